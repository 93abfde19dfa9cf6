#include "geometry/ndf.h"

#include "core/conventions.h"
#include "geometry/vgroove.h"
#include "numerics/quadrature.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace gonio::geometry {
namespace {

std::string vector_text(const glm::dvec3& v) {
  return "(" + std::to_string(v.x) + ", " + std::to_string(v.y) + ", " + std::to_string(v.z) + ")";
}

bool is_profile(const NdfHistogram::Binning& binning) { return binning.domain == NdfHistogram::Domain::Profile; }

double phi_range(const NdfHistogram::Binning& binning) { return binning.fold_mirror ? kPi : 2 * kPi; }

}  // namespace

NdfHistogram::NdfHistogram(const Binning& binning) : binning_(binning) {
  if (binning_.theta_bins < 1 || (!is_profile(binning_) && binning_.phi_bins < 1))
    throw std::invalid_argument("NdfHistogram: need at least one θ and one φ bin");
  if (!(binning_.theta_max_rad > 0.0 && binning_.theta_max_rad <= kPi / 2))
    throw std::invalid_argument("NdfHistogram: theta_max must be in (0, pi/2], got " +
                                std::to_string(binning_.theta_max_rad));
  if (is_profile(binning_)) binning_.phi_bins = 1;
  const int regular = binning_.theta_bins * binning_.phi_bins;
  area_.assign(regular + 1, 0.0);
  projected_area_.assign(regular + 1, 0.0);
}

double NdfHistogram::theta_lo(int bin) const {
  const int theta_bin = bin / binning_.phi_bins;
  if (is_profile(binning_) && !binning_.fold_mirror)
    return -binning_.theta_max_rad + 2 * binning_.theta_max_rad * theta_bin / binning_.theta_bins;
  return binning_.theta_max_rad * theta_bin / binning_.theta_bins;
}

double NdfHistogram::theta_hi(int bin) const { return theta_lo(bin + binning_.phi_bins); }

double NdfHistogram::phi_lo(int bin) const {
  return phi_range(binning_) * (bin % binning_.phi_bins) / binning_.phi_bins;
}

double NdfHistogram::phi_hi(int bin) const {
  return phi_range(binning_) * (bin % binning_.phi_bins + 1) / binning_.phi_bins;
}

double NdfHistogram::measure(int bin) const {
  const double folds = binning_.fold_mirror ? 2.0 : 1.0;
  if (is_profile(binning_)) return folds * (theta_hi(bin) - theta_lo(bin));
  const double phi_width = (phi_hi(bin) - phi_lo(bin)) * folds;
  return phi_width * (std::cos(theta_lo(bin)) - std::cos(theta_hi(bin)));
}

int NdfHistogram::bin_of(const glm::dvec3& normal) const {
  if (is_profile(binning_)) {
    const double theta_x = std::atan2(normal.x, normal.z);
    const double position = binning_.fold_mirror
                                ? std::abs(theta_x) / binning_.theta_max_rad
                                : (theta_x + binning_.theta_max_rad) / (2 * binning_.theta_max_rad);
    if (position < 0.0 || position >= 1.0) return overflow_bin();
    return std::min(static_cast<int>(position * binning_.theta_bins), binning_.theta_bins - 1);
  }
  const double theta = theta_of(normal);
  if (theta >= binning_.theta_max_rad) return overflow_bin();
  const int theta_bin = std::min(static_cast<int>(theta / binning_.theta_max_rad * binning_.theta_bins),
                                 binning_.theta_bins - 1);
  double phi = phi_of(normal);
  if (binning_.fold_mirror && phi >= kPi) phi -= kPi;
  const int phi_bin =
      std::min(static_cast<int>(phi / phi_range(binning_) * binning_.phi_bins), binning_.phi_bins - 1);
  return theta_bin * binning_.phi_bins + phi_bin;
}

void NdfHistogram::add_facet(const glm::dvec3& normal, double area) {
  if (!(normal.z > 0.0))
    throw std::invalid_argument("NdfHistogram: facet normal " + vector_text(normal) +
                                " does not face up (not a heightfield facet)");
  if (is_profile(binning_) && std::abs(normal.y) > 1e-9)
    throw std::invalid_argument("NdfHistogram: profile facet normal " + vector_text(normal) +
                                " is not in the x-z plane");
  const int bin = bin_of(normal);
  area_[bin] += area;
  projected_area_[bin] += area * normal.z;
  projected_area_total_ += area * normal.z;
}

std::vector<double> NdfHistogram::projected_fractions() const {
  std::vector<double> fractions(projected_area_.size(), 0.0);
  if (projected_area_total_ > 0.0)
    for (std::size_t i = 0; i < fractions.size(); ++i) fractions[i] = projected_area_[i] / projected_area_total_;
  return fractions;
}

double NdfHistogram::ndf_estimate(int bin) const {
  if (projected_area_total_ <= 0.0) return 0.0;
  return area_[bin] / (projected_area_total_ * measure(bin));
}

double NdfHistogram::mean_cos_theta(int bin) const {
  return area_[bin] > 0.0 ? projected_area_[bin] / area_[bin] : 0.0;
}

NdfHistogram measure_ndf(const TriMesh& mesh, const NdfHistogram::Binning& binning) {
  NdfHistogram histogram(binning);
  for (auto face : mesh.faces()) {
    const FacetGeometry facet = facet_geometry(mesh, face);
    if (facet.area > 0.0) histogram.add_facet(facet.normal, facet.area);
  }
  return histogram;
}

