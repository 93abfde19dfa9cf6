#pragma once
// Strauss's artist-oriented model (Strauss 1990, "A Realistic Lighting Model for Computer
// Animators", IEEE CG&A 10(6), 56-64), reflection part only, scalar colour.
//
// With s smoothness, m metalness, t transparency, c colour, α = θi, γ = θo, x = angle/(π/2):
//   diffuse   Qd = cos θi · (1 − m s) · rd · c,            rd = (1 − s³)(1 − t)
//   specular  Qs = max(0, r·ωo)^(3/(1−s)) · rj · cs,        r the mirror direction of ωi
//             rn = (1 − t) − rd,  j = F(α) G(α) G(γ),  rj = min(1, rn + (rn + kj) j)
//             cs = 1 + m (1 − F(α)) (c − 1)                 (white highlight colour C1 = 1)
//   F(x) = (1/(x−Kf)² − 1/Kf²) / (1/(1−Kf)² − 1/Kf²)       (Fresnel-like, 0 at normal, 1 at grazing)
//   G(x) = (1/(1−Kg)² − 1/(x−Kg)²) / (1/(1−Kg)² − 1/Kg²)   (shadowing-like, 1 at normal, 0 at grazing)
// Pinned constants: Kf = 1.12, Kg = 1.01, kj = 0.1 (the paper's; some implementations use Kg = 1.02).
// As a BRDF, with the same rule as Phong's intensity formula (radiance = Q E/π):
//   f = (Qd + Qs) / (π cos θi).
// Not reciprocal, not normalized.
#include "core/real.h"
#include "models/brdf_model.h"

namespace gonio::models {

inline constexpr double kStraussKf = 1.12;
inline constexpr double kStraussKg = 1.01;
inline constexpr double kStraussKj = 0.1;

// Strauss's F(x), x = angle/(π/2) ∈ [0, 1]. The paper's difference 1/(x−Kf)² − 1/Kf² cancels
// near x = 0 (F ≈ 2x/Kf³ / norm would keep only the absolute accuracy); multiplied out it is
// x (2Kf − x) / (Kf² (Kf − x)²), and the normalization 1/(1−Kf)² − 1/Kf² is (2Kf − 1)/(Kf² (Kf − 1)²):
//   F(x) = x (2Kf − x) (Kf − 1)² / ((Kf − x)² (2Kf − 1)).
template <class T> T strauss_fresnel(T x) {
  const T k = T(kStraussKf);
  return x * (T(2) * k - x) * math::sqr(k - T(1)) / (math::sqr(k - x) * (T(2) * k - T(1)));
}

// Strauss's G(x), written in the complement y = 1 − x (at grazing y is what matters, and 1 − x
// formed from x would round it away). The paper's 1/(1−Kg)² − 1/(x−Kg)² cancels near x = 1;
// multiplied out it is y (y + 2(Kg − 1)) / ((Kg − 1)² (Kg − x)²), with Kg − x = (Kg − 1) + y, so
// with the normalization above
//   G = y (y + 2(Kg − 1)) Kg² / (((Kg − 1) + y)² (2Kg − 1)).
template <class T> T strauss_shadow_of_complement(T one_minus_x) {
  const T k = T(kStraussKg), y = one_minus_x;
  return y * (y + T(2) * (k - T(1))) * k * k / (math::sqr((k - T(1)) + y) * (T(2) * k - T(1)));
}
// G(x) for x ∈ [0, 1] (y = 1 − x rounded; the model itself passes an accurate y).
double strauss_shadow(double x);

std::unique_ptr<BrdfModel> make_strauss();

}  // namespace gonio::models
