// The default entry points (tracer::default_entry_strata): a grating, constant along its grooves,
// is stratified across them only; other surfaces on a square grid; every stratum gets one ray;
// and a wide grating traced that way stays bit-identical for any thread count.
#include "core/conventions.h"
#include "geometry/microsurface.h"
#include "tracer/sample_tracer.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <utility>

using namespace gonio;
using namespace gonio::tracer;

// Gratings (also rotated by their axis, which turns the frame, not the tile) are constant along y
// in the tile frame; pyramids, crossed grooves and a Gaussian heightfield are not.
TEST(EntryStrata, GratingsAreStratifiedAcrossTheGroovesOnly) {
  EmbreeDevice device;
  for (const std::string spec :
       {"vgroove:angle=45", "vgroove:angle=60,axis=30", "vgroove:distribution=beckmann,alpha=0.5,grooves=64",
        "vcavity:distribution=beckmann,alpha=0.3", "flat"}) {
    const TracedSample sample(device, geometry::make_microsurface(spec));
    EXPECT_TRUE(sample.scene().constant_along_y()) << spec;
    const EntryStrata strata = default_entry_strata(sample.scene(), 1000);
    EXPECT_EQ(strata.x, 1000u) << spec;
    EXPECT_EQ(strata.y, 1u) << spec;
  }
  for (const std::string spec : {"pyramids:angle=30", "crossed:angle=40", "gaussian:slope=0.3,size=16"}) {
    const TracedSample sample(device, geometry::make_microsurface(spec));
    EXPECT_FALSE(sample.scene().constant_along_y()) << spec;
    const EntryStrata strata = default_entry_strata(sample.scene(), 1000);
    EXPECT_EQ(strata.x, 31u) << spec;  // ⌊√1000⌋
    EXPECT_EQ(strata.y, 32u) << spec;  // 1000 / 31: rays 992..999 are not stratified
  }
}

// Rays 0 .. x·y − 1 fall one in each stratum, at their jitter inside it; the rest take the jitter.
TEST(EntryStrata, EveryStratumGetsExactlyOneRay) {
  for (const EntryStrata strata : {EntryStrata{1000, 1}, EntryStrata{31, 32}, EntryStrata{1, 1}}) {
    std::set<std::pair<std::uint64_t, std::uint64_t>> cells;
    const glm::dvec2 jitter(0.25, 0.75);
    for (std::uint64_t ray = 0; ray < strata.x * strata.y; ++ray) {
      const glm::dvec2 u = strata.point(ray, jitter);
      ASSERT_GE(u.x, 0.0);
      ASSERT_LT(u.x, 1.0);
      ASSERT_GE(u.y, 0.0);
      ASSERT_LT(u.y, 1.0);
      const auto cell_x = static_cast<std::uint64_t>(u.x * static_cast<double>(strata.x));
      const auto cell_y = static_cast<std::uint64_t>(u.y * static_cast<double>(strata.y));
      EXPECT_NEAR(u.x * static_cast<double>(strata.x) - static_cast<double>(cell_x), jitter.x, 1e-9);
      EXPECT_NEAR(u.y * static_cast<double>(strata.y) - static_cast<double>(cell_y), jitter.y, 1e-9);
      cells.insert({cell_x, cell_y});
    }
    EXPECT_EQ(cells.size(), strata.x * strata.y);
    EXPECT_EQ(strata.point(strata.x * strata.y, jitter), jitter);
  }
}

// A wide Beckmann grating (strata across x, ~60 consecutive rays per groove) with gold: the same
// numbers, bit for bit, with 1 and 2 threads, and every unit of energy accounted for.
TEST(EntryStrata, WideGratingIsThreadCountIndependentAndConservesEnergy) {
  EmbreeDevice device;
  const TracedSample sample(device,
                            geometry::make_microsurface("vgroove:distribution=beckmann,alpha=0.5,grooves=4096"));
  TraceSettings settings;
  settings.incident_direction = direction_from_degrees(30.0, 0.0);
  settings.rays = 40000;
  settings.block_size = 1000;
  settings.eta = {{0.43, 2.455}};
  settings.threads = 1;
  const TraceResult one = sample.trace(settings);
  settings.threads = 2;
  const TraceResult two = sample.trace(settings);
  EXPECT_EQ(one.energy.escaped[0], two.energy.escaped[0]);
  EXPECT_EQ(one.energy.absorbed[0], two.energy.absorbed[0]);
  EXPECT_EQ(one.energy.bounce_energy, two.energy.bounce_energy);
  EXPECT_EQ(one.energy.embree_queries, two.energy.embree_queries);
  EXPECT_EQ(one.energy.leaked_rays, 0u);
  EXPECT_EQ(one.energy.missed[0], 0.0);
  EXPECT_NEAR(one.energy.escaped[0] + one.energy.absorbed[0] + one.energy.truncated[0], 1.0, 1e-12);
}
