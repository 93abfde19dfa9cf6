#include "optics/microfacet.h"

#include "core/conventions.h"
#include "numerics/quadrature.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace gonio::optics {

// ---------------------------------------------------------------------------------------------
// The interface's shared pieces.

double MicrofacetDistribution::G1(const glm::dvec3& w) const {
  if (!(w.z > 0)) return 0.0;
  return smith_G1(Lambda(w));
}

double MicrofacetDistribution::G1(const glm::dvec3& w, const glm::dvec3& m) const {
  return glm::dot(w, m) > 0 ? G1(w) : 0.0;
}

double MicrofacetDistribution::pdf_normal(const glm::dvec3& m) const { return m.z > 0 ? D(m) * m.z : 0.0; }

double MicrofacetDistribution::pdf_visible_normal(const glm::dvec3& w, const glm::dvec3& m) const {
  const double cos_wm = glm::dot(w, m);
  if (!(w.z >= 0) || !(cos_wm > 0)) return 0.0;
  return cos_wm * D(m) / projected_area(w);
}

namespace {

void require_upper_hemisphere(const glm::dvec3& w, const char* who) {
  if (!(w.z >= 0)) {
    std::ostringstream message;
    message << who << ": visible normals need a direction with z >= 0, got (" << w.x << ", " << w.y << ", " << w.z
            << ")";
    throw std::invalid_argument(message.str());
  }
}

// Quantile of the standard normal distribution: Acklam's rational approximation (relative error
// 1.15e-9) refined by one Halley step on the exact CDF ½ erfc(−x/√2), which brings it to full
// double precision. The lower tail is computed directly, the upper by symmetry (1 − p is exact
// for p ≥ ½), so no digits are lost to 1 − p.
double standard_normal_quantile(double p) {
  if (p > 0.5) return -standard_normal_quantile(1 - p);
  if (!(p > 0)) return -HUGE_VAL;
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01, -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }
  const double error = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = error * std::sqrt(2 * kPi) * std::exp(0.5 * x * x);
  return x - u / (1 + 0.5 * x * u);
}

// Normal from the slopes (x̃, ỹ) of the microsurface: m ∝ (−x̃, −ỹ, 1) (Heitz 2014).
glm::dvec3 normal_from_slopes(double slope_x, double slope_y) {
  return glm::normalize(glm::dvec3(-slope_x, -slope_y, 1.0));
}

// The visible slope x̃ of the α = 1 Beckmann distribution seen from θ with cot θ = mu ≥ 0
// (Heitz & d'Eon 2014, sec. 4.2): density ∝ (μ − x) exp(−x²) on x < μ, whose CDF is
// N(x)/N(μ) with N(x) = μ√π erfc(−x) + exp(−x²). Solved by Newton's method on
// log N(x) = log(u N(μ)), which is increasing and concave on (−∞, μ) (N is the CDF of a
// log-concave density): from any start Newton lands left of the root after at most one step
// and then climbs to it monotonically, so no bracketing or clamping of u to [1e-6, 1 − 1e-6]
// (as in pbrt-v3) is needed, and there is no ad-hoc initial fit. μ = 0 (grazing) has the closed
// form x = −√(−ln u); μ = ∞ (normal incidence) is a Gaussian.
double sample_beckmann_visible_slope_x(double mu, double u) {
  u = std::max(u, 1e-300);  // u = 0 maps to x = −∞; the smallest positive u keeps x ≈ −26
  if (mu > 1e100) return standard_normal_quantile(u) / std::sqrt(2.0);  // (μ − x) ∝ 1 to 1e-100
  if (mu == 0) return -std::sqrt(-std::log(u));
  const double sqrt_pi = std::sqrt(kPi);
  auto log_n = [&](double x) { return std::log(mu * sqrt_pi * std::erfc(-x) + std::exp(-x * x)); };
  const double target = std::log(u) + log_n(mu);
  // Start: the Gaussian limit for large μ, the μ = 0 solution otherwise; both left of μ.
  double x = mu > 2 ? standard_normal_quantile(u) / std::sqrt(2.0) : -std::sqrt(-std::log(u));
  x = std::min(x, mu - 1);
  constexpr double kLowest = -27;  // N(−27) ≈ 1e-318 still positive; the root is above for u ≥ 1e-300
  for (int iteration = 0; iteration < 100; ++iteration) {
    const double n = mu * sqrt_pi * std::erfc(-x) + std::exp(-x * x);
    const double h = std::log(n) - target;
    const double slope = 2 * (mu - x) * std::exp(-x * x) / n;  // d log N / dx
    if (!(slope > 0)) break;
    const double next = std::max(kLowest, x - h / slope);
    const double step = next - x;
    x = std::min(next, mu);
    if (std::abs(step) <= 1e-15 * (1 + std::abs(x))) break;
  }
  return x;
}

