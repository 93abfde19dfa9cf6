// Microfacet distributions: closed forms against numerical integration (normalization, the Smith
// identity, the visible-normal pdf), published values of Λ, quad-precision agreement on extreme
// inputs, and chi-square tests of every sampler.
#include "core/conventions.h"
#include "numerics/chi_square.h"
#include "numerics/quadrature.h"
#include "optics/microfacet.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>

using namespace gonio;
using optics::make_distribution;
using optics::MicrofacetDistribution;

namespace {

// ∫_hemisphere f(m) dωm by nested adaptive Gauss-Kronrod, independent of the code under test.
// θ is split at a few multiples of both α (so the adaptive rule cannot step over a narrow peak)
// and at `kink_theta`; φ is integrated over [φ0(θ), φ1(θ)] (a caller-given range where f is
// smooth, e.g. where ω·m > 0) in 32 panels, for the narrow φ lobes of anisotropic D.
double integrate_hemisphere(const std::function<double(const glm::dvec3&)>& f, double alpha_min, double alpha_max,
                            const std::function<std::pair<double, double>(double)>& phi_range,
                            double kink_theta = 0) {
  auto over_phi = [&](double theta) {
    const auto [phi0, phi1] = phi_range(theta);
    if (!(phi1 > phi0)) return 0.0;
    const int panels = alpha_max > alpha_min ? 32 : 4;
    const double width = (phi1 - phi0) / panels;
    double sum = 0;
    for (int k = 0; k < panels; ++k)
      sum += numerics::integrate_adaptive([&](double phi) { return f(direction_from_spherical(theta, phi)); },
                                          phi0 + k * width, phi0 + (k + 1) * width, 1e-10, 1e-12);
    return std::sin(theta) * sum;
  };
  std::vector<double> breaks{0.0, kPi / 2};
  for (double alpha : {alpha_min, alpha_max})
    for (double multiple : {1.0, 3.0, 10.0, 30.0})
      if (std::atan(multiple * alpha) < kPi / 2 * 0.95) breaks.push_back(std::atan(multiple * alpha));
  if (kink_theta > 1e-6 && kink_theta < kPi / 2 - 1e-6) breaks.push_back(kink_theta);
  std::sort(breaks.begin(), breaks.end());
  double total = 0;
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i)
    if (breaks[i + 1] > breaks[i])
      total += numerics::integrate_adaptive(over_phi, breaks[i], breaks[i + 1], 1e-10, 1e-11);
  return total;
}

std::pair<double, double> full_circle(double) { return {0.0, 2 * kPi}; }

// φ range of m = (θ, φ) with ω·m > 0, ω = (θω, φω): |φ − φω| < acos(−cot θω cot θ).
std::function<std::pair<double, double>(double)> front_facing_range(const glm::dvec3& w) {
  return [w](double theta) -> std::pair<double, double> {
    const double phi_w = phi_of(w);
    const double a = w.z * std::cos(theta), b = std::hypot(w.x, w.y) * std::sin(theta);
    if (a >= b) return {0.0, 2 * kPi};
    if (a <= -b) return {0.0, 0.0};
    const double half = std::acos(-a / b);
    return {phi_w - half, phi_w + half};
  };
}

// ∫ ⟨ω·m⟩ D(m) dm by quadrature.
double projected_area_by_quadrature(const MicrofacetDistribution& d, const glm::dvec3& w) {
  return integrate_hemisphere([&](const glm::dvec3& m) { return std::max(0.0, glm::dot(w, m)) * d.D(m); },
                              std::min(d.alpha_x(), d.alpha_y()), std::max(d.alpha_x(), d.alpha_y()),
                              front_facing_range(w), kPi / 2 - theta_of(w));
}

struct Case {
  std::string name;
  double alpha_x, alpha_y;
};

