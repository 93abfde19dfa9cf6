// The simulated BRDF's statistics: reciprocity within uncertainty, and error bars that mean what
// they say (over repeated seeds the z-scores have unit spread).
#include "common/traced_sample.h"
#include "measurement/measurement.h"
#include "tracer/embree_device.h"

#include <gtest/gtest.h>

using namespace gonio;
using namespace gonio::measurement;

namespace {
using Fixture = gonio::testing::TracedSampleFixture;

DetectorReading measure_one(const Fixture& fixture, double theta_i, double phi_i, double theta_r, double phi_r,
                            Sampling sampling, std::uint64_t seed, std::uint64_t rays, double aperture = 3.0) {
  MeasurementSettings settings;
  settings.beam = {theta_i, phi_i};
  settings.detectors = {{theta_r, phi_r}};
  settings.aperture_half_angle_deg = aperture;
  settings.rays = rays;
  settings.seed = seed;
  settings.sampling = sampling;
  settings.eta = {{0.4241, 2.472}};  // gold at 550 nm
  return measure(fixture.sample, settings).readings.front();
}
}  // namespace

// Helmholtz reciprocity of the simulated BRDF, multiple bounces included: f(ωi → ωo) = f(ωo → ωi).
// (Exact for specular paths with per-bounce unpolarized Fresnel; a finite aperture averages both
// sides over the same cone sizes.)
TEST(SimulatedBrdf, IsReciprocalWithinItsUncertainty) {
  Fixture fixture("vcavity:distribution=beckmann,alpha=0.4");
  const std::vector<std::array<double, 4>> pairs = {{30, 0, 50, 180}, {20, 0, 60, 150}, {45, 30, 10, 250}};
  for (const auto& [ti, pi, tr, pr] : pairs) {
    const auto forward = measure_one(fixture, ti, pi, tr, pr, Sampling::Sobol, 3, 400000);
    const auto backward = measure_one(fixture, tr, pr, ti, pi, Sampling::Sobol, 4, 400000);
    const double z = (forward.brdf.value - backward.brdf.value) /
                     std::hypot(forward.brdf.standard_error, backward.brdf.standard_error);
    EXPECT_LT(std::abs(z), 4.0) << ti << "," << pi << " <-> " << tr << "," << pr << ": " << forward.brdf.value << " vs "
                                << backward.brdf.value;
    EXPECT_GT(forward.brdf.value, 0.0);
  }
}

// Over independent seeds, (estimate − truth)/stderr has mean ≈ 0 and spread ≈ 1, for Sobol
// replicates and for per-ray Monte Carlo. Truth: the Lambertian reference, ρ/π (1 + cos β)/2.
TEST(SimulatedBrdf, UncertaintiesAreCalibrated) {
  Fixture fixture("lambertian:albedo=0.6");
  const double aperture = 6.0;
  const double truth = 0.6 / kPi * (1 + std::cos(radians_from_degrees(aperture))) / 2;
  for (Sampling sampling : {Sampling::Sobol, Sampling::Random}) {
    const int seeds = 60;
    double sum = 0, sum_of_squares = 0;
    for (int seed = 1; seed <= seeds; ++seed) {
      MeasurementSettings settings;
      settings.beam = {25.0, 0.0};
      settings.detectors = {{35.0, 160.0}};
      settings.aperture_half_angle_deg = aperture;
      settings.rays = 40000;
      settings.seed = static_cast<std::uint64_t>(seed);
      settings.sampling = sampling;
      const auto reading = measure(fixture.sample, settings).readings.front();
      const double z = (reading.brdf.value - truth) / reading.brdf.standard_error;
      sum += z;
      sum_of_squares += z * z;
    }
    const double mean = sum / seeds;
    const double spread = std::sqrt(sum_of_squares / seeds - mean * mean);
    // 60 draws: the spread of a unit normal is 1 ± 0.09; Sobol's 64-replicate t-statistic has
    // spread √(63/61) ≈ 1.02.
    EXPECT_NEAR(mean, 0.0, 0.45) << sampling_name(sampling);
    EXPECT_GT(spread, 0.75) << sampling_name(sampling);
    EXPECT_LT(spread, 1.35) << sampling_name(sampling);
  }
}
