// On a large mesh the measurement traces each replicate's Sobol points in spatial order
// (MeasurementSettings::sobol_spatial_order): the same points as index order, so every reading
// has the same hits and, up to the order of the sums, the same value and error bar.
#include "common/traced_sample.h"
#include "measurement/measurement.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace gonio;
using namespace gonio::measurement;

namespace {
MeasurementSettings heightfield_settings(bool spatial_order) {
  MeasurementSettings settings;
  settings.beam = {30.0, 20.0};
  settings.beam.divergence_half_angle_deg = 2.0;  // the beam's Sobol pair follows the same order
  settings.detectors = {{30.0, 200.0}, {10.0, 200.0}, {45.0, 120.0}, {0.0, 0.0}};
  settings.aperture_half_angle_deg = 4.0;
  settings.rays = 64000;
  settings.sobol_spatial_order = spatial_order;
  return settings;
}
}  // namespace

TEST(SpatialOrder, SameReadingsAsIndexOrderOnALargeMesh) {
  gonio::testing::TracedSampleFixture fixture("gaussian:slope=0.5,size=128");  // 32768 triangles
  const MeasurementResult ordered = measure(fixture.sample, heightfield_settings(true));
  const MeasurementResult indexed = measure(fixture.sample, heightfield_settings(false));
  EXPECT_TRUE(ordered.sobol_spatial_order);
  EXPECT_FALSE(indexed.sobol_spatial_order);
  ASSERT_EQ(ordered.readings.size(), indexed.readings.size());
  for (std::size_t k = 0; k < ordered.readings.size(); ++k) {
    const auto& a = ordered.readings[k];
    const auto& b = indexed.readings[k];
    EXPECT_GT(a.hits, 100u) << k;
    EXPECT_EQ(a.hits, b.hits) << k;
    EXPECT_NEAR(a.brdf.value, b.brdf.value, 1e-12 * b.brdf.value) << k;
    EXPECT_NEAR(a.brdf.standard_error, b.brdf.standard_error, 1e-9 * b.brdf.standard_error) << k;
  }
  EXPECT_NEAR(ordered.energy.escaped[0], indexed.energy.escaped[0], 1e-12);
}

TEST(SpatialOrder, SmallScenesAndRandomSamplingKeepIndexOrder) {
  gonio::testing::TracedSampleFixture tile("vgroove:angle=45");
  EXPECT_FALSE(measure(tile.sample, heightfield_settings(true)).sobol_spatial_order);
  gonio::testing::TracedSampleFixture mesh("gaussian:slope=0.5,size=128");
  auto settings = heightfield_settings(true);
  settings.sampling = Sampling::Random;
  settings.rays = 6400;
  EXPECT_FALSE(measure(mesh.sample, settings).sobol_spatial_order);
}
