// Oren & Nayar 1994: the limits and identities its two forms must meet, and the directional albedo
// in the closed forms the paper's terms give at normal and grazing incidence.
#include "core/conventions.h"
#include "model_test_support.h"
#include "models/albedo.h"
#include "models/oren_nayar.h"
#include "models/registry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace gonio;
using namespace gonio::models;

namespace {

double eval(const BrdfModel& model, double rho, double sigma_deg, const glm::dvec3& wi, const glm::dvec3& wo) {
  return model.evaluate(model.parameters_from({{"rho", rho}, {"sigma_deg", sigma_deg}}), wi, wo);
}

double sigma2(double sigma_deg) { return std::pow(radians_from_degrees(sigma_deg), 2); }
double coefficient_a(double sigma_deg) { return 1.0 - 0.5 * sigma2(sigma_deg) / (sigma2(sigma_deg) + 0.33); }
double coefficient_b(double sigma_deg) { return 0.45 * sigma2(sigma_deg) / (sigma2(sigma_deg) + 0.09); }

}  // namespace

TEST(OrenNayar, SmoothFacetsAreLambert) {
  std::mt19937_64 rng(1994);
  for (const char* name : {"oren-nayar", "oren-nayar-qualitative"}) {
    const auto model = make_model(name);
    for (int trial = 0; trial < 500; ++trial) {
      const glm::dvec3 wi = test_support::random_upper_direction(rng), wo = test_support::random_upper_direction(rng);
      EXPECT_NEAR(eval(*model, 0.6, 0.0, wi, wo), 0.6 / kPi, 1e-15) << name;
    }
  }
}

TEST(OrenNayar, FullModelWithoutInterreflectionIsTheQualitativeOneInThePlaneTowardsTheLight) {
  // With φo = φi the C3 term vanishes (1 − |cos Δφ| = 0) and C1, C2 are A and B sin α.
  const auto full = make_model("oren-nayar"), qualitative = make_model("oren-nayar-qualitative");
  for (double sigma_deg : {5.0, 20.0, 40.0})
    for (double theta_i : {0.0, 30.0, 70.0, 89.0})
      for (double theta_o : {10.0, 45.0, 85.0}) {
        const glm::dvec3 wi = direction_from_degrees(theta_i, 30.0), wo = direction_from_degrees(theta_o, 30.0);
        const double sigma_rad = radians_from_degrees(sigma_deg);
        const OrenNayarTerms terms = oren_nayar_terms(0.7, sigma_rad, wi, wo);
        EXPECT_NEAR(terms.single_bounce, eval(*qualitative, 0.7, sigma_deg, wi, wo), 1e-14 * terms.single_bounce);
        EXPECT_NEAR(terms.single_bounce + terms.interreflection, eval(*full, 0.7, sigma_deg, wi, wo), 1e-15);
      }
}

TEST(OrenNayar, QualitativeModelBrightensTowardsTheLightOnly) {
  const auto model = make_model("oren-nayar-qualitative");
  const glm::dvec3 wi = direction_from_degrees(60.0, 0.0);
  const double back = eval(*model, 1.0, 30.0, wi, direction_from_degrees(40.0, 0.0));
  const double mirror_side = eval(*model, 1.0, 30.0, wi, direction_from_degrees(40.0, 180.0));
  EXPECT_NEAR(back, (coefficient_a(30.0) + coefficient_b(30.0) * std::sin(radians_from_degrees(60.0)) *
                                               std::tan(radians_from_degrees(40.0))) / kPi,
              1e-15);
  EXPECT_NEAR(mirror_side, coefficient_a(30.0) / kPi, 1e-15);  // max(0, cos Δφ) = 0
}

TEST(OrenNayar, AlbedoAtNormalIncidenceIsC1PlusTheInterreflection) {
  // θi = 0: β = 0, so only C1 and the constant L2 = 0.17 ρ²/π σ²/(σ² + 0.13) remain.
  for (double sigma_deg : {10.0, 30.0}) {
    const double rho = 0.8, s2 = sigma2(sigma_deg);
    const auto full = make_model("oren-nayar"), qualitative = make_model("oren-nayar-qualitative");
    const std::vector<double> p{rho, sigma_deg};
    EXPECT_NEAR(directional_albedo(*qualitative, p, 0.0), rho * coefficient_a(sigma_deg), 1e-7);
    EXPECT_NEAR(directional_albedo(*full, p, 0.0), rho * coefficient_a(sigma_deg) + 0.17 * rho * rho * s2 / (s2 + 0.13),
                1e-7);
  }
}

TEST(OrenNayar, QualitativeAlbedoTowardsGrazingIsAPlusHalfBAndExceedsRho) {
  // θi → 90°: ∫ f cos θo dωo = ρ (A + B/2), which is 1.0055 ρ at σ² = 0.09: not energy-bounded.
  const double sigma_deg = 180.0 / kPi * 0.3;
  const auto model = make_model("oren-nayar-qualitative");
  const double albedo = directional_albedo(*model, std::vector<double>{1.0, sigma_deg}, 89.99, 0.0, 1e-9);
  EXPECT_NEAR(albedo, coefficient_a(sigma_deg) + coefficient_b(sigma_deg) / 2.0, 2e-4);
  EXPECT_GT(albedo, 1.0);
  EXPECT_FALSE(model->energy_bounded());
}

TEST(OrenNayar, FullModelsSingleBounceTermStopsAtZeroWhereTheFittedC2Overshoots) {
  // Grazing forward scatter at large σ: the bracket C1 + cos Δφ C2 tan β goes negative, L1 stops at 0.
  const glm::dvec3 wi = direction_from_degrees(89.9, 0.0), wo = direction_from_degrees(89.8, 180.0);
  EXPECT_EQ(oren_nayar_terms(0.5, radians_from_degrees(50.0), wi, wo).single_bounce, 0.0);
  EXPECT_GT(oren_nayar_terms(0.5, radians_from_degrees(30.0), wi, wo).single_bounce, 0.0);
}
