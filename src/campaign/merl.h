#pragma once
// MERL BRDF database `.binary` tables (Matusik, Pfister, Brand & McMillan 2003, "A Data-Driven
// Reflectance Model"), the format Disney's BRDF Explorer, pbrt and Mitsuba read:
//   three int32 (90, 90, 180), then 3 × 1,458,000 float64, channel-planar (all R, then G, then B);
//   cell index φd + θd·180 + θh·180·90 with θh bin int(sqrt(θh/(π/2))·90), θd bin int(θd/(π/2)·90),
//   φd bin int(φd/π·180) (φd in [0, π): φd and φd + π are the same cell by reciprocity);
//   stored value = BRDF / scale, scales 1/1500, 1.15/1500, 1.66/1500 for R, G, B (the reader
//   multiplies); negative (−1) marks an unmeasured cell. Isotropic BRDFs only (φh is dropped).
// Half/difference angles after Rusinkiewicz 1998, "A New Change of Variables for Efficient BRDF
// Representation". Angles in radians; directions point away from the surface (core/conventions.h).
#include <glm/glm.hpp>

#include <array>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <utility>
#include <vector>

namespace gonio::campaign::merl {

constexpr int kThetaHalfBins = 90;
constexpr int kThetaDiffBins = 90;
constexpr int kPhiDiffBins = 180;
constexpr std::size_t kCellCount = std::size_t(kThetaHalfBins) * kThetaDiffBins * kPhiDiffBins;  // 1,458,000
constexpr std::array<double, 3> kChannelScale{1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0};
constexpr double kUnmeasured = -1.0;
constexpr std::uintmax_t kFileBytes = 12 + 3 * kCellCount * sizeof(double);

using Rgb = std::array<double, 3>;

struct HalfDiff {
  double theta_half = 0, phi_half = 0, theta_diff = 0, phi_diff = 0;  // φd in (−π, π]
};

// (ωi, ωo) → half/difference angles, computed as MERL's BRDFRead.cpp does (h = normalize(ωi + ωo);
// the difference vector is ωi rotated by −φh about z, then by −θh about y).
HalfDiff half_diff_from_directions(const glm::dvec3& wi, const glm::dvec3& wo);
// The inverse: ωi = Rz(φh) Ry(θh) d(θd, φd), ωo its mirror about h.
std::pair<glm::dvec3, glm::dvec3> directions_from_half_diff(const HalfDiff& angles);

// The reference reader's bin functions (BRDFRead.cpp), clamped to the table.
int theta_half_index(double theta_half);
int theta_diff_index(double theta_diff);
int phi_diff_index(double phi_diff);
std::size_t cell_index(int theta_half_bin, int theta_diff_bin, int phi_diff_bin);
// Centre of a cell (φh = 0): the middle of its bins in the index variables (so θh is the square of
// the middle of the sqrt-mapped bin).
HalfDiff cell_centre(std::size_t cell);

class MerlTable {
 public:
  MerlTable();  // every cell unmeasured

  // BRDF in 1/sr; stored divided by the channel scale. Negative or non-finite: unmeasured.
  void set_brdf(std::size_t cell, const Rgb& brdf);
  // The file's number for a channel (BRDF / scale, or −1).
  double stored(int channel, std::size_t cell) const { return values_[std::size_t(channel) * kCellCount + cell]; }
  bool measured(std::size_t cell) const { return stored(0, cell) >= 0.0; }
  std::size_t measured_count() const;

  // The mean of the samples falling in each cell; cells without samples stay unmeasured.
  struct Sample {
    glm::dvec3 wi, wo;
    Rgb brdf;
  };
  static MerlTable from_samples(const std::vector<Sample>& samples);
  // `brdf(ωi, ωo)` at every cell centre (directions as directions_from_half_diff(cell_centre)
  // gives them: one may lie below the horizon near grazing cells, and the callback decides what to
  // return there); nullopt marks the cell unmeasured. This is how the `merl` preset fills the table
  // densely, from a TabulatedIsotropicBrdf per channel. Cells are filled in parallel: `brdf` is
  // called from several threads at once (each cell's value depends on that cell alone).
  using BrdfFunction = std::function<std::optional<Rgb>(const glm::dvec3& wi, const glm::dvec3& wo)>;
  static MerlTable from_function(const BrdfFunction& brdf);

  void write(const std::filesystem::path& file) const;  // atomically
  // Reads a table; throws std::runtime_error naming the file if the size or dimensions are wrong.
  static MerlTable read(const std::filesystem::path& file);

  // The reference reader's lookup_brdf_val (BRDFRead.cpp), spherical angles in radians: the cell of
  // (θi, φi, θo, φo) times the channel scales (so an unmeasured cell reads negative).
  Rgb lookup(double theta_in, double phi_in, double theta_out, double phi_out) const;

 private:
  std::vector<double> values_;  // 3 × kCellCount, channel-planar
};

// An isotropic BRDF tabulated from hemispherical tallies over a θi sweep (the `merl` preset): for
// each θi node (light at φi = 0), the BRDF (1/sr) averaged over detector bins uniform in θo on
// [0°, 90°] and in φo on [0°, 360°). Evaluation rotates (ωi, ωo) so φi = 0 (isotropy) and
// interpolates linearly in θi between nodes and in θo, φo between bin centres (φ periodic); θ
// beyond the first or last node or bin centre takes the edge value, so grazing cells are filled
// from the nearest tally. NaN entries (empty bins) are left out of the interpolation.
class TabulatedIsotropicBrdf {
 public:
  TabulatedIsotropicBrdf(std::vector<double> theta_i_nodes_deg, int theta_o_bins, int phi_o_bins);

  double& at(std::size_t theta_i_node, int theta_o_bin, int phi_o_bin);
  double at(std::size_t theta_i_node, int theta_o_bin, int phi_o_bin) const;
  const std::vector<double>& theta_i_nodes_deg() const { return theta_i_nodes_deg_; }
  int theta_o_bins() const { return theta_o_bins_; }
  int phi_o_bins() const { return phi_o_bins_; }

  // Interpolated BRDF, or NaN where no tally contributes: evaluate(stencil(wi, wo)).
  double operator()(const glm::dvec3& wi, const glm::dvec3& wo) const;

  // Where (ωi, ωo) falls in the table: the neighbours in θi, θo and φo and the weight of the upper
  // one of each. It depends on the grid only, so tables of one grid (the channels of a scan) share it.
  struct Bracket {
    int lo = 0, hi = 0;
    double t = 0.0;
  };
  struct Stencil {
    Bracket node, theta_bin, phi_bin;
  };
  Stencil stencil(const glm::dvec3& wi, const glm::dvec3& wo) const;
  double evaluate(const Stencil& stencil) const;
  bool same_grid(const TabulatedIsotropicBrdf& other) const {
    return theta_i_nodes_deg_ == other.theta_i_nodes_deg_ && theta_o_bins_ == other.theta_o_bins_ &&
           phi_o_bins_ == other.phi_o_bins_;
  }

 private:
  std::vector<double> theta_i_nodes_deg_;  // ascending
  int theta_o_bins_, phi_o_bins_;
  std::vector<double> values_;  // [node][θo bin][φo bin]
};

// The MERL table of three channels (R, G, B); channels may be the same object for a grey sample.
MerlTable merl_from_tallies(const TabulatedIsotropicBrdf& red, const TabulatedIsotropicBrdf& green,
                            const TabulatedIsotropicBrdf& blue);

}  // namespace gonio::campaign::merl
