// The validation of src/validation on a small budget: the simulated single-bounce BRDF of the V-cavity ensemble equals
// the Cook-Torrance microfacet BRDF F(ωi·h) D(h) G_vcavity(ωi, ωo, h) / (4 cos θi cos θo)
// (Heitz 2014: the V-cavity G is exact for this microsurface), in and out of the plane of
// incidence, for Beckmann and GGX, a metal and a dielectric — within the simulation's uncertainty.
#include "core/conventions.h"
#include "geometry/microsurface.h"
#include "measurement/measurement.h"
#include "optics/microfacet.h"
#include "tracer/embree_device.h"
#include "validation/truths.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <iostream>

using namespace gonio;
using namespace gonio::measurement;

namespace {

struct Case {
  std::string distribution;
  double alpha;
  std::complex<double> eta;
  double theta_i;
};

}  // namespace

TEST(CookTorranceAgreement, VCavitySingleBounceMatchesTheMicrofacetFormula) {
  tracer::EmbreeDevice device;
  const std::vector<Case> cases = {{"beckmann", 0.3, {0.4241, 2.472}, 30.0},  // gold at 550 nm
                                   {"ggx", 0.3, {1.5, 0.0}, 50.0},             // glass
                                   {"beckmann", 0.6, {1.5, 0.0}, 10.0},
                                   {"ggx", 0.5, {0.4241, 2.472}, 60.0}};
  const std::vector<DetectorPosition> detectors = {{0, 0},    {20, 180}, {40, 180}, {60, 180}, {30, 0},
                                                   {40, 120}, {50, 240}, {25, 90},  {70, 200}};
  double sum_z2 = 0.0;
  int count = 0;
  for (const Case& c : cases) {
    const auto surface =
        geometry::make_microsurface(fmt::format("vcavity:distribution={},alpha={}", c.distribution, c.alpha));
    tracer::TracedSample sample(device, surface);
    const auto distribution = optics::make_distribution(c.distribution, c.alpha);
    MeasurementSettings settings;
    settings.beam = {c.theta_i, 0.0};
    settings.detectors = detectors;
    settings.aperture_half_angle_deg = 2.0;
    settings.rays = 1000000;
    settings.eta = {c.eta};
    const auto result = measure(sample, settings);
    const glm::dvec3 wi = direction_from_degrees(c.theta_i, 0.0);
    for (const auto& reading : result.readings) {
      const glm::dvec3 wo = direction_from_degrees(reading.position.theta_deg, reading.position.phi_deg);
      if (reading.hits < 200) continue;  // a replicate error bar of a few hits is not yet a σ
      // The formula averaged over the detector's cone, as the detector reads it.
      const double expected = validation::detector_average(
          [&](const glm::dvec3& w) { return validation::vcavity_single_bounce_brdf(*distribution, c.eta, wi, w); },
          reading.position, settings.aperture_half_angle_deg);
      const double simulated = reading.single_bounce_brdf.value;
      const double sigma = reading.single_bounce_brdf.standard_error;
      if (glm::dot(wi, wo) > std::cos(radians_from_degrees(5.0))) continue;  // near retro: not a test of F D G
      ASSERT_GT(sigma, 0.0) << c.distribution << " theta_r " << reading.position.theta_deg;
      const double z = (simulated - expected) / sigma;
      sum_z2 += z * z;
      ++count;
      EXPECT_LT(std::abs(z), 4.0) << c.distribution << " alpha " << c.alpha << " eta " << c.eta << " theta_i "
                                  << c.theta_i << " detector (" << reading.position.theta_deg << ", "
                                  << reading.position.phi_deg << "): simulated " << simulated << " ± " << sigma
                                  << ", Cook-Torrance " << expected;
    }
  }
  std::cout << "Cook-Torrance agreement: mean z^2 = " << sum_z2 / count << " over " << count << " readings\n";
  EXPECT_LT(sum_z2 / count, 2.0) << "mean z² over " << count << " detector readings";
}
