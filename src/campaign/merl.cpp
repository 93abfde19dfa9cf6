#include "campaign/merl.h"

#include "campaign/checksum.h"
#include "core/conventions.h"
#include "io/files.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

namespace gonio::campaign::merl {
namespace {

// Rotation of v about the unit axis by angle (Rodrigues), as BRDFRead.cpp's rotate_vector.
glm::dvec3 rotate_vector(const glm::dvec3& v, const glm::dvec3& axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return v * c + axis * (glm::dot(axis, v) * (1.0 - c)) + glm::cross(axis, v) * s;
}

const glm::dvec3 kNormal{0.0, 0.0, 1.0};
const glm::dvec3 kBinormal{0.0, 1.0, 0.0};

// acos that tolerates rounding just outside [−1, 1] (the reference would return NaN there).
double safe_acos(double x) { return std::acos(std::clamp(x, -1.0, 1.0)); }

}  // namespace

HalfDiff half_diff_from_directions(const glm::dvec3& wi, const glm::dvec3& wo) {
  const glm::dvec3 in = glm::normalize(wi), out = glm::normalize(wo);
  const glm::dvec3 half = glm::normalize((in + out) / 2.0);
  HalfDiff angles;
  angles.theta_half = safe_acos(half.z);
  angles.phi_half = std::atan2(half.y, half.x);
  const glm::dvec3 diff = rotate_vector(rotate_vector(in, kNormal, -angles.phi_half), kBinormal, -angles.theta_half);
  angles.theta_diff = safe_acos(diff.z);
  angles.phi_diff = std::atan2(diff.y, diff.x);
  return angles;
}

std::pair<glm::dvec3, glm::dvec3> directions_from_half_diff(const HalfDiff& angles) {
  const glm::dvec3 diff = direction_from_spherical(angles.theta_diff, angles.phi_diff);
  const glm::dvec3 wi = rotate_vector(rotate_vector(diff, kBinormal, angles.theta_half), kNormal, angles.phi_half);
  const glm::dvec3 half = direction_from_spherical(angles.theta_half, angles.phi_half);
  return {wi, reflect_about(wi, half)};
}

int theta_half_index(double theta_half) {
  if (theta_half <= 0.0) return 0;
  const double theta_half_deg = theta_half / (kPi / 2.0) * kThetaHalfBins;
  const int index = int(std::sqrt(theta_half_deg * kThetaHalfBins));
  return std::clamp(index, 0, kThetaHalfBins - 1);
}

int theta_diff_index(double theta_diff) {
  const int index = int(theta_diff / (kPi * 0.5) * kThetaDiffBins);
  return std::clamp(index, 0, kThetaDiffBins - 1);
}

int phi_diff_index(double phi_diff) {
  if (phi_diff < 0.0) phi_diff += kPi;  // reciprocity: φd and φd + π are the same
  const int index = int(phi_diff / kPi * kPhiDiffBins);
  return std::clamp(index, 0, kPhiDiffBins - 1);
}

std::size_t cell_index(int theta_half_bin, int theta_diff_bin, int phi_diff_bin) {
  return std::size_t(phi_diff_bin) + std::size_t(theta_diff_bin) * kPhiDiffBins +
         std::size_t(theta_half_bin) * kPhiDiffBins * kThetaDiffBins;
}

HalfDiff cell_centre(std::size_t cell) {
  const int phi_diff_bin = int(cell % kPhiDiffBins);
  const int theta_diff_bin = int((cell / kPhiDiffBins) % kThetaDiffBins);
  const int theta_half_bin = int(cell / (std::size_t(kPhiDiffBins) * kThetaDiffBins));
  const double u = (theta_half_bin + 0.5) / kThetaHalfBins;  // sqrt(θh / (π/2)) at the bin middle
  HalfDiff angles;
  angles.theta_half = u * u * (kPi / 2.0);
  angles.theta_diff = (theta_diff_bin + 0.5) / kThetaDiffBins * (kPi / 2.0);
  angles.phi_diff = (phi_diff_bin + 0.5) / kPhiDiffBins * kPi;
  return angles;
}

MerlTable::MerlTable() : values_(3 * kCellCount, kUnmeasured) {}

void MerlTable::set_brdf(std::size_t cell, const Rgb& brdf) {
  const bool valid = std::all_of(brdf.begin(), brdf.end(), [](double v) { return std::isfinite(v) && v >= 0.0; });
  for (int c = 0; c < 3; ++c)
    values_[std::size_t(c) * kCellCount + cell] =
        valid ? brdf[std::size_t(c)] / kChannelScale[std::size_t(c)] : kUnmeasured;
}

std::size_t MerlTable::measured_count() const {
  std::size_t count = 0;
  for (std::size_t cell = 0; cell < kCellCount; ++cell) count += measured(cell) ? 1 : 0;
  return count;
}

MerlTable MerlTable::from_samples(const std::vector<Sample>& samples) {
  std::vector<Rgb> sum(kCellCount, Rgb{0.0, 0.0, 0.0});
  std::vector<std::uint32_t> count(kCellCount, 0);
  for (const Sample& sample : samples) {
    const HalfDiff a = half_diff_from_directions(sample.wi, sample.wo);
    const std::size_t cell =
        cell_index(theta_half_index(a.theta_half), theta_diff_index(a.theta_diff), phi_diff_index(a.phi_diff));
    for (int c = 0; c < 3; ++c) sum[cell][std::size_t(c)] += sample.brdf[std::size_t(c)];
    ++count[cell];
  }
  MerlTable table;
  for (std::size_t cell = 0; cell < kCellCount; ++cell)
    if (count[cell] > 0)
      table.set_brdf(cell, {sum[cell][0] / count[cell], sum[cell][1] / count[cell], sum[cell][2] / count[cell]});
  return table;
}

MerlTable MerlTable::from_function(const BrdfFunction& brdf) {
  MerlTable table;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, kCellCount), [&](const tbb::blocked_range<std::size_t>& cells) {
    for (std::size_t cell = cells.begin(); cell != cells.end(); ++cell) {
      const auto [wi, wo] = directions_from_half_diff(cell_centre(cell));
      if (const std::optional<Rgb> value = brdf(wi, wo)) table.set_brdf(cell, *value);
    }
  });
  return table;
}