std::string describe(const Case& c) {
  std::ostringstream out;
  out << c.name << " alpha = (" << c.alpha_x << ", " << c.alpha_y << ")";
  return out.str();
}

// Every distribution at widths 1e-3 … 2, and anisotropic ones; `few` keeps three widths.
std::vector<Case> all_cases(bool few = false) {
  std::vector<Case> cases;
  for (const std::string name : {"beckmann", "ggx", "gaussian"})
    for (double alpha : {1e-3, 0.01, 0.1, 0.5, 1.0, 2.0})
      if (!few || alpha == 0.01 || alpha == 0.5 || alpha == 2.0) cases.push_back({name, alpha, alpha});
  for (const std::string name : {"beckmann", "ggx"}) {
    cases.push_back({name, 0.02, 0.3});
    cases.push_back({name, 1.5, 0.5});
    if (!few) cases.push_back({name, 0.1, 0.4});
  }
  return cases;
}

// pbrt-v3's rational approximation of the Beckmann Λ (BeckmannDistribution::Lambda), here only
// to show that the Smith-identity test is sharp enough to reject it.
double rational_beckmann_lambda(const glm::dvec3& w, double alpha) {
  const double a = w.z / (alpha * std::hypot(w.x, w.y));
  if (a >= 1.6) return 0;
  return (1 - 1.259 * a + 0.396 * a * a) / (3.535 * a + 2.181 * a * a);
}

}  // namespace

TEST(MicrofacetFactory, NamesAndBadInput) {
  EXPECT_EQ(optics::distribution_names(), (std::vector<std::string>{"beckmann", "ggx", "gaussian"}));
  for (const auto& name : optics::distribution_names()) {
    const auto d = make_distribution(name, 0.3);
    EXPECT_EQ(d->name(), name);
    EXPECT_EQ(d->alpha_y(), 0.3);
    EXPECT_TRUE(d->is_isotropic());
  }
  EXPECT_FALSE(make_distribution("ggx", 0.1, 0.2)->is_isotropic());
  EXPECT_THROW(make_distribution("phong", 0.1), std::invalid_argument);
  EXPECT_THROW(make_distribution("beckmann", 0.0), std::invalid_argument);
  EXPECT_THROW(make_distribution("ggx", -0.1), std::invalid_argument);
  EXPECT_THROW(make_distribution("ggx", 0.1, 0.0), std::invalid_argument);
  EXPECT_THROW(make_distribution("beckmann", std::nan("")), std::invalid_argument);
  EXPECT_THROW(make_distribution("beckmann", HUGE_VAL), std::invalid_argument);
  EXPECT_THROW(make_distribution("gaussian", 0.1, 0.2), std::invalid_argument);
  try {
    make_distribution("gaussian", 0.1, 0.2);
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("isotropic"), std::string::npos) << error.what();
  }
  EXPECT_FALSE(make_distribution("gaussian", 0.2)->has_visible_normal_sampling());
  EXPECT_THROW(make_distribution("gaussian", 0.2)->sample_visible_normal({0, 0, 1}, {0.5, 0.5}), std::logic_error);
  EXPECT_THROW(make_distribution("ggx", 0.2)->sample_visible_normal({0, 0, -1}, {0.5, 0.5}), std::invalid_argument);
}

TEST(MicrofacetNormalization, ProjectedDIntegratesToOne) {
  for (const auto& c : all_cases()) {
    const auto d = make_distribution(c.name, c.alpha_x, c.alpha_y);
    const double integral =
        integrate_hemisphere([&](const glm::dvec3& m) { return d->D(m) * m.z; }, std::min(c.alpha_x, c.alpha_y),
                             std::max(c.alpha_x, c.alpha_y), full_circle);
    EXPECT_NEAR(integral, 1.0, 1e-8) << describe(c);
  }
}

