// Fresnel equations: published values, identities between the forms, and quad-vs-double accuracy.
//
// What "accurate" means here: R, Rs and Rp are compared by relative error against the same
// template evaluated in quad precision (__float128) from the same double inputs. At grazing
// incidence R → 1, so a small relative error of R can still be a large relative error of 1 − R;
// we test R itself (what a renderer multiplies by), plus the exact value R = 1 at 90°.
#include "optics/fresnel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

namespace gonio::optics {
namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;
// cosθ from degrees without the 6e-17 that cos(π/2) leaves at 90°.
double cos_deg(double theta_deg) { return std::sin((90.0 - theta_deg) * kDegree); }

// The textbook form (Hecht, "Optics", 4th ed., §4.6.2) in long double, written directly with
// Snell's law n_i sinθi = n_t sinθt: an independent reference where it does not cancel.
struct Textbook {
  std::complex<long double> rs, rp;
};
Textbook textbook(long double cos_i, std::complex<long double> n_i, std::complex<long double> n_t) {
  const std::complex<long double> sin_t = n_i * std::sqrt(1.0L - cos_i * cos_i) / n_t;
  std::complex<long double> cos_t = std::sqrt(1.0L - sin_t * sin_t);
  // Past the critical angle cosθt is imaginary; the physical root is the evanescent one,
  // Im(n_t cosθt) ≥ 0 (the limit k → 0+ of an absorbing medium). sqrt's sign of zero may pick −i.
  if (cos_t.real() == 0.0L && cos_t.imag() < 0.0L) cos_t = -cos_t;
  return {(n_i * cos_i - n_t * cos_t) / (n_i * cos_i + n_t * cos_t),
          (n_t * cos_i - n_i * cos_t) / (n_t * cos_i + n_i * cos_t)};
}

double relative_error(double value, quad reference) {
  const quad difference = fabsq(quad(value) - reference);
  return reference == 0 ? double(difference) : double(difference / fabsq(reference));
}

TEST(FresnelDielectric, GlassAtNormalIncidenceIsFourPercent) {
  // Hecht §4.6.2: R = ((n_t − n_i)/(n_t + n_i))² = (0.5/2.5)² = 0.04 for n = 1.5 in air.
  const auto terms = fresnel_dielectric(1.0, 1.5);
  EXPECT_NEAR(terms.R, 0.04, 1e-16);
  EXPECT_NEAR(terms.Rs, 0.04, 1e-16);
  EXPECT_NEAR(terms.Rp, 0.04, 1e-16);
  EXPECT_NEAR(terms.rs.real(), -0.2, 1e-16);  // Hecht convention: rs = (n_i − n_t)/(n_i + n_t)
  EXPECT_NEAR(terms.rp.real(), 0.2, 1e-16);
}

TEST(FresnelDielectric, BrewsterAngleHasNoPReflection) {
  // Brewster's law tanθB = n_t/n_i (Hecht §4.6.3): Rp = 0 at θB = atan(1.5) ≈ 56.31°.
  for (double eta : {1.5, 1.0 / 1.5, 2.4, 1.0 + 1e-6}) {
    const double cos_brewster = std::cos(std::atan(eta));
    const auto terms = fresnel_dielectric(cos_brewster, eta);
    EXPECT_LT(terms.Rp, 1e-16) << "eta " << eta;
    EXPECT_GT(terms.Rs, 0.0);
  }
  // Rs at Brewster for glass: Rs = sin²(θi − θt), θi + θt = 90° (Hecht 4.42): (cos2θB)² = ((1−n²)/(1+n²))².
  EXPECT_NEAR(fresnel_dielectric(std::cos(std::atan(1.5)), 1.5).Rs, std::pow(1.25 / 3.25, 2), 1e-15);
}

TEST(FresnelDielectric, TotalInternalReflectionBeyondTheCriticalAngle) {
  // Glass to air (η = 1/1.5): critical angle asin(1/1.5) = 41.8103149°(Hecht §4.7).
  const double eta = 1.0 / 1.5;
  const double critical_deg = std::asin(eta) / kDegree;
  EXPECT_NEAR(critical_deg, 41.8103149, 1e-7);
  EXPECT_LT(fresnel_dielectric(cos_deg(critical_deg - 0.01), eta).R, 1.0);
  EXPECT_GT(fresnel_dielectric(cos_deg(critical_deg - 0.01), eta).R, 0.85);  // R rises steeply towards 1
  for (double theta_deg : {critical_deg + 1e-9, critical_deg + 0.01, 45.0, 60.0, 89.9999, 90.0}) {
    const auto terms = fresnel_dielectric(cos_deg(theta_deg), eta);
    EXPECT_EQ(terms.R, 1.0) << theta_deg;
    EXPECT_EQ(terms.Rs, 1.0) << theta_deg;
    EXPECT_EQ(terms.Rp, 1.0) << theta_deg;
    // The amplitudes are pure phases (|r| = 1), the reflected wave shifted in phase.
    EXPECT_NEAR(std::abs(terms.rs), 1.0, 1e-15) << theta_deg;
    EXPECT_NEAR(std::abs(terms.rp), 1.0, 1e-15) << theta_deg;
  }
  // The same from the other side of a glass interface: cosθ < 0 with η = 1.5.
  EXPECT_EQ(fresnel_dielectric(-cos_deg(60.0), 1.5).R, 1.0);
  // TIR phase of rs (Hecht 4.7): tan(δs/2) = √(sin²θ − η²)/cosθ, with rs = e^{−iδs} here.
  const double c = cos_deg(60.0), s2 = 1.0 - c * c;
  const double delta_s = 2.0 * std::atan(std::sqrt(s2 - eta * eta) / c);
  EXPECT_NEAR(std::arg(fresnel_dielectric(c, eta).rs), -delta_s, 1e-14);
}

TEST(FresnelDielectric, MatchesTheTextbookFormAtManyAngles) {
  for (double eta : {1.33, 1.5, 2.4, 1.0 / 1.5, 0.75, 10.0})
    for (double theta_deg = 0.0; theta_deg <= 90.0; theta_deg += 0.5) {
      const double c = cos_deg(theta_deg);
      const auto terms = fresnel_dielectric(c, eta);
      const Textbook ref = textbook(c, 1.0L, eta);
      EXPECT_NEAR(terms.rs.real(), double(ref.rs.real()), 1e-14) << eta << " " << theta_deg;
      EXPECT_NEAR(terms.rs.imag(), double(ref.rs.imag()), 1e-14) << eta << " " << theta_deg;
      EXPECT_NEAR(terms.rp.real(), double(ref.rp.real()), 1e-14) << eta << " " << theta_deg;
      EXPECT_NEAR(terms.rp.imag(), double(ref.rp.imag()), 1e-14) << eta << " " << theta_deg;
    }
}

TEST(FresnelDielectric, ReflectancesAreTheSquaredAmplitudes) {
  for (double eta : {1.5, 1.0 / 1.5, 3.0})
    for (double theta_deg = 0.0; theta_deg <= 90.0; theta_deg += 1.0) {
      const auto terms = fresnel_dielectric(cos_deg(theta_deg), eta);
      EXPECT_NEAR(terms.Rs, std::norm(terms.rs), 1e-15);
      EXPECT_NEAR(terms.Rp, std::norm(terms.rp), 1e-15);
      EXPECT_EQ(terms.R, (terms.Rs + terms.Rp) / 2);
    }
}

TEST(FresnelDielectric, EnergyIsConservedWithTheTransmittedAmplitudes) {
  // Hecht §4.6.2: ts = 2 n_i cosθi/(n_i cosθi + n_t cosθt), tp = 2 n_i cosθi/(n_t cosθi + n_i cosθt),
  // T = (n_t cosθt)/(n_i cosθi) |t|², and R + T = 1 for each polarization.
  for (double eta : {1.5, 1.0 / 1.5, 2.4})
    for (double theta_deg = 0.0; theta_deg < 90.0; theta_deg += 1.0) {
      const double c = cos_deg(theta_deg), sin_t2 = (1.0 - c * c) / (eta * eta);
      if (sin_t2 >= 1.0) continue;  // TIR: nothing transmitted, covered above
      const double cos_t = std::sqrt(1.0 - sin_t2);
      const double ts = 2.0 * c / (c + eta * cos_t), tp = 2.0 * c / (eta * c + cos_t);
      const double flux_ratio = eta * cos_t / c;
      const auto terms = fresnel_dielectric(c, eta);
      EXPECT_NEAR(terms.Rs + flux_ratio * ts * ts, 1.0, 1e-14) << eta << " " << theta_deg;
      EXPECT_NEAR(terms.Rp + flux_ratio * tp * tp, 1.0, 1e-14) << eta << " " << theta_deg;
    }
}

TEST(FresnelDielectric, StokesRelationsFromTheOtherSide) {
  // Stokes: r' = −r for the reverse path (Hecht §4.10), both polarizations; R is reciprocal.
  const double eta = 1.5;
  for (double theta_deg = 0.0; theta_deg < 90.0; theta_deg += 2.5) {
    const double c = cos_deg(theta_deg);
    const double cos_t = std::sqrt(1.0 - (1.0 - c * c) / (eta * eta));
    const auto forward = fresnel_dielectric(c, eta);
    const auto reverse = fresnel_dielectric(-cos_t, eta);  // from inside the glass at θt
    EXPECT_NEAR(reverse.rs.real(), -forward.rs.real(), 1e-14) << theta_deg;
    EXPECT_NEAR(reverse.rp.real(), -forward.rp.real(), 1e-14) << theta_deg;
    EXPECT_NEAR(reverse.R, forward.R, 1e-14) << theta_deg;
    // Other side with η equals this side with 1/η (pbrt-v4 FrDielectric's inversion).
    const auto inverted = fresnel_dielectric(cos_t, 1.0 / eta);
    EXPECT_NEAR(reverse.R, inverted.R, 1e-14) << theta_deg;
  }
}

TEST(FresnelDielectric, GrazingIncidenceReflectsEverything) {
  for (double eta : {1.0 + 1e-9, 1.5, 1.0 / 1.5, 100.0}) {
    const auto terms = fresnel_dielectric(0.0, eta);
    EXPECT_NEAR(terms.R, 1.0, 1e-15) << eta;  // within rounding (a few ulps)
    EXPECT_LE(terms.R, 1.0);
  }
  EXPECT_EQ(fresnel_dielectric(1.0, 1.0).R, 0.0);  // matched media: no interface at all
  EXPECT_EQ(fresnel_dielectric(0.0, 1.0).R, 0.0);
}

TEST(FresnelConductor, EqualsDielectricWhenKappaIsZero) {
  for (double eta : {1.0 + 1e-9, 1.001, 1.33, 1.5, 2.4, 10.0, 100.0, 1.0 / 1.5, 0.5})
    for (double theta_deg = 0.0; theta_deg <= 90.0; theta_deg += 0.25) {
      const double c = cos_deg(theta_deg);
      const auto dielectric = fresnel_dielectric(c, eta);
      const auto conductor = fresnel_conductor(c, std::complex<double>(eta, 0.0));
      EXPECT_NEAR(conductor.R, dielectric.R, 1e-15 * dielectric.R + 1e-300) << eta << " " << theta_deg;
      EXPECT_NEAR(conductor.Rs, dielectric.Rs, 1e-15 * dielectric.Rs + 1e-300) << eta << " " << theta_deg;
      EXPECT_NEAR(conductor.Rp, dielectric.Rp, 2e-15 * dielectric.Rp + 1e-300) << eta << " " << theta_deg;
      EXPECT_NEAR(std::abs(conductor.rs - dielectric.rs), 0.0, 1e-15) << eta << " " << theta_deg;
      EXPECT_NEAR(std::abs(conductor.rp - dielectric.rp), 0.0, 1e-15) << eta << " " << theta_deg;
    }
}

TEST(FresnelConductor, NormalIncidenceIsTheClosedForm) {
  // Born & Wolf, "Principles of Optics" (7th ed.), §14.2: R = ((n − 1)² + k²)/((n + 1)² + k²).
  for (double n : {0.05, 0.2, 0.47, 1.0 + 1e-9, 1.44, 3.0, 100.0})
    for (double k : {0.0, 1e-9, 0.1, 2.83, 5.23, 1000.0}) {
      const auto terms = fresnel_conductor(1.0, std::complex<double>(n, k));
      const double closed = normal_incidence_reflectance(std::complex<double>(n, k));
      EXPECT_NEAR(terms.R, closed, 2e-15 * closed) << n << " " << k;
      EXPECT_NEAR(terms.Rs, terms.Rp, 2e-15 * closed) << n << " " << k;
    }
}

TEST(FresnelConductor, PublishedMetalReflectances) {
  // Normal-incidence reflectance from published optical constants, evaluated by hand in exact
  // decimal arithmetic: R = ((n − 1)² + k²)/((n + 1)² + k²).
  // Gold, Johnson & Christy, Phys. Rev. B 6, 4370 (1972), at 548.6 nm: n = 0.43, k = 2.455
  // → 0.57² + 2.455² over 1.43² + 2.455² = 6.351925/8.071925 ≈ 0.78692.
  EXPECT_NEAR(fresnel_conductor(1.0, std::complex<double>(0.43, 2.455)).R, 6.351925 / 8.071925, 1e-15);
  // Aluminium, Rakić, Appl. Opt. 34, 4755 (1995), at 563.57 nm: n = 1.0728, k = 6.7839
  // → 46.02659905/50.31779905 ≈ 0.91472, the familiar ~91.5 % of an aluminium mirror.
  EXPECT_NEAR(fresnel_conductor(1.0, std::complex<double>(1.0728, 6.7839)).R, 46.02659905 / 50.31779905, 1e-15);
  // Off normal incidence s and p split, Rp < Rs for a metal as for a dielectric (Born & Wolf §14.2).
  const auto gold45 = fresnel_conductor(cos_deg(45.0), std::complex<double>(0.43, 2.455));
  EXPECT_GT(gold45.Rs, gold45.Rp);
}

TEST(FresnelConductor, TextbookFormAwayFromCancellation) {
  // Absorbing media: textbook complex Snell (Born & Wolf §14.2) in long double.
  for (std::complex<double> eta : {std::complex<double>(0.43, 2.455), {0.05, 3.586}, {1.02, 2.577}, {0.96, 6.69},
                                   {3.0, 0.5}, {100.0, 1000.0}})
    for (double theta_deg = 0.0; theta_deg <= 90.0; theta_deg += 0.5) {
      const double c = cos_deg(theta_deg);
      const auto terms = fresnel_conductor(c, eta);
      const Textbook ref = textbook(c, 1.0L, std::complex<long double>(eta.real(), eta.imag()));
      EXPECT_NEAR(std::abs(std::complex<long double>(terms.rs) - ref.rs), 0.0L, 1e-14) << eta << " " << theta_deg;
      EXPECT_NEAR(std::abs(std::complex<long double>(terms.rp) - ref.rp), 0.0L, 1e-14) << eta << " " << theta_deg;
      EXPECT_NEAR(terms.Rs, std::norm(terms.rs), 1e-15);
      EXPECT_NEAR(terms.Rp, std::norm(terms.rp), 1e-15);
    }
}

TEST(FresnelConductor, GrazingIncidenceReflectsEverything) {
  for (std::complex<double> eta : {std::complex<double>(0.43, 2.455), {1.0 + 1e-9, 0.0}, {1.0 + 1e-9, 1e-9},
                                   {100.0, 1000.0}, {1.0, 1000.0}}) {
    const auto terms = fresnel_conductor(0.0, eta);
    EXPECT_NEAR(terms.R, 1.0, 1e-15) << eta;
    EXPECT_LE(terms.R, 1.0) << eta;
  }
}

TEST(FresnelConductor, NearlyMatchedIndexDoesNotCancel) {
  // pbrt-v3's real-arithmetic FrConductor loses all digits here; the exact answer at normal
  // incidence is ((n−1)² + k²)/((n+1)² + k²) ≈ 2.5e-19 for n = 1 + 1e-9, k = 0.
  const std::complex<double> eta(1.0 + 1e-9, 0.0);
  const double expected = normal_incidence_reflectance(eta);
  EXPECT_NEAR(fresnel_conductor(1.0, eta).R, expected, 1e-15 * expected);
  // Away from normal incidence: against quad precision.
  const auto q = fresnel_conductor(quad(cos_deg(30.0)), std::complex<quad>(quad(eta.real()), 0));
  EXPECT_LT(relative_error(fresnel_conductor(cos_deg(30.0), eta).R, q.R), 4e-15);
}

TEST(FresnelSchlick, ExactAtNormalAndGrazingIncidence) {
  // Schlick 1994 interpolates between F0 at 0° and 1 at 90°, where it equals the exact Fresnel term.
  for (std::complex<double> eta : {std::complex<double>(1.5, 0.0), {0.43, 2.455}, {1.44, 5.23}}) {
    const double f0 = normal_incidence_reflectance(eta);
    EXPECT_NEAR(fresnel_schlick(1.0, f0), fresnel_conductor(1.0, eta).R, 1e-15);
    EXPECT_NEAR(fresnel_schlick(0.0, f0), fresnel_conductor(0.0, eta).R, 1e-15);
  }
  // And only an approximation in between: glass at 80° differs from the exact value by > 1e-3.
  const double c = cos_deg(80.0);
  EXPECT_NEAR(fresnel_schlick(c, 0.04), 0.04 + 0.96 * std::pow(1.0 - c, 5), 1e-15);
  EXPECT_GT(std::abs(fresnel_schlick(c, 0.04) - fresnel_dielectric(c, 1.5).R), 1e-3);
}

// The extreme grid of the stability report (src/stability/stability_report.h), checked here locally: every value
// finite and in [0, 1], and R, Rs, Rp within a few ulps of the quad-precision evaluation.
TEST(FresnelStability, ConductorAgreesWithQuadOnTheExtremeGrid) {
  const std::vector<double> thetas_deg{0.0, 1e-6, 10.0, 30.0, 41.8, 45.0, 60.0, 80.0, 89.0, 89.9, 89.9999, 90.0};
  const std::vector<double> ns{1.0 + 1e-9, 1.0 + 1e-6, 1.0001, 1.5, 2.0, 10.0, 100.0, 1.0 / 1.5, 0.5, 0.05};
  const std::vector<double> ks{0.0, 1e-12, 1e-9, 1e-3, 0.1, 1.0, 10.0, 100.0, 1000.0};
  double worst = 0.0;
  for (double theta_deg : thetas_deg)
    for (double n : ns)
      for (double k : ks) {
        const double c = cos_deg(theta_deg);
        const auto d = fresnel_conductor(c, std::complex<double>(n, k));
        const auto q = fresnel_conductor(quad(c), std::complex<quad>(quad(n), quad(k)));
        for (double value : {d.R, d.Rs, d.Rp}) {
          ASSERT_TRUE(std::isfinite(value)) << theta_deg << " " << n << " " << k;
          ASSERT_GE(value, 0.0);
          ASSERT_LE(value, 1.0);
        }
        const double error =
            std::max({relative_error(d.R, q.R), relative_error(d.Rs, q.Rs), relative_error(d.Rp, q.Rp)});
        EXPECT_LT(error, 4e-15) << "theta " << theta_deg << " n " << n << " k " << k;
        worst = std::max(worst, error);
      }
  RecordProperty("max_relative_error", std::to_string(worst));
}

TEST(FresnelStability, DielectricAgreesWithQuadNearCriticalAndBrewsterAngles) {
  double worst = 0.0;
  for (double eta : {1.0 + 1e-9, 1.0001, 1.5, 2.0, 100.0, 1.0 / 1.5, 0.5, 1.0 - 1e-9})
    for (double side : {1.0, -1.0}) {
      const double seen = side > 0 ? eta : 1.0 / eta;  // relative index seen from the incident side
      std::vector<double> cosines;
      for (double theta_deg : {0.0, 1e-6, 30.0, 45.0, 60.0, 89.0, 89.9999, 90.0}) cosines.push_back(cos_deg(theta_deg));
      if (seen < 1.0) {  // approach the critical angle, cos²θc = 1 − η², from both sides
        const double cos_critical = std::sqrt((1.0 - seen) * (1.0 + seen));
        for (double f : {1.0 - 1e-3, 1.0 - 1e-9, 1.0 - 1e-15, 1.0, 1.0 + 1e-15, 1.0 + 1e-9})
          cosines.push_back(cos_critical * f);
      }
      cosines.push_back(1.0 / std::sqrt(1.0 + seen * seen));  // Brewster: Rp ≈ 0, its relative error tested too
      for (double c : cosines) {
        const auto d = fresnel_dielectric(side * c, eta);
        const auto q = fresnel_dielectric(quad(side * c), quad(eta));
        for (double value : {d.R, d.Rs, d.Rp}) {
          ASSERT_TRUE(std::isfinite(value));
          ASSERT_GE(value, 0.0);
          ASSERT_LE(value, 1.0);
        }
        const double error =
            std::max({relative_error(d.R, q.R), relative_error(d.Rs, q.Rs), relative_error(d.Rp, q.Rp)});
        EXPECT_LT(error, 4e-15) << "cos " << c << " eta " << eta << " side " << side;
        worst = std::max(worst, error);
      }
    }
  RecordProperty("max_relative_error", std::to_string(worst));
}

}  // namespace
}  // namespace gonio::optics
