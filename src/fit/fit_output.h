#pragma once
// What `gonio fit` and `gonio report` show of a fit: JSON, a Markdown ranking table, and PNG
// plots (in-plane curves per θi with the data's error bars and the best models, log y; residual
// maps r = e/s over (φr − φi, θr) per θi for the best models), all written through src/io.
#include "fit/fit.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace gonio::fit {

// One model: {"name", "family", "wavelength_nm", "parameters": {…}, "parameter_stderr": {…: null
// when none}, "fixed_parameters": […], "rms_error", "max_error", "rms_relative_error",
// "max_relative_error", "reduced_chi2", "chi2", "points", "free_parameters", "albedo": [{"theta_i_deg",
// "albedo"}], "reciprocal", "energy_bounded", "isotropic", "starts", "starts_at_best", "seconds"}.
nlohmann::json model_fit_json(const ModelFit& fit);

// {"models": [...]}: every wavelength's fits, best first within a wavelength, wavelengths ascending.
nlohmann::json models_json(const FitReport& report);

// fit.json: the models plus the source, quantity, metric, row counts, notes and per-wavelength times.
nlohmann::json report_json(const FitReport& report);

// The ranking table(s) in Markdown, one per wavelength, best first; `image_links` (relative paths)
// are embedded after the tables. `heading` is the Markdown heading prefix ("##").
std::string fit_markdown(const FitReport& report, const std::vector<std::string>& image_links,
                         const std::string& heading = "##");

struct FitPlots {
  std::vector<std::filesystem::path> pngs;  // that gnuplot wrote
  std::vector<std::string> warnings;
};

// PNGs (with .dat and .gp beside them) into `directory`, for the best `best_models` fits.
FitPlots write_fit_plots(const std::filesystem::path& directory, const FitReport& report,
                         const MeasurementTable& table, std::size_t best_models = 3);

// fit.md, fit.json and plots/ in `directory` (created); returns the plots.
FitPlots write_fit_outputs(const std::filesystem::path& directory, const FitReport& report,
                           const MeasurementTable& table);

}  // namespace gonio::fit
