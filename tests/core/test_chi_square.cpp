// The chi-square tool that every sampler test relies on: its p-values are right, it accepts
// correct samplers, and it rejects wrong ones (a test tool that cannot fail proves nothing).
#include "core/conventions.h"
#include "numerics/chi_square.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace gonio;
using numerics::chi_square_direction_test;
using numerics::DirectionChiSquareOptions;

namespace {

// Directions with density ∝ cosⁿθ on the upper hemisphere: cos θ = (1 − u0)^{1/(n+1)}.
glm::dvec3 sample_cosine_power(const glm::dvec2& u, double n) {
  const double cos_theta = std::pow(1 - u.x, 1 / (n + 1));
  const double sin_theta = std::sqrt(std::max(0.0, 1 - cos_theta * cos_theta));
  const double phi = 2 * kPi * u.y;
  return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}

double cosine_power_pdf(const glm::dvec3& w, double n) {
  return w.z > 0 ? (n + 1) / (2 * kPi) * std::pow(w.z, n) : 0.0;
}

constexpr int kTestsInFile = 6;  // Šidák: the direction tests below share one 1% level

}  // namespace

TEST(ChiSquarePValue, MatchesPublishedQuantiles) {
  // 95th percentiles of χ² (NIST/SEMATECH e-Handbook of Statistical Methods, table 1.3.6.7.4).
  EXPECT_NEAR(numerics::chi_square_p_value(3.841, 1), 0.05, 2e-5);
  EXPECT_NEAR(numerics::chi_square_p_value(18.307, 10), 0.05, 2e-5);
  EXPECT_NEAR(numerics::chi_square_p_value(124.342, 100), 0.05, 2e-5);
  // 1st percentile, dof 10: 2.558 → p = 0.99.
  EXPECT_NEAR(numerics::chi_square_p_value(2.558, 10), 0.99, 2e-5);
}

TEST(RegularizedGammaQ, ClosedForms) {
  // Q(1, x) = e^{−x}; Q(1/2, x) = erfc(√x) — both branches (series and continued fraction).
  for (double x : {0.01, 0.5, 1.9, 2.5, 10.0, 40.0}) {
    EXPECT_NEAR(numerics::regularized_gamma_q(1.0, x) / std::exp(-x), 1.0, 1e-13) << x;
    EXPECT_NEAR(numerics::regularized_gamma_q(0.5, x) / std::erfc(std::sqrt(x)), 1.0, 1e-12) << x;
  }
  EXPECT_EQ(numerics::regularized_gamma_q(3.0, 0.0), 1.0);
  EXPECT_THROW(numerics::regularized_gamma_q(0.0, 1.0), std::invalid_argument);
}

TEST(Sidak, CorrectedLevel) {
  EXPECT_NEAR(numerics::sidak_significance(0.01, 1), 0.01, 1e-15);
  EXPECT_NEAR(numerics::sidak_significance(0.01, 10), 1 - std::pow(0.99, 0.1), 1e-16);
}

TEST(ChiSquareTest, PoolsSmallCellsAndRejectsSamplesWhereNothingIsExpected) {
  // Hand-made histograms: observed = expected up to noise; cells expected < 5 are pooled.
  const auto passed = numerics::chi_square_test({100, 98, 103, 1, 2, 1}, {100, 100, 100, 2, 2, 2});
  EXPECT_TRUE(passed.passed) << passed.message;
  EXPECT_EQ(passed.degrees_of_freedom, 3);  // 3 big cells + 1 pool (expected 6) − 1
  // A pool too small to stand alone (4.5 < 5) is merged with the smallest regular cell.
  const auto merged = numerics::chi_square_test({100, 98, 103, 1, 2, 1}, {100, 100, 100, 1.5, 1.5, 1.5});
  EXPECT_TRUE(merged.passed) << merged.message;
  EXPECT_EQ(merged.degrees_of_freedom, 2);
  const auto impossible = numerics::chi_square_test({100, 100, 1}, {100, 101, 0});
  EXPECT_FALSE(impossible.passed);
  EXPECT_NE(impossible.message.find("expected count is 0"), std::string::npos) << impossible.message;
}

