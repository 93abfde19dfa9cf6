// The path tracer on hand-built tiles: bounce counts of mirror V-grooves, watertightness at
// ridges, valleys and vertices, energy conservation, Fresnel on a flat facet, determinism.
#include "core/conventions.h"
#include "geometry/pyramids.h"
#include "optics/fresnel.h"
#include "tracer/path_tracer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <numeric>

using namespace gonio;
using namespace gonio::tracer;

namespace {

// A heightfield tile over [0, 1]² from a profile z(x) sampled at xs (constant along y): two
// counter-clockwise triangles per strip, so normals point up.
geometry::TriMesh profile_tile(const std::vector<double>& xs, const std::vector<double>& zs) {
  geometry::TriMesh mesh;
  std::vector<geometry::TriMesh::VertexHandle> front, back;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    front.push_back(mesh.add_vertex({xs[i], 0.0, zs[i]}));
    back.push_back(mesh.add_vertex({xs[i], 1.0, zs[i]}));
  }
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    mesh.add_face(front[i], front[i + 1], back[i + 1]);
    mesh.add_face(front[i], back[i + 1], back[i]);
  }
  return mesh;
}

// One symmetric V-groove of facet angle θ: rims at x = 0 and 1 (z = 0), valley at x = ½.
geometry::TriMesh vgroove_tile(double facet_angle_deg) {
  return profile_tile({0.0, 0.5, 1.0}, {0.0, -0.5 * std::tan(radians_from_degrees(facet_angle_deg)), 0.0});
}

// The test tiles are generated heightfields: traced, by default, as generated samples are (with
// clear starts, SurfaceScene::clear_start); heightfield = false traces them as an imported mesh.
TileBounds unit_tile(const geometry::TriMesh& mesh, bool heightfield = true) {
  TileBounds bounds;
  bounds.periodic = true;
  bounds.heightfield = heightfield;
  bounds.tile_min = {0.0, 0.0};
  bounds.tile_size = {1.0, 1.0};
  bounds.z_min = INFINITY, bounds.z_max = -INFINITY;
  for (auto v : mesh.vertices()) {
    bounds.z_min = std::min(bounds.z_min, mesh.point(v)[2]);
    bounds.z_max = std::max(bounds.z_max, mesh.point(v)[2]);
  }
  return bounds;
}

struct Fixture {
  EmbreeDevice device;
  SurfaceScene scene;
  TraceTarget target;
  explicit Fixture(const geometry::TriMesh& mesh, bool heightfield = true)
      : scene(device, mesh, unit_tile(mesh, heightfield)) {
    target.scene = &scene;
  }
};

TraceSettings settings_at(double theta_deg, double phi_deg, std::uint64_t rays) {
  TraceSettings settings;
  settings.incident_direction = direction_from_degrees(theta_deg, phi_deg);
  settings.rays = rays;
  settings.seed = 7;
  return settings;
}

double energy_sum(const EnergyTally& e, std::size_t w = 0) {
  return e.escaped[w] + e.absorbed[w] + e.truncated[w] + e.missed[w] + e.leaked[w];
}

}  // namespace

TEST(MirrorVGroove, FortyFiveDegreesAtNormalIncidenceLeavesAfterExactlyTwoBounces) {
  Fixture f(vgroove_tile(45.0));
  const auto result = trace(f.target, settings_at(0.0, 0.0, 20000));
  ASSERT_GE(result.energy.bounce_energy.size(), 3u);
  EXPECT_EQ(result.energy.bounce_energy[2][0], 1.0);
  EXPECT_EQ(result.energy.bounce_energy.size(), 3u);  // nothing after more than 2 bounces
  EXPECT_EQ(result.energy.escaped[0], 1.0);
  EXPECT_EQ(result.energy.leaked_rays, 0u);
}

TEST(MirrorVGroove, SixtyDegreesAtNormalIncidenceLeavesAfterExactlyThreeBounces) {
  Fixture f(vgroove_tile(60.0));
  const auto result = trace(f.target, settings_at(0.0, 0.0, 20000));
  ASSERT_EQ(result.energy.bounce_energy.size(), 4u);
  EXPECT_EQ(result.energy.bounce_energy[3][0], 1.0);
  EXPECT_EQ(result.energy.leaked_rays, 0u);
}