double checked_alpha(double alpha, const char* what, const std::string& distribution) {
  if (!std::isfinite(alpha) || !(alpha > 0)) {
    std::ostringstream message;
    message << distribution << ": " << what << " must be positive and finite, got " << alpha;
    throw std::invalid_argument(message.str());
  }
  return alpha;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Beckmann

BeckmannDistribution::BeckmannDistribution(double alpha_x, double alpha_y)
    : alpha_x_(checked_alpha(alpha_x, "alpha_x", "beckmann")),
      alpha_y_(checked_alpha(alpha_y, "alpha_y", "beckmann")) {}

double BeckmannDistribution::projected_area(const glm::dvec3& w) const {
  return w.z >= 0 ? beckmann_projected_area(w.x, w.y, w.z, alpha_x_, alpha_y_) : 0.0;
}

// Slopes (x̃/αx, ỹ/αy) of Beckmann are a 2D Gaussian, density exp(−r²)/π: r² = −ln(1 − u0)
// (Walter et al. 2007 eq. 28, anisotropic by scaling the slopes).
glm::dvec3 BeckmannDistribution::sample_normal(const glm::dvec2& u) const {
  const double r = std::sqrt(-std::log1p(-u.x));
  const double phi = 2 * kPi * u.y;
  return normal_from_slopes(alpha_x_ * r * std::cos(phi), alpha_y_ * r * std::sin(phi));
}

// Heitz & d'Eon 2014, "Importance Sampling Microfacet-Based BSDFs using the Distribution of
// Visible Normals", sec. 4: stretch ω to the α = 1 configuration, sample its visible slopes,
// rotate them to ω's azimuth, unstretch.
glm::dvec3 BeckmannDistribution::sample_visible_normal(const glm::dvec3& w, const glm::dvec2& u) const {
  require_upper_hemisphere(w, "beckmann");
  const glm::dvec3 stretched(alpha_x_ * w.x, alpha_y_ * w.y, w.z);
  const double horizontal = std::hypot(stretched.x, stretched.y);
  const double cos_phi = horizontal > 0 ? stretched.x / horizontal : 1.0;
  const double sin_phi = horizontal > 0 ? stretched.y / horizontal : 0.0;
  const double cot_theta = horizontal > 0 ? stretched.z / horizontal : HUGE_VAL;
  const double slope_x = sample_beckmann_visible_slope_x(cot_theta, u.x);
  const double slope_y = standard_normal_quantile(u.y) / std::sqrt(2.0);  // density exp(−ỹ²)/√π
  return normal_from_slopes(alpha_x_ * (cos_phi * slope_x - sin_phi * slope_y),
                            alpha_y_ * (sin_phi * slope_x + cos_phi * slope_y));
}

// ---------------------------------------------------------------------------------------------
// GGX

GgxDistribution::GgxDistribution(double alpha_x, double alpha_y)
    : alpha_x_(checked_alpha(alpha_x, "alpha_x", "ggx")), alpha_y_(checked_alpha(alpha_y, "alpha_y", "ggx")) {}

double GgxDistribution::projected_area(const glm::dvec3& w) const {
  return w.z >= 0 ? ggx_projected_area(w.x, w.y, w.z, alpha_x_, alpha_y_) : 0.0;
}

// Slopes (x̃/αx, ỹ/αy) of GGX have density 1/(π (1 + r²)²): r² = u0/(1 − u0) (Walter et al.
// 2007 eq. 35, anisotropic by scaling the slopes).
glm::dvec3 GgxDistribution::sample_normal(const glm::dvec2& u) const {
  const double r = std::sqrt(u.x / (1 - u.x));
  const double phi = 2 * kPi * u.y;
  return normal_from_slopes(alpha_x_ * r * std::cos(phi), alpha_y_ * r * std::sin(phi));
}

// Heitz 2018, "Sampling the GGX Distribution of Visible Normals" (JCGT 7(4)), listing 1.
glm::dvec3 GgxDistribution::sample_visible_normal(const glm::dvec3& w, const glm::dvec2& u) const {
  require_upper_hemisphere(w, "ggx");
  const glm::dvec3 vh = glm::normalize(glm::dvec3(alpha_x_ * w.x, alpha_y_ * w.y, w.z));  // hemisphere config
  const double length_sq = vh.x * vh.x + vh.y * vh.y;
  const glm::dvec3 t1 = length_sq > 0 ? glm::dvec3(-vh.y, vh.x, 0) / std::sqrt(length_sq) : glm::dvec3(1, 0, 0);
  const glm::dvec3 t2 = glm::cross(vh, t1);
  // Uniform disk point, then warped to the projection of the visible hemisphere.
  const double r = std::sqrt(u.x), phi = 2 * kPi * u.y;
  const double p1 = r * std::cos(phi);
  const double s = 0.5 * (1 + vh.z);
  const double p2 = (1 - s) * std::sqrt(std::max(0.0, 1 - p1 * p1)) + s * r * std::sin(phi);
  const glm::dvec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0, 1 - p1 * p1 - p2 * p2)) * vh;
  return glm::normalize(glm::dvec3(alpha_x_ * nh.x, alpha_y_ * nh.y, std::max(0.0, nh.z)));
}

