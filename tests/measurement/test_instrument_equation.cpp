// The instrument equation on samples with closed-form answers.
#include "common/traced_sample.h"
#include "measurement/measurement.h"
#include "tracer/embree_device.h"

#include <gtest/gtest.h>

using namespace gonio;
using namespace gonio::measurement;

namespace {

using Fixture = gonio::testing::TracedSampleFixture;

}  // namespace

TEST(DetectorSolidAngle, SmallAperturesKeepTheirDigits) {
  EXPECT_NEAR(detector_solid_angle_sr(radians_from_degrees(90.0)), 2 * kPi, 1e-15);
  const double beta = 1e-5;
  EXPECT_NEAR(detector_solid_angle_sr(beta) / (kPi * beta * beta), 1.0, 1e-10);
}

// A perfect Lambertian reference: f = ρ/π at every detector position (the reference standard). A detector of
// finite half-angle β averages f cos θ over its cone: ∫_cone cos θ dω = cos θr π sin²β exactly
// (cone above the horizon), so the instrument equation reads ρ/π · π sin²β / Ω = ρ/π (1 + cos β)/2.
TEST(InstrumentEquation, LambertianReferenceGivesAlbedoOverPi) {
  Fixture fixture("lambertian:albedo=0.8");
  MeasurementSettings settings;
  settings.beam.theta_i_deg = 30.0;
  for (double theta : {0.0, 20.0, 40.0, 60.0, 75.0})
    for (double phi : {0.0, 90.0, 200.0}) settings.detectors.push_back({theta, phi});
  settings.aperture_half_angle_deg = 5.0;
  settings.rays = 400000;
  const double expected = 0.8 / kPi * (1.0 + std::cos(radians_from_degrees(5.0))) / 2.0;
  for (Sampling sampling : {Sampling::Sobol, Sampling::Random}) {
    settings.sampling = sampling;
    const MeasurementResult result = measure(fixture.sample, settings);
    double chi2 = 0.0, weighted_sum = 0.0, weight_total = 0.0;
    for (const auto& reading : result.readings) {
      const double z = (reading.brdf.value - expected) / reading.brdf.standard_error;
      chi2 += z * z;
      EXPECT_LT(std::abs(z), 4.5) << sampling_name(sampling) << " theta_r " << reading.position.theta_deg;
      EXPECT_EQ(reading.multiple_bounce_brdf.value, 0.0);
      EXPECT_EQ(reading.single_bounce_brdf.value, reading.brdf.value);
      EXPECT_NEAR(reading.cosine_corrected_brdf.value,
                  reading.brdf.value * std::cos(radians_from_degrees(reading.position.theta_deg)), 1e-15);
      const double weight = 1.0 / (reading.brdf.standard_error * reading.brdf.standard_error);
      weighted_sum += weight * reading.brdf.value;
      weight_total += weight;
    }
    EXPECT_LT(chi2 / result.readings.size(), 2.5) << sampling_name(sampling);
    // All positions together: the pooled estimate within 4σ of ρ/π (σ ≈ 0.5 %).
    EXPECT_NEAR(weighted_sum / weight_total, expected, 4.0 / std::sqrt(weight_total)) << sampling_name(sampling);
    EXPECT_NEAR(result.energy.escaped[0], 0.8, 1e-12);
    EXPECT_EQ(result.fill, "infinite (periodic sample)");
  }
}
