#include "tracer/conductor_reflectance.h"

#include "optics/fresnel.h"

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace gonio::tracer {

namespace {

// One lane of the batch: the branches of the sum-of-squares form become selections. For
// t0 ≥ 0, a² = (|a² + b²| + t0)/2 and b² = 2n²k² / that sum; for t0 < 0 the roles swap, so both are
// one sum u = (a² + b²) + |t0|. u = 0 only when n²k² = 0, where the division by DBL_MIN gives the
// 0 it should (written without a branch so the division can be vectorized).
inline double sum_of_squares_reflectance(double cos_theta, double n2_minus_k2, double four_n2_k2) {
  const double cos2 = cos_theta * cos_theta, sin2 = 1.0 - cos2;
  const double t0 = n2_minus_k2 - sin2;  // a² − b²
  const double a2_plus_b2 = std::sqrt(t0 * t0 + four_n2_k2);
  const double u = a2_plus_b2 + std::fabs(t0);
  const double larger = 0.5 * u, smaller = 0.5 * four_n2_k2 / std::max(u, DBL_MIN);
  const double a2 = t0 >= 0.0 ? larger : smaller, b2 = t0 >= 0.0 ? smaller : larger;
  const double a = std::sqrt(a2), c = cos_theta, ca = c * a;
  // Rs = s_num / s_den and Rp = Rs · p_num / p_den; ½ (Rs + Rp) with one division.
  const double s_num = (a - c) * (a - c) + b2, s_den = (a + c) * (a + c) + b2;
  const double p_num = (ca - sin2) * (ca - sin2) + cos2 * b2, p_den = (ca + sin2) * (ca + sin2) + cos2 * b2;
  return 0.5 * s_num * (p_den + p_num) / (s_den * p_den);
}

// The loop the compiler vectorizes: a clone for AVX2 (4 bounces per instruction) is chosen at
// load time where the CPU has it. No FMA clone, and the file is built with -ffp-contract=off:
// contracting a·b + c would change the rounding with the CPU. It is also built with
// -fno-math-errno, without which std::sqrt keeps a scalar call for errno and nothing vectorizes.
__attribute__((target_clones("avx2", "default")))
void sum_of_squares_batch(const double* cos_theta, std::size_t count, double n2_minus_k2, double four_n2_k2,
                          double* reflectance) {
  for (std::size_t i = 0; i < count; ++i)
    reflectance[i] = sum_of_squares_reflectance(cos_theta[i], n2_minus_k2, four_n2_k2);
}

}  // namespace

ConductorReflectance::ConductorReflectance(std::complex<double> index) : eta_(index) {
  const double n = index.real(), k = index.imag();
  n2_minus_k2_ = n * n - k * k;
  four_n2_k2_ = 4.0 * n * n * k * k;
  complex_form_ = k < 1e-2 && n < 1.01;
}

void ConductorReflectance::batch(const double* cos_theta, std::size_t count, double* reflectance) const {
  if (complex_form_) {
    for (std::size_t i = 0; i < count; ++i) reflectance[i] = optics::fresnel_conductor(cos_theta[i], eta_).R;
    return;
  }
  sum_of_squares_batch(cos_theta, count, n2_minus_k2_, four_n2_k2_, reflectance);
}

}  // namespace gonio::tracer
