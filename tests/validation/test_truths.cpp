// The analytic truths of src/validation: closed forms checked against known values and, for the
// mirror grating, against the 3D tracer.
#include "common/traced_sample.h"
#include "core/conventions.h"
#include "measurement/measurement.h"
#include "optics/microfacet.h"
#include "validation/truths.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace gonio;
using namespace gonio::validation;

// Cook & Torrance 1981's F D G / (π cos cos) with D lacking 1/π is 4× the modern form (DOMAIN.md;
// models/cook_torrance.h), for every distribution.
TEST(Truths, CookTorrance1981FormIsFourTimesTheModernForm) {
  EXPECT_NEAR(cook_torrance_1981_factor("beckmann", 0.3), 4.0, 1e-12);
  EXPECT_NEAR(cook_torrance_1981_factor("ggx", 0.5), 4.0, 1e-12);
}

// A constant BRDF f read through a cone of half-angle β: ∫_cone cos θ dω = cos θr π sin²β, so the
// reading is f (1 + cos β)/2 (the cone above the horizon).
TEST(Truths, DetectorAverageOfAConstantBrdf) {
  for (double beta : {0.5, 2.0, 10.0}) {
    const double reading = detector_average([](const glm::dvec3&) { return 0.7; }, {40.0, 30.0}, beta);
    EXPECT_NEAR(reading, 0.7 * (1 + std::cos(radians_from_degrees(beta))) / 2, 1e-13) << beta;
  }
}

TEST(Truths, FlatFresnelCurvePublishedValues) {
  EXPECT_NEAR(fresnel_reflectance(std::complex<double>(1.5, 0.0), 1.0), 0.04, 1e-15);  // (0.5/2.5)²
  EXPECT_EQ(fresnel_reflectance(std::nullopt, 0.3), 1.0);
}

TEST(Truths, VCavitySingleBounceIsFDGOver4CosCos) {
  const auto d = optics::make_distribution("beckmann", 0.3);
  const glm::dvec3 wi = direction_from_degrees(30, 0), wo = direction_from_degrees(30, 180);  // h = n, G = 1
  const double expected = fresnel_reflectance(std::complex<double>(1.5, 0), std::cos(radians_from_degrees(30))) /
                          (kPi * 0.09) / (4 * std::pow(std::cos(radians_from_degrees(30)), 2));
  EXPECT_NEAR(vcavity_single_bounce_brdf(*d, std::complex<double>(1.5, 0), wi, wo), expected, 1e-12 * expected);
}

// A 45° groove at normal incidence is a retroreflector: every ray bounces twice and goes straight back.
// A 30° groove at normal incidence: one bounce, out at 60° on either side (the reflected ray runs
// parallel to the other wall).
TEST(Truths, MirrorGratingKnownCases) {
  const auto retro = mirror_grating_exits(radians_from_degrees(45.0), 0.0, std::nullopt);
  ASSERT_EQ(retro.size(), 1u);
  EXPECT_EQ(retro[0].bounces, 2);
  EXPECT_NEAR(retro[0].fraction, 1.0, 1e-12);
  EXPECT_NEAR(retro[0].direction.z, 1.0, 1e-12);
  const auto single = mirror_grating_exits(radians_from_degrees(30.0), 0.0, std::nullopt);
  ASSERT_EQ(single.size(), 2u);
  for (const auto& exit : single) {
    EXPECT_EQ(exit.bounces, 1);
    EXPECT_NEAR(exit.fraction, 0.5, 1e-12);
    EXPECT_NEAR(degrees_from_radians(theta_of(exit.direction)), 60.0, 1e-9);
  }
}

// The closed form against the tracer: every exit direction's energy (gold, so Π F matters).
TEST(Truths, MirrorGratingClosedFormMatchesTheTracer) {
  const std::complex<double> gold(0.4241, 2.472);
  for (const auto& [facet, theta_i] : {std::pair{30.0, 40.0}, {60.0, 20.0}}) {
    gonio::testing::TracedSampleFixture fixture("vgroove:angle=" + std::to_string(facet));
    const auto exits = mirror_grating_exits(radians_from_degrees(facet), radians_from_degrees(theta_i), gold);
    double total_fraction = 0.0;
    for (const auto& e : exits) total_fraction += e.fraction;
    EXPECT_NEAR(total_fraction, 1.0, 1e-12);
    measurement::MeasurementSettings settings;
    settings.beam = {theta_i, 0.0};
    settings.aperture_half_angle_deg = 0.25;
    settings.eta = {gold};
    settings.rays = 64000;
    std::vector<double> truth;
    for (const auto& e : exits) {
      // Merge exits of one direction (different bounce counts) into one detector.
      const measurement::DetectorPosition p{degrees_from_radians(theta_of(e.direction)),
                                            degrees_from_radians(phi_of(e.direction))};
      bool merged = false;
      for (std::size_t k = 0; k < settings.detectors.size(); ++k)
        if (std::abs(settings.detectors[k].theta_deg - p.theta_deg) < 1e-6 &&
            std::abs(settings.detectors[k].phi_deg - p.phi_deg) < 1e-6)
          truth[k] += e.energy, merged = true;
      if (!merged && p.theta_deg < 89.0) settings.detectors.push_back(p), truth.push_back(e.energy);
    }
    ASSERT_GE(settings.detectors.size(), 2u) << facet;
    const auto result = measurement::measure(fixture.sample, settings);
    double detected = 0.0;
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const auto& s = result.readings[k].signal;
      detected += s.value;
      EXPECT_NEAR(s.value, truth[k], 5.0 * s.standard_error + 2e-3 * truth[k])
          << "facet " << facet << " θi " << theta_i << " exit θ " << settings.detectors[k].theta_deg;
    }
    // Every escaping ray went into one of the exit directions.
    EXPECT_NEAR(detected, result.energy.escaped[0], 1e-9);
  }
}