// Away from triangle borders a bounce costs one Embree query: the lifted, unfiltered query's
// answer stands. At normal incidence into a 45° groove every path asks exactly three (down, across
// the valley, up and out); a lifted query that had to be asked again with the filter (a lift that
// left the origin behind its facet, say) would add one.
TEST(UnfilteredQueries, ABounceAwayFromBordersCostsOneQuery) {
  Fixture f(vgroove_tile(45.0));
  const std::uint64_t rays = 20000;
  const auto result = trace(f.target, settings_at(0.0, 0.0, rays));
  EXPECT_EQ(result.energy.bounce_energy[2][0], 1.0);
  EXPECT_GE(result.energy.embree_queries, 3 * rays);
  EXPECT_LE(result.energy.embree_queries, 3 * rays + rays / 1000);
}

// The clearance a bounce point needs for a lifted, unfiltered query is set per triangle by its own
// sharpest valley: a wide valley needs none beyond near_border_distance(), even in a tile that
// also holds a sharp one. Two grooves, 80° and 20°; rays at normal incidence hit a facet a few
// near_border_distance()s from its valley: inside the 80° valley's clearance (~4e-6 here, ~3x
// more), outside the 20° valley's. From the 20° groove every path leaves after one bounce by two
// unfiltered queries; in the 80° groove the same distance takes the filter.
TEST(UnfilteredQueries, TheClearanceIsSetByTheTrianglesOwnValleys) {
  const double sharp = 80.0, wide = 20.0;
  const auto depth = [](double angle_deg) { return -0.25 * std::tan(radians_from_degrees(angle_deg)); };
  Fixture f(profile_tile({0.0, 0.25, 0.5, 0.75, 1.0}, {0.0, depth(sharp), 0.0, depth(wide), 0.0}));
  const double in_plane = 4.0 * f.scene.near_border_distance();
  const std::uint64_t rays = 2000;
  const auto near_valley = [&](double valley_x, double angle_deg) {
    auto settings = settings_at(0.0, 0.0, rays);
    const double offset = in_plane * std::cos(radians_from_degrees(angle_deg));  // horizontal
    settings.entry_point = [=](std::uint64_t ray, RayRandomStream& random) {
      return glm::dvec2(valley_x + (ray % 2 == 0 ? offset : -offset), 0.25 + 0.5 * random.uniform());
    };
    return trace(f.target, settings);
  };
  const auto wide_groove = near_valley(0.75, wide);
  ASSERT_EQ(wide_groove.energy.bounce_energy.size(), 2u);
  EXPECT_EQ(wide_groove.energy.bounce_energy[1][0], 1.0);
  EXPECT_EQ(wide_groove.energy.embree_queries, 2 * rays);
  EXPECT_EQ(wide_groove.energy.filtered_queries, 0u);
  const auto sharp_groove = near_valley(0.25, sharp);
  EXPECT_GE(sharp_groove.energy.filtered_queries, rays);
  EXPECT_EQ(sharp_groove.energy.leaked_rays, 0u);
  EXPECT_EQ(sharp_groove.energy.escaped[0], 1.0);
}

namespace {

// A bumpy profile: an irregular heightfield with valleys and ridges of many angles (up to ~80°).
geometry::TriMesh bumpy_tile() {
  std::vector<double> xs, zs;
  const int n = 24;
  for (int i = 0; i <= n; ++i) {
    xs.push_back(static_cast<double>(i) / n);
    zs.push_back(i == n ? 0.0 : 0.1 * std::sin(7.0 * i) + 0.05 * std::cos(13.0 * i * i));
  }
  zs[n] = zs[0];  // periodic
  return profile_tile(xs, zs);
}

struct RecordingSink : EscapeSink {
  std::vector<EscapedRay> rays;
  std::vector<std::vector<double>> weights;
  void record(const EscapedRay& ray) override {
    rays.push_back(ray);
    weights.emplace_back(ray.weights.begin(), ray.weights.end());
  }
};

// Traces `f` from θi = 0°, 30°, 70° at each azimuth with `rays` rays whose entry points `aim`
// chooses (given the ray and its downward direction), and expects no leak and no lost energy.
using AimedEntry = std::function<glm::dvec2(std::uint64_t ray, RayRandomStream& random, const glm::dvec3& down)>;
void expect_no_leaks(const Fixture& f, const std::string& name, std::initializer_list<double> phis, std::uint64_t rays,
                     const AimedEntry& aim) {
  for (const double theta : {0.0, 30.0, 70.0}) {
    for (const double phi : phis) {
      auto settings = settings_at(theta, phi, rays);
      const glm::dvec3 down = -direction_from_degrees(theta, phi);
      settings.entry_point = [&](std::uint64_t ray, RayRandomStream& random) { return aim(ray, random, down); };
      const auto result = trace(f.target, settings);
      SCOPED_TRACE(name + " theta " + std::to_string(theta) + " phi " + std::to_string(phi));
      EXPECT_EQ(result.energy.leaked_rays, 0u);
      EXPECT_EQ(result.energy.leaked[0], 0.0);
      EXPECT_NEAR(result.energy.escaped[0], 1.0, 1e-12);
    }
  }
}

// Traces `rays` rays from (θ, φ), each aimed at the point aim(ray, random) of a unit tile whose top
// is z = 0: it enters where it crosses the top on its way there.
TraceResult trace_aimed(const Fixture& f, double theta_deg, double phi_deg, std::uint64_t rays,
                        const std::function<glm::dvec3(std::uint64_t, RayRandomStream&)>& aim) {
  auto settings = settings_at(theta_deg, phi_deg, rays);
  const glm::dvec3 down = -settings.incident_direction;
  settings.entry_point = [&](std::uint64_t ray, RayRandomStream& random) {
    const glm::dvec3 point = aim(ray, random);
    const glm::dvec3 top = point + down * ((0.0 - point.z) / down.z);
    return glm::dvec2(top.x - std::floor(top.x), top.y - std::floor(top.y));
  };
  return trace(f.target, settings);
}

}  // namespace

