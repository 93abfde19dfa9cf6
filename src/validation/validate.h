#pragma once
// The validation set for one sample: simulated readings against the analytic truths
// of validation/truths.h, with z-scores and a pass/fail verdict per check (its criterion stated).
//
//   vcavity   single-bounce BRDF vs F(ωi·h) D G_vcavity / (4 cos θi cos θo), in and out of the plane
//             of incidence at several θi; the 1981 π-form (factor 4) rejected; the multiple-bounce
//             part reported (the energy Cook-Torrance leaves out); the extracted
//             G = f1 / (F D / (4 cos θi cos θo)) vs G_vcavity; the highlight follows F at the
//             microfacet angle ωi·h, not at θi (shown with glass, η = 1.5, whatever the sample)
//   gaussian  extracted G vs Smith (height-correlated) and vs the Cook-Torrance V-cavity G, with D
//             the Beckmann NDF of α = the field's RMS slope (geometry/gaussian_heightfield.h)
//   flat      specular reflectance against θi vs the exact Fresnel curve
// Each reading's analytic side is averaged over the detector cone (truths.h detector_average).
#include "measurement/measurement.h"
#include "validation/truths.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace gonio::validation {

struct ValidationSettings {
  FacetIndex eta;           // none: perfect mirrors (F = 1)
  std::string index_label;  // e.g. "Au at 550 nm"
  std::uint64_t rays = 400000;  // per light position
  std::uint64_t seed = 1;
  int threads = 0;
  double aperture_half_angle_deg = 2.0;
  // Test hook: the analytic side is multiplied by (1 + inject_error), to show the checks can fail.
  double inject_error = 0.0;
};

// One detector reading against its analytic value.
struct Comparison {
  double theta_i_deg = 0.0, theta_r_deg = 0.0, phi_r_deg = 0.0;
  bool in_plane = false;
  double signed_theta_r_deg = 0.0;  // in plane: < 0 on the specular side (φr = 180°)
  measurement::Estimate simulated;  // single-bounce BRDF (flat: the specular reflectance)
  measurement::Estimate multiple;   // multiple-bounce BRDF
  double analytic = 0.0;
  double z = 0.0;                   // (simulated − analytic) / σ
  bool scored = false;              // enough detector hits for a z-score (see validate.cpp)
  // Extracted G = simulated / detector-averaged F D/(4 cos cos), and the models' G (same average).
  measurement::Estimate extracted_G;
  double model_G = 0.0;      // G_vcavity (vcavity) or Smith height-correlated (gaussian)
  double vcavity_G = 0.0;    // Cook-Torrance's G (gaussian: for comparison)
  double alternative = 0.0;  // fresnel-angle points: the F(θi) model's value
};

struct Check {
  std::string name;
  std::string criterion;
  std::string result;
  bool passed = false;
};

struct LightEnergy {
  double theta_i_deg = 0.0;
  double single_bounce = 0.0, multiple_bounce = 0.0;  // escaped energy fractions
};

struct ValidationReport {
  std::string sample_spec;
  std::string sample_kind;  // "vcavity" | "gaussian" | "flat"
  std::string distribution_label;
  ValidationSettings settings;
  std::string fresnel_angle_index_label;  // the index of the F(ωi·h)-vs-F(θi) check
  std::vector<Comparison> brdf;
  std::vector<Comparison> fresnel_angle;
  std::vector<LightEnergy> energy;
  double cook_torrance_1981_factor = 0.0;
  std::vector<Check> checks;
  std::uint64_t rays = 0;
  double seconds = 0.0;
  bool passed() const;
};

// Runs the set that applies to `sample_spec` (vcavity:, gaussian:, flat); std::invalid_argument
// for other samples or bad settings.
ValidationReport run_validation(const std::string& sample_spec, const ValidationSettings& settings);

// DIR/validation.md (self-contained: settings, tables, checks with criteria) and the PNG plots
// (with their .dat/.gp beside them). Returns the files written and gnuplot warnings (if any).
struct WrittenFiles {
  std::vector<std::filesystem::path> files;
  std::vector<std::string> warnings;
};
WrittenFiles write_validation_report(const ValidationReport& report, const std::filesystem::path& directory);

// Renders DIRECTORY/STEM.png from STEM.dat (`data`) and the gnuplot `commands`; the PNG goes into
// `written.files`, or gnuplot's warning into `written.warnings`.
void add_plot(const std::filesystem::path& directory, const std::string& stem, const std::string& data,
              const std::string& commands, WrittenFiles& written);

nlohmann::json validation_json(const ValidationReport& report);

}  // namespace gonio::validation
