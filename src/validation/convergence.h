#pragma once
// Error against run time: reference cases with closed-form truth measured at growing
// ray budgets by plain Monte Carlo and by Owen-scrambled Sobol (and, for the V-cavity, Sobol entry
// points with random cavities, to show what the quasi-random cavity draws add).
//
//   flat-conductor  flat gold (Au, 550 nm) under a divergent beam (δ = 2°), detector β = 1.5° at
//                   the specular direction: Φ_det/Φ_inc = (Ω_β/Ω_δ) · mean of R over the β-cone of
//                   incidence (exact Fresnel; the mirror maps that cone onto the detector's)
//   vcavity         V-cavity Beckmann α = 0.3, gold, θi = 30°, in-plane detectors (β = 2°) over the
//                   lobe: single-bounce BRDF = detector-averaged F D G_vcavity / (4 cos θi cos θo)
//   mirror-grating  symmetric V-groove grating (facet angle 30°), gold, θi = 10° and 40°: a detector
//                   (β = 0.5°) at every exit direction reads the closed-form exit energy
//                   (validation/truths.h mirror_grating_exits)
// Per row: rays, wall seconds of the traces, RMS and max relative error over the readings, mean z
// and mean z² (z = error / the estimator's own standard error).
#include "validation/validate.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace gonio::validation {

std::vector<std::string> convergence_case_names();  // flat-conductor, vcavity, mirror-grating
std::vector<std::uint64_t> default_budgets(const std::string& case_name);

struct ConvergenceSettings {
  std::vector<std::uint64_t> budgets;  // rays per light position; empty: default_budgets
  std::uint64_t seed = 1;
  int threads = 0;
};

struct ConvergenceRow {
  std::string estimator;  // "random", "sobol", "sobol-entry"
  std::uint64_t rays = 0;
  double seconds = 0.0;
  double rms_relative_error = 0.0, max_relative_error = 0.0;
  double mean_z = 0.0, mean_z2 = 0.0;
  int readings = 0;
};

struct ConvergenceReport {
  std::string case_name, description, sample_spec;
  std::vector<std::string> estimators;
  std::vector<ConvergenceRow> rows;
  // Wall time to 1 % RMS relative error per estimator, from a least-squares fit of
  // log(error) against log(seconds) over its rows (NaN if the rows do not decrease).
  std::map<std::string, double> seconds_to_one_percent;
  std::map<std::string, double> fitted_slope;  // d log(error) / d log(seconds); −½ for plain MC
  double load_average = 0.0;                   // 1-minute load of the machine when it ran
  int threads = 0;
};

// std::invalid_argument for an unknown case (listing the names) or an empty budget.
ConvergenceReport run_convergence(const std::string& case_name, const ConvergenceSettings& settings);

// DIR/convergence-NAME.md and DIR/convergence-NAME.png (with .dat/.gp).
WrittenFiles write_convergence_report(const ConvergenceReport& report, const std::filesystem::path& directory);

nlohmann::json convergence_json(const ConvergenceReport& report);

}  // namespace gonio::validation