TEST(MicrofacetNormalization, GaussianConstantIsExactNotTheSmallWidthLimit) {
  // c → 1/(π m²) for m → 0, but not for wide distributions: at m = 1, π m² c = 1.7 or so.
  const auto narrow = optics::GaussianDistribution(1e-4);
  EXPECT_NEAR(narrow.normalization() * kPi * 1e-8, 1.0, 1e-7);
  const auto wide = optics::GaussianDistribution(1.0);
  EXPECT_GT(std::abs(wide.normalization() * kPi - 1.0), 0.1);
  // Double against the same quadrature in quad precision.
  for (double width : {1e-4, 1e-2, 0.3, 1.0, 5.0}) {
    const double c = optics::gaussian_normalization<double>(width);
    const quad reference = optics::gaussian_normalization<quad>(quad(width));
    EXPECT_LT(std::abs(c - double(reference)) / double(reference), 1e-14) << width;
  }
}

TEST(SmithIdentity, G1TimesProjectedAreaIsCosine) {
  // ∫ G1(ω, m) ⟨ω·m⟩ D(m) dm = cos θω (Heitz 2014): a test of Λ against an independent integral.
  for (const auto& c : all_cases()) {
    if (c.alpha_x < 0.01) continue;  // (Λ is ~0 there except at grazing; covered by other tests)
    const auto d = make_distribution(c.name, c.alpha_x, c.alpha_y);
    for (double theta_deg : {0.0, 30.0, 60.0, 80.0, 89.0}) {
      for (double phi_deg : {0.0, 60.0}) {
        if (c.alpha_x == c.alpha_y && phi_deg != 0) continue;
        const glm::dvec3 w = direction_from_degrees(theta_deg, phi_deg);
        const double lhs = d->G1(w) * projected_area_by_quadrature(*d, w);
        EXPECT_NEAR(lhs / w.z, 1.0, 1e-8) << describe(c) << " theta " << theta_deg << " phi " << phi_deg;
      }
    }
  }
}

TEST(SmithIdentity, IsSharpEnoughToRejectTheRationalBeckmannApproximation) {
  const auto d = make_distribution("beckmann", 0.5);
  double worst = 0;
  for (double theta_deg : {30.0, 45.0, 60.0, 70.0, 80.0, 89.0}) {
    const glm::dvec3 w = direction_from_degrees(theta_deg, 0);
    const double approximate_g1 = 1 / (1 + rational_beckmann_lambda(w, 0.5));
    worst = std::max(worst, std::abs(approximate_g1 * projected_area_by_quadrature(*d, w) / w.z - 1));
  }
  EXPECT_GT(worst, 1e-4);  // the identity test above allows 1e-8
}

TEST(ProjectedArea, ClosedFormsMatchQuadratureIncludingTheHorizon) {
  for (const auto& c : all_cases(true)) {
    const auto d = make_distribution(c.name, c.alpha_x, c.alpha_y);
    for (double theta_deg : {0.0, 45.0, 85.0, 90.0}) {
      const glm::dvec3 w = direction_from_degrees(theta_deg, 30.0);
      const double expected = projected_area_by_quadrature(*d, w);
      EXPECT_NEAR(d->projected_area(w) / expected, 1.0, 1e-8) << describe(c) << " theta " << theta_deg;
    }
  }
}

TEST(VisibleNormalPdf, IntegratesToOne) {
  for (const auto& c : all_cases(true)) {
    // (The Gaussian's pdf integrates Λ on every call: one width keeps the test fast.)
    if (c.name == "gaussian" && c.alpha_x != 0.5) continue;
    const auto d = make_distribution(c.name, c.alpha_x, c.alpha_y);
    for (double theta_deg : {0.0, 50.0, 89.0, 90.0}) {
      if (c.name == "gaussian" && (theta_deg == 0.0 || theta_deg == 89.0)) continue;
      const glm::dvec3 w = direction_from_degrees(theta_deg, 20.0);
      const double integral =
          integrate_hemisphere([&](const glm::dvec3& m) { return d->pdf_visible_normal(w, m); },
                               std::min(c.alpha_x, c.alpha_y), std::max(c.alpha_x, c.alpha_y), front_facing_range(w),
                               kPi / 2 - theta_of(w));
      EXPECT_NEAR(integral, 1.0, 1e-8) << describe(c) << " theta " << theta_deg;
    }
  }
}