std::vector<double> expected_projected_fractions(const NdfHistogram& histogram,
                                                 const optics::MicrofacetDistribution& distribution) {
  const auto& binning = histogram.binning();
  std::vector<double> expected(histogram.bin_count() + 1, 0.0);
  if (is_profile(binning)) {
    // The projected fraction with slope in dp is P2(p) dp, p = −tan θx, dp = dθx / cos²θx.
    const auto density = [&](double theta_x) {
      const double c = std::cos(theta_x);
      return profile_slope_density(distribution, -std::tan(theta_x)) / (c * c);
    };
    for (int bin = 0; bin < histogram.bin_count(); ++bin) {
      const double lo = histogram.theta_lo(bin), hi = histogram.theta_hi(bin);
      expected[bin] = numerics::integrate_adaptive<double>(density, lo, hi, 1e-8);
      if (binning.fold_mirror) expected[bin] += numerics::integrate_adaptive<double>(density, -hi, -lo, 1e-8);
    }
    const double theta_max = binning.theta_max_rad;
    if (theta_max < kPi / 2)
      expected.back() = numerics::integrate_adaptive<double>(density, theta_max, kPi / 2, 1e-8) +
                        numerics::integrate_adaptive<double>(density, -kPi / 2, -theta_max, 1e-8);
    return expected;
  }
  // ∫∫ D(m) cos θ sin θ dθ dφ per cell by a tensor Gauss-Legendre rule (as pbrt's Chi2Test).
  const auto rule = numerics::gauss_legendre<double>(12);
  const auto cell_integral = [&](double theta_lo, double theta_hi, double phi_lo, double phi_hi) {
    double sum = 0.0;
    const double theta_half = (theta_hi - theta_lo) / 2, phi_half = (phi_hi - phi_lo) / 2;
    for (std::size_t i = 0; i < rule.nodes.size(); ++i) {
      const double theta = theta_lo + theta_half * (1 + rule.nodes[i]);
      for (std::size_t j = 0; j < rule.nodes.size(); ++j) {
        const double phi = phi_lo + phi_half * (1 + rule.nodes[j]);
        const glm::dvec3 m = direction_from_spherical(theta, phi);
        sum += rule.weights[i] * rule.weights[j] * distribution.D(m) * std::cos(theta) * std::sin(theta);
      }
    }
    return sum * theta_half * phi_half;
  };
  for (int bin = 0; bin < histogram.bin_count(); ++bin) {
    expected[bin] = cell_integral(histogram.theta_lo(bin), histogram.theta_hi(bin), histogram.phi_lo(bin),
                                  histogram.phi_hi(bin));
    if (binning.fold_mirror)
      expected[bin] += cell_integral(histogram.theta_lo(bin), histogram.theta_hi(bin), histogram.phi_lo(bin) + kPi,
                                     histogram.phi_hi(bin) + kPi);
  }
  if (binning.theta_max_rad < kPi / 2) {
    // The overflow cap, in φ panels fine enough for anisotropic D.
    const int panels = 16;
    for (int p = 0; p < panels; ++p)
      expected.back() +=
          cell_integral(binning.theta_max_rad, kPi / 2, 2 * kPi * p / panels, 2 * kPi * (p + 1) / panels);
  }
  return expected;
}

NdfComparison compare_ndf(const NdfHistogram& histogram, const optics::MicrofacetDistribution& distribution,
                          double independent_samples, double significance, double min_fraction_for_deviation) {
  const std::vector<double> measured = histogram.projected_fractions();
  const std::vector<double> expected = expected_projected_fractions(histogram, distribution);
  std::vector<double> observed_counts(measured.size()), expected_counts(expected.size());
  NdfComparison comparison;
  for (std::size_t i = 0; i < measured.size(); ++i) {
    observed_counts[i] = measured[i] * independent_samples;
    expected_counts[i] = expected[i] * independent_samples;
    if (static_cast<int>(i) < histogram.bin_count() && expected[i] >= min_fraction_for_deviation)
      comparison.max_relative_deviation =
          std::max(comparison.max_relative_deviation, std::abs(measured[i] - expected[i]) / expected[i]);
  }
  comparison.chi_square = numerics::chi_square_test(observed_counts, expected_counts, significance);
  return comparison;
}

double measure_rms_slope(const TriMesh& mesh) {
  double projected_area = 0.0, weighted_slope2 = 0.0;
  for (auto face : mesh.faces()) {
    const FacetGeometry facet = facet_geometry(mesh, face);
    if (facet.area == 0.0) continue;
    if (!(facet.normal.z > 0.0))
      throw std::invalid_argument("measure_rms_slope: face " + std::to_string(face.idx()) + " has normal " +
                                  vector_text(facet.normal) + " (not a heightfield)");
    const double p = -facet.normal.x / facet.normal.z, q = -facet.normal.y / facet.normal.z;
    const double projected = facet.area * facet.normal.z;
    projected_area += projected;
    weighted_slope2 += projected * (p * p + q * q);
  }
  if (projected_area <= 0.0) throw std::invalid_argument("measure_rms_slope: mesh has no area");
  return std::sqrt(weighted_slope2 / projected_area);
}

}  // namespace gonio::geometry
