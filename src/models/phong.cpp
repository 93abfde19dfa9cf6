#include "models/phong.h"

#include "models/model_base.h"

namespace gonio::models {
namespace {

enum class PhongForm { Original1975, Normalized, BlinnHalfVector };

// Phong 1975 (CACM 18(6)), Lewis 1994 (CGF 13(2)), Blinn 1977 (SIGGRAPH): see phong.h.
class PhongBrdf final : public FormulaBrdf<PhongBrdf> {
 public:
  PhongBrdf(PhongForm form, double kd, double ks, double exponent)
      : form_(form), kd_(kd), ks_(ks), exponent_(exponent) {}

  template <class T> T f(const Vec3<T>& wi, const Vec3<T>& wo) const {
    using math::pi;
    if (!above_horizon(wi, wo)) return T(0);
    const T kd = T(kd_), ks = T(ks_), n = T(exponent_);
    const T diffuse = kd / pi<T>();
    switch (form_) {
      case PhongForm::Original1975:
        return diffuse + ks * cosine_power(cosines_to_mirror(wi, wo), n) / (pi<T>() * wi.z);
      case PhongForm::Normalized:
        return diffuse + ks * (n + T(2)) / (T(2) * pi<T>()) * cosine_power(cosines_to_mirror(wi, wo), n);
      case PhongForm::BlinnHalfVector: {
        // cos θh = hz/|h| for h = ωi + ωo, and 1 − cos θh = (hx² + hy²)/(|h| (|h| + hz)) from the
        // horizontal components, so nothing cancels when h is near the normal.
        const Vec3<T> h = wi + wo;
        const T horizontal2 = h.x * h.x + h.y * h.y;
        const T length = math::sqrt(horizontal2 + h.z * h.z);
        const CosineAndComplement<T> cos_h{h.z / length, horizontal2 / (length * (length + h.z))};
        return diffuse + ks * (n + T(8)) / (T(8) * pi<T>()) * cosine_power(cos_h, n);
      }
    }
    return T(0);
  }

 private:
  PhongForm form_;
  double kd_, ks_, exponent_;
};

std::vector<ParameterSpec> phong_parameters() {
  return {{"kd", 0.5, 0.0, 1.0, "diffuse (Lambert) albedo"},
          {"ks", 0.5, 0.0, 1.0, "specular weight"},
          {"n", 20.0, 0.0, 10000.0, "specular exponent"}};
}

std::unique_ptr<BrdfModel> make(PhongForm form, ModelTraits traits) {
  return std::make_unique<DescribedModel>(std::move(traits), [form](std::span<const double> p) {
    return std::make_unique<PhongBrdf>(form, p[0], p[1], p[2]);
  });
}

}  // namespace

std::unique_ptr<BrdfModel> make_phong() {
  return make(PhongForm::Original1975,
              {.name = "phong",
               .description =
                   "Phong's original highlight (Phong 1975, CACM 18(6)) as a BRDF: f = kd/pi + ks "
                   "max(0, r.wo)^n / (pi cos(theta_i)), r the mirror direction of wi; Phong's intensity "
                   "kd cos(theta_i) + ks cos^n divided by pi cos(theta_i). NOT reciprocal (the 1/cos(theta_i)). "
                   "NOT energy-bounded: the albedo is kd + 2 ks/(n+2) at normal incidence and grows like "
                   "1/cos(theta_i) towards grazing light.",
               .parameters = phong_parameters(),
               .reciprocal = false,
               .energy_bounded = false});
}

std::unique_ptr<BrdfModel> make_phong_normalized() {
  return make(PhongForm::Normalized,
              {.name = "phong-normalized",
               .description =
                   "Energy-normalized Phong (Lewis 1994, CGF 13(2); Lafortune & Willems 1994): f = kd/pi + "
                   "ks (n+2)/(2 pi) max(0, r.wo)^n. Reciprocal. Energy-bounded when kd + ks <= 1: the albedo "
                   "is exactly kd + ks at normal incidence and smaller at oblique incidence.",
               .parameters = phong_parameters(),
               .reciprocal = true,
               .energy_bounded = true});
}

std::unique_ptr<BrdfModel> make_blinn_phong() {
  return make(PhongForm::BlinnHalfVector,
              {.name = "blinn-phong",
               .description =
                   "Blinn-Phong (Blinn 1977, SIGGRAPH) with the usual normalization (Akenine-Moller et al., "
                   "Real-Time Rendering): f = kd/pi + ks (n+8)/(8 pi) max(0, n.h)^n. Reciprocal. Only "
                   "approximately normalized, NOT energy-bounded: with kd = 0, ks = 1 the albedo at normal "
                   "incidence is (n+8)(n + 2^(-n/2))/((n+2)(n+4)) (from Giesen 2009's exact normalization), "
                   "maximum 1.075 at n = 9; measured, it decreases off normal incidence (0.31 at 70 deg, n = 9).",
               .parameters = phong_parameters(),
               .reciprocal = true,
               .energy_bounded = false});
}

}  // namespace gonio::models
