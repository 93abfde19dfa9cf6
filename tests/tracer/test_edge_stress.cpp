// Stress test of watertightness (no ray may leak, src/tracer/README.md): rays aimed at points on and
// beside the edges and corners of every generated sample's triangles, 1 to 10^4 lifts away
// (SurfaceScene::lift), from random, grazing and near-horizon directions, traced with and without
// clear starts (SurfaceScene::clear_start). No ray may cross a facet from behind or fall through.
// 10.8 million rays, ~17 s on one core. Without the tracer's floor exit (a query leaving by the
// box floor goes on without end) and slip retries (a run of queries that slipped past a vertex is
// traced again) up to 1756 of 100000 rays per case leak (tests/tracer/test_path_tracer.cpp and
// test_sample_tracer.cpp hold one focused test per fault).
#include "common/traced_sample.h"
#include "core/conventions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <string>

using namespace gonio;
using namespace gonio::tracer;

namespace {

enum class Directions { Random, Grazing, NearHorizon };

const char* name_of(Directions directions) {
  switch (directions) {
    case Directions::Random: return "random";
    case Directions::Grazing: return "grazing";
    case Directions::NearHorizon: return "near-horizon";
  }
  return "";
}

// ωi of a ray: uniform in solid angle (random), θ in [85°, 89.99°] (grazing) or cos θ in (0, 1e-3]
// (near the horizon); φ uniform.
glm::dvec3 incident_direction(Directions directions, RayRandomStream& random) {
  double cos_theta = 0.0;
  switch (directions) {
    case Directions::Random: cos_theta = 1.0 - random.uniform(); break;
    case Directions::Grazing:
      cos_theta = std::cos(radians_from_degrees(85.0 + 4.99 * random.uniform()));
      break;
    case Directions::NearHorizon: cos_theta = 1e-3 * (1.0 - random.uniform()); break;
  }
  const double sin_theta = std::sqrt(1.0 - cos_theta * cos_theta), phi = 2.0 * kPi * random.uniform();
  return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}

// Traces `rays` rays at `scene` aimed at a random triangle's edge or corner: exactly on it, or
// 1 to 10^4 lifts from it, into the triangle or out of it. Returns the tally.
TraceResult trace_at_edges(const TraceTarget& target, Directions directions, std::uint64_t rays, std::uint64_t seed) {
  const SurfaceScene& scene = *target.scene;
  TraceSettings settings;
  settings.rays = rays;
  settings.seed = seed;
  // The hooks run in ray order on one thread per block (the V-cavity's frame point first): the
  // entry point knows the ray's direction in the scene.
  thread_local RayFrame cavity_frame;
  thread_local glm::dvec3 towards_surface_scene;
  if (target.frame_per_ray) {
    settings.frame_point = [&](std::uint64_t, RayRandomStream& random) {
      const glm::dvec2 u(random.uniform(), random.uniform());
      cavity_frame = target.frame_per_ray(u);
      return u;
    };
  }
  settings.incident_direction_per_ray = [&](std::uint64_t, RayRandomStream& random) {
    const glm::dvec3 wi = incident_direction(directions, random);
    const RayFrame& frame = target.frame_per_ray ? cavity_frame : target.frame;
    towards_surface_scene = glm::normalize(frame.scene_from_sample * -wi);
    return wi;
  };
  settings.entry_point = [&](std::uint64_t, RayRandomStream& random) {
    const auto triangle = static_cast<std::uint32_t>(random.uniform() * static_cast<double>(scene.triangle_count()));
    const int edge = static_cast<int>(3.0 * random.uniform());
    const double along = random.uniform(), mode = random.uniform(), offset_draw = random.uniform();
    // The aim on edge `edge` (barycentric (u, v): v = 0, u + v = 1, u = 0), at a corner 1 in 8.
    const double s = mode < 0.125 ? 0.0 : along;
    const glm::dvec2 on_edge =
        edge == 0 ? glm::dvec2(s, 0.0) : (edge == 1 ? glm::dvec2(1.0 - s, s) : glm::dvec2(0.0, s));
    glm::dvec3 aim = scene.point_on_triangle(triangle, on_edge.x, on_edge.y);
    if (mode >= 0.25) {  // 3 in 4 beside the edge, into the triangle (towards its centroid) or out of it
      const glm::dvec3 centroid = scene.point_on_triangle(triangle, 1.0 / 3.0, 1.0 / 3.0);
      const double distance = scene.lift() * std::pow(1e4, offset_draw) * (mode < 0.625 ? 1.0 : -1.0);
      aim += distance * glm::normalize(centroid - aim);
    }
    return gonio::testing::entry_towards(scene, aim, towards_surface_scene);
  };
  return trace(target, settings);
}

struct StressCase {
  std::string spec;
  std::uint64_t rays;
};

void PrintTo(const StressCase& stress, std::ostream* out) { *out << stress.spec; }

class EdgeStress : public ::testing::TestWithParam<StressCase> {};

TEST_P(EdgeStress, NoRayLeaks) {
  const StressCase& stress = GetParam();
  gonio::testing::TracedSampleFixture fixture(stress.spec);
  // The same tile traced as an imported mesh would be: no clear starts.
  TileBounds bounds = tile_bounds_of(fixture.surface);
  bounds.heightfield = false;
  const SurfaceScene plain_scene(fixture.device, fixture.surface.mesh, bounds);
  TraceTarget plain = fixture.sample.target();
  plain.scene = &plain_scene;
  for (const TraceTarget* target : {&fixture.sample.target(), static_cast<const TraceTarget*>(&plain)}) {
    for (const Directions directions : {Directions::Random, Directions::Grazing, Directions::NearHorizon}) {
      SCOPED_TRACE(std::string(name_of(directions)) + (target == &plain ? ", no clear starts" : ", clear starts"));
      const TraceResult result = trace_at_edges(*target, directions, stress.rays, 11);
      EXPECT_EQ(result.energy.leaked_rays, 0u);
      EXPECT_EQ(result.energy.leaked[0], 0.0);
      EXPECT_EQ(result.energy.missed[0], 0.0);
      EXPECT_NEAR(result.energy.escaped[0] + result.energy.truncated[0], 1.0, 1e-12);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    GeneratedSamples, EdgeStress,
    ::testing::Values(StressCase{"vgroove:angle=45", 100000}, StressCase{"vgroove:angle=80", 100000},
                      StressCase{"vgroove:angle=89", 100000},
                      StressCase{"vgroove:distribution=beckmann,alpha=0.5,grooves=64", 100000},
                      StressCase{"vgroove:distribution=beckmann,alpha=3,grooves=64", 100000},
                      StressCase{"vgroove:distribution=ggx,alpha=0.3,grooves=1024,axis=30", 100000},
                      StressCase{"pyramids:angle=30", 100000}, StressCase{"pyramids:angle=54", 100000},
                      StressCase{"pyramids:angle=80", 100000}, StressCase{"pyramids:angle=89", 100000},
                      StressCase{"pyramids:angle=60,inverted=1", 100000},
                      StressCase{"pyramids:angle=85,inverted=1", 100000}, StressCase{"crossed:angle=50", 100000},
                      StressCase{"crossed:angle=85", 100000}, StressCase{"gaussian:slope=0.5,size=64", 100000},
                      StressCase{"gaussian:slope=2,size=64", 100000},
                      StressCase{"vcavity:distribution=beckmann,alpha=0.5", 100000},
                      StressCase{"vcavity:distribution=ggx,alpha=2", 100000}),
    [](const ::testing::TestParamInfo<StressCase>& info) {
      std::string name = info.param.spec;
      for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      }
      return name;
    });

}  // namespace