// Rays aimed exactly at ridge lines (the tile border, z = 0), valley lines and vertices (corners
// of the tile), and at ±1e-9 around them, must neither slip through the mesh nor lose energy.
TEST(Watertight, RaysAimedAtRidgesValleysAndVerticesNeverLeak) {
  for (const bool heightfield : {true, false}) {
    for (const double facet_angle : {45.0, 60.0, 85.0}) {
      Fixture f(vgroove_tile(facet_angle), heightfield);
      const double depth = 0.5 * std::tan(radians_from_degrees(facet_angle));
      const std::string name = "facet " + std::to_string(facet_angle) + (heightfield ? "" : ", no clear starts");
      expect_no_leaks(f, name, {0.0, 90.0, 200.0}, 6000,
                      [&](std::uint64_t ray, RayRandomStream& random, const glm::dvec3& down) {
                        const double offsets[] = {0.0, 1e-9, -1e-9, 1e-12};
                        const double offset = offsets[ray % 4];
                        const double y = (ray / 4) % 3 == 0 ? 0.0 : random.uniform();  // every third: a vertex
                        double x;
                        if ((ray / 12) % 2 == 0) {
                          x = offset;  // ridge line: the rim at the tile border, on the top plane
                        } else {       // valley line x = ½, z = −depth, seen on the top plane along the ray
                          x = 0.5 + offset + down.x * depth / down.z;
                        }
                        const double y_top = y + down.y * ((ray / 12) % 2 == 0 ? 0.0 : depth / down.z);
                        return glm::dvec2(x - std::floor(x), y_top - std::floor(y_top));
                      });
    }
  }
}

// Rays grazing along the grooves of a grating, aimed at a facet exactly where it crosses the y
// wrap plane (and 1e-9, 1e-12 beside it): the facet's boundary edge there is not shared with any
// triangle of the scene, and a float ray could pass just outside it before the wrap and again
// after it, then fall through. A surface constant along y reaches past its y wrap planes instead
// (SurfaceScene's constructor), so the ray meets the facet inside a triangle.
TEST(Watertight, RaysGrazingAlongTheGroovesAcrossTheWrapPlaneNeverLeak) {
  for (const double facet_angle : {30.0, 60.0}) {
    Fixture f(vgroove_tile(facet_angle));
    const double slope = std::tan(radians_from_degrees(facet_angle));
    for (const double theta : {80.0, 87.0, 89.0, 89.9}) {
      for (const double phi : {60.0, 85.0, 89.0, 95.0, 120.0, 265.0, 271.0}) {
        const auto result = trace_aimed(f, theta, phi, 4000, [&](std::uint64_t ray, RayRandomStream& random) {
          const double offsets[] = {0.0, 1e-9, -1e-9, 1e-12};
          const double x = 0.02 + 0.46 * random.uniform();  // on the facet falling from x = 0 to ½
          return glm::dvec3(x, 1.0 + offsets[ray % 4], -x * slope);
        });
        SCOPED_TRACE("facet " + std::to_string(facet_angle) + " theta " + std::to_string(theta) + " phi " +
                     std::to_string(phi));
        EXPECT_EQ(result.energy.leaked_rays, 0u);
        EXPECT_EQ(result.energy.leaked[0], 0.0);
        EXPECT_NEAR(result.energy.escaped[0], 1.0, 1e-12);
      }
    }
  }
}

