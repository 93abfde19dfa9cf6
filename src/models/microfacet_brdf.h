#pragma once
// The single-scattering microfacet BRDF with F = 1 (Walter et al. 2007, "Microfacet models for
// refraction through rough surfaces", EGSR, eq. 20 without Fresnel):
//   f = D(h) G(ωi, ωo, h) / (4 cos θi cos θo),  h = normalize(ωi + ωo),
// for any distribution of optics/microfacet.h and any masking model of optics/masking.h. It is the
// core of the modern Cook-Torrance form and the BRDF behind `gonio albedo`.
//
// Written once on the scalar T (models/model_base.h): in double D and Λ come from the bound
// MicrofacetDistribution, in quad from the same templates of optics/microfacet_formulas.h
// evaluated in __float128 (set up at the first evaluate_quad, so binding does not pay for the quad set-up).
#include "models/brdf_model.h"
#include "models/model_base.h"
#include "optics/masking.h"
#include "optics/microfacet.h"

#include <memory>
#include <mutex>

namespace gonio::models {

// The factors of a microfacet BRDF at one pair of directions, in the scalar type T.
template <class T> struct MicrofacetTermsOf {
  bool valid = false;          // both directions strictly above the horizon
  glm::vec<3, T> half_vector;  // normalize(ωi + ωo)
  T D = 0;                     // normalized distribution, ∫ D cos θm dωm = 1
  T G = 0;                     // masking-shadowing G(ωi, ωo, h)
  T cos_theta_i = 0, cos_theta_o = 0;
  T cos_theta_d = 0;           // ωi·h = ωo·h, computed as |ωi + ωo|/2 (no cancellation)
};
using MicrofacetTerms = MicrofacetTermsOf<double>;

class QuadDistribution;  // the distribution's formulas in quad (microfacet_brdf.cpp)

class MicrofacetBrdf final : public FormulaBrdf<MicrofacetBrdf> {
 public:
  MicrofacetBrdf(std::shared_ptr<const optics::MicrofacetDistribution> distribution, optics::MaskingModel masking);
  ~MicrofacetBrdf() override;

  // D G / (4 cos θi cos θo); 0 below the horizon. T = double or quad (instantiated for both).
  template <class T> T f(const glm::vec<3, T>& wi, const glm::vec<3, T>& wo) const;
  // D, G and h, for models that add a Fresnel factor or write the denominator differently.
  MicrofacetTerms terms(const glm::dvec3& wi, const glm::dvec3& wo) const { return terms_of<double>(wi, wo); }
  template <class T> MicrofacetTermsOf<T> terms_of(const glm::vec<3, T>& wi, const glm::vec<3, T>& wo) const;

  const optics::MicrofacetDistribution& distribution() const { return *distribution_; }
  optics::MaskingModel masking() const { return masking_; }

 private:
  template <class T> T D_of(const glm::vec<3, T>& m) const;
  template <class T> T lambda_of(const glm::vec<3, T>& w) const;
  const QuadDistribution& quad_distribution() const;

  std::shared_ptr<const optics::MicrofacetDistribution> distribution_;
  optics::MaskingModel masking_;
  mutable std::once_flag quad_once_;
  mutable std::unique_ptr<const QuadDistribution> quad_;
};

// Registry entry "microfacet": choices distribution (beckmann|ggx|gaussian) and masking
// (vcavity|smith-separable|smith-correlated), parameter alpha.
std::unique_ptr<BrdfModel> make_microfacet_model(const ChoiceValues& choices);

// The choice lists shared by every microfacet-based model.
ChoiceSpec distribution_choice();
ChoiceSpec masking_choice(const std::string& default_value);

// The value of `choice` in `given` (or its default), checked against its list; std::invalid_argument
// naming the model, the choice and the valid values otherwise.
std::string choice_value(const std::string& model_name, const ChoiceSpec& choice, const ChoiceValues& given);

}  // namespace gonio::models
