#include "numerics/chi_square.h"

#include "core/conventions.h"
#include "numerics/quadrature.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

namespace gonio::numerics {
namespace {

// Text of any streamable values, for messages.
template <class... Args> std::string text(const Args&... args) {
  std::ostringstream out;
  out.precision(10);
  (out << ... << args);
  return out.str();
}

}  // namespace

double regularized_gamma_q(double a, double x) {
  if (!(a > 0) || !(x >= 0))
    throw std::invalid_argument(text("regularized_gamma_q: need a > 0, x >= 0, got a = ", a, ", x = ", x));
  if (x == 0) return 1;
  const double log_prefactor = -x + a * std::log(x) - std::lgamma(a);
  constexpr double kEpsilon = 1e-16;
  if (x < a + 1) {
    // P(a, x) = e^{-x} x^a / Γ(a+1) Σ x^n / ((a+1)…(a+n)), then Q = 1 − P.
    double term = 1 / a, sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * kEpsilon) break;
    }
    return std::max(0.0, 1 - sum * std::exp(log_prefactor));
  }
  // Q(a, x) = e^{-x} x^a / Γ(a) · 1/(x + 1 − a − 1·(1−a)/(x + 3 − a − …)), modified Lentz.
  constexpr double kTiny = 1e-300;
  double b = x + 1 - a, c = 1 / kTiny, d = 1 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < kEpsilon) break;
  }
  return std::exp(log_prefactor) * h;
}

double chi_square_p_value(double statistic, int degrees_of_freedom) {
  if (degrees_of_freedom <= 0)
    throw std::invalid_argument(
        text("chi_square_p_value: degrees of freedom must be positive, got ", degrees_of_freedom));
  return regularized_gamma_q(0.5 * degrees_of_freedom, 0.5 * std::max(0.0, statistic));
}

double sidak_significance(double significance, int test_count) {
  if (!(significance > 0 && significance < 1) || test_count < 1)
    throw std::invalid_argument(text("sidak_significance: need 0 < significance < 1 and test_count >= 1, got ",
                                     significance, ", ", test_count));
  return 1 - std::pow(1 - significance, 1.0 / test_count);
}

ChiSquareResult chi_square_test(const std::vector<double>& observed, const std::vector<double>& expected,
                                double significance, int test_count, double min_expected) {
  if (observed.size() != expected.size() || observed.empty())
    throw std::invalid_argument("chi_square_test: observed and expected must be non-empty and of equal size");
  ChiSquareResult result;
  result.significance = sidak_significance(significance, test_count);
  for (std::size_t i = 0; i < observed.size(); ++i) {
    if (expected[i] == 0 && observed[i] > 0) {
      result.message = text(observed[i], " samples in cell ", i, " whose expected count is 0");
      return result;
    }
  }
  std::vector<std::size_t> order(observed.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return expected[a] < expected[b]; });
  double pooled_observed = 0, pooled_expected = 0, statistic = 0;
  int cells = 0;
  for (std::size_t i : order) {
    if (expected[i] < min_expected) {
      pooled_observed += observed[i];
      pooled_expected += expected[i];
    } else if (pooled_expected > 0 && pooled_expected < min_expected) {
      // A pool still too small to stand alone absorbs the smallest regular cell.
      pooled_observed += observed[i];
      pooled_expected += expected[i];
    } else {
      statistic += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
      ++cells;
    }
  }
  if (pooled_expected > 0) {
    statistic += (pooled_observed - pooled_expected) * (pooled_observed - pooled_expected) / pooled_expected;
    ++cells;
  }
  result.statistic = statistic;
  result.degrees_of_freedom = cells - 1;
  if (result.degrees_of_freedom < 1) {
    result.message = text("only ", cells, " cell(s) after pooling: the histogram cannot tell anything");
    return result;
  }
  result.p_value = chi_square_p_value(statistic, result.degrees_of_freedom);
  result.passed = result.p_value >= result.significance;
  result.message = text("chi2 = ", statistic, ", dof = ", result.degrees_of_freedom, ", p = ", result.p_value,
                        result.passed ? " >= " : " < ", "significance ", result.significance);
  return result;
}

namespace {

// ∫∫ pdf(θ, φ) sin θ dθ dφ over [θ0, θ1] × [φ0, φ1] with a tensor Gauss-Legendre rule.
double integrate_cell(const DirectionPdf& pdf, const QuadratureRule<double>& rule, double theta0, double theta1,
                      double phi0, double phi1, bool& bad_pdf) {
  const double theta_half = 0.5 * (theta1 - theta0), theta_mid = theta0 + theta_half;
  const double phi_half = 0.5 * (phi1 - phi0), phi_mid = phi0 + phi_half;
  double sum = 0;
  for (std::size_t i = 0; i < rule.nodes.size(); ++i) {
    const double theta = theta_mid + theta_half * rule.nodes[i];
    const double sin_theta = std::sin(theta);
    for (std::size_t j = 0; j < rule.nodes.size(); ++j) {
      const double value = pdf(direction_from_spherical(theta, phi_mid + phi_half * rule.nodes[j]));
      if (!std::isfinite(value) || value < 0) bad_pdf = true;
      sum += rule.weights[i] * rule.weights[j] * value * sin_theta;
    }
  }
  return sum * theta_half * phi_half;
}

}  // namespace