// A valley on the box floor, met by rays grazing along it: aimed exactly at the valley line of a
// groove tile, nearly parallel to both its facets, a ray meets them within rounding of the floor,
// and Embree's float t may round past the floor (by ~1e-7·scale/|d·n|, far more than the query's
// margin). A query that leaves by the floor goes on without end (nothing lies below it).
TEST(Watertight, RaysGrazingAlongAValleyOnTheFloorNeverLeak) {
  for (const double facet_angle : {45.0, 80.0}) {
    Fixture f(vgroove_tile(facet_angle));
    const double depth = 0.5 * std::tan(radians_from_degrees(facet_angle));
    for (const double theta : {80.0, 85.0, 89.0}) {
      for (const double phi : {89.5, 90.0, 90.03, 269.97, 271.0}) {
        const auto result = trace_aimed(f, theta, phi, 4000, [&](std::uint64_t, RayRandomStream& random) {
          return glm::dvec3(0.5, random.uniform(), -depth);  // on the valley line
        });
        SCOPED_TRACE("facet " + std::to_string(facet_angle) + " theta " + std::to_string(theta) + " phi " +
                     std::to_string(phi));
        EXPECT_EQ(result.energy.leaked_rays, 0u);
        EXPECT_EQ(result.energy.slip_retries, 0u);  // found at once, not on a retry after falling through
        EXPECT_NEAR(result.energy.escaped[0], 1.0, 1e-12);
      }
    }
  }
}

// A valley on the periodic tile's border: the pyramid array's bases meet at x = 0 and y = 0, so
// the facet across such a valley is met only after the ray wraps around the tile. Rays aimed
// exactly at those valleys and the corner, at ±1e-9 around them, and rays bouncing within 1e-6 of
// a border valley (their reflection crosses the border into the facet beyond) neither leak nor
// lose energy.
TEST(Watertight, ValleysOnThePeriodicTileBorderNeverLeak) {
  for (const bool heightfield : {true, false}) {
    for (const double facet_angle : {45.0, 60.0, 80.0}) {
      Fixture f(geometry::make_pyramid_tile(radians_from_degrees(facet_angle), false), heightfield);
      // Each face's base edge is a border valley: the opposite face's copy lies across it.
      EXPECT_EQ(f.scene.border_copy_count(), 4u);
      EXPECT_EQ(f.scene.triangle_count(), 4u);
      const double apex_height = 0.5 * std::tan(radians_from_degrees(facet_angle));  // above the valleys
      const std::string name = "pyramids " + std::to_string(facet_angle) + (heightfield ? "" : ", no clear starts");
      expect_no_leaks(f, name, {0.0, 45.0, 200.0}, 8000,
                      [&](std::uint64_t ray, RayRandomStream& random, const glm::dvec3& down) {
                        const double offsets[] = {0.0, 1e-9, -1e-9, 1e-12};
                        const double along = random.uniform();
                        glm::dvec3 hit;  // on a valley line (the base z = 0), or on a facet just beside it
                        switch (ray % 4) {
                          case 0: hit = {offsets[(ray / 4) % 4], along, 0.0}; break;  // the valley x = 0
                          case 1: hit = {along, offsets[(ray / 4) % 4], 0.0}; break;  // the valley y = 0
                          case 2: hit = {offsets[(ray / 4) % 4], offsets[(ray / 16) % 4], 0.0}; break;  // the corner
                          default: {  // on the facet rising from x = 0 (|y − ½| < ½ − s), s < 1e-6 from
                                      // the valley
                            const double s = 1e-6 * random.uniform();
                            hit = {s, 0.25 + 0.5 * along, s * 2.0 * apex_height};
                          }
                        }
                        // Where the ray crosses the top plane (the apex height) on its way to `hit`.
                        const glm::dvec3 top = hit + down * ((apex_height - hit.z) / down.z);
                        return glm::dvec2(top.x - std::floor(top.x), top.y - std::floor(top.y));
                      });
    }
  }
}

// Border copies only where a valley lies on the border: none for tiles whose border lines are
// rims or ridges (groove tiles, the bumpy profile, inverted pyramids, crossed grooves; the border
// edges across a groove are shared with coplanar facets).
TEST(Watertight, BorderCopiesOnlyWhereAValleyLiesOnTheBorder) {
  EXPECT_EQ(Fixture(vgroove_tile(60.0)).scene.border_copy_count(), 0u);
  EXPECT_EQ(Fixture(bumpy_tile()).scene.border_copy_count(), 0u);
  EXPECT_EQ(Fixture(geometry::make_pyramid_tile(radians_from_degrees(50.0), true)).scene.border_copy_count(), 0u);
  EXPECT_EQ(Fixture(geometry::make_crossed_vgroove_tile(radians_from_degrees(50.0))).scene.border_copy_count(), 0u);
}

