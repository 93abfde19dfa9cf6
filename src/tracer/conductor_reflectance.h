#pragma once
// The tracer's per-bounce Fresnel: unpolarized (Rs + Rp)/2 of a conductor (or dielectric, k = 0)
// for a whole batch of bounce cosines at once.
//
// Unpolarized at every bounce: this ignores the polarization that one bounce gives the light
// arriving at the next (an approximation for multiple bounces, stated in src/tracer/README.md).
//
// Per bounce, in real arithmetic with the index's constants computed once: the exact conductor
// reflectance of Born & Wolf (§14.2; pbrt-v3's FrConductor), with cosθt = a + ib implicit in
//   a² − b² = n² − k² − sin²θ,  a² + b² = √((n² − k² − sin²θ)² + 4n²k²),
// each numerator written as a sum of squares ((a − cosθ)² + b² for Rs) and a² or b² from the
// product a²b² = n²k² where the difference would cancel, so nothing cancels. Two square roots and
// two divisions, ~5x cheaper than the complex form; it agrees with optics::fresnel_conductor to
// ~4e-15 absolute (tests/tracer/test_conductor_reflectance.cpp). An index with k < 0.01 and
// n < 1.01 (n ≈ 1, and total internal reflection below it, whose critical angle the compensated
// complex form resolves better) goes to optics::fresnel_conductor.
//
// The batch form is written without branches so that the compiler evaluates several bounces per
// instruction (square roots and divisions are the cost); every lane does the scalar form's
// operations in the scalar form's order, so the result does not depend on the batch or the CPU.

#include <complex>
#include <cstddef>

namespace gonio::tracer {

class ConductorReflectance {
 public:
  explicit ConductorReflectance(std::complex<double> index);

  // reflectance[i] = R(cos_theta[i]) for i < count, cosθ ∈ [0, 1] from the facet normal. Each value
  // is the same to the bit whatever the batch it is part of.
  void batch(const double* cos_theta, std::size_t count, double* reflectance) const;

 private:
  std::complex<double> eta_;
  double n2_minus_k2_ = 0.0, four_n2_k2_ = 0.0;
  bool complex_form_ = false;  // n ≈ 1 and k ≈ 0: the compensated complex form of optics/fresnel.h
};

}  // namespace gonio::tracer
