// The measured NDF: normalization, bins, and expected fractions against closed forms.
#include "core/conventions.h"
#include "geometry/microsurface.h"
#include "geometry/ndf.h"
#include "geometry/pyramids.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gonio::geometry {
namespace {

TEST(MeasuredNdf, PyramidsFillOneThetaRingAndAreNormalized) {
  NdfHistogram::Binning binning;
  binning.theta_bins = 9;  // 10° rings
  binning.phi_bins = 4;
  const auto histogram = measure_ndf(make_pyramid_tile(radians_from_degrees(35), false), binning);
  double normalization = 0.0;
  for (int bin = 0; bin < histogram.bin_count(); ++bin) {
    const bool ring =
        histogram.theta_lo(bin) < radians_from_degrees(35) && radians_from_degrees(35) < histogram.theta_hi(bin);
    if (!ring) {
      EXPECT_EQ(histogram.ndf_estimate(bin), 0.0) << bin;
    }
    normalization += histogram.ndf_estimate(bin) * histogram.mean_cos_theta(bin) * histogram.measure(bin);
  }
  EXPECT_NEAR(normalization, 1.0, 1e-12);  // Σ D c̄ Δω = 1
  EXPECT_NEAR(histogram.projected_area(), 1.0, 1e-12);
  // Each of the four faces (azimuths 0, 90, 180, 270: one per φ quadrant [0, 90), ...) holds ¼.
  const auto fractions = histogram.projected_fractions();
  for (int phi_bin = 0; phi_bin < 4; ++phi_bin) EXPECT_NEAR(fractions[3 * 4 + phi_bin], 0.25, 1e-12);
}

TEST(MeasuredNdf, FlatSurfaceIsAllAtTheNormal) {
  NdfHistogram::Binning binning;
  const auto histogram = measure_ndf(make_microsurface("flat").mesh, binning);
  EXPECT_EQ(histogram.projected_fractions()[0], 1.0);
  // D_hist of the pole bin: all the area in one 5° cap, Δω = 2π (1 − cos 5°).
  EXPECT_NEAR(histogram.ndf_estimate(0), 1.0 / (2 * kPi * (1 - std::cos(radians_from_degrees(5)))), 1e-9);
}

TEST(ExpectedFractions, SumToOneAndMatchTheClosedFormRingIntegral) {
  // Beckmann: the fraction of D cos θ with θ < t is 1 − exp(−tan²t/α²).
  const double alpha = 0.35;
  const auto beckmann = optics::make_distribution("beckmann", alpha);
  const auto ggx = optics::make_distribution("ggx", alpha);
  NdfHistogram::Binning binning;
  binning.theta_bins = 10;
  binning.phi_bins = 6;
  binning.theta_max_rad = radians_from_degrees(70);
  const NdfHistogram histogram(binning);
  const auto expected = expected_projected_fractions(histogram, *beckmann);
  double total = 0.0;
  for (double fraction : expected) total += fraction;
  EXPECT_NEAR(total, 1.0, 1e-9);
  for (int theta_bin = 0; theta_bin < 10; ++theta_bin) {
    double ring = 0.0;
    for (int phi_bin = 0; phi_bin < 6; ++phi_bin) ring += expected[theta_bin * 6 + phi_bin];
    const double lo = histogram.theta_lo(theta_bin * 6), hi = histogram.theta_hi(theta_bin * 6);
    const auto cdf = [&](double t) { return 1 - std::exp(-std::pow(std::tan(t) / alpha, 2)); };
    EXPECT_NEAR(ring, cdf(hi) - cdf(lo), 1e-10) << theta_bin;
  }
  // GGX: fraction with θ < t is tan²t / (α² + tan²t).
  const auto ggx_expected = expected_projected_fractions(histogram, *ggx);
  const double t = binning.theta_max_rad;
  EXPECT_NEAR(ggx_expected.back(), 1 - std::pow(std::tan(t), 2) / (alpha * alpha + std::pow(std::tan(t), 2)), 1e-9);
}

TEST(ExpectedFractions, ProfileBinsIntegrateTheSlopeMarginal) {
  // Beckmann's x-slope marginal is a Gaussian of variance α²/2: P(|p| < tan t) = erf(tan t / α).
  const double alpha = 0.5;
  const auto beckmann = optics::make_distribution("beckmann", alpha);
  NdfHistogram::Binning binning;
  binning.domain = NdfHistogram::Domain::Profile;
  binning.theta_bins = 6;
  binning.theta_max_rad = radians_from_degrees(60);
  binning.fold_mirror = true;
  const auto expected = expected_projected_fractions(NdfHistogram(binning), *beckmann);
  double cumulative = 0.0;
  for (int bin = 0; bin < 6; ++bin) {
    cumulative += expected[bin];
    EXPECT_NEAR(cumulative, std::erf(std::tan(radians_from_degrees(10.0 * (bin + 1))) / alpha), 1e-7) << bin;
  }
  EXPECT_NEAR(cumulative + expected.back(), 1.0, 1e-7);
}

TEST(MeasuredNdf, RejectsDownFacingAndOutOfPlaneFacets) {
  NdfHistogram hemisphere(NdfHistogram::Binning{});
  EXPECT_THROW(hemisphere.add_facet({0, 0, -1}, 1.0), std::invalid_argument);
  NdfHistogram::Binning profile_binning;
  profile_binning.domain = NdfHistogram::Domain::Profile;
  NdfHistogram profile(profile_binning);
  EXPECT_THROW(profile.add_facet(glm::normalize(glm::dvec3(0.1, 0.2, 1.0)), 1.0), std::invalid_argument);
  EXPECT_THROW(measure_rms_slope(TriMesh{}), std::invalid_argument);
}

}  // namespace
}  // namespace gonio::geometry
