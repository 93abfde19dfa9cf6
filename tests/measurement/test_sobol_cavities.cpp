// Under Sobol sampling the V-cavity of each ray comes from a scrambled Sobol pair (pair 1, the
// entry point being pair 0): deterministic, independent of the thread count, and different from
// drawing the cavities from the rays' random streams.
#include "common/traced_sample.h"
#include "measurement/measurement.h"

#include <gtest/gtest.h>

using namespace gonio;
using namespace gonio::measurement;

namespace {
MeasurementSettings cavity_settings(int threads, bool sobol_cavities) {
  MeasurementSettings settings;
  settings.beam = {35.0, 0.0};
  settings.detectors = {{35.0, 180.0}, {10.0, 180.0}, {40.0, 120.0}};
  settings.aperture_half_angle_deg = 3.0;
  settings.rays = 40000;
  settings.threads = threads;
  settings.eta = {{0.4241, 2.472}};
  settings.sobol_cavities = sobol_cavities;
  return settings;
}
}  // namespace

TEST(SobolCavities, DeterministicAndThreadCountIndependent) {
  gonio::testing::TracedSampleFixture fixture("vcavity:distribution=ggx,alpha=0.4");
  const auto one = measure(fixture.sample, cavity_settings(1, true));
  const auto two = measure(fixture.sample, cavity_settings(2, true));
  const auto again = measure(fixture.sample, cavity_settings(2, true));
  EXPECT_TRUE(one.sobol_cavities);
  ASSERT_EQ(one.readings.size(), two.readings.size());
  for (std::size_t k = 0; k < one.readings.size(); ++k) {
    EXPECT_EQ(one.readings[k].brdf.value, two.readings[k].brdf.value);  // bit-identical
    EXPECT_EQ(one.readings[k].brdf.standard_error, two.readings[k].brdf.standard_error);
    EXPECT_EQ(two.readings[k].brdf.value, again.readings[k].brdf.value);
    EXPECT_GT(one.readings[k].hits, 0u);
  }
  const auto random_cavities = measure(fixture.sample, cavity_settings(2, false));
  EXPECT_FALSE(random_cavities.sobol_cavities);
  EXPECT_NE(random_cavities.readings[0].brdf.value, one.readings[0].brdf.value);  // the hook is in use
  // Both estimate the same BRDF.
  for (std::size_t k = 0; k < one.readings.size(); ++k) {
    const auto& a = one.readings[k].brdf;
    const auto& b = random_cavities.readings[k].brdf;
    EXPECT_LT(std::abs(a.value - b.value), 5.0 * std::hypot(a.standard_error, b.standard_error)) << k;
  }
}

TEST(SobolCavities, OnlyVCavitySamplesReportThem) {
  gonio::testing::TracedSampleFixture fixture("flat");
  auto settings = cavity_settings(1, true);
  EXPECT_FALSE(measure(fixture.sample, settings).sobol_cavities);
}
