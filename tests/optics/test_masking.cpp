// Masking-shadowing: the V-cavity G against values computed by hand from Cook & Torrance's
// formula, its symmetry and range; the Smith forms' bounds and ordering; behaviour on the horizon
// and in retro-reflection; double against quad precision.
#include "core/conventions.h"
#include "optics/masking.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace gonio;
using optics::MaskingModel;
using optics::masking_shadowing;

namespace {

const std::vector<MaskingModel> kModels = {MaskingModel::VCavity, MaskingModel::SmithSeparable,
                                           MaskingModel::SmithCorrelated};

// A grid of directions including the normal, grazing 89.9999° and the horizon itself.
std::vector<glm::dvec3> direction_grid() {
  std::vector<glm::dvec3> directions;
  for (double theta : {0.0, 20.0, 45.0, 70.0, 85.0, 89.9999, 90.0})
    for (double phi : {0.0, 100.0, 180.0, 290.0}) directions.push_back(direction_from_degrees(theta, phi));
  return directions;
}

glm::dvec3 half_vector(const glm::dvec3& wi, const glm::dvec3& wo) { return glm::normalize(wi + wo); }

}  // namespace

TEST(MaskingModelNames, RoundTripAndBadInput) {
  for (const auto& name : optics::masking_model_names())
    EXPECT_EQ(optics::masking_model_name(optics::masking_model_from_name(name)), name);
  EXPECT_EQ(optics::masking_model_from_name("vcavity"), MaskingModel::VCavity);
  EXPECT_THROW(optics::masking_model_from_name("torrance"), std::invalid_argument);
}

TEST(VCavity, HandComputedValues) {
  const auto d = optics::make_distribution("beckmann", 0.3);  // unused by the V-cavity G
  const glm::dvec3 n(0, 0, 1);
  // Normal incidence and view on m = n: min(1, 2·1·1/1, 2·1·1/1) = 1.
  EXPECT_EQ(masking_shadowing(MaskingModel::VCavity, *d, n, n, n), 1.0);
  // ωi at 30°, ωo at 70°, same azimuth, m = h at 50°: masking 2 cos50 cos70 / cos20
  // = 0.4679111137620441, shadowing 2 cos50 cos30 / cos20 = 1.18 > masking.
  const glm::dvec3 wi = direction_from_degrees(30, 0), wo = direction_from_degrees(70, 0);
  EXPECT_NEAR(masking_shadowing(MaskingModel::VCavity, *d, wi, wo, half_vector(wi, wo)), 0.4679111137620441, 1e-15);
  // Retro-reflection at 80° on a facet tilted 40° towards the light: 2 cos40 cos80 / cos40 = 2 cos80.
  const glm::dvec3 retro = direction_from_degrees(80, 0);
  EXPECT_NEAR(masking_shadowing(MaskingModel::VCavity, *d, retro, retro, direction_from_degrees(40, 0)),
              0.34729635533386083, 1e-15);
  // Light and view in the specular plane on opposite sides, at 60°: h = n, G = min(1, 2·0.5/0.5) = 1.
  EXPECT_EQ(
      masking_shadowing(MaskingModel::VCavity, *d, direction_from_degrees(60, 0), direction_from_degrees(60, 180), n),
      1.0);
  // Back-facing facet (tilted 40° away from a light at 80°: ωo·m = cos 120° < 0) → 0.
  EXPECT_EQ(masking_shadowing(MaskingModel::VCavity, *d, retro, retro, direction_from_degrees(40, 180)), 0.0);
}

TEST(VCavity, EqualsTheCookTorranceFormOnTheHalfVector) {
  // Cook & Torrance 1981 wrote both terms over (ωo·h); with m = h that is the same G.
  const auto d = optics::make_distribution("ggx", 0.3);
  for (const auto& wi : direction_grid())
    for (const auto& wo : direction_grid()) {
      if (wi.z < 1e-9 || wo.z < 1e-9 || glm::length(wi + wo) < 1e-6) continue;
      const glm::dvec3 h = half_vector(wi, wo);
      const double cook_torrance =
          std::min({1.0, 2 * h.z * wo.z / glm::dot(wo, h), 2 * h.z * wi.z / glm::dot(wo, h)});
      EXPECT_NEAR(masking_shadowing(MaskingModel::VCavity, *d, wi, wo, h), cook_torrance, 1e-14);
    }
}