namespace {

// Traces rays that bounce off the facet falling towards +x into the valley at x = valley_x (its
// slope `facet_rad`, its normal leaning towards +x), 1 to 30 lifts from the valley along the
// facet, and leave it in direction `reflected`.
TraceResult trace_from_beside_a_valley(const Fixture& f, double facet_rad, double valley_x,
                                       const glm::dvec3& reflected) {
  const double depth = valley_x * std::tan(facet_rad);
  const glm::dvec3 facet_normal(std::sin(facet_rad), 0.0, std::cos(facet_rad));
  const glm::dvec3 down = reflected - 2.0 * glm::dot(reflected, facet_normal) * facet_normal;
  EXPECT_LT(down.z, 0.0);
  TraceSettings settings;
  settings.incident_direction = -down;
  settings.rays = 20000;
  const double lift = f.scene.lift();
  settings.entry_point = [&](std::uint64_t, RayRandomStream& random) {
    const double from_valley = lift * std::pow(30.0, random.uniform());
    const glm::dvec3 hit(valley_x - from_valley * std::cos(facet_rad), 0.2 + 0.6 * random.uniform(),
                         -depth + from_valley * std::sin(facet_rad));
    const glm::dvec3 top = hit + down * ((0.0 - hit.z) / down.z);  // where it crosses the tile's top, z = 0
    return glm::dvec2(top.x - std::floor(top.x), top.y);
  };
  return trace(f.target, settings);
}

// Every ray went on into the facet across the valley, and none leaked.
void expect_all_met_the_facet_across(const TraceResult& result) {
  EXPECT_EQ(result.energy.leaked_rays, 0u);
  EXPECT_EQ(result.energy.escaped[0], 1.0);
  ASSERT_GE(result.energy.bounce_energy.size(), 3u);
  EXPECT_EQ(result.energy.bounce_energy[1][0], 0.0);
}

}  // namespace

// Clear starts (SurfaceScene::clear_start) must never skip a facet. The tightest case: a ray
// leaving a shallow facet (10°) almost parallel to it, towards a near-vertical wall (89°) across
// the valley, from a few lifts beyond the valley's clearance. The wall is then only ~1 % further
// along the ray than the clear radius, while the lift moves the origin towards it: without the
// margin (SurfaceScene::kClearStartMarginLifts) some of these rays pass the wall and leak (checked).
TEST(ClearStarts, ARaySkimmingTowardsASteepWallStillMeetsIt) {
  const double shallow = radians_from_degrees(10.0), wall = radians_from_degrees(89.0);
  const double valley_x = 0.1, depth = valley_x * std::tan(shallow);
  Fixture f(profile_tile({0.0, valley_x, valley_x + depth / std::tan(wall), 1.0}, {0.0, -depth, 0.0, 0.0}));
  const double skim = radians_from_degrees(0.5);  // the reflected ray's elevation above the horizontal
  const auto result = trace_from_beside_a_valley(f, shallow, valley_x, {std::cos(skim), 0.0, std::sin(skim)});
  expect_all_met_the_facet_across(result);
  EXPECT_EQ(result.energy.filtered_queries, 0u);  // from beyond the clearance: lifted queries
}

// A lifted query's origin is up to lift·|n_i|/|d_i| further than its bounce point from the plane
// it leaves the box by; the query must go that much further. In a shallow valley on the box floor
// (5° grooves), a ray leaving a facet a few lifts from the valley, 3° downwards towards the facet
// across it, meets that facet just above the floor: a lifted query that ended where the bounce
// point's ray meets the floor would let the ray fall through.
TEST(LiftedQueries, ReachTheBoxFloorFromTheLiftedOrigin) {
  const double descent = radians_from_degrees(3.0);
  Fixture f(vgroove_tile(5.0));
  expect_all_met_the_facet_across(
      trace_from_beside_a_valley(f, radians_from_degrees(5.0), 0.5, {std::cos(descent), 0.0, -std::sin(descent)}));
}

