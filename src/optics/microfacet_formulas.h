#pragma once
// The microfacet formulas, written once as templates on the scalar type T: instantiated with
// double in production and with gonio::quad (__float128) as the reference of the stability
// report (the same code in quad precision is the reference; every function here is exact
// mathematics up to rounding, no fitted approximations).
//
// Inputs are components of UNIT vectors in the local frame (core/conventions.h). sin²θ and
// tan²θ are formed from x² + y² of the vector, never as 1 − z², so nothing cancels at the
// highlight (m ≈ n) and the small slopes of α = 1e-4 stay accurate. Math goes through
// gonio::math:: so that quad works.
//
// Conventions of every template below: m.z ≤ 0 gives D = 0; ω on the horizon (ω.z = 0, ω not
// along n) gives Λ = +∞ exactly (then G1 = 1/(1 + Λ) = 0, never NaN).
#include "core/real.h"
#include "numerics/quadrature.h"

#include <cmath>

namespace gonio::optics {

template <class T> T positive_infinity() { return T(HUGE_VAL); }

// ---------------------------------------------------------------------------------------------
// Beckmann (Beckmann & Spizzichino 1963; anisotropic form of Heitz 2014 "Understanding the
// Masking-Shadowing Function", with slopes scaled by αx, αy).

// D(m) = exp(−(mx²/αx² + my²/αy²)/mz²) / (π αx αy mz⁴). Inputs: m's components, αx, αy > 0.
template <class T> T beckmann_D(T mx, T my, T mz, T alpha_x, T alpha_y) {
  using namespace math;
  if (!(mz > T(0))) return T(0);
  const T mz2 = mz * mz;
  const T exponent = (sqr(mx / alpha_x) + sqr(my / alpha_y)) / mz2;  // tan²θ (cos²φ/αx² + sin²φ/αy²)
  const T denominator = pi<T>() * alpha_x * alpha_y * mz2 * mz2;
  if (!(denominator > T(0))) return T(0);  // mz⁴ underflowed: exp(−exponent) is 0 there too
  // exp(−exponent) is subnormal from exponent ≈ 708 while D may still be a normal number.
  return scaled_exp(T(1) / denominator, -exponent);
}

// exp(−a²) with a² carried as an exact sum hi + lo (fma): for a ~ 10, the rounding of a·a alone
// would perturb exp(−a²) by a²·ε ≈ 1e-14, which the cancellation in Λ below amplifies 200-fold.
template <class T> T exp_minus_square(T a) {
  using namespace math;
  const T hi = a * a;
  const T lo = fma(a, a, -hi);
  return exp(-hi) * (T(1) - lo);
}

// Smith Λ of Beckmann as a function of a = 1/(α(φ) tanθ) (Walter et al. 2007 eq. 27, the exact
// erf form, not the rational approximation of pbrt/Mitsuba):
//   Λ(a) = (erf(a) − 1)/2 + exp(−a²)/(2a√π).
// For large a the two terms cancel to ~1/(2a²) of each other; from a = 7 (double; 10 for wider
// types) the asymptotic series of erfc is used instead,
//   Λ = exp(−a²)/(2a√π) Σ_{k≥1} (−1)^{k+1} (2k−1)!!/(2a²)^k,
// whose smallest term, ~e^{−a²}, is there below the type's precision. Input a ≥ 0; a = 0 gives +∞.
template <class T> T beckmann_lambda_of_a(T a) {
  using namespace math;
  if (!(a > T(0))) return positive_infinity<T>();
  const T sqrt_pi = sqrt(pi<T>());
  const T series_from = sizeof(T) <= sizeof(double) ? T(7) : T(10);
  if (a < series_from) return exp_minus_square(a) / (T(2) * a * sqrt_pi) - erfc(a) / T(2);
  const T inverse_2a2 = T(1) / (T(2) * a * a);
  T term = inverse_2a2, sum = term;
  for (int k = 2; k < 200; ++k) {
    term *= -T(2 * k - 1) * inverse_2a2;
    sum += term;
    if (abs(term) <= epsilon<T>() * abs(sum)) break;
  }
  return exp_minus_square(a) / (T(2) * a * sqrt_pi) * sum;
}

// Smith Λ(ω) of anisotropic Beckmann, with α(φ)² tan²θ = (αx² ωx² + αy² ωy²)/ωz² (Heitz 2014).
// Inputs: ω's components, αx, αy. Λ is even in ωz (the caller decides the hemisphere).
template <class T> T beckmann_lambda(T wx, T wy, T wz, T alpha_x, T alpha_y) {
  using namespace math;
  const T alpha_sin = hypot(alpha_x * wx, alpha_y * wy);  // α(φ) sin θ
  if (alpha_sin == T(0)) return T(0);
  return beckmann_lambda_of_a(abs(wz) / alpha_sin);
}

// Projected area of the visible microfacets, cos θ (1 + Λ(ω)) = ∫ ⟨ω·m⟩ D(m) dm (Heitz 2014):
// the normalization of the visible-normal density, finite also at θ = 90° where it
// is α(φ)/(2√π). Closed form: cosθ (1 + erf a)/2 + α(φ) sinθ exp(−a²)/(2√π). Inputs as Λ,
// ω.z ≥ 0.
template <class T> T beckmann_projected_area(T wx, T wy, T wz, T alpha_x, T alpha_y) {
  using namespace math;
  const T alpha_sin = hypot(alpha_x * wx, alpha_y * wy);
  if (alpha_sin == T(0)) return wz;
  const T a = wz / alpha_sin;
  return wz * erfc(-a) / T(2) + alpha_sin * exp_minus_square(a) / (T(2) * sqrt(pi<T>()));
}

// ---------------------------------------------------------------------------------------------
// GGX / Trowbridge-Reitz (Trowbridge & Reitz 1975; Walter et al. 2007 eq. 33; anisotropic
// Heitz 2014).

// D(m) = 1 / (π αx αy cos⁴θ (1 + tan²θ (cos²φ/αx² + sin²φ/αy²))²), written for unit m as
// 1 / (π αx αy (mx²/αx² + my²/αy² + mz²)²): no tan θ, no division by cos θ. Inputs: m, αx, αy.
template <class T> T ggx_D(T mx, T my, T mz, T alpha_x, T alpha_y) {
  using namespace math;
  if (!(mz > T(0))) return T(0);
  const T denominator = sqr(mx / alpha_x) + sqr(my / alpha_y) + mz * mz;
  return T(1) / (pi<T>() * alpha_x * alpha_y * denominator * denominator);
}

// Smith Λ(ω) = (√(1 + α(φ)² tan²θ) − 1)/2 (Walter et al. 2007 eq. 34; Heitz 2014),
// evaluated as s²/(2|z|(|z| + √(z² + s²))) with s = α(φ) sin θ: no cancellation when α tanθ is
// small. Inputs: ω's components, αx, αy.
template <class T> T ggx_lambda(T wx, T wy, T wz, T alpha_x, T alpha_y) {
  using namespace math;
  const T s2 = sqr(alpha_x * wx) + sqr(alpha_y * wy);
  if (s2 == T(0)) return T(0);
  const T z = abs(wz);
  if (z == T(0)) return positive_infinity<T>();
  return s2 / (T(2) * z * (z + sqrt(z * z + s2)));
}

// cos θ (1 + Λ(ω)) = (cos θ + √(cos²θ + α(φ)² sin²θ))/2, finite at θ = 90°. Inputs as Λ, ω.z ≥ 0.
template <class T> T ggx_projected_area(T wx, T wy, T wz, T alpha_x, T alpha_y) {
  using namespace math;
  return (wz + sqrt(wz * wz + sqr(alpha_x * wx) + sqr(alpha_y * wy))) / T(2);
}

// ---------------------------------------------------------------------------------------------
// The seed lecture's Gaussian distribution D = c exp(−(θ/m)²), θ the angle of m from the normal
// in radians, width m (isotropic only). c makes ∫ D cos θ dω = 1 exactly.

// 1/c = 2π ∫_0^{π/2} exp(−θ²/m²) cos θ sin θ dθ = π m ∫_0^{π/(2m)} exp(−t²) sin(2mt) dt (θ = mt).
// The t integral stops at t = 10 (exp(−100) ≈ 4e-44, below quad precision) and is done with
// 40-point Gauss-Legendre on 8 panels: the integrand is entire, so this is exact to rounding
// for every m from 1e-4 to 5 and beyond. Returns c. Input: m > 0.
template <class T> T gaussian_normalization(T width) {
  using namespace math;
  static const numerics::QuadratureRule<T> rule = numerics::gauss_legendre<T>(40);
  const T t_end = min(pi<T>() / (T(2) * width), T(10));
  const T integral =
      numerics::integrate([&](T t) { return exp(-t * t) * sin(T(2) * width * t); }, T(0), t_end, rule, 8);
  return T(1) / (pi<T>() * width * integral);
}

// D(m) = c exp(−(θ/m)²), θ = atan2(√(mx² + my²), mz). Inputs: m's components, width m,
// c = gaussian_normalization(m).
template <class T> T gaussian_D(T mx, T my, T mz, T width, T normalization) {
  using namespace math;
  if (!(mz > T(0))) return T(0);
  const T theta = atan2(hypot(mx, my), mz);
  return normalization * exp(-sqr(theta / width));
}

namespace detail {
// sin ψ − ψ cos ψ for ψ ∈ [0, π/2], by its Taylor series Σ (−1)^{k+1} 2k ψ^{2k+1}/(2k+1)! for
// small ψ (the difference cancels as ψ³/3).
template <class T> T sin_minus_psi_cos(T psi) {
  using namespace math;
  if (psi > T(0.5)) return sin(psi) - psi * cos(psi);
  const T psi2 = psi * psi;
  T power = psi * psi2, factorial = T(6), sum = T(0);  // ψ^{2k+1}, (2k+1)!
  for (int k = 1; k < 40; ++k) {
    const T term = T(2 * k) * power / factorial;
    sum += (k % 2 == 1) ? term : -term;
    if (term <= epsilon<T>() * sum) break;
    power *= psi2;
    factorial *= T((2 * k + 2) * (2 * k + 3));
  }
  return sum;
}
}  // namespace detail

// cos θω · Λ(ω) = ∫ ⟨−ω·m⟩ D(m) dm for the Gaussian D (Heitz 2014 rearranged: with
// ∫ (ω·m) D dm = cos θω, Λ cos θω = ∫ ⟨ω·m⟩ D dm − cos θω = ∫ max(0, −ω·m) D dm, which has no
// cancellation). The φ integral is analytic: with A = cos θω cos θ, B = sin θω sin θ and
// cos ψ = A/B, ∫_0^{2π} max(0, −A − B cos φ) dφ = 2B (sin ψ − ψ cos ψ), nonzero only for
// θ > θ_lo = π/2 − θω. What remains is a 1D integral over θ ∈ [θ_lo, min(π/2, 10 m)], done with
// 24-point Gauss-Legendre on panels graded geometrically (ratio 4) towards θ_lo, where the
// integrand behaves like (θ − θ_lo)^{3/2} on the scale of θ_lo itself; the innermost panel uses
// θ − θ_lo = s² to remove the singular derivative. Accuracy: within 1e-13 relative of an
// adaptive long-double integral (test_microfacet GaussianLambda), for m from 1e-3 to 2 and θω
// up to 89.9999°. Cost: 24 × (5 … 30 panels) evaluations of exp/sin/atan2, ~10-40 µs.
// Inputs: ω's components (ω.z ≥ 0), width m, c. Returns 0 when no facet is back-facing to ω
// (to below exp(−100) relative).
template <class T> T gaussian_lambda_cos(T wx, T wy, T wz, T width, T normalization) {
  using namespace math;
  static const numerics::QuadratureRule<T> rule = numerics::gauss_legendre<T>(24);
  const T sin_o = hypot(wx, wy);
  const T cos_o = abs(wz);
  const T theta_lo = atan2(cos_o, sin_o);  // π/2 − θω, accurate near grazing
  const T theta_o = atan2(sin_o, cos_o);   // θω, accurate near the normal
  const T theta_hi = min(pi<T>() / T(2), T(10) * width);
  if (!(theta_lo < theta_hi)) return T(0);
  const T cos_lo = sin_o, sin_lo = cos_o;  // cos θ_lo, sin θ_lo
  // θ_hi − θ_lo = θω − (π/2 − θ_hi): near the normal θω is tiny and the plain difference of two
  // numbers close to π/2 would keep only its absolute accuracy.
  const T length = theta_o - (pi<T>() / T(2) - theta_hi);
  // Integrand in δ = θ − θ_lo.
  auto integrand = [&](T delta) {
    const T theta = theta_lo + delta;
    // A = cos θω cos θ, with cos θ = sin(θω − δ): near grazing θ ≈ π/2 and cos θ would keep only
    // the absolute accuracy of θ, while θω − δ is a difference of two small exact-ish numbers.
    const T a = sin_lo * sin(theta_o - delta);
    const T b = cos_lo * sin(theta);  // B = sin θω sin θ
    // B² − A² = sin(θ − θ_lo) sin(θ + θ_lo), so ψ = atan2(√(B² − A²), A) keeps its digits near ψ = 0;
    // θ + θ_lo = π − (2θω − δ), and the sine is taken of the small complement.
    const T psi = atan2(sqrt(max(T(0), sin(delta) * sin(T(2) * theta_o - delta))), a);
    return normalization * exp(-sqr(theta / width)) * sin(theta) * T(2) * b * detail::sin_minus_psi_cos(psi);
  };
  // Panels [L 4^{-k-1}, L 4^{-k}] down to the scale 1e-3 · min(L, θ_lo), then [0, that] with δ = s².
  const T smallest = T(1e-3) * max(min(length, theta_lo), length * T(1e-12));
  T total = T(0), hi = length;
  for (int k = 0; k < 40 && hi > smallest; ++k) {
    const T lo = hi / T(4);
    total += numerics::integrate(integrand, lo, hi, rule);
    hi = lo;
  }
  const T s_hi = sqrt(hi);
  total += numerics::integrate([&](T s) { return T(2) * s * integrand(s * s); }, T(0), s_hi, rule);
  return total;
}

// Smith Λ(ω) of the Gaussian D: gaussian_lambda_cos / cos θω (+∞ on the horizon).
template <class T> T gaussian_lambda(T wx, T wy, T wz, T width, T normalization) {
  using namespace math;
  const T integral = gaussian_lambda_cos(wx, wy, wz, width, normalization);
  if (integral == T(0)) return T(0);
  if (wz == T(0)) return positive_infinity<T>();
  return integral / abs(wz);
}

// cos θ (1 + Λ(ω)) = cos θ + ∫ ⟨−ω·m⟩ D dm. Inputs as Λ, ω.z ≥ 0.
template <class T> T gaussian_projected_area(T wx, T wy, T wz, T width, T normalization) {
  return wz + gaussian_lambda_cos(wx, wy, wz, width, normalization);
}

// ---------------------------------------------------------------------------------------------
// Smith G1(ω) = 1/(1 + Λ(ω)) (Smith 1967; Heitz 2014). Λ = +∞ gives 0.
template <class T> T smith_G1(T lambda) { return T(1) / (T(1) + lambda); }

}  // namespace gonio::optics
