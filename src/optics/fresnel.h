#pragma once
// Fresnel reflection at a smooth planar interface: exact dielectric and conductor forms, and
// Schlick's approximation as a separate, named choice.
//
// Templates on the scalar T so the same formula runs in double (production) and in gonio::quad
// (the reference of the stability report); everything goes through gonio::math, never std::.
//
// Amplitude sign convention: Hecht, "Optics" (4th ed., 2002), §4.6.2, the same as pbrt-v4
// FrComplex, with cosθt the (complex) cosine of the transmitted angle:
//   rs = (n_i cosθi − n_t cosθt) / (n_i cosθi + n_t cosθt)
//   rp = (n_t cosθi − n_i cosθt) / (n_t cosθi + n_i cosθt)
// so at normal incidence rs = (n_i − n_t)/(n_i + n_t) = −rp. Beyond the critical angle and in
// absorbing media cosθt is the principal square root (Re ≥ 0: the transmitted wave decays), so rs
// and rp carry the phase shifts; with the opposite (Born & Wolf) convention rp changes sign.
//
// Numerics. The textbook numerators subtract nearly equal numbers in three places: rs when the
// indices nearly match (n ≈ 1, k ≈ 0, the failure of pbrt-v3's real-arithmetic conductor
// formula), n_t² − n_i² sin²θi near the critical angle, and rp near Brewster's angle. Here each
// numerator is multiplied out by its denominator (n_i cosθi + n_t cosθt) so the cancelling
// difference becomes a difference of squares of the inputs, and those few sums of squares are
// computed in compensated arithmetic (twice the working precision, then rounded). The result is
// accurate to a few ulps wherever the inputs determine it; see tests/optics/test_fresnel.cpp.
#include "core/real.h"

#include <complex>
#include <type_traits>