void MerlTable::write(const std::filesystem::path& file) const {
  static_assert(sizeof(double) == 8 && sizeof(std::int32_t) == 4);
  std::string bytes(std::size_t(kFileBytes), '\0');
  const std::int32_t dims[3] = {kThetaHalfBins, kThetaDiffBins, kPhiDiffBins};  // little-endian hosts, as MERL's
  std::memcpy(bytes.data(), dims, sizeof dims);
  std::memcpy(bytes.data() + sizeof dims, values_.data(), values_.size() * sizeof(double));
  io::write_file_atomically(file, bytes);
}

MerlTable MerlTable::read(const std::filesystem::path& file) {
  const std::string bytes = read_file_bytes(file);
  if (bytes.size() != kFileBytes)
    throw std::runtime_error(fmt::format("{}: {} bytes, a MERL table has {} (12 + 3 x 1458000 x 8)", file.string(),
                                         bytes.size(), kFileBytes));
  std::int32_t dims[3];
  std::memcpy(dims, bytes.data(), sizeof dims);
  if (std::int64_t(dims[0]) * dims[1] * dims[2] != std::int64_t(kCellCount))
    throw std::runtime_error(fmt::format("{}: dimensions {} x {} x {} do not match 90 x 90 x 180", file.string(),
                                         dims[0], dims[1], dims[2]));
  MerlTable table;
  std::memcpy(table.values_.data(), bytes.data() + sizeof dims, table.values_.size() * sizeof(double));
  return table;
}

Rgb MerlTable::lookup(double theta_in, double phi_in, double theta_out, double phi_out) const {
  const HalfDiff a = half_diff_from_directions(direction_from_spherical(theta_in, phi_in),
                                               direction_from_spherical(theta_out, phi_out));
  // φh is ignored: isotropic BRDFs.
  const std::size_t cell =
      cell_index(theta_half_index(a.theta_half), theta_diff_index(a.theta_diff), phi_diff_index(a.phi_diff));
  return {stored(0, cell) * kChannelScale[0], stored(1, cell) * kChannelScale[1], stored(2, cell) * kChannelScale[2]};
}

TabulatedIsotropicBrdf::TabulatedIsotropicBrdf(std::vector<double> theta_i_nodes_deg, int theta_o_bins, int phi_o_bins)
    : theta_i_nodes_deg_(std::move(theta_i_nodes_deg)), theta_o_bins_(theta_o_bins), phi_o_bins_(phi_o_bins) {
  if (theta_i_nodes_deg_.empty() || theta_o_bins_ <= 0 || phi_o_bins_ <= 0)
    throw std::invalid_argument(fmt::format("TabulatedIsotropicBrdf: need θi nodes and positive bin counts (got {} "
                                            "nodes, {} x {} bins)",
                                            theta_i_nodes_deg_.size(), theta_o_bins_, phi_o_bins_));
  if (!std::is_sorted(theta_i_nodes_deg_.begin(), theta_i_nodes_deg_.end()) ||
      std::adjacent_find(theta_i_nodes_deg_.begin(), theta_i_nodes_deg_.end()) != theta_i_nodes_deg_.end())
    throw std::invalid_argument("TabulatedIsotropicBrdf: θi nodes must be strictly ascending");
  values_.assign(theta_i_nodes_deg_.size() * std::size_t(theta_o_bins_) * std::size_t(phi_o_bins_), std::nan(""));
}

