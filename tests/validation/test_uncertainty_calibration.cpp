// Error bars that mean what they say on dim readings at a small budget: over repeated seeds the
// z-scores of the simulated V-cavity single-bounce BRDF against its closed form (Cook-Torrance
// with the V-cavity G, exact for this microsurface) have unit mean square and a normal tail.
// Each reading holds only a few hundred detector hits, the regime where a replicate error bar from
// too few replicates is itself noisy and falls with the estimate (measurement.h: 16 replicates
// gave mean z² 1.2-1.4 and 3-5× the normal rate of |z| > 3 here).
#include "core/conventions.h"
#include "geometry/microsurface.h"
#include "measurement/measurement.h"
#include "optics/microfacet.h"
#include "tracer/embree_device.h"
#include "validation/truths.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace gonio;
using namespace gonio::measurement;

namespace {

struct ZScoreSpread {
  int readings = 0;
  double mean_z2 = 0.0;
  int beyond_3_sigma = 0;
};

// z-scores of `seeds` independent measurements of one light position at `rays` rays each.
ZScoreSpread z_scores_over_seeds(int replicates, std::uint64_t rays, int seeds) {
  tracer::EmbreeDevice device;
  const auto surface = geometry::make_microsurface("vcavity:distribution=beckmann,alpha=0.3");
  tracer::TracedSample sample(device, surface);
  const auto distribution = optics::make_distribution("beckmann", 0.3);
  const double theta_i = 30.0, aperture = 2.0;
  const std::vector<DetectorPosition> detectors = {{0, 0},   {20, 180}, {40, 180}, {60, 180},
                                                   {20, 135}, {40, 135}, {20, 225}, {10, 0}};
  const glm::dvec3 wi = direction_from_degrees(theta_i, 0.0);
  std::vector<double> truth;
  for (const auto& position : detectors)
    truth.push_back(validation::detector_average(
        [&](const glm::dvec3& wo) { return validation::vcavity_single_bounce_brdf(*distribution, {}, wi, wo); },
        position, aperture));

  ZScoreSpread spread;
  double sum_z2 = 0.0;
  for (int seed = 1; seed <= seeds; ++seed) {
    MeasurementSettings settings;
    settings.beam = {theta_i, 0.0};
    settings.detectors = detectors;
    settings.aperture_half_angle_deg = aperture;
    settings.rays = rays;
    settings.seed = static_cast<std::uint64_t>(seed);
    settings.replicates = replicates;
    const auto result = measure(sample, settings);
    for (std::size_t d = 0; d < detectors.size(); ++d) {
      const Estimate& f = result.readings[d].single_bounce_brdf;
      const double z = (f.value - truth[d]) / f.standard_error;
      sum_z2 += z * z;
      spread.beyond_3_sigma += std::abs(z) > 3.0 ? 1 : 0;
      ++spread.readings;
    }
  }
  spread.mean_z2 = sum_z2 / spread.readings;
  return spread;
}

}  // namespace

TEST(UncertaintyCalibration, DimVCavityReadingsHaveUnitMeanSquareZ) {
  // 60 seeds × 8 detectors at 1e5 rays: 150-400 hits per reading.
  const ZScoreSpread spread = z_scores_over_seeds(kDefaultReplicates, 100000, 60);
  std::cout << spread.readings << " readings: mean z² " << spread.mean_z2 << ", |z| > 3: " << spread.beyond_3_sigma
            << "\n";
  // A normal (or t with 63 degrees of freedom, 1.03) z has mean z² 1 ± 0.065 over 480 readings
  // (more with the correlation between the detectors of one trace), and 1.3 readings beyond 3σ.
  EXPECT_GT(spread.mean_z2, 0.8);
  EXPECT_LT(spread.mean_z2, 1.2);
  EXPECT_LE(spread.beyond_3_sigma, 5);
}
