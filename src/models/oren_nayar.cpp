#include "models/oren_nayar.h"

#include "models/model_base.h"

namespace gonio::models {
namespace {

// The angles the Oren-Nayar formulas are written in, from the directions' components: sines and
// cosines straight from (x, y, z), so tan β and sin α keep their accuracy at grazing and at normal
// incidence; cos Δφ = 0 where an azimuth is undefined (every term it multiplies vanishes there).
template <class T> struct CavityAngles {
  T alpha, beta;                 // max(θi, θo), min(θi, θo), radians
  T sin_alpha, tan_beta;
  T tan_half_sum;                // tan((α + β)/2)
  T sin_alpha_minus_cubed;       // sin α − (2β/π)³, which C2 multiplies by tan β where both → 1
  T cos_delta_phi;               // cos(φo − φi): +1 towards the light (back-scatter), −1 at the mirror
  T one_minus_abs_cos_delta_phi;  // 1 − |cos Δφ|, which C3 multiplies by tan((α + β)/2)
};

template <class T> CavityAngles<T> cavity_angles(const Vec3<T>& wi, const Vec3<T>& wo) {
  using namespace math;
  const T sin_i = hypot(wi.x, wi.y), sin_o = hypot(wo.x, wo.y);
  const bool light_is_lower = wi.z < wo.z;  // θi > θo
  const T sin_a = light_is_lower ? sin_i : sin_o, cos_a = light_is_lower ? wi.z : wo.z;
  const T sin_b = light_is_lower ? sin_o : sin_i, cos_b = light_is_lower ? wo.z : wi.z;
  CavityAngles<T> angles;
  angles.alpha = atan2(sin_a, cos_a);
  angles.beta = atan2(sin_b, cos_b);
  angles.sin_alpha = sin_a;
  angles.tan_beta = sin_b / cos_b;
  angles.tan_half_sum = (sin_a + sin_b) / (cos_a + cos_b);  // tan((a + b)/2) = (sin a + sin b)/(cos a + cos b)
  // As (1 − x)(1 + x + x²) − (1 − sin α), x = 2β/π: 1 − x = 2(π/2 − β)/π from the angle to the horizon and
  // 1 − sin α = cos²α/(1 + sin α), both without cancellation, so the product with tan β stays accurate at grazing.
  const T one_minus_x = T(2) * atan2(cos_b, sin_b) / pi<T>(), x = T(2) * angles.beta / pi<T>();
  angles.sin_alpha_minus_cubed = one_minus_x * (T(1) + x + x * x) - cos_a * cos_a / (T(1) + sin_a);
  // cos Δφ and sin Δφ from the exactly summed dot and cross products of the horizontal components, and
  // 1 − |cos Δφ| as sin²Δφ/(1 + |cos Δφ|): accurate next to Δφ = 0°, 90° and 180° alike.
  angles.cos_delta_phi = T(0);
  angles.one_minus_abs_cos_delta_phi = T(1);
  if (sin_i > T(0) && sin_o > T(0)) {
    using optics::detail::accurate_sum, optics::detail::exact_product;
    const T dot = accurate_sum(exact_product(wi.x, wo.x), exact_product(wi.y, wo.y));
    const T cross = accurate_sum(exact_product(wi.x, wo.y), -exact_product(wi.y, wo.x));
    const T scale = sin_i * sin_o;
    angles.cos_delta_phi = clamp(dot / scale, T(-1), T(1));
    angles.one_minus_abs_cos_delta_phi = sqr(cross / scale) / (T(1) + abs(angles.cos_delta_phi));
  }
  return angles;
}

// The coefficients both forms share, of s2 = σ²: C1 = A and the factor of C2 = B.
template <class T> T coefficient_a(T s2) { return T(1) - T(0.5) * s2 / (s2 + T(0.33)); }
template <class T> T coefficient_b(T s2) { return T(0.45) * s2 / (s2 + T(0.09)); }

template <class T> struct Terms {
  T single_bounce, interreflection;
};

// Oren & Nayar 1994, the full model (eqs. 26-30): see oren_nayar.h.
template <class T> Terms<T> full_model(T rho, T sigma_rad, const Vec3<T>& wi, const Vec3<T>& wo) {
  using namespace math;
  if (!above_horizon(wi, wo)) return {T(0), T(0)};
  const CavityAngles<T> a = cavity_angles(wi, wo);
  const T s2 = sigma_rad * sigma_rad, two_beta_over_pi = T(2) * a.beta / pi<T>();
  const T c1 = coefficient_a(s2);
  const T c2 = coefficient_b(s2) * (a.cos_delta_phi >= T(0) ? a.sin_alpha : a.sin_alpha_minus_cubed);
  const T c3 = T(0.125) * s2 / (s2 + T(0.09)) * sqr(T(4) * a.alpha * a.beta / sqr(pi<T>()));
  // The fitted C2 overshoots at grazing forward scatter (cos Δφ < 0, β → 90°): for σ ≳ 38° the bracket
  // dips below 0 there; a reflected radiance cannot, so L1 stops at 0.
  const T l1 = rho / pi<T>() *
               max(T(0), c1 + a.cos_delta_phi * c2 * a.tan_beta + a.one_minus_abs_cos_delta_phi * c3 * a.tan_half_sum);
  const T l2 = T(0.17) * rho * rho / pi<T>() * s2 / (s2 + T(0.13)) *
               (T(1) - a.cos_delta_phi * two_beta_over_pi * two_beta_over_pi);
  return {l1, l2};
}

class OrenNayarBrdf final : public FormulaBrdf<OrenNayarBrdf> {
 public:
  OrenNayarBrdf(double rho, double sigma_rad) : rho_(rho), sigma_rad_(sigma_rad) {}
  template <class T> T f(const Vec3<T>& wi, const Vec3<T>& wo) const {
    const Terms<T> terms = full_model(T(rho_), T(sigma_rad_), wi, wo);
    return terms.single_bounce + terms.interreflection;
  }

