#pragma once
// Masking-shadowing G(ωi, ωo, m): the fraction of the microfacets with normal m that are both lit
// from ωi and seen from ωo. Three models:
//   VCavity          Cook & Torrance 1981 (after Torrance & Sparrow 1967), exact for the V-cavity
//                    microsurface (Heitz 2014)
//   SmithSeparable   G1(ωi, m) G1(ωo, m) (Smith 1967; Walter et al. 2007 eq. 23)
//   SmithCorrelated  χ⁺ / (1 + Λ(ωi) + Λ(ωo)) (height-correlated Smith; Heitz 2014)
// The formulas are templates (double in production, quad in the stability report).
#include "core/real.h"
#include "optics/microfacet.h"

#include <glm/glm.hpp>

#include <string>
#include <vector>

namespace gonio::optics {

// V-cavity G (Cook & Torrance 1981; for a general m, with each direction's own denominator, Heitz 2014):
//   G = min(1, 2 (n·m)(n·ωo)/(ωo·m), 2 (n·m)(n·ωi)/(ωi·m)).
// For m = h the two denominators are equal (ωi·h = ωo·h), which is the form Cook & Torrance wrote.
// Inputs are the five cosines n·m, n·ωi, n·ωo, ωi·m, ωo·m (take them from the vectors, they do
// not cancel). Returns 0 for back-facing m or directions (any input ≤ 0); result in [0, 1].
template <class T> T vcavity_G(T cos_m, T cos_i, T cos_o, T cos_im, T cos_om) {
  using namespace math;
  if (!(cos_m > T(0)) || !(cos_i > T(0)) || !(cos_o > T(0)) || !(cos_im > T(0)) || !(cos_om > T(0))) return T(0);
  const T masking = T(2) * cos_m * cos_o / cos_om;
  const T shadowing = T(2) * cos_m * cos_i / cos_im;
  return min(T(1), min(masking, shadowing));
}

// Smith separable G = G1(ωi) G1(ωo) = 1/((1 + Λi)(1 + Λo)). Inputs: the two Smith Λ (≥ 0, may
// be +∞ on the horizon, giving 0). The caller applies χ⁺(ω·m).
template <class T> T smith_separable_G(T lambda_i, T lambda_o) {
  return T(1) / ((T(1) + lambda_i) * (T(1) + lambda_o));
}

// Smith height-correlated G = 1/(1 + Λi + Λo) (Heitz 2014). Inputs as above.
template <class T> T smith_correlated_G(T lambda_i, T lambda_o) {
  return T(1) / (T(1) + lambda_i + lambda_o);
}

enum class MaskingModel { VCavity, SmithSeparable, SmithCorrelated };

// The one dispatch of the three models, on any scalar type: G for microfacet normal m given
// m·n = cos_m, ωi·m = cos_im, ωo·m = cos_om (the caller computes them the way that keeps their
// digits) and `lambda_of(ω)`, the distribution's Smith Λ (not called for the V-cavity). Zero when
// any of the five cosines is ≤ 0.
template <class T, class LambdaOf>
T masking_shadowing_of(MaskingModel model, const glm::vec<3, T>& wi, const glm::vec<3, T>& wo, T cos_m, T cos_im,
                       T cos_om, LambdaOf&& lambda_of) {
  if (!(cos_im > T(0)) || !(cos_om > T(0)) || !(wi.z > T(0)) || !(wo.z > T(0)) || !(cos_m > T(0))) return T(0);
  switch (model) {
    case MaskingModel::VCavity: return vcavity_G(cos_m, wi.z, wo.z, cos_im, cos_om);
    case MaskingModel::SmithSeparable: return smith_separable_G(lambda_of(wi), lambda_of(wo));
    case MaskingModel::SmithCorrelated: return smith_correlated_G(lambda_of(wi), lambda_of(wo));
  }
  return T(0);
}

// "vcavity" | "smith-separable" | "smith-correlated"; throws std::invalid_argument otherwise.
MaskingModel masking_model_from_name(const std::string& name);
std::string masking_model_name(MaskingModel model);
std::vector<std::string> masking_model_names();

// G(ωi, ωo, m) for microfacet normal m (not necessarily the half vector); ωi, ωo point away from
// the surface. Zero for back-facing m (ωi·m ≤ 0 or ωo·m ≤ 0) and for ωi or ωo at or below the
// horizon. The V-cavity model does not use the distribution (its G depends on m only).
double masking_shadowing(MaskingModel model, const MicrofacetDistribution& distribution, const glm::dvec3& wi,
                         const glm::dvec3& wo, const glm::dvec3& m);

}  // namespace gonio::optics
