#include "models/microfacet_brdf.h"

#include "models/model_base.h"

#include <stdexcept>
#include <type_traits>

namespace gonio::models {

// The formulas of optics/microfacet_formulas.h for one bound distribution, in quad.
class QuadDistribution {
 public:
  explicit QuadDistribution(const optics::MicrofacetDistribution& d)
      : name_(d.name()), alpha_x_(d.alpha_x()), alpha_y_(d.alpha_y()) {
    if (name_ == "gaussian") normalization_ = optics::gaussian_normalization<quad>(alpha_x_);
    else if (name_ != "beckmann" && name_ != "ggx")
      throw std::logic_error("MicrofacetBrdf: no quad-precision formula for distribution '" + name_ + "'");
  }
  quad D(const Vec3<quad>& m) const {
    if (name_ == "beckmann") return optics::beckmann_D(m.x, m.y, m.z, alpha_x_, alpha_y_);
    if (name_ == "ggx") return optics::ggx_D(m.x, m.y, m.z, alpha_x_, alpha_y_);
    return optics::gaussian_D(m.x, m.y, m.z, alpha_x_, normalization_);
  }
  quad Lambda(const Vec3<quad>& w) const {
    if (name_ == "beckmann") return optics::beckmann_lambda(w.x, w.y, w.z, alpha_x_, alpha_y_);
    if (name_ == "ggx") return optics::ggx_lambda(w.x, w.y, w.z, alpha_x_, alpha_y_);
    return optics::gaussian_lambda(w.x, w.y, w.z, alpha_x_, normalization_);
  }