// ---------------------------------------------------------------------------------------------
// The seed's Gaussian

namespace {
// 1024 cells of width ≤ 0.01 m: on that scale the θ density is a polynomial of low degree to
// rounding, so 8-point Gauss-Legendre (exact to degree 15) integrates any part of a cell exactly.
constexpr std::size_t kGaussianCdfCells = 1024;
const numerics::QuadratureRule<double>& cdf_rule() {
  static const auto rule = numerics::gauss_legendre<double>(8);
  return rule;
}
}  // namespace

GaussianDistribution::GaussianDistribution(double width)
    : width_(checked_alpha(width, "alpha (the width m)", "gaussian")),
      normalization_(gaussian_normalization(width_)),
      theta_end_(std::min(kPi / 2, 10 * width_)) {
  cdf_.resize(kGaussianCdfCells + 1, 0.0);
  const double step = theta_end_ / kGaussianCdfCells;
  for (std::size_t k = 0; k < kGaussianCdfCells; ++k)
    cdf_[k + 1] =
        cdf_[k] + numerics::integrate([&](double t) { return pdf_theta(t); }, k * step, (k + 1) * step, cdf_rule());
}

double GaussianDistribution::pdf_theta(double theta) const {
  return kPi * normalization_ * std::exp(-(theta / width_) * (theta / width_)) *
         std::sin(2 * theta);  // 2 cos θ sin θ = sin 2θ
}

double GaussianDistribution::Lambda(const glm::dvec3& w) const {
  return gaussian_lambda(w.x, w.y, w.z, width_, normalization_);
}

double GaussianDistribution::projected_area(const glm::dvec3& w) const {
  return w.z >= 0 ? gaussian_projected_area(w.x, w.y, w.z, width_, normalization_) : 0.0;
}

// θ by inversion of the tabulated CDF: the table brackets θ in one of 1024 cells, linear
// interpolation in the cell gives the start, then Newton's method on the exact CDF (the table
// value plus the Gauss-Legendre integral from the cell's start), safeguarded by bisection;
// two or three steps reach rounding. φ uniform.
glm::dvec3 GaussianDistribution::sample_normal(const glm::dvec2& u) const {
  const double target = u.x * cdf_.back();
  const std::size_t cell = std::min<std::size_t>(kGaussianCdfCells - 1,
                                                 std::upper_bound(cdf_.begin(), cdf_.end(), target) - cdf_.begin() - 1);
  const double step = theta_end_ / kGaussianCdfCells;
  const double start = cell * step;
  double lo = start, hi = start + step;
  const double cell_mass = cdf_[cell + 1] - cdf_[cell];
  double theta = cell_mass > 0 ? start + step * std::clamp((target - cdf_[cell]) / cell_mass, 0.0, 1.0) : start;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const double value =
        cdf_[cell] + numerics::integrate([&](double t) { return pdf_theta(t); }, start, theta, cdf_rule()) - target;
    if (value > 0) hi = theta; else lo = theta;
    const double density = pdf_theta(theta);
    double next = density > 0 ? theta - value / density : 0.5 * (lo + hi);
    if (!(next >= lo && next <= hi)) next = 0.5 * (lo + hi);
    const bool converged = std::abs(next - theta) <= 1e-15 * step || hi - lo <= 1e-15 * step;
    theta = next;
    if (converged) break;
  }
  return direction_from_spherical(theta, 2 * kPi * u.y);
}

glm::dvec3 GaussianDistribution::sample_visible_normal(const glm::dvec3&, const glm::dvec2&) const {
  throw std::logic_error("gaussian: no visible-normal sampler exists for the seed's Gaussian distribution");
}

// ---------------------------------------------------------------------------------------------

std::unique_ptr<MicrofacetDistribution> make_distribution(const std::string& name, double alpha_x, double alpha_y) {
  if (alpha_y == -1) alpha_y = alpha_x;
  if (name == "beckmann") return std::make_unique<BeckmannDistribution>(alpha_x, alpha_y);
  if (name == "ggx") return std::make_unique<GgxDistribution>(alpha_x, alpha_y);
  if (name == "gaussian") {
    if (alpha_y != alpha_x) {
      std::ostringstream message;
      message << "gaussian: the seed's Gaussian distribution is isotropic only, got alpha_x = " << alpha_x
              << ", alpha_y = " << alpha_y;
      throw std::invalid_argument(message.str());
    }
    return std::make_unique<GaussianDistribution>(alpha_x);
  }
  throw std::invalid_argument("unknown microfacet distribution '" + name + "' (choose beckmann, ggx or gaussian)");
}

std::vector<std::string> distribution_names() { return {"beckmann", "ggx", "gaussian"}; }

}  // namespace gonio::optics