TEST(BeckmannLambda, PublishedClosedFormValues) {
  // Λ(a) = (erf(a) − 1)/2 + exp(−a²)/(2a√π) (Walter et al. 2007 eq. 27), values from that formula
  // in double-precision libm: a = 1 → 0.02512727083000614, a = 0.5 → 0.1996412283742457,
  // a = 2 → 0.0002445056787378627.
  EXPECT_NEAR(optics::beckmann_lambda_of_a(1.0) / 0.02512727083000614, 1, 1e-14);
  EXPECT_NEAR(optics::beckmann_lambda_of_a(0.5) / 0.1996412283742457, 1, 1e-14);
  EXPECT_NEAR(optics::beckmann_lambda_of_a(2.0) / 0.0002445056787378627, 1, 1e-12);
  // Through a direction: a = 1/(α tan θ), α = 0.5, tan θ = 2 → a = 1.
  const auto d = make_distribution("beckmann", 0.5);
  EXPECT_NEAR(d->Lambda(glm::normalize(glm::dvec3(2, 0, 1))) / 0.02512727083000614, 1, 1e-13);
  // Anisotropic: α(φ) = √(cos²φ αx² + sin²φ αy²); at φ = 90° only αy counts.
  const auto aniso = make_distribution("beckmann", 0.1, 0.5);
  EXPECT_NEAR(aniso->Lambda(glm::normalize(glm::dvec3(0, 2, 1))) / 0.02512727083000614, 1, 1e-13);
  // Limits: Λ = 0 at the normal, +∞ on the horizon (G1 = 0, not NaN).
  EXPECT_EQ(d->Lambda({0, 0, 1}), 0.0);
  EXPECT_TRUE(std::isinf(d->Lambda({1, 0, 0})));
  EXPECT_EQ(d->G1({1, 0, 0}), 0.0);
}

TEST(BeckmannLambda, AsymptoticBranchAgreesWithQuadDirectFormula) {
  // For a ≥ 7 (double) the series replaces the cancelling difference; compare with the direct
  // formula in quad precision (which loses only ~2a² ≤ 2e3 of its 1e-34).
  for (double a : {3.0, 6.99, 7.0, 9.99, 10.0, 12.0, 20.0, 26.0}) {
    const quad qa = a;
    const quad direct = expq(-qa * qa) / (2 * qa * sqrtq(M_PIq)) - erfcq(qa) / 2;
    const double value = optics::beckmann_lambda_of_a(a);
    EXPECT_LT(std::abs(value - double(direct)) / double(direct), 1e-13) << a;
    const quad series = optics::beckmann_lambda_of_a<quad>(quad(a));
    EXPECT_LT(double(fabsq(series - direct) / direct), 1e-26) << a;
  }
}

// Far down the tail of a broad lobe, exp(−tan²θ/α²) is subnormal (from 708) while D, divided by
// a tiny cos⁴θ, is an ordinary number: α = 5 with tan²θ/α² = 709-720. A subnormal exp keeps
// only ~1e-11 of its digits; D must keep double precision (quad reference).
TEST(BeckmannD, KeepsItsDigitsWhereTheExponentialIsSubnormal) {
  const double alpha = 5.0;
  for (double u : {709.0, 712.0, 716.0, 720.0}) {
    const double tan_theta = alpha * std::sqrt(u);
    const double mz = 1.0 / std::sqrt(1.0 + tan_theta * tan_theta), mx = tan_theta * mz;
    const double value = optics::beckmann_D(mx, 0.0, mz, alpha, alpha);
    const quad reference = optics::beckmann_D<quad>(mx, 0, mz, alpha, alpha);
    ASSERT_GT(value, std::numeric_limits<double>::min()) << u;  // the case: D itself is normal
    EXPECT_LT(std::abs(value - double(reference)) / double(reference), 1e-13) << u;
  }
}