TEST(MaskingShadowing, InRangeSymmetricAndFiniteEverywhere) {
  for (const std::string name : {"beckmann", "ggx"}) {
    for (double alpha : {1e-4, 0.2, 1.0, 5.0}) {
      const auto d = optics::make_distribution(name, alpha, 1.5 * alpha);
      for (const auto& wi : direction_grid())
        for (const auto& wo : direction_grid()) {
          const glm::dvec3 sum = wi + wo;
          const glm::dvec3 h = glm::length(sum) > 1e-9 ? glm::normalize(sum) : glm::dvec3(0, 0, 1);
          for (const glm::dvec3& m : {h, glm::dvec3(0, 0, 1), glm::normalize(glm::dvec3(0.3, -0.2, 1))}) {
            for (MaskingModel model : kModels) {
              const double g = masking_shadowing(model, *d, wi, wo, m);
              ASSERT_TRUE(std::isfinite(g)) << name << " " << optics::masking_model_name(model);
              EXPECT_GE(g, 0.0);
              EXPECT_LE(g, 1.0);
              EXPECT_NEAR(g, masking_shadowing(model, *d, wo, wi, m), 1e-15);  // reciprocity
            }
            const double separable = masking_shadowing(MaskingModel::SmithSeparable, *d, wi, wo, m);
            const double correlated = masking_shadowing(MaskingModel::SmithCorrelated, *d, wi, wo, m);
            EXPECT_GE(correlated, separable);  // 1/(1+a+b) ≥ 1/((1+a)(1+b))
            if (std::abs(wi.z) < 1e-12 || std::abs(wo.z) < 1e-12) {
              // On the horizon (to rounding of cos 90°) every model sees nothing.
              EXPECT_LT(separable, 1e-6);
              EXPECT_LT(correlated, 1e-6);
            }
          }
        }
    }
  }
}

TEST(Smith, SeparableIsTheProductOfG1AndRetroIsFinite) {
  for (const std::string name : {"beckmann", "ggx", "gaussian"}) {
    const auto d = optics::make_distribution(name, 0.4);
    const glm::dvec3 wi = direction_from_degrees(50, 10), wo = direction_from_degrees(75, 200);
    const glm::dvec3 h = half_vector(wi, wo);
    EXPECT_NEAR(masking_shadowing(MaskingModel::SmithSeparable, *d, wi, wo, h), d->G1(wi, h) * d->G1(wo, h), 1e-15)
        << name;
    EXPECT_NEAR(masking_shadowing(MaskingModel::SmithCorrelated, *d, wi, wo, h),
                1 / (1 + d->Lambda(wi) + d->Lambda(wo)), 1e-15)
        << name;
    // Retro-reflection ωi = ωo = h at 89.9999°: tiny but finite and positive.
    const glm::dvec3 grazing = direction_from_degrees(89.9999, 30);
    for (MaskingModel model : kModels) {
      const double g = masking_shadowing(model, *d, grazing, grazing, grazing);
      EXPECT_TRUE(std::isfinite(g) && g >= 0 && g < 1e-3)
          << name << " " << optics::masking_model_name(model) << " " << g;
    }
    // Exactly on the horizon G1 = 0, not NaN.
    EXPECT_EQ(d->G1(glm::dvec3(1, 0, 0)), 0.0) << name;
    EXPECT_EQ(masking_shadowing(MaskingModel::SmithCorrelated, *d, glm::dvec3(1, 0, 0), wo, h), 0.0);
  }
}

TEST(MaskingTemplates, QuadAgreementOnExtremeInputs) {
  double worst = 0;
  for (double theta_i : {0.0, 45.0, 89.0, 89.9999, 90.0})
    for (double theta_o : {0.0, 30.0, 89.9999}) {
      const glm::dvec3 wi = direction_from_degrees(theta_i, 0), wo = direction_from_degrees(theta_o, 150);
      for (const glm::dvec3& m : {half_vector(wi, wo), wi, glm::dvec3(0, 0, 1)}) {
        const double cos_im = glm::dot(wi, m), cos_om = glm::dot(wo, m);
        const double g = optics::vcavity_G(m.z, wi.z, wo.z, cos_im, cos_om);
        const quad qg = optics::vcavity_G<quad>(m.z, wi.z, wo.z, cos_im, cos_om);
        worst = std::max(worst, std::abs(g - double(qg)));
        for (double alpha : {1e-4, 0.3, 5.0}) {
          const double li = optics::beckmann_lambda(wi.x, wi.y, wi.z, alpha, alpha);
          const double lo = optics::ggx_lambda(wo.x, wo.y, wo.z, alpha, alpha);
          const quad qli = optics::beckmann_lambda<quad>(wi.x, wi.y, wi.z, alpha, alpha);
          const quad qlo = optics::ggx_lambda<quad>(wo.x, wo.y, wo.z, alpha, alpha);
          worst = std::max(
              {worst, std::abs(optics::smith_separable_G(li, lo) - double(optics::smith_separable_G(qli, qlo))),
               std::abs(optics::smith_correlated_G(li, lo) - double(optics::smith_correlated_G(qli, qlo)))});
        }
      }
    }
  EXPECT_LT(worst, 1e-15);
}