TEST(ChiSquareDirections, AcceptsACorrectCosineSampler) {
  DirectionChiSquareOptions options;
  options.test_count = kTestsInFile;
  const auto result = chi_square_direction_test([](const glm::dvec2& u) { return sample_cosine_power(u, 1); },
                                                [](const glm::dvec3& w) { return cosine_power_pdf(w, 1); }, options);
  EXPECT_TRUE(result.passed) << result.message;
}

TEST(ChiSquareDirections, AcceptsAUniformSphereSampler) {
  DirectionChiSquareOptions options;
  options.test_count = kTestsInFile;
  options.seed = 7;
  const auto result = chi_square_direction_test(
      [](const glm::dvec2& u) {
        const double z = 1 - 2 * u.x, r = std::sqrt(std::max(0.0, 1 - z * z)), phi = 2 * kPi * u.y;
        return glm::dvec3(r * std::cos(phi), r * std::sin(phi), z);
      },
      [](const glm::dvec3&) { return 1 / (4 * kPi); }, options);
  EXPECT_TRUE(result.passed) << result.message;
}

TEST(ChiSquareDirections, AcceptsANarrowLobeWithTheOverflowCell) {
  // cos^2000 θ: a lobe of width ~0.03 rad, histogrammed over θ ∈ [0, 0.1] plus the overflow cell.
  DirectionChiSquareOptions options;
  options.test_count = kTestsInFile;
  options.theta_max_rad = 0.1;
  const auto result = chi_square_direction_test([](const glm::dvec2& u) { return sample_cosine_power(u, 2000); },
                                                [](const glm::dvec3& w) { return cosine_power_pdf(w, 2000); }, options);
  EXPECT_TRUE(result.passed) << result.message;
}

TEST(ChiSquareDirections, RejectsUniformSamplesAgainstTheCosinePdf) {
  DirectionChiSquareOptions options;
  options.test_count = kTestsInFile;
  const auto result = chi_square_direction_test([](const glm::dvec2& u) { return sample_cosine_power(u, 0); },
                                                [](const glm::dvec3& w) { return cosine_power_pdf(w, 1); }, options);
  EXPECT_FALSE(result.passed) << result.message;
}

TEST(ChiSquareDirections, RejectsASlightlyWrongExponent) {
  // cos^1.05 instead of cos: at most a few percent off anywhere.
  DirectionChiSquareOptions options;
  options.test_count = kTestsInFile;
  const auto result = chi_square_direction_test([](const glm::dvec2& u) { return sample_cosine_power(u, 1.05); },
                                                [](const glm::dvec3& w) { return cosine_power_pdf(w, 1); }, options);
  EXPECT_FALSE(result.passed) << result.message;
  EXPECT_LT(result.p_value, 1e-6);
}

TEST(ChiSquareDirections, RejectsAPdfThatIsNotNormalized) {
  // Right shape, 2% too much probability everywhere (a pdf off by a constant factor).
  DirectionChiSquareOptions options;
  options.test_count = kTestsInFile;
  options.theta_max_rad = 1.0;
  const auto result =
      chi_square_direction_test([](const glm::dvec2& u) { return sample_cosine_power(u, 1); },
                                [](const glm::dvec3& w) { return 1.02 * cosine_power_pdf(w, 1); }, options);
  EXPECT_FALSE(result.passed) << result.message;
}

TEST(ChiSquareDirections, RejectsNonUnitSamples) {
  const auto result = chi_square_direction_test([](const glm::dvec2&) { return glm::dvec3(0, 0, 2); },
                                                [](const glm::dvec3& w) { return cosine_power_pdf(w, 1); });
  EXPECT_FALSE(result.passed);
  EXPECT_NE(result.message.find("not a unit vector"), std::string::npos) << result.message;
}
