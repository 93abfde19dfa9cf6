// gonio fit: fits the analytic models to a campaign's results.csv (metric, solver and
// uncertainties: src/fit/fit.h) and ranks them, best first.
#include "cli/command.h"
#include "cli/option_ranges.h"
#include "fit/fit.h"
#include "fit/fit_output.h"
#include "fit/measurement_table.h"

#include <fmt/format.h>

#include <charconv>
#include <iostream>

namespace gonio::cli {
namespace {

struct FitCommandOptions {
  std::string results;
  std::string models;
  std::string quantity = "brdf";
  std::vector<std::string> fixed;
  std::string material;
  std::string out;
  int starts = 8;
  double sigma_floor = 1e-3;
  bool json = false;
};

// "name=value" pairs (repeatable option, each may also be comma-separated).
std::map<std::string, double> parse_fixed(const std::vector<std::string>& items) {
  std::map<std::string, double> fixed;
  for (const std::string& group : items) {
    std::size_t begin = 0;
    while (begin <= group.size()) {
      const std::size_t end = std::min(group.find(',', begin), group.size());
      const std::string item = group.substr(begin, end - begin);
      begin = end + 1;
      if (item.empty()) continue;
      const std::size_t equals = item.find('=');
      double value = 0;
      const char* first = item.data() + (equals == std::string::npos ? 0 : equals + 1);
      const char* last = item.data() + item.size();
      const auto [ptr, error] = std::from_chars(first, last, value);
      if (equals == std::string::npos || equals == 0 || error != std::errc() || ptr != last || first == last)
        throw UsageError("--fix '" + item + "': expected name=value, e.g. --fix kd=0");
      fixed[item.substr(0, equals)] = value;
    }
  }
  return fixed;
}

// The fit with bad input (unknown model, fixed value out of bounds, material) as a UsageError.
fit::FitReport run_fit_command(const fit::MeasurementTable& table, const std::string& models,
                               const fit::FitOptions& options) {
  try {
    return fit::fit_table(table, models, options);
  } catch (const std::invalid_argument& error) {
    throw UsageError(error.what());
  } catch (const std::out_of_range& error) {
    throw UsageError(error.what());
  }
}

CommandRegistration registration{
    "fit", "Fit the analytic BRDF models to a results.csv and rank them (metric: Ngan et al. 2005 log-cosine)",
    [](CLI::App& sub) -> Action {
      auto options = std::make_shared<FitCommandOptions>();
      sub.add_option("RESULTS", options->results, "results.csv of a campaign")->required();
      sub.add_option("--models", options->models,
                     "Comma-separated families or labels (default: every variant; `gonio model --list`)");
      sub.add_option("--quantity", options->quantity,
                     "Column to fit: brdf | single_bounce_brdf | multiple_bounce_brdf | cosine_corrected_brdf");
      sub.add_option("--fix", options->fixed, "Hold a parameter: name=value (repeatable, e.g. --fix kd=0)");
      sub.add_option("--material", options->material,
                     "Known material (Au, Ag, Cu, Al or none = F 1): holds eta, kappa at the data's wavelength");
      sub.add_option("--starts", options->starts, "Starts per model: defaults + Halton points (default 8)")
          ->check(integer_in(1, kMaxFitStarts));
      sub.add_option("--sigma-floor", options->sigma_floor, "Floor of the log-space uncertainty s (default 1e-3)")
          ->check(number_in({0.0, 10.0, true, false}));
      sub.add_option("--out", options->out, "Write fit.md, fit.json and plots/ here");
      sub.add_flag("--json", options->json, "Print {\"models\": [...]} best first");
      sub.footer(
          "Metric: e = ln(1 + f_data cos θr) − ln(1 + f_model cos θr), weighted by the measurement uncertainty "
          "carried into that space (floor --sigma-floor). A multi-wavelength file is fitted per wavelength. "
          "Anisotropic models are fitted only when the data has out-of-plane points or several plane azimuths.");
      return [options] {
        fit::MeasurementTable table;
        try {
          table = fit::read_results_csv(options->results, options->quantity);
        } catch (const std::exception& error) {
          throw UsageError(error.what());
        }
        fit::FitOptions fit_options;
        fit_options.fixed = parse_fixed(options->fixed);
        fit_options.material = options->material;
        fit_options.starts = options->starts;
        fit_options.log_sigma_floor = options->sigma_floor;
        const fit::FitReport report = run_fit_command(table, options->models, fit_options);
        fit::FitPlots plots;
        if (!options->out.empty()) plots = fit::write_fit_outputs(options->out, report, table);
        if (options->json) {
          print_json(fit::models_json(report));
          return 0;
        }
        for (const auto& note : report.notes) std::cout << "note: " << note << "\n";
        for (const auto& wavelength : report.wavelengths) {
          std::cout << fmt::format("{} at {} nm: {} points ({} skipped, {} failed rows), {:.2f} s\n", report.quantity,
                                   wavelength.wavelength_nm, wavelength.points, report.skipped_rows,
                                   report.failed_rows, wavelength.seconds);
          int rank = 0;
          for (const auto& fit : wavelength.fits) {
            std::string parameters;
            for (const auto& p : fit.parameters)
              parameters += fmt::format(" {}={:.4g}{}", p.name, p.value,
                                        p.fixed ? "(held)"
                                        : std::isfinite(p.standard_error) ? fmt::format("±{:.2g}", p.standard_error)
                                        : p.at_bound                      ? std::string("(at bound)")
                                                                          : std::string("(unconstrained)"));
            std::cout << fmt::format("{:3d}. {:<56} chi2_red {:10.4g}  rms {:8.3g}  max {:8.3g} |{}\n", ++rank,
                                     fit.label, fit.reduced_chi2, fit.rms_error, fit.max_error, parameters);
          }
        }
        if (!options->out.empty()) {
          std::cout << "wrote " << (std::filesystem::path(options->out) / "fit.md").string() << ", fit.json and "
                    << plots.pngs.size() << " plots\n";
          for (const auto& warning : plots.warnings) std::cerr << "warning: " << warning << "\n";
        }
        return 0;
      };
    }};

}  // namespace
}  // namespace gonio::cli