TEST(GgxLambda, MatchesTheClosedForm) {
  for (double alpha : {1e-4, 0.1, 0.7, 3.0}) {
    const auto d = make_distribution("ggx", alpha);
    for (double theta_deg : {1.0, 30.0, 60.0, 89.0, 89.9999}) {
      const double theta = radians_from_degrees(theta_deg);
      const long double t = std::tan((long double)theta) * alpha;
      const long double expected = (std::sqrt(1.0L + t * t) - 1.0L) / 2.0L;
      const glm::dvec3 w = direction_from_spherical(theta, 0.4);
      const double value = d->Lambda(w);
      // Long double still cancels for α tan θ ≲ 1e-4; compare against the series t²/4 there.
      const long double reference = t < 1e-3L ? t * t / 4 * (1 - t * t / 4) : expected;
      EXPECT_NEAR(value / double(reference), 1, 1e-9) << alpha << " " << theta_deg;
    }
  }
}

TEST(QuadAgreement, ExtremeInputs) {
  // The templates in double against themselves in quad precision, on the extreme grid of the
  // stability report: α from 1e-4 to 5, θ up to 89.9999° and 90°, half-vectors at the highlight.
  double worst_D = 0, worst_lambda = 0, worst_g1 = 0;
  for (double alpha : {1e-4, 1e-3, 0.05, 0.5, 2.0, 5.0}) {
    const double c = optics::gaussian_normalization(alpha);
    const quad qc = optics::gaussian_normalization<quad>(quad(alpha));
    for (double theta_deg : {0.0, 1e-6, 1e-3, 0.01, 1.0, 30.0, 60.0, 85.0, 89.0, 89.9999, 90.0}) {
      const double theta = radians_from_degrees(theta_deg);
      // m from its components (the highlight: θ = 1e-6° has x² + y² ≈ 3e-16).
      const double x = std::sin(theta) * std::cos(0.3), y = std::sin(theta) * std::sin(0.3), z = std::cos(theta);
      const quad qx = x, qy = y, qz = z;
      auto relative = [](double value, quad reference) {
        EXPECT_TRUE(std::isfinite(value) || std::isinf(double(reference)));
        if (reference == 0) return value == 0 ? 0.0 : 1.0;
        if (fabsq(reference) < quad(1e-300)) return 0.0;  // below the double range
        if (std::isinf(value) && std::isinf(double(reference))) return 0.0;
        return double(fabsq(quad(value) - reference) / fabsq(reference));
      };
      worst_D = std::max(
          {worst_D,
           relative(optics::beckmann_D(x, y, z, alpha, 2 * alpha),
                    optics::beckmann_D<quad>(qx, qy, qz, alpha, 2 * alpha)),
           relative(optics::ggx_D(x, y, z, alpha, 2 * alpha), optics::ggx_D<quad>(qx, qy, qz, alpha, 2 * alpha)),
           relative(optics::gaussian_D(x, y, z, alpha, c), optics::gaussian_D<quad>(qx, qy, qz, alpha, qc))});
      const double lb = optics::beckmann_lambda(x, y, z, alpha, 2 * alpha);
      const double lg = optics::ggx_lambda(x, y, z, alpha, 2 * alpha);
      const quad qlb = optics::beckmann_lambda<quad>(qx, qy, qz, alpha, 2 * alpha);
      const quad qlg = optics::ggx_lambda<quad>(qx, qy, qz, alpha, 2 * alpha);
      worst_lambda = std::max({worst_lambda, relative(lb, qlb), relative(lg, qlg)});
      EXPECT_GE(lb, 0);
      EXPECT_GE(lg, 0);
      worst_g1 = std::max({worst_g1, std::abs(optics::smith_G1(lb) - double(optics::smith_G1(qlb))),
                           std::abs(optics::smith_G1(lg) - double(optics::smith_G1(qlg)))});
      if (alpha >= 1e-3 && theta_deg >= 1.0) {  // the Gaussian Λ quadrature is slower: a subset
        const double lgauss = optics::gaussian_lambda(x, y, z, alpha, c);
        const quad qlgauss = optics::gaussian_lambda<quad>(qx, qy, qz, alpha, qc);
        worst_lambda = std::max(worst_lambda, relative(lgauss, qlgauss));
        worst_g1 = std::max(worst_g1, std::abs(optics::smith_G1(lgauss) - double(optics::smith_G1(qlgauss))));
      }
    }
  }
  EXPECT_LT(worst_D, 1e-13);
  EXPECT_LT(worst_lambda, 1e-12);
  EXPECT_LT(worst_g1, 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Chi-square tests of the samplers (numerics/chi_square.h), one Šidák-corrected family.

namespace {

constexpr int kChiSquareTests = 40;  // ≥ the number of chi-square runs in this file

numerics::DirectionChiSquareOptions chi_square_options(double alpha_max, double theta_cap, std::size_t samples) {
  numerics::DirectionChiSquareOptions options;
  options.test_count = kChiSquareTests;
  options.sample_count = samples;
  options.theta_max_rad = std::min(theta_cap, std::atan(5 * alpha_max));
  return options;
}

}  // namespace

TEST(SampleNormal, ChiSquareEveryDistribution) {
  const std::vector<Case> cases = {{"beckmann", 0.05, 0.05}, {"beckmann", 0.4, 0.4}, {"beckmann", 1.2, 1.2},
                                   {"beckmann", 0.1, 0.4},  {"ggx", 0.05, 0.05},   {"ggx", 0.4, 0.4},
                                   {"ggx", 1.2, 1.2},       {"ggx", 0.4, 0.1},     {"gaussian", 0.05, 0.05},
                                   {"gaussian", 0.4, 0.4},  {"gaussian", 1.2, 1.2}};
  std::uint64_t seed = 1;
  for (const auto& c : cases) {
    const auto d = make_distribution(c.name, c.alpha_x, c.alpha_y);
    auto options =
        chi_square_options(std::max(c.alpha_x, c.alpha_y), kPi / 2, c.name == "gaussian" ? 200'000 : 500'000);
    options.seed = seed++;
    const auto result =
        numerics::chi_square_direction_test([&](const glm::dvec2& u) { return d->sample_normal(u); },
                                            [&](const glm::dvec3& m) { return d->pdf_normal(m); }, options);
    EXPECT_TRUE(result.passed) << describe(c) << ": " << result.message;
  }
}

TEST(SampleVisibleNormal, ChiSquareIncludingGrazing) {
  const std::vector<Case> cases = {{"beckmann", 0.1, 0.1}, {"beckmann", 0.8, 0.8}, {"beckmann", 0.2, 0.6},
                                   {"ggx", 0.1, 0.1},      {"ggx", 0.8, 0.8},      {"ggx", 0.6, 0.2}};
  std::uint64_t seed = 100;
  for (const auto& c : cases) {
    const auto d = make_distribution(c.name, c.alpha_x, c.alpha_y);
    for (double theta_deg : {0.0, 45.0, 80.0, 89.9, 90.0}) {
      const glm::dvec3 w = direction_from_degrees(theta_deg, 35.0);
      auto options = chi_square_options(std::max(c.alpha_x, c.alpha_y), kPi / 2, 300'000);
      options.seed = seed++;
      const auto result = numerics::chi_square_direction_test(
          [&](const glm::dvec2& u) { return d->sample_visible_normal(w, u); },
          [&](const glm::dvec3& m) { return d->pdf_visible_normal(w, m); }, options);
      EXPECT_TRUE(result.passed) << describe(c) << " theta " << theta_deg << ": " << result.message;
    }
  }
}

TEST(SampleVisibleNormal, SmallAlphaStaysFiniteAndNearTheNormal) {
  for (const std::string name : {"beckmann", "ggx"}) {
    const auto d = make_distribution(name, 1e-4);
    for (double theta_deg : {0.0, 60.0, 89.9999, 90.0}) {
      const glm::dvec3 w = direction_from_degrees(theta_deg, 10.0);
      for (double u0 : {0.0, 1e-12, 0.5, 1 - 1e-12}) {
        const glm::dvec3 m = d->sample_visible_normal(w, {u0, 0.7});
        EXPECT_TRUE(std::isfinite(m.x) && std::isfinite(m.y) && std::isfinite(m.z)) << name << " " << theta_deg;
        EXPECT_NEAR(glm::length(m), 1.0, 1e-12);
        if (u0 <= 0.5) {
          EXPECT_GT(m.z, 0.999) << name << " theta " << theta_deg;  // (GGX's tail is long)
        }
        EXPECT_GE(glm::dot(w, m), -1e-12) << name << " theta " << theta_deg << " u0 " << u0;
      }
    }
  }
}

TEST(SampleVisibleNormal, ChiSquareRejectsTheWrongDensity) {
  // The same test, sharp enough here: visible normals at 60° are not distributed as D cos θ.
  for (const std::string name : {"beckmann", "ggx"}) {
    const auto d = make_distribution(name, 0.5);
    const glm::dvec3 w = direction_from_degrees(60.0, 0.0);
    auto options = chi_square_options(0.5, kPi / 2, 300'000);
    const auto result = numerics::chi_square_direction_test(
        [&](const glm::dvec2& u) { return d->sample_visible_normal(w, u); },
        [&](const glm::dvec3& m) { return d->pdf_normal(m); }, options);
    EXPECT_FALSE(result.passed) << name << ": " << result.message;
  }
}

TEST(GaussianLambda, GradedQuadratureMatchesAnIndependentAdaptiveIntegral) {
  // cos θω Λ(ω) = ∫_{π/2−θω}^{π/2} c e^{−θ²/m²} sin θ · 2(B sin ψ − A ψ) dθ, A = cos θω cos θ,
  // B = sin θω sin θ, ψ = acos(A/B), here in long double with adaptive Gauss-Kronrod.
  for (double width : {1e-3, 0.05, 0.5, 2.0}) {
    const optics::GaussianDistribution d(width);
    const long double c = d.normalization();
    for (double theta_deg : {60.0, 85.0, 89.0, 89.99, 89.9999}) {
      const long double theta_o = theta_deg * 3.14159265358979323846264338327950288L / 180;
      const long double lo = 3.14159265358979323846264338327950288L / 2 - theta_o;
      const long double hi = std::min(3.14159265358979323846264338327950288L / 2, 10.0L * width);
      if (lo >= hi) continue;
      auto integrand = [&](long double theta) {
        const long double a = std::cos(theta_o) * std::cos(theta), b = std::sin(theta_o) * std::sin(theta);
        const long double psi = std::acos(std::min(1.0L, a / b));
        return c * std::exp(-(theta / width) * (theta / width)) * std::sin(theta) * 2 * (b * std::sin(psi) - a * psi);
      };
      const long double reference = numerics::integrate_adaptive<long double>(integrand, lo, hi, 1e-15L);
      const glm::dvec3 w = direction_from_spherical(double(theta_o), 0.0);
      const double value = optics::gaussian_lambda_cos(w.x, w.y, w.z, width, d.normalization());
      EXPECT_NEAR(value / double(reference), 1.0, 1e-12) << "m " << width << " theta " << theta_deg;
    }
  }
}
