#pragma once
// Scalar math for formulas written once as templates and evaluated both in double (production)
// and in quad precision (__float128, the reference of the stability report).
//
// std:: functions do not accept __float128 and std::complex<__float128> has no working sqrt/abs,
// so formulas call gonio::math:: instead of std::.
#include <quadmath.h>

#include <cmath>
#include <complex>
#include <limits>
#include <string>

namespace gonio {

using quad = __float128;

namespace math {

#define GONIO_MATH_UNARY(fn)                                  \
  inline double fn(double x) { return std::fn(x); }           \
  inline long double fn(long double x) { return std::fn(x); } \
  inline quad fn(quad x) { return fn##q(x); }
GONIO_MATH_UNARY(sqrt)
GONIO_MATH_UNARY(exp)
GONIO_MATH_UNARY(expm1)
GONIO_MATH_UNARY(log)
GONIO_MATH_UNARY(log1p)
GONIO_MATH_UNARY(sin)
GONIO_MATH_UNARY(cos)
GONIO_MATH_UNARY(tan)
GONIO_MATH_UNARY(asin)
GONIO_MATH_UNARY(acos)
GONIO_MATH_UNARY(atan)
GONIO_MATH_UNARY(erf)
GONIO_MATH_UNARY(erfc)
GONIO_MATH_UNARY(floor)
#undef GONIO_MATH_UNARY

inline double abs(double x) { return std::fabs(x); }
inline long double abs(long double x) { return std::fabs(x); }
inline quad abs(quad x) { return fabsq(x); }
inline double atan2(double y, double x) { return std::atan2(y, x); }
inline quad atan2(quad y, quad x) { return atan2q(y, x); }
inline double hypot(double x, double y) { return std::hypot(x, y); }
inline quad hypot(quad x, quad y) { return hypotq(x, y); }
inline double pow(double x, double y) { return std::pow(x, y); }
inline quad pow(quad x, quad y) { return powq(x, y); }
// a·b + c with one rounding: the exact-product building block of compensated arithmetic.
inline double fma(double a, double b, double c) { return std::fma(a, b, c); }
inline long double fma(long double a, long double b, long double c) { return std::fma(a, b, c); }
inline quad fma(quad a, quad b, quad c) { return fmaq(a, b, c); }
inline bool isfinite(double x) { return std::isfinite(x); }
inline bool isfinite(quad x) { return finiteq(x); }

template <class T> constexpr T pi() { return T(3.14159265358979323846264338327950288Q); }
template <class T> T min(T a, T b) { return b < a ? b : a; }
template <class T> T max(T a, T b) { return a < b ? b : a; }
template <class T> T clamp(T x, T lo, T hi) { return x < lo ? lo : (hi < x ? hi : x); }
template <class T> T sqr(T x) { return x * x; }
// sqrt that maps the tiny negative values rounding produces to 0 instead of NaN.
template <class T> T safe_sqrt(T x) { return sqrt(max(T(0), x)); }

// |z|² without overflow-free scaling: enough for the magnitudes optics uses (|η| ≤ 1e3).
template <class T> T complex_norm(const std::complex<T>& z) { return z.real() * z.real() + z.imag() * z.imag(); }
template <class T> T complex_abs(const std::complex<T>& z) { return hypot(z.real(), z.imag()); }

// (std::complex's own abs/norm/sqrt do not compile for __float128; ADL would pick them over
// same-named overloads here, hence the complex_ prefix.)
// Principal square root (Re ≥ 0), computed without cancellation (Kahan's branch on the sign of Re).
template <class T> std::complex<T> complex_sqrt(const std::complex<T>& z) {
  const T x = z.real(), y = z.imag();
  if (x == T(0) && y == T(0)) return {T(0), y};
  const T t = sqrt((abs(x) + complex_abs(z)) / T(2));
  if (x >= T(0)) return {t, y / (T(2) * t)};
  return {abs(y) / (T(2) * t), y < T(0) ? -t : t};
}

template <class T> T epsilon() { return std::numeric_limits<T>::epsilon(); }
template <> inline quad epsilon<quad>() { return FLT128_EPSILON; }

// scale · e^x for scale > 0 without a subnormal intermediate: where e^x alone would be below the
// normal double range (x < −708) but the product is not (a sharp lobe divided by tiny cosines at
// grazing), e^x would keep only a few digits; there e^(x + log scale) is taken instead. Below
// x = −1500 the product is 0 in double for every scale the formulas form (< e^200), which keeps
// the far tails of narrow lobes at one exp.
template <class T> T scaled_exp(T scale, T x) {
  const T e = exp(x);
  if (e >= T(std::numeric_limits<double>::min()) || !(scale > T(1))) return scale * e;
  if (x < T(-1500)) return T(0);
  return exp(x + log(scale));
}

}  // namespace math

// Text of a quad value with all its digits, for reports and test messages.
inline std::string to_string(quad x) {
  char buffer[64];
  quadmath_snprintf(buffer, sizeof buffer, "%.36Qg", x);
  return buffer;
}

}  // namespace gonio
