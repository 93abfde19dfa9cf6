#pragma once
// The hemisphere plot every BRDF paper draws: a polar map of the detector hemisphere, θr as the
// radius (0° at the centre, 90° at the rim) and φr as the angle, each measured cell an annular
// sector coloured by its BRDF on a log scale. Cells where nothing was detected (a zero reading)
// have their own colour, named in the key; cells not measured stay blank. The light direction and
// the specular direction are marked and labelled.
#include "io/gnuplot.h"

#include <filesystem>
#include <string>
#include <vector>

namespace gonio::campaign {

// Cells on a θ-φ grid: centres theta_deg × phi_deg, each ± a half step (a cell reaching below
// θ = 0 is cut there, so the cells of the normal fill a disc).
struct HemisphereMap {
  std::vector<double> theta_deg, phi_deg;
  // theta_deg.size() × phi_deg.size(), row-major; NaN: not measured, 0: nothing detected.
  std::vector<double> brdf_per_sr;
  double theta_half_step_deg = 0, phi_half_step_deg = 0;
};

// The direction a marker stands for, on the plot at x = θ cos φ, y = θ sin φ (degrees).
struct HemisphereMarker {
  double theta_deg = 0, phi_deg = 0;
  double x() const;
  double y() const;
};

inline constexpr const char* kNothingDetectedColour = "#b8b8b8";  // no colour of the BRDF palette is grey

// The plot job: STEM.dat (the cells with a BRDF) and STEM_nothing_detected.dat, one polygon per
// cell, each after a comment line `# cell theta_r_deg phi_r_deg brdf_per_sr`; STEM.gp draws them.
// The light marker is at (θi, φi), the specular one at (θi, φi + 180°).
io::PlotJob hemisphere_plot(const std::filesystem::path& directory, const std::string& stem, const std::string& title,
                            const HemisphereMap& map, const HemisphereMarker& light);

}  // namespace gonio::campaign
