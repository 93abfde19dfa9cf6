// A divergent beam: each ray's ωi uniform in solid angle over the cone of half-angle δ around the
// nominal ωi. On a flat mirror (F = 1) the reflected rays fill the coaxial cone of the same
// half-angle around the specular direction, so a detector of half-angle β at the specular
// direction collects everything when β ≥ δ and the solid-angle ratio (1 − cos β)/(1 − cos δ) when
// β < δ (two coaxial cones, exact). Near grazing, the part of the cone below the horizon misses.
#include "common/traced_sample.h"
#include "core/conventions.h"
#include "measurement/measurement.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace gonio;
using namespace gonio::measurement;

namespace {
using Fixture = gonio::testing::TracedSampleFixture;

MeasurementSettings mirror_settings(double theta_i, double divergence, double aperture, Sampling sampling) {
  MeasurementSettings settings;
  settings.beam = {theta_i, 0.0, divergence, 0.0};
  settings.detectors = {{theta_i, 180.0}};
  settings.aperture_half_angle_deg = aperture;
  settings.rays = 64000;
  settings.sampling = sampling;
  return settings;
}
}  // namespace

TEST(BeamDivergence, ConeDirectionsAreUniformInSolidAngleAndInsideTheCone) {
  const glm::dvec3 axis = direction_from_degrees(40.0, 70.0);
  const double half_angle = radians_from_degrees(6.0);
  // The fraction of directions within angle γ of the axis is (1 − cos γ)/(1 − cos δ).
  const double gamma = radians_from_degrees(4.0);
  int inside = 0, n = 0;
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j, ++n) {
      const glm::dvec3 w = beam_direction_in_cone(axis, half_angle, {(i + 0.5) / 200, (j + 0.5) / 200});
      ASSERT_NEAR(glm::length(w), 1.0, 1e-12);
      ASSERT_GE(glm::dot(w, axis), std::cos(half_angle) - 1e-12);
      inside += glm::dot(w, axis) >= std::cos(gamma) ? 1 : 0;
    }
  EXPECT_NEAR(static_cast<double>(inside) / n, (1 - std::cos(gamma)) / (1 - std::cos(half_angle)), 2e-3);
}

TEST(BeamDivergence, ApertureWiderThanTheConeCollectsTheWholeBeam) {
  Fixture fixture("flat");
  for (Sampling sampling : {Sampling::Sobol, Sampling::Random}) {
    const auto result = measure(fixture.sample, mirror_settings(30.0, 5.0, 6.0, sampling));
    const auto& reading = result.readings.front();
    // f Ω cos θr = Φ_det / Φ_inc = R = 1 for a perfect mirror.
    EXPECT_NEAR(reading.brdf.value * reading.solid_angle_sr * std::cos(radians_from_degrees(30.0)), 1.0, 1e-12);
    EXPECT_TRUE(result.used.incident_direction_per_ray);
    EXPECT_EQ(result.below_horizon_fraction, 0.0);
  }
}

TEST(BeamDivergence, ApertureNarrowerThanTheConeCollectsTheSolidAngleRatio) {
  Fixture fixture("flat");
  const double divergence = 5.0, aperture = 3.0;
  const double expected =
      (1 - std::cos(radians_from_degrees(aperture))) / (1 - std::cos(radians_from_degrees(divergence)));
  for (Sampling sampling : {Sampling::Sobol, Sampling::Random}) {
    const auto result = measure(fixture.sample, mirror_settings(30.0, divergence, aperture, sampling));
    const auto& signal = result.readings.front().signal;
    EXPECT_NEAR(signal.value, expected, 4.0 * signal.standard_error + 1e-9) << sampling_name(sampling);
    EXPECT_GT(signal.standard_error, 0.0);
    EXPECT_LT(signal.standard_error, 0.01 * expected) << sampling_name(sampling);
  }
  // Without divergence the same narrow detector sees the whole (collimated) beam.
  const auto collimated = measure(fixture.sample, mirror_settings(30.0, 0.0, aperture, Sampling::Sobol));
  EXPECT_NEAR(collimated.readings.front().signal.value, 1.0, 1e-12);
  EXPECT_FALSE(collimated.used.incident_direction_per_ray);
}

// θi + δ > 90°: the part of the cone below the horizon is part of Φ_inc but never reaches the
// sample. Its closed form: a direction at angle t from the axis and azimuth φ about it has
// z = cos t cos θi + sin t sin θi cos φ, so the fraction of φ with z ≤ 0 is acos(cot t cot θi)/π.
TEST(BeamDivergence, ConeBelowTheHorizonIsCountedAsMissed) {
  Fixture fixture("flat");
  const double theta_i = 88.0, divergence = 4.0;
  const double ti = radians_from_degrees(theta_i), delta = radians_from_degrees(divergence);
  double below = 0.0;
  const int steps = 200000;
  for (int k = 0; k < steps; ++k) {
    const double t = (k + 0.5) * delta / steps;
    const double c = std::cos(t) * std::cos(ti) / (std::sin(t) * std::sin(ti));
    below += std::acos(std::clamp(c, -1.0, 1.0)) / kPi * std::sin(t) * delta / steps;
  }
  below /= 1 - std::cos(delta);
  auto settings = mirror_settings(theta_i, divergence, 10.0, Sampling::Sobol);
  settings.detectors = {{85.0, 180.0}};  // takes in all of the reflected cone (within 7° of it)
  const auto result = measure(fixture.sample, settings);
  EXPECT_NEAR(result.below_horizon_fraction, below, 5e-4);
  EXPECT_NEAR(result.energy.missed[0], result.below_horizon_fraction, 1e-12);
  EXPECT_GT(below, 0.15);  // ≈ 0.196
  EXPECT_NEAR(result.intercepted_fraction, 1.0 - below, 5e-4);
  EXPECT_NEAR(result.energy.escaped[0], 1.0 - result.below_horizon_fraction, 1e-12);
  // Φ_inc is the whole beam: the detector sees only what reached the mirror.
  EXPECT_NEAR(result.readings.front().signal.value, 1.0 - result.below_horizon_fraction, 1e-12);
}

TEST(BeamDivergence, RejectsAnOutOfRangeHalfAngle) {
  Fixture fixture("flat");
  EXPECT_THROW(measure(fixture.sample, mirror_settings(30.0, 50.0, 3.0, Sampling::Sobol)), std::invalid_argument);
  EXPECT_THROW(measure(fixture.sample, mirror_settings(30.0, -1.0, 3.0, Sampling::Sobol)), std::invalid_argument);
}