ChiSquareResult chi_square_direction_test(const DirectionSampler& sampler, const DirectionPdf& pdf,
                                          const DirectionChiSquareOptions& options) {
  if (options.theta_bins < 1 || options.phi_bins < 1 || !(options.theta_max_rad > 0 && options.theta_max_rad <= kPi) ||
      options.sample_count == 0 || options.quadrature_order < 1)
    throw std::invalid_argument(text("chi_square_direction_test: bad options (theta_bins ", options.theta_bins,
                                     ", phi_bins ", options.phi_bins, ", theta_max_rad ", options.theta_max_rad,
                                     ", sample_count ", options.sample_count, ")"));
  const bool has_overflow_cell = options.theta_max_rad < kPi;
  const std::size_t histogram_cells = std::size_t(options.theta_bins) * options.phi_bins;
  std::vector<double> observed(histogram_cells + (has_overflow_cell ? 1 : 0), 0.0);
  std::vector<double> expected(observed.size(), 0.0);
  const double theta_step = options.theta_max_rad / options.theta_bins;
  const double phi_step = 2 * kPi / options.phi_bins;

  std::mt19937_64 generator(options.seed);
  constexpr double kToUnit = 0x1.0p-53;  // 53 random bits → [0, 1)
  ChiSquareResult failure;
  failure.significance = sidak_significance(options.significance, options.test_count);
  for (std::size_t n = 0; n < options.sample_count; ++n) {
    const double u0 = double(generator() >> 11) * kToUnit;
    const double u1 = double(generator() >> 11) * kToUnit;
    const glm::dvec3 w = sampler({u0, u1});
    const double length = glm::length(w);
    if (!std::isfinite(length) || std::abs(length - 1) > 1e-6) {
      failure.message = text("sample ", n, " (u = ", u0, ", ", u1, ") is not a unit vector: (", w.x, ", ", w.y, ", ",
                             w.z, ")");
      return failure;
    }
    const double density = pdf(w);
    if (!(density > 0) || !std::isfinite(density)) {
      failure.message = text("sample ", n, " (u = ", u0, ", ", u1, ") = (", w.x, ", ", w.y, ", ", w.z,
                             ") lies where the pdf is ", density);
      return failure;
    }
    const std::size_t theta_bin = std::size_t(theta_of(w) / theta_step);
    if (has_overflow_cell && theta_bin >= std::size_t(options.theta_bins)) {
      observed[histogram_cells] += 1;
      continue;
    }
    const std::size_t phi_bin = std::min<std::size_t>(options.phi_bins - 1, std::size_t(phi_of(w) / phi_step));
    observed[std::min<std::size_t>(theta_bin, options.theta_bins - 1) * options.phi_bins + phi_bin] +=
        1;  // θ = π: last row
  }

  const auto rule = gauss_legendre<double>(options.quadrature_order);
  bool bad_pdf = false;
  for (int i = 0; i < options.theta_bins; ++i)
    for (int j = 0; j < options.phi_bins; ++j)
      expected[std::size_t(i) * options.phi_bins + j] =
          options.sample_count *
          integrate_cell(pdf, rule, i * theta_step, (i + 1) * theta_step, j * phi_step, (j + 1) * phi_step, bad_pdf);
  // A cell the rule saw as empty but that got samples (all where the pdf is > 0, checked above)
  // holds a sliver of the pdf's support, e.g. cut by the ω·m = 0 boundary of visible normals:
  // integrate it again on 16 × 16 sub-cells.
  for (int i = 0; i < options.theta_bins; ++i)
    for (int j = 0; j < options.phi_bins; ++j) {
      const std::size_t index = std::size_t(i) * options.phi_bins + j;
      if (expected[index] > 0 || observed[index] == 0) continue;
      constexpr int kSub = 16;
      double probability = 0;
      for (int a = 0; a < kSub; ++a)
        for (int b = 0; b < kSub; ++b)
          probability +=
              integrate_cell(pdf, rule, (i + double(a) / kSub) * theta_step, (i + double(a + 1) / kSub) * theta_step,
                             (j + double(b) / kSub) * phi_step, (j + double(b + 1) / kSub) * phi_step, bad_pdf);
      expected[index] = options.sample_count * probability;
    }
  if (has_overflow_cell) {
    // θ ∈ [θmax, π], integrated as carefully as the histogram: the pdf's normalization is tested too.
    constexpr int kThetaPanels = 64, kPhiPanels = 32;
    const double step = (kPi - options.theta_max_rad) / kThetaPanels;
    double probability = 0;
    for (int i = 0; i < kThetaPanels; ++i)
      for (int j = 0; j < kPhiPanels; ++j)
        probability +=
            integrate_cell(pdf, rule, options.theta_max_rad + i * step, options.theta_max_rad + (i + 1) * step,
                           j * 2 * kPi / kPhiPanels, (j + 1) * 2 * kPi / kPhiPanels, bad_pdf);
    expected[histogram_cells] = options.sample_count * probability;
  }
  if (bad_pdf) {
    failure.message = "the pdf is negative or non-finite somewhere";
    return failure;
  }
  return chi_square_test(observed, expected, options.significance, options.test_count, options.min_expected);
}

}  // namespace gonio::numerics