// With clear starts the tracer meets the same facets at the same points as from the lifted point
// alone: the same energies, bounce by bounce, and the same number of queries.
TEST(ClearStarts, GiveTheSameResultsAsStartingFromTheLiftedPoint) {
  const std::complex<double> gold(0.43, 2.455);
  std::vector<std::pair<std::string, geometry::TriMesh>> tiles;
  tiles.emplace_back("vgroove 60", vgroove_tile(60.0));
  tiles.emplace_back("vgroove 85", vgroove_tile(85.0));
  tiles.emplace_back("bumpy", bumpy_tile());
  tiles.emplace_back("pyramids 60", geometry::make_pyramid_tile(radians_from_degrees(60.0), false));
  tiles.emplace_back("crossed 50", geometry::make_crossed_vgroove_tile(radians_from_degrees(50.0)));
  for (auto& [name, mesh] : tiles) {
    Fixture with(mesh, true), without(mesh, false);
    ASSERT_TRUE(with.scene.heightfield());
    ASSERT_FALSE(without.scene.heightfield());
    for (const double theta : {0.0, 40.0, 80.0, 89.9}) {
      SCOPED_TRACE(name + " theta " + std::to_string(theta));
      auto settings = settings_at(theta, 23.0, 20000);
      settings.eta = {gold};
      const auto a = trace(with.target, settings), b = trace(without.target, settings);
      EXPECT_TRUE(a.used.clear_starts);
      EXPECT_FALSE(b.used.clear_starts);
      EXPECT_EQ(a.energy.escaped, b.energy.escaped);
      EXPECT_EQ(a.energy.absorbed, b.energy.absorbed);
      EXPECT_EQ(a.energy.bounce_energy, b.energy.bounce_energy);
      EXPECT_EQ(a.energy.embree_queries, b.energy.embree_queries);
      EXPECT_EQ(a.energy.leaked_rays, 0u);
    }
  }
}

// F = 1: all the energy leaves, at every incidence up to 89.9°, in steep grooves too.
// An 85° groove needs ~18 bounces at normal incidence; the default cap (1000) is never reached.
TEST(EnergyConservation, PerfectMirrorsReturnAllEnergyAtEveryIncidence) {
  std::vector<std::pair<std::string, geometry::TriMesh>> tiles;
  tiles.emplace_back("vgroove 45", vgroove_tile(45.0));
  tiles.emplace_back("vgroove 85", vgroove_tile(85.0));
  tiles.emplace_back("bumpy", bumpy_tile());
  tiles.emplace_back("flat", profile_tile({0.0, 1.0}, {0.0, 0.0}));
  for (auto& [name, mesh] : tiles) {
    for (const bool heightfield : {true, false}) {
      Fixture f(mesh, heightfield);
      SCOPED_TRACE(heightfield ? "clear starts" : "no clear starts");
      std::uint64_t most_bounces = 0;
      for (const double theta : {0.0, 30.0, 60.0, 85.0, 89.9}) {
        for (const double phi : {0.0, 37.0}) {
          const auto result = trace(f.target, settings_at(theta, phi, 4000));
          SCOPED_TRACE(name + " theta " + std::to_string(theta) + " phi " + std::to_string(phi));
          EXPECT_NEAR(result.energy.escaped[0], 1.0, 1e-12);
          EXPECT_EQ(result.energy.truncated[0], 0.0);
          EXPECT_EQ(result.energy.leaked_rays, 0u);
          const auto& per_bounce = result.energy.bounce_energy;
          const double bounce_sum = std::accumulate(per_bounce.begin(), per_bounce.end(), 0.0,
                                                    [](double s, const auto& e) { return s + e[0]; });
          EXPECT_NEAR(bounce_sum, 1.0, 1e-12);
          most_bounces = std::max(most_bounces, result.energy.max_bounces_seen);
        }
      }
      RecordProperty(name + " max bounces", static_cast<int>(most_bounces));
      if (name == "vgroove 85") {
        EXPECT_GE(most_bounces, 18u);  // normal incidence: ⌈90/(90−85)⌉ = 18 bounces
        EXPECT_LT(most_bounces, 1000u);
      }
    }
  }
}