double& TabulatedIsotropicBrdf::at(std::size_t node, int theta_o_bin, int phi_o_bin) {
  return values_[(node * std::size_t(theta_o_bins_) + std::size_t(theta_o_bin)) * std::size_t(phi_o_bins_) +
                 std::size_t(phi_o_bin)];
}

double TabulatedIsotropicBrdf::at(std::size_t node, int theta_o_bin, int phi_o_bin) const {
  return const_cast<TabulatedIsotropicBrdf*>(this)->at(node, theta_o_bin, phi_o_bin);
}

double TabulatedIsotropicBrdf::operator()(const glm::dvec3& wi, const glm::dvec3& wo) const {
  return evaluate(stencil(wi, wo));
}

TabulatedIsotropicBrdf::Stencil TabulatedIsotropicBrdf::stencil(const glm::dvec3& wi, const glm::dvec3& wo) const {
  const double theta_i = degrees_from_radians(theta_of(wi));
  const double theta_o = std::clamp(degrees_from_radians(theta_of(wo)), 0.0, 90.0);
  double phi_o = degrees_from_radians(phi_of(wo) - (theta_i > 0.0 ? phi_of(wi) : 0.0));  // light at φi = 0
  phi_o = std::fmod(phi_o + 720.0, 360.0);

  // Linear weights between neighbours, clamped at the ends.
  auto clamp_bracket = [](double x, int count) {  // x in index units of bin centres (0 … count − 1)
    if (x <= 0.0) return Bracket{0, 0, 0.0};
    if (x >= count - 1) return Bracket{count - 1, count - 1, 0.0};
    const int lo = int(std::floor(x));
    return Bracket{lo, lo + 1, x - lo};
  };
  Stencil stencil;
  const auto& nodes = theta_i_nodes_deg_;
  if (theta_i >= nodes.back()) {
    stencil.node = {int(nodes.size()) - 1, int(nodes.size()) - 1, 0.0};
  } else if (theta_i > nodes.front()) {
    const int hi = int(std::upper_bound(nodes.begin(), nodes.end(), theta_i) - nodes.begin());
    stencil.node = {hi - 1, hi,
                    (theta_i - nodes[std::size_t(hi - 1)]) / (nodes[std::size_t(hi)] - nodes[std::size_t(hi - 1)])};
  }
  stencil.theta_bin = clamp_bracket(theta_o / (90.0 / theta_o_bins_) - 0.5, theta_o_bins_);
  const double phi_x = phi_o / (360.0 / phi_o_bins_) - 0.5;  // periodic
  const int phi_lo = int(std::floor(phi_x));
  stencil.phi_bin = {(phi_lo % phi_o_bins_ + phi_o_bins_) % phi_o_bins_,
                     ((phi_lo + 1) % phi_o_bins_ + phi_o_bins_) % phi_o_bins_, phi_x - phi_lo};
  return stencil;
}

double TabulatedIsotropicBrdf::evaluate(const Stencil& stencil) const {
  const auto& [node, theta_bin, phi_bin] = stencil;
  double sum = 0.0, weight_sum = 0.0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c) {
        const double weight = (a ? node.t : 1.0 - node.t) * (b ? theta_bin.t : 1.0 - theta_bin.t) *
                              (c ? phi_bin.t : 1.0 - phi_bin.t);
        if (weight == 0.0) continue;
        const double value = at(std::size_t(a ? node.hi : node.lo), b ? theta_bin.hi : theta_bin.lo,
                                c ? phi_bin.hi : phi_bin.lo);
        if (!std::isfinite(value)) continue;
        sum += weight * value;
        weight_sum += weight;
      }
  return weight_sum > 0.0 ? sum / weight_sum : std::nan("");
}

MerlTable merl_from_tallies(const TabulatedIsotropicBrdf& red, const TabulatedIsotropicBrdf& green,
                            const TabulatedIsotropicBrdf& blue) {
  // The channels of a scan share one grid: one stencil serves all three.
  const bool one_grid = red.same_grid(green) && red.same_grid(blue);
  return MerlTable::from_function([&](const glm::dvec3& wi, const glm::dvec3& wo) -> std::optional<Rgb> {
    const TabulatedIsotropicBrdf::Stencil stencil = red.stencil(wi, wo);
    const Rgb value = {red.evaluate(stencil), green.evaluate(one_grid ? stencil : green.stencil(wi, wo)),
                       blue.evaluate(one_grid ? stencil : blue.stencil(wi, wo))};
    if (!std::all_of(value.begin(), value.end(), [](double v) { return std::isfinite(v); })) return std::nullopt;
    return value;
  });
}

}  // namespace gonio::campaign::merl
