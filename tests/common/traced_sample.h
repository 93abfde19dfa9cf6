#pragma once
// A sample ready to trace in a test: its Embree device, the microsurface of a SPEC, the scene; and
// rays aimed at a point of it.
#include "common/scratch_files.h"
#include "geometry/microsurface.h"
#include "tracer/embree_device.h"
#include "tracer/sample_tracer.h"

#include <glm/glm.hpp>

#include <fstream>

#include <string>

namespace gonio::testing {

struct TracedSampleFixture {
  tracer::EmbreeDevice device;
  geometry::Microsurface surface;
  tracer::TracedSample sample;
  explicit TracedSampleFixture(const std::string& spec)
      : surface(geometry::make_microsurface(spec)), sample(device, surface) {}
};

// The entry point (TraceSettings::entry_point) of a ray going `towards_surface` (scene frame) through
// the point `aim` (scene coordinates) of a periodic tile: where it crosses the tile's top.
inline glm::dvec2 entry_towards(const tracer::SurfaceScene& scene, const glm::dvec3& aim,
                                const glm::dvec3& towards_surface) {
  const glm::dvec3 top = aim + towards_surface * ((scene.upper().z - aim.z) / towards_surface.z);
  const glm::dvec2 unit = (glm::dvec2(top) - glm::dvec2(scene.lower())) / scene.period();
  return unit - glm::floor(unit);
}

// A square pyramid over [0, 1]², apex at height `height` (mm), written as an OBJ into the scratch
// directory `directory_name`: a finite (non-periodic) mesh that covers its whole rectangle.
inline std::string write_pyramid_obj(const std::string& directory_name, double height) {
  const auto file = fresh_directory(directory_name) / "pyramid.obj";
  std::ofstream(file) << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 " << height
                      << "\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n";
  return file.string();
}

}  // namespace gonio::testing