namespace gonio::optics {

template <class T> struct FresnelTerms {
  T Rs, Rp, R;             // power reflectances s, p, and unpolarized R = (Rs + Rp) / 2
  std::complex<T> rs, rp;  // amplitude reflection coefficients, Hecht / pbrt-v4 sign convention (above)
};

namespace detail {

// A value carried as the unevaluated sum hi + lo: about twice the working precision.
template <class T> struct TwoFold {
  T hi, lo;
  TwoFold operator-() const { return {-hi, -lo}; }
};

// a·b exactly as hi + lo, with a fused multiply-add (TwoProduct, Ogita, Rump & Oishi, "Accurate
// sum and dot product", SIAM J. Sci. Comput. 26:1955, 2005).
template <class T> TwoFold<T> exact_product(T a, T b) {
  const T hi = a * b;
  return {hi, math::fma(a, b, -hi)};
}

// a² exactly as hi + lo.
template <class T> TwoFold<T> square(T a) { return exact_product(a, a); }

// (a·b)² as hi + lo: a·b = x + x_lo exactly, then x² exactly; only the tiny x_lo² is dropped.
template <class T> TwoFold<T> square_of_product(T a, T b) {
  const TwoFold<T> x = exact_product(a, b);
  const TwoFold<T> x2 = square(x.hi);
  return {x2.hi, x2.lo + T(2) * x.hi * x.lo};
}

// a / b for the real (lossless) and complex (absorbing) instantiations of fresnel_interface; the
// complex one as a·conj(b)/|b|², no library call (|b| stays far from overflow for |η| ≤ 1e3).
template <class T> T divide(T a, T b) { return a / b; }
template <class T> std::complex<T> divide(const std::complex<T>& a, const std::complex<T>& b) {
  return a * std::complex<T>(b.real(), -b.imag()) / math::complex_norm(b);
}
template <class T> T real_part(T x) { return x; }
template <class T> T real_part(const std::complex<T>& z) { return z.real(); }
template <class T> T squared_modulus(T x) { return x * x; }
template <class T> T squared_modulus(const std::complex<T>& z) { return math::complex_norm(z); }

// Σ terms, accurate as if summed in twice the working precision (Sum2 of Ogita, Rump & Oishi:
// Knuth's TwoSum collects each rounding error, the errors are added at the end).
template <class T, class... More> T accurate_sum(TwoFold<T> first, More... more) {
  T sum = first.hi, error = first.lo;
  auto add = [&](TwoFold<T> term) {
    const T new_sum = sum + term.hi;
    const T term_part = new_sum - sum;
    error += (sum - (new_sum - term_part)) + (term.hi - term_part) + term.lo;
    sum = new_sum;
  };
  (add(more), ...);
  return sum + error;
}

// Reflection from a medium of real index n_i into a medium of index eta_t, cos_theta_i = cosθi
// in [0, 1]. The one implementation behind the dielectric and conductor forms. Index is T for a
// lossless medium (all-real arithmetic while the transmitted wave propagates) or std::complex<T>
// for ñ_t = n_t + i k_t, k_t ≥ 0.
template <class T, class Index> FresnelTerms<T> fresnel_interface(T cos_theta_i, T n_i, Index eta_t) {
  using Complex = std::complex<T>;
  constexpr bool absorbing = std::is_same_v<Index, Complex>;
  const T c = math::clamp(cos_theta_i, T(0), T(1));
  T n_t, k_t;
  if constexpr (absorbing) n_t = eta_t.real(), k_t = eta_t.imag(); else n_t = eta_t, k_t = T(0);
  // A value of the Index type from accurately summed real part and imaginary part.
  auto value = [](T real, [[maybe_unused]] T imag) -> Index {
    if constexpr (absorbing) return {real, imag}; else return real;
  };
  const TwoFold<T> n_t2 = square(n_t), k_t2 = square(k_t), n_i2 = square(n_i), n_i_c2 = square_of_product(n_i, c);
  const T two_n_t_k_t = T(2) * n_t * k_t;  // Im ñ_t²

  const Index index_contrast = value(accurate_sum(n_t2, -k_t2, -n_i2), two_n_t_k_t);  // ñ_t² − n_i²
  if (index_contrast == Index(0)) return {T(0), T(0), T(0), Complex(0), Complex(0)};  // no interface

  // Snell's law without forming sinθt: w = ñ_t cosθt, w² = ñ_t² − n_i² sin²θi = (ñ_t² − n_i²) + (n_i cosθi)².
  const Index w2 = value(accurate_sum(n_t2, -k_t2, -n_i2, n_i_c2), two_n_t_k_t);
  Index w;
  if constexpr (absorbing) {
    w = math::complex_sqrt(w2);  // principal root, Re w ≥ 0: the transmitted wave decays
  } else {
    // No propagating transmitted wave: total internal reflection, R = 1 exactly; the amplitudes
    // carry the phase shifts, so they come from the complex form with w imaginary.
    if (w2 <= T(0)) {
      const FresnelTerms<T> amplitudes = fresnel_interface(c, n_i, Complex(n_t, T(0)));
      return {T(1), T(1), T(1), amplitudes.rs, amplitudes.rp};
    }
    w = math::sqrt(w2);
  }

  // Hecht's rs = (n_i c − w)/(n_i c + w). Multiplied by (n_i c + w) above and below, the numerator
  // becomes (n_i c)² − w² = n_i² − ñ_t²: no cancellation when the indices nearly match.
  const Index rs = divide(-index_contrast, math::sqr(n_i * c + w));

  // Hecht's rp = (ñ_t c − n_i cosθt)/(ñ_t c + n_i cosθt) = (ñ_t² c − n_i w)/(ñ_t² c + n_i w). Multiplied
  // out the same way, the numerator is (ñ_t² − n_i²)(c² (ñ_t² + n_i²) − n_i²); its second factor
  // vanishes at Brewster's angle and is summed accurately.
  const Index eta_t_squared = value(accurate_sum(n_t2, -k_t2), two_n_t_k_t);
  const Index brewster_factor =
      value(accurate_sum(square_of_product(c, n_t), -square_of_product(c, k_t), n_i_c2, -n_i2),
            two_n_t_k_t * c * c);
  const Index rp = divide(index_contrast * brewster_factor, math::sqr(eta_t_squared * c + n_i * w));

  const T Rs = math::min(T(1), squared_modulus(rs)), Rp = math::min(T(1), squared_modulus(rp));
  if (absorbing && k_t == T(0) && real_part(w2) <= T(0)) return {T(1), T(1), T(1), rs, rp};  // TIR, as above
  return {Rs, Rp, (Rs + Rp) / T(2), Complex(rs), Complex(rp)};
}

}  // namespace detail

// Dielectric interface, eta = n_transmitted / n_incident (real, > 0). cos_theta_i in [-1, 1]:
// negative means light arriving from the other side, where the media swap roles (pbrt-v4
// FrDielectric inverts η; here the two indices are swapped instead, so no rounded 1/η is formed).
// Past the critical angle (η < 1 seen from the incident side) R = Rs = Rp = 1 exactly.
template <class T> FresnelTerms<T> fresnel_dielectric(T cos_theta_i, T eta) {
  if (cos_theta_i < T(0)) return detail::fresnel_interface(-cos_theta_i, eta, T(1));
  return detail::fresnel_interface(cos_theta_i, T(1), eta);
}

// Conductor (or absorbing dielectric) of complex relative index eta = n + i k (k ≥ 0), light
// arriving from the outside, cos_theta_i in [0, 1] (clamped, as pbrt-v4 FrComplex does).
template <class T> FresnelTerms<T> fresnel_conductor(T cos_theta_i, std::complex<T> eta) {
  return detail::fresnel_interface(cos_theta_i, T(1), eta);
}

// Schlick, "An inexpensive BRDF model for physically-based rendering", Computer Graphics Forum
// 13(3), 1994: F ≈ F0 + (1 − F0)(1 − cosθ)^5. An approximation, not the exact Fresnel term.
template <class T> T fresnel_schlick(T cos_theta_i, T normal_incidence_reflectance) {
  const T m = T(1) - math::clamp(cos_theta_i, T(0), T(1));
  const T m2 = m * m;
  return normal_incidence_reflectance + (T(1) - normal_incidence_reflectance) * (m2 * m2 * m);
}

// R at normal incidence, |(η − 1)/(η + 1)|² = ((n − 1)² + k²)/((n + 1)² + k²) (Born & Wolf,
// "Principles of Optics", 7th ed., §14.2): Schlick's F0 from a complex index.
template <class T> T normal_incidence_reflectance(std::complex<T> eta) {
  const T n = eta.real(), k = eta.imag();
  return (math::sqr(n - T(1)) + k * k) / (math::sqr(n + T(1)) + k * k);
}

}  // namespace gonio::optics