 private:
  std::string name_;
  quad alpha_x_, alpha_y_, normalization_ = 0;
};

MicrofacetBrdf::MicrofacetBrdf(std::shared_ptr<const optics::MicrofacetDistribution> distribution,
                               optics::MaskingModel masking)
    : distribution_(std::move(distribution)), masking_(masking) {
  if (!distribution_) throw std::invalid_argument("MicrofacetBrdf: no distribution");
}

MicrofacetBrdf::~MicrofacetBrdf() = default;

const QuadDistribution& MicrofacetBrdf::quad_distribution() const {
  std::call_once(quad_once_, [this] { quad_ = std::make_unique<const QuadDistribution>(*distribution_); });
  return *quad_;
}

template <class T> T MicrofacetBrdf::D_of(const glm::vec<3, T>& m) const {
  if constexpr (std::is_same_v<T, double>) return distribution_->D(m);
  else return quad_distribution().D(m);
}

template <class T> T MicrofacetBrdf::lambda_of(const glm::vec<3, T>& w) const {
  if constexpr (std::is_same_v<T, double>) return distribution_->Lambda(w);
  else return quad_distribution().Lambda(w);
}

template <class T>
MicrofacetTermsOf<T> MicrofacetBrdf::terms_of(const glm::vec<3, T>& wi, const glm::vec<3, T>& wo) const {
  MicrofacetTermsOf<T> t;
  if (!above_horizon(wi, wo)) return t;
  t.valid = true;
  // ωi + ωo has z > 0 here, so it never vanishes (retro-reflection gives h = ωi exactly). Scaled
  // by 1/√(h·h) as glm::normalize does.
  const glm::vec<3, T> sum = wi + wo;
  const T length = math::sqrt(dot_of(sum, sum));
  const glm::vec<3, T> h = sum * (T(1) / length);
  t.half_vector = h;
  t.D = D_of(h);
  // G(ωi, ωo, h) by optics/masking.h. ωi·h = ωo·h = |ωi + ωo|/2 for unit vectors
  // (ωi·(ωi + ωo) = 1 + ωi·ωo = |ωi + ωo|²/2): the dot products cancel where ωi and ωo are nearly
  // opposite (grazing, near the mirror), the length does not.
  const T cos_im = length / T(2), cos_om = cos_im;
  t.G = optics::masking_shadowing_of(masking_, wi, wo, h.z, cos_im, cos_om,
                                     [&](const glm::vec<3, T>& w) { return lambda_of(w); });
  t.cos_theta_i = wi.z;
  t.cos_theta_o = wo.z;
  t.cos_theta_d = cos_im;
  return t;
}

// Walter et al. 2007 (EGSR) eq. 20 with F = 1.
template <class T> T MicrofacetBrdf::f(const glm::vec<3, T>& wi, const glm::vec<3, T>& wo) const {
  const MicrofacetTermsOf<T> t = terms_of(wi, wo);
  if (!t.valid || t.D == T(0) || t.G == T(0)) return T(0);
  return t.D * t.G / (T(4) * t.cos_theta_i * t.cos_theta_o);
}

template double MicrofacetBrdf::f<double>(const glm::dvec3&, const glm::dvec3&) const;
template quad MicrofacetBrdf::f<quad>(const glm::vec<3, quad>&, const glm::vec<3, quad>&) const;
template MicrofacetTermsOf<double> MicrofacetBrdf::terms_of<double>(const glm::dvec3&, const glm::dvec3&) const;
template MicrofacetTermsOf<quad> MicrofacetBrdf::terms_of<quad>(const glm::vec<3, quad>&,
                                                                const glm::vec<3, quad>&) const;

ChoiceSpec distribution_choice() {
  return {"distribution", {"beckmann", "ggx", "gaussian"}, "beckmann",
          "microfacet normal distribution D (optics/microfacet.h)"};
}

ChoiceSpec masking_choice(const std::string& default_value) {
  return {"masking", {"vcavity", "smith-separable", "smith-correlated"}, default_value,
          "masking-shadowing G (optics/masking.h)"};
}

std::string choice_value(const std::string& model_name, const ChoiceSpec& choice, const ChoiceValues& given) {
  const auto found = given.find(choice.name);
  if (found == given.end()) return choice.default_value;
  for (const auto& value : choice.values)
    if (value == found->second) return value;
  std::string valid;
  for (const auto& value : choice.values) valid += (valid.empty() ? "" : "|") + value;
  throw std::invalid_argument("model " + model_name + ": " + choice.name + " '" + found->second +
                              "' is not one of " + valid);
}

std::unique_ptr<BrdfModel> make_microfacet_model(const ChoiceValues& given) {
  const std::string distribution = choice_value("microfacet", distribution_choice(), given);
  const std::string masking = choice_value("microfacet", masking_choice("smith-correlated"), given);
  for (const auto& [name, value] : given)
    if (name != "distribution" && name != "masking")
      throw std::invalid_argument("model microfacet has no choice '" + name +
                                  "'; valid choices: distribution, masking");
  ModelTraits traits{
      .name = "microfacet",
      .description =
          "Single-scattering microfacet BRDF with F = 1 (Walter et al. 2007, EGSR, eq. 20): f = D(h) "
          "G(wi, wo, h) / (4 cos(theta_i) cos(theta_o)). Reciprocal. Energy-bounded: with F = 1 the "
          "single-scattering albedo is <= 1 for Smith G (G <= G1(wi) and the Smith identity) and for the "
          "V-cavity G (exact for its own microsurface, Heitz 2014); the missing energy is multiple "
          "scattering.",
      .parameters = {{"alpha", 0.3, 1e-4, 5.0, "roughness (Beckmann/GGX alpha, Gaussian m)"}},
      .reciprocal = true,
      .energy_bounded = true,
      .choices = {{"distribution", distribution}, {"masking", masking}},
  };
  const optics::MaskingModel masking_model = optics::masking_model_from_name(masking);
  return std::make_unique<DescribedModel>(std::move(traits), [distribution, masking_model](std::span<const double> p) {
    return std::make_unique<MicrofacetBrdf>(optics::make_distribution(distribution, p[0]), masking_model);
  });
}

}  // namespace gonio::models
