#include "models/strauss.h"

#include "models/model_base.h"

namespace gonio::models {

double strauss_shadow(double x) { return strauss_shadow_of_complement(1.0 - x); }

namespace {

// Strauss 1990 (IEEE CG&A 10(6)), reflection part: see strauss.h.
class StraussBrdf final : public FormulaBrdf<StraussBrdf> {
 public:
  StraussBrdf(double smoothness, double metalness, double transparency, double colour)
      : smoothness_(smoothness), metalness_(metalness), transparency_(transparency), colour_(colour) {}

  template <class T> T f(const Vec3<T>& wi, const Vec3<T>& wo) const {
    using namespace math;
    if (!above_horizon(wi, wo)) return T(0);
    const T s = T(smoothness_), m = T(metalness_), t = T(transparency_), c = T(colour_);
    const T rd = (T(1) - s * s * s) * (T(1) - t);
    const T diffuse = (T(1) - m * s) * rd * c;  // Qd / cos θi
    // x = θ/(π/2) and its complement 1 − x = (π/2 − θ)/(π/2), each from its own atan2 so the
    // shadowing G, which vanishes as 1 − x at grazing, keeps its relative accuracy there.
    const T quarter_turn = pi<T>() / T(2);
    auto x_of = [&](const Vec3<T>& w) { return clamp(atan2(hypot(w.x, w.y), w.z) / quarter_turn, T(0), T(1)); };
    auto complement_of = [&](const Vec3<T>& w) {
      return clamp(atan2(w.z, hypot(w.x, w.y)) / quarter_turn, T(0), T(1));
    };
    const T x_i = x_of(wi);
    const T fresnel_i = strauss_fresnel(x_i);
    const T rn = (T(1) - t) - rd;
    const T j =
        fresnel_i * strauss_shadow_of_complement(complement_of(wi)) * strauss_shadow_of_complement(complement_of(wo));
    const T rj = min(T(1), rn + (rn + T(kStraussKj)) * j);
    const T cs = T(1) + m * (T(1) - fresnel_i) * (c - T(1));
    const T specular = cosine_power(cosines_to_mirror(wi, wo), T(3) / (T(1) - s)) * rj * cs;  // Qs
    return diffuse / pi<T>() + specular / (pi<T>() * wi.z);
  }

 private:
  double smoothness_, metalness_, transparency_, colour_;
};

}  // namespace

std::unique_ptr<BrdfModel> make_strauss() {
  ModelTraits traits{
      .name = "strauss",
      .description =
          "Strauss (Strauss 1990, IEEE CG&A 10(6) 56-64), reflection only, scalar colour, constants pinned "
          "Kf = 1.12, Kg = 1.01, kj = 0.1: f = (Qd + Qs)/(pi cos(theta_i)), Qd = cos(theta_i)(1 - m s) rd c, "
          "Qs = max(0, r.wo)^(3/(1-s)) rj cs, rd = (1 - s^3)(1 - t), rn = (1 - t) - rd, rj = min(1, rn + "
          "(rn + kj) F(theta_i) G(theta_i) G(theta_o)), cs = 1 + m (1 - F(theta_i))(c - 1). NOT reciprocal "
          "(F and the 1/cos(theta_i) depend on the incidence only). NOT energy-bounded (the highlight's "
          "albedo grows like 1/cos(theta_i) towards grazing light).",
      .parameters = {{"smoothness", 0.5, 0.0, 0.999, "s: 0 dull, towards 1 mirror-like (exponent 3/(1-s))"},
                     {"metalness", 0.0, 0.0, 1.0, "m: 0 dielectric, 1 metal (tints the highlight)"},
                     {"transparency", 0.0, 0.0, 1.0, "t: fraction not reflected"},
                     {"colour", 0.8, 0.0, 1.0, "c: surface colour (one channel)"}},
      .reciprocal = false,
      .energy_bounded = false,
  };
  return std::make_unique<DescribedModel>(std::move(traits), [](std::span<const double> p) {
    return std::make_unique<StraussBrdf>(p[0], p[1], p[2], p[3]);
  });
}

}  // namespace gonio::models