 private:
  double rho_, sigma_rad_;
};

// Oren & Nayar 1994, the qualitative model (eq. 30): see oren_nayar.h.
class OrenNayarQualitativeBrdf final : public FormulaBrdf<OrenNayarQualitativeBrdf> {
 public:
  OrenNayarQualitativeBrdf(double rho, double sigma_rad) : rho_(rho), sigma_rad_(sigma_rad) {}
  template <class T> T f(const Vec3<T>& wi, const Vec3<T>& wo) const {
    using namespace math;
    if (!above_horizon(wi, wo)) return T(0);
    const CavityAngles<T> a = cavity_angles(wi, wo);
    const T s2 = T(sigma_rad_) * T(sigma_rad_);
    return T(rho_) / pi<T>() *
           (coefficient_a(s2) + coefficient_b(s2) * max(T(0), a.cos_delta_phi) * a.sin_alpha * a.tan_beta);
  }

 private:
  double rho_, sigma_rad_;
};

// Both forms: the same parameters, and what the paper's approximations promise and what they do not.
template <class Form> std::unique_ptr<BrdfModel> oren_nayar_model(std::string name, const std::string& formula) {
  ModelTraits traits{
      .name = std::move(name),
      .description = formula +
                     " Reciprocal (symmetric in theta_i, theta_o and in phi_o - phi_i). NOT energy-bounded: the "
                     "fitted C2 term lets the directional albedo exceed rho slightly towards grazing light "
                     "(qualitative form: A + B/2 = 1.0055 at sigma = 17 deg, theta_i -> 90 deg).",
      .parameters = {{"rho", 0.8, 0.0, 1.0, "albedo of the Lambertian facets"},
                     {"sigma_deg", 20.0, 0.0, 60.0,
                      "standard deviation of the facet slope angle, degrees (0: Lambert)"}},
      .reciprocal = true,
      .energy_bounded = false,
  };
  return std::make_unique<DescribedModel>(std::move(traits), [](std::span<const double> p) {
    return std::make_unique<Form>(p[0], radians_from_degrees(p[1]));
  });
}

}  // namespace

OrenNayarTerms oren_nayar_terms(double rho, double sigma_rad, const glm::dvec3& wi, const glm::dvec3& wo) {
  const Terms<double> terms = full_model(rho, sigma_rad, wi, wo);
  return {terms.single_bounce, terms.interreflection};
}

std::unique_ptr<BrdfModel> make_oren_nayar() {
  return oren_nayar_model<OrenNayarBrdf>(
      "oren-nayar",
      "Oren-Nayar full model (Oren & Nayar 1994, SIGGRAPH '94, eqs. 26-30): Lambertian V-cavities, Gaussian facet "
      "slopes of std sigma; f = L1 + L2, L1 = rho/pi [C1 + cos(dphi) C2 tan(beta) + (1 - |cos(dphi)|) C3 "
      "tan((alpha + beta)/2)], L2 = 0.17 rho^2/pi sigma^2/(sigma^2 + 0.13) [1 - cos(dphi) (2 beta/pi)^2] "
      "(interreflection).");
}

std::unique_ptr<BrdfModel> make_oren_nayar_qualitative() {
  return oren_nayar_model<OrenNayarQualitativeBrdf>(
      "oren-nayar-qualitative",
      "Oren-Nayar qualitative model (Oren & Nayar 1994, eq. 30): f = rho/pi [A + B max(0, cos(dphi)) sin(alpha) "
      "tan(beta)], A = 1 - 0.5 sigma^2/(sigma^2 + 0.33), B = 0.45 sigma^2/(sigma^2 + 0.09); one bounce, no "
      "interreflection.");
}

}  // namespace gonio::models