// A flat facet returns exactly the Fresnel reflectance (every ray bounces once).
// Published check: R(0°, η = 1.5) = 0.04.
TEST(FlatFacet, ReproducesFresnelReflectance) {
  Fixture f(profile_tile({0.0, 1.0}, {0.0, 0.0}));
  auto settings = settings_at(0.0, 0.0, 1000);
  settings.eta = {{1.5, 0.0}};
  EXPECT_NEAR(trace(f.target, settings).energy.escaped[0], 0.04, 1e-15);
  const std::complex<double> gold(0.43, 2.455);  // Au near 550 nm (Johnson & Christy 1972)
  for (const double theta : {0.0, 45.0, 80.0, 89.9}) {
    settings = settings_at(theta, 10.0, 1000);
    settings.eta = {gold, {1.5, 0.0}};
    const auto result = trace(f.target, settings);
    const double cos_theta = std::cos(radians_from_degrees(theta));
    EXPECT_NEAR(result.energy.escaped[0], optics::fresnel_conductor(cos_theta, gold).R, 1e-13) << theta;
    EXPECT_NEAR(result.energy.escaped[1], optics::fresnel_conductor(cos_theta, std::complex<double>(1.5, 0.0)).R,
                1e-13);
    EXPECT_NEAR(result.energy.absorbed[0], 1.0 - optics::fresnel_conductor(cos_theta, gold).R, 1e-13);
    EXPECT_TRUE(result.used.fresnel);
    EXPECT_EQ(result.used.wavelengths, 2u);
  }
}

// The tracer's real-arithmetic Fresnel (per-index constants, sums of squares) is the complex form
// of optics::fresnel_conductor to rounding, for metals, dielectrics, strong and weak absorption,
// at every incidence; a lossless index below 1 (total internal reflection) takes the complex form.
TEST(FlatFacet, TracerFresnelMatchesTheComplexFormAtEveryIncidence) {
  Fixture f(profile_tile({0.0, 1.0}, {0.0, 0.0}));
  const std::vector<std::complex<double>> indices = {
      {0.43, 2.455}, {0.05, 4.0}, {1.5, 0.0}, {2.5, 0.01}, {1.0001, 0.0}, {0.7, 0.0}, {15.0, 10.0}, {0.2, 0.3}};
  for (double theta = 0.0; theta < 90.0; theta += 7.3) {
    auto settings = settings_at(theta, 0.0, 64);
    settings.eta = indices;
    const auto result = trace(f.target, settings);
    const double cos_theta = std::cos(radians_from_degrees(theta));
    for (std::size_t w = 0; w < indices.size(); ++w) {
      EXPECT_NEAR(result.energy.escaped[w], optics::fresnel_conductor(cos_theta, indices[w]).R, 2e-14)
          << "theta " << theta << " eta " << indices[w];
    }
  }
}

// escaped + absorbed + truncated = 1 with a material and a depth cap that truncates.
TEST(EnergyIdentity, HoldsWithAMaterialAndALowDepthCap) {
  Fixture f(vgroove_tile(85.0));
  auto settings = settings_at(20.0, 0.0, 5000);
  settings.eta = {{0.43, 2.455}, {0.2, 3.0}};
  settings.max_bounces = 4;
  const auto result = trace(f.target, settings);
  EXPECT_GT(result.energy.truncated[0], 0.1);
  EXPECT_GT(result.energy.truncated_rays, 0u);
  for (std::size_t w = 0; w < 2; ++w) {
    EXPECT_NEAR(energy_sum(result.energy, w), 1.0, 1e-12);
    EXPECT_EQ(result.energy.missed[w], 0.0);
    EXPECT_GT(result.energy.absorbed[w], 0.0);
  }
  EXPECT_LE(result.energy.bounce_energy.size(), 5u);
}

// The same numbers, bit for bit, whatever the thread count; the escape sinks too.
TEST(Determinism, OneAndTwoThreadsGiveIdenticalResults) {
  Fixture f(bumpy_tile());
  auto settings = settings_at(50.0, 20.0, 30000);
  settings.eta = {{0.43, 2.455}, {1.5, 0.0}, {0.05, 4.0}};
  settings.block_size = 1000;
  settings.escape_sink = [](std::size_t) { return std::make_unique<RecordingSink>(); };
  settings.threads = 1;
  const auto one = trace(f.target, settings);
  settings.threads = 2;
  const auto two = trace(f.target, settings);
  EXPECT_EQ(two.used.threads, 2);
  for (std::size_t w = 0; w < 3; ++w) {
    EXPECT_EQ(one.energy.escaped[w], two.energy.escaped[w]);
    EXPECT_EQ(one.energy.absorbed[w], two.energy.absorbed[w]);
  }
  ASSERT_EQ(one.energy.bounce_energy.size(), two.energy.bounce_energy.size());
  for (std::size_t k = 0; k < one.energy.bounce_energy.size(); ++k)
    EXPECT_EQ(one.energy.bounce_energy[k], two.energy.bounce_energy[k]);
  ASSERT_EQ(one.sinks.size(), 30u);
  double escaped_from_sinks = 0.0;
  std::size_t records = 0;
  for (std::size_t block = 0; block < one.sinks.size(); ++block) {
    const auto& a = static_cast<const RecordingSink&>(*one.sinks[block]);
    const auto& b = static_cast<const RecordingSink&>(*two.sinks[block]);
    ASSERT_EQ(a.rays.size(), b.rays.size());
    for (std::size_t i = 0; i < a.rays.size(); ++i) {
      EXPECT_EQ(a.rays[i].ray_index, b.rays[i].ray_index);
      EXPECT_EQ(a.rays[i].direction, b.rays[i].direction);
      EXPECT_EQ(a.weights[i], b.weights[i]);
      EXPECT_GT(a.rays[i].direction.z, 0.0);
      EXPECT_NEAR(glm::length(a.rays[i].direction), 1.0, 1e-12);
      escaped_from_sinks += a.weights[i][0];
    }
    records += a.rays.size();
  }
  EXPECT_EQ(records, 30000u);  // periodic tile, no cap reached: every ray escapes
  EXPECT_NEAR(escaped_from_sinks / 30000.0, one.energy.escaped[0], 1e-12);
}

