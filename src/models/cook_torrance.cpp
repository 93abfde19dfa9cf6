#include "models/cook_torrance.h"

#include "models/microfacet_brdf.h"
#include "models/model_base.h"
#include "optics/fresnel.h"

#include <complex>
#include <stdexcept>
#include <type_traits>

namespace gonio::models {
namespace {

enum class FresnelChoice { Exact, Schlick };

// Cook & Torrance 1981 (SIGGRAPH) as published, and the modern form (Walter et al. 2007): see cook_torrance.h.
class CookTorranceBrdf final : public FormulaBrdf<CookTorranceBrdf> {
 public:
  CookTorranceBrdf(CookTorranceForm form, FresnelChoice fresnel,
                   std::shared_ptr<const optics::MicrofacetDistribution> d, double kd, double ks,
                   std::complex<double> eta)
      : form_(form),
        fresnel_(fresnel),
        microfacet_(std::move(d), optics::MaskingModel::VCavity),
        kd_(kd),
        ks_(ks),
        eta_(eta),
        normal_reflectance_(optics::normal_incidence_reflectance<double>(eta)) {}

  template <class T> T f(const Vec3<T>& wi, const Vec3<T>& wo) const {
    using math::pi;
    const MicrofacetTermsOf<T> t = microfacet_.terms_of(wi, wo);
    if (!t.valid) return T(0);
    const T diffuse = T(kd_) / pi<T>();
    if (ks_ == 0.0 || t.D == T(0) || t.G == T(0)) return diffuse;
    const T F = fresnel(t.cos_theta_d);
    if (form_ == CookTorranceForm::Paper1981) {
      const T D_1981 = pi<T>() * t.D;  // the paper's D has no 1/π
      return diffuse + T(ks_) * F * D_1981 * t.G / (pi<T>() * t.cos_theta_i * t.cos_theta_o);
    }
    return diffuse + T(ks_) * F * t.D * t.G / (T(4) * t.cos_theta_i * t.cos_theta_o);
  }

 private:
  template <class T> T fresnel(T cos_theta_d) const {
    const std::complex<T> eta(T(eta_.real()), T(eta_.imag()));
    if (fresnel_ == FresnelChoice::Schlick) {
      // F0 precomputed at binding for double; the quad reference forms it from the same index.
      if constexpr (std::is_same_v<T, double>) return optics::fresnel_schlick<T>(cos_theta_d, normal_reflectance_);
      else return optics::fresnel_schlick<T>(cos_theta_d, optics::normal_incidence_reflectance<T>(eta));
    }
    return optics::fresnel_conductor<T>(cos_theta_d, eta).R;
  }

  CookTorranceForm form_;
  FresnelChoice fresnel_;
  MicrofacetBrdf microfacet_;
  double kd_, ks_;
  std::complex<double> eta_;
  double normal_reflectance_;
};

}  // namespace

ChoiceSpec fresnel_choice() {
  return {"fresnel", {"exact", "schlick"}, "exact",
          "exact conductor Fresnel with n + ik, or Schlick's approximation with F0 from the same index"};
}

std::unique_ptr<BrdfModel> make_cook_torrance(CookTorranceForm form, const ChoiceValues& given) {
  const bool paper = form == CookTorranceForm::Paper1981;
  const std::string model_name = paper ? "cook-torrance-1981" : "cook-torrance";
  const std::string distribution = choice_value(model_name, distribution_choice(), given);
  const std::string fresnel = choice_value(model_name, fresnel_choice(), given);
  for (const auto& [name, value] : given)
    if (name != "distribution" && name != "fresnel")
      throw std::invalid_argument("model " + model_name + " has no choice '" + name +
                                  "'; valid choices: distribution, fresnel");
  const std::string common =
      " G = V-cavity masking-shadowing (Cook & Torrance 1981), h = normalize(wi + wo), F at wi.h: exact "
      "conductor Fresnel with eta + i kappa, or Schlick (1994) with F0 from the same index. Reciprocal.";
  ModelTraits traits{
      .name = model_name,
      .description =
          paper ? "Cook-Torrance as published (Cook & Torrance 1981, SIGGRAPH; ACM TOG 1(1) 1982): f = kd/pi + ks F "
                  "D_1981 G / (pi (n.l)(n.v)), with the paper's D without 1/pi, D_1981 = pi D (Beckmann: "
                  "exp(-tan^2/m^2)/(m^2 cos^4)). Exactly 4x the modern form for equal ks." +
                      common +
                      " NOT energy-bounded: the specular albedo is 4x the single-scattering albedo (up to ~4)."
                : "Cook-Torrance, modern microfacet form (Walter et al. 2007, EGSR): f = kd/pi + ks F D G / "
                  "(4 (n.l)(n.v)) with the normalized D (integral of D cos = 1)." +
                      common +
                      " Energy-bounded when kd + ks <= 1 (F <= 1 and the V-cavity single-scattering "
                      "albedo <= 1).",
      .parameters = {{"kd", 0.0, 0.0, 1.0, "diffuse (Lambert) albedo"},
                     {"ks", 1.0, 0.0, 1.0, "specular weight"},
                     {"alpha", 0.3, 1e-4, 5.0, "roughness (Beckmann/GGX alpha, Gaussian m)"},
                     {"eta", 1.5, 0.01, 100.0, "real part n of the complex index of refraction"},
                     {"kappa", 0.0, 0.0, 1000.0, "extinction coefficient k of the index n + ik"}},
      .reciprocal = true,
      .energy_bounded = !paper,
      .choices = {{"distribution", distribution}, {"fresnel", fresnel}},
  };
  const FresnelChoice fresnel_kind = fresnel == "schlick" ? FresnelChoice::Schlick : FresnelChoice::Exact;
  return std::make_unique<DescribedModel>(
      std::move(traits), [form, fresnel_kind, distribution](std::span<const double> p) {
        return std::make_unique<CookTorranceBrdf>(form, fresnel_kind, optics::make_distribution(distribution, p[2]),
                                                  p[0], p[1], std::complex<double>(p[3], p[4]));
      });
}

}  // namespace gonio::models
