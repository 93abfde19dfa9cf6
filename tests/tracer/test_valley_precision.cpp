// Watertightness where float precision is coarse next to the features: a grating of 32768 unit
// grooves (131k triangles, the bench's groove mesh size) is a tile 32768 wide, so a float ray
// origin is only good to ~1e-3 there while a bounce point may lie 1e-5 from a valley line. A ray
// that bounces that close to a valley must still meet the facet across the valley: no ray may
// leak (src/tracer/README.md).
#include "core/conventions.h"
#include "geometry/vgroove.h"
#include "tracer/path_tracer.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace gonio;
using namespace gonio::tracer;

namespace {

struct WideGrating {
  static constexpr std::size_t kGrooves = 32768;
  double facet_angle_rad;
  EmbreeDevice device;
  SurfaceScene scene;
  TraceTarget target;

  static TileBounds bounds(double facet_angle_rad, bool heightfield) {
    TileBounds tile;
    tile.periodic = true;
    tile.heightfield = heightfield;  // as generated samples are traced; false: as an imported mesh
    tile.tile_min = {0.0, 0.0};
    tile.tile_size = {double(kGrooves), double(kGrooves)};
    tile.z_min = -0.5 * std::tan(facet_angle_rad), tile.z_max = 0.0;
    return tile;
  }
  WideGrating(double facet_angle_deg, bool heightfield)
      : facet_angle_rad(radians_from_degrees(facet_angle_deg)),
        scene(device,
              geometry::make_vgroove_grating_tile(std::vector<double>(kGrooves, facet_angle_rad), double(kGrooves)),
              bounds(facet_angle_rad, heightfield)) {
    target.scene = &scene;
  }
};

// Rays at θi, φi = 0 (travelling towards −x) aimed at the rising facet of a random valley, hitting
// it at a distance s ∈ (0, max_offset) from the valley line x = k + ½: their reflection goes
// straight into the facet across the valley, so none may escape after one bounce, and none leak.
// With and without clear starts (SurfaceScene::clear_start).
void expect_valley_bounces_are_watertight(double facet_angle_deg, double theta_deg, double max_offset,
                                          std::uint64_t rays, bool heightfield) {
  WideGrating grating(facet_angle_deg, heightfield);
  const double slope = std::tan(grating.facet_angle_rad);
  const double depth = 0.5 * slope;
  TraceSettings settings;
  settings.incident_direction = direction_from_degrees(theta_deg, 0.0);
  settings.rays = rays;
  settings.seed = 11;
  const glm::dvec3 down = -settings.incident_direction;
  const double width = double(WideGrating::kGrooves);
  settings.entry_point = [&](std::uint64_t, RayRandomStream& random) {
    const double valley = std::floor(random.uniform() * width) + 0.5;
    const double s = max_offset * random.uniform();
    const glm::dvec3 hit(valley + s, random.uniform() * width, -depth + s * slope);
    const glm::dvec3 aim = hit + down * ((0.0 - hit.z) / down.z);  // where the ray crosses z = 0
    return glm::dvec2(aim.x / width - std::floor(aim.x / width), aim.y / width - std::floor(aim.y / width));
  };
  const TraceResult result = trace(grating.target, settings);
  SCOPED_TRACE("facet " + std::to_string(facet_angle_deg) + " theta " + std::to_string(theta_deg) +
               (heightfield ? "" : ", no clear starts"));
  EXPECT_EQ(result.energy.leaked_rays, 0u);
  EXPECT_EQ(result.energy.leaked[0], 0.0);
  EXPECT_NEAR(result.energy.escaped[0], 1.0, 1e-12);
  // The rays whose float ray meets the rising facet first go on to the facet across the valley
  // (the others, aimed closer to the valley line than float resolution, meet that one first).
  ASSERT_GE(result.energy.bounce_energy.size(), 3u);
  EXPECT_LT(result.energy.bounce_energy[1][0], 0.75);
}

void expect_valley_bounces_are_watertight(double facet_angle_deg, double theta_deg, double max_offset,
                                          std::uint64_t rays) {
  for (const bool heightfield : {true, false})
    expect_valley_bounces_are_watertight(facet_angle_deg, theta_deg, max_offset, rays, heightfield);
}

}  // namespace

// The configuration of the bench's groove mesh (Beckmann α = 0.5 slopes there; 35.6° is one of
// them), θi = 30°.
TEST(ValleyPrecision, BouncesNextToValleyLinesOfAWideTileNeverLeak) {
  expect_valley_bounces_are_watertight(35.6, 30.0, 1e-4, 20000);
}

// Without the neighbour test (SurfaceScene::nearest_concave_neighbour_hit) about 3 in 10 of the
// 60° rays fall through the tile under the valley line.
TEST(ValleyPrecision, SteepAndShallowGroovesAtOtherIncidences) {
  expect_valley_bounces_are_watertight(60.0, 0.0, 1e-3, 10000);
  expect_valley_bounces_are_watertight(45.0, 0.0, 1e-3, 10000);
  expect_valley_bounces_are_watertight(20.0, 55.0, 1e-5, 10000);
}