// An ideal diffuse plane: escaped = albedo after one bounce, directions cosine-distributed
// (E[cos θ] = 2/3, Var = 1/2 − 4/9 = 1/18).
TEST(Lambertian, ReturnsTheAlbedoWithCosineDistributedDirections) {
  Fixture f(profile_tile({0.0, 1.0}, {0.0, 0.0}));
  f.target.response = SurfaceResponse::Lambertian;
  f.target.lambertian_albedo = 0.7;
  auto settings = settings_at(40.0, 0.0, 20000);
  settings.escape_sink = [](std::size_t) { return std::make_unique<RecordingSink>(); };
  const auto result = trace(f.target, settings);
  EXPECT_NEAR(result.energy.escaped[0], 0.7, 1e-12);
  EXPECT_NEAR(result.energy.absorbed[0], 0.3, 1e-12);
  EXPECT_NEAR(result.energy.bounce_energy[1][0], 0.7, 1e-12);
  double cos_sum = 0.0;
  for (const auto& sink : result.sinks)
    for (const auto& ray : static_cast<const RecordingSink&>(*sink).rays) cos_sum += ray.direction.z;
  const double mean_cos = cos_sum / 20000.0;
  EXPECT_NEAR(mean_cos, 2.0 / 3.0, 4.0 * std::sqrt(1.0 / 18.0 / 20000.0));
}

// A finite (non-periodic) flat sample at oblique incidence: the beam covers its bounding box,
// so part of it passes beside the sample — reported as missed, not dropped.
TEST(FiniteSample, RaysBesideTheSampleAreReportedAsMissed) {
  EmbreeDevice device;
  const auto mesh = profile_tile({0.0, 1.0}, {0.0, 0.0});
  TileBounds bounds = unit_tile(mesh);
  bounds.periodic = false;
  SurfaceScene scene(device, mesh, bounds);
  TraceTarget target;
  target.scene = &scene;
  const auto result = trace(target, settings_at(60.0, 0.0, 10000));
  EXPECT_NEAR(energy_sum(result.energy), 1.0, 1e-12);
  EXPECT_GT(result.energy.escaped[0], 0.9);
  EXPECT_FALSE(result.used.periodic_tile);
}

TEST(TraceSettingsValidation, BadSettingsNameTheValue) {
  Fixture f(vgroove_tile(45.0));
  auto settings = settings_at(10.0, 0.0, 0);
  EXPECT_THROW(trace(f.target, settings), std::invalid_argument);
  settings.rays = 10;
  settings.incident_direction = {0.0, 1.0, -0.1};
  try {
    trace(f.target, settings);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("z > 0"), std::string::npos) << e.what();
  }
  settings = settings_at(10.0, 0.0, 10);
  settings.max_bounces = 0;
  EXPECT_THROW(trace(f.target, settings), std::invalid_argument);
}

// The leak detector itself: a tile with a missing triangle lets rays fall through, and the
// tracer must say so (this is what keeps the watertightness tests above honest).
TEST(Watertight, ATileWithAHoleReportsLeakedRays) {
  auto mesh = vgroove_tile(45.0);
  mesh.request_face_status();
  mesh.request_edge_status();
  mesh.request_vertex_status();
  mesh.delete_face(*mesh.faces_begin(), false);
  mesh.garbage_collection();
  Fixture f(mesh);
  const auto result = trace(f.target, settings_at(10.0, 0.0, 4000));
  EXPECT_GT(result.energy.leaked_rays, 500u);
  EXPECT_GT(result.energy.leaked[0], 0.1);
  EXPECT_NEAR(energy_sum(result.energy), 1.0, 1e-12);
}
