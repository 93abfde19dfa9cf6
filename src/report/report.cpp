#include "report/report.h"

#include "fit/fit.h"
#include "fit/measurement_table.h"
#include "io/files.h"
#include "report/child_section.h"
#include "report/fit_sections.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <ctime>
#include <fstream>

namespace gonio::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The start document of run.jsonl (its first line, ["start", {...}]).
json read_start_document(const fs::path& run_record) {
  std::ifstream in(run_record);
  if (!in) throw ReportInputError(run_record.string() + ": cannot open (is this a campaign output directory?)");
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    json document;
    try {
      document = json::parse(line);
    } catch (const json::exception& error) {
      throw ReportInputError(fmt::format("{}:{}: not JSON: {}", run_record.string(), number, error.what()));
    }
    if (document.is_array() && document.size() == 2 && document[0] == "start") return document[1];
  }
  throw ReportInputError(run_record.string() + ": no start document");
}

std::string value_text(const json& value) {
  if (value.is_string()) return value.get<std::string>();
  if (value.is_null()) return "—";
  return value.dump();
}

std::string utc_time(double unix_seconds) {
  const std::time_t t = static_cast<std::time_t>(unix_seconds);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return text;
}

// What the report needs to know of the run, from its start document.
struct RunFacts {
  json start, sample, campaign;
  std::string spec, material;
};

RunFacts run_facts(const fs::path& run_directory) {
  RunFacts run;
  run.start = read_start_document(run_directory / "run.jsonl");
  run.sample = run.start.value("sample", json::object());
  run.campaign = run.start.value("campaign", json::object());
  run.spec = run.sample.value("spec", "");
  run.material = run.sample.value("material", "");
  return run;
}

std::string title_section(const RunFacts& run, const fs::path& run_directory) {
  std::string md = fmt::format("# Validation report — campaign `{}`\n\n", run.campaign.value("name", "?"));
  md += fmt::format("Run `{}`, started {}, gonio {}. Run directory: `{}`.\n\n", run.start.value("uid", "?"),
                    run.start.contains("time") ? utc_time(run.start["time"].get<double>()) : "?",
                    run.start.value("software", json::object()).value("gonio", "?"),
                    fs::absolute(run_directory).string());
  return md;
}

std::string sample_section(const RunFacts& run) {
  std::string md = "## Sample and instrument\n\n| | |\n|---|---|\n";
  md += fmt::format("| sample | `{}` |\n| material | {} |\n| wavelengths (nm) | {} |\n", run.spec,
                    run.material == "none" ? "none (Fresnel factor 1)" : run.material,
                    value_text(run.sample.value("wavelengths_nm", json::array())));
  const json instrument = run.start.value("instrument", json::object());
  for (const auto& [key, value] : instrument.items())
    md += fmt::format("| instrument: {} | {} |\n", key, value_text(value));
  md += fmt::format("| campaign file | `{}` (sha256 {}) |\n", run.campaign.value("file", "?"),
                    run.campaign.value("sha256", "?"));
  md += fmt::format("| seeds | {} |\n", value_text(run.start.value("seeds", json::object())));
  const json metadata = run.start.value("metadata", json::object());
  for (const auto& [key, value] : metadata.items()) md += fmt::format("| {} | {} |\n", key, value_text(value));
  return md + "\n";
}

std::string reference_section(const RunFacts& run) {
  std::string md = "## Reference standard\n\n";
  const json references = run.start.value("references", json::array());
  if (references.empty()) return md + "No reference standard was recorded for this run.\n\n";
  md += "| kind | θi | θr | λ (nm) | measured BRDF | expected | z |\n|---|---|---|---|---|---|---|\n";
  for (const auto& reference : references)
    md += fmt::format("| {} | {} | {} | {} | {} ± {} | {} | {} |\n", reference.value("kind", "?"),
                      value_text(reference.value("theta_i", json())), value_text(reference.value("theta_r", json())),
                      value_text(reference.value("wavelength_nm", json())),
                      value_text(reference.value("brdf", json())), value_text(reference.value("brdf_stderr", json())),
                      value_text(reference.value("expected_brdf", json())),
                      value_text(reference.value("z_score", json())));
  return md + fmt::format("\nInstrument: {}.\n\n", references[0].value("instrument", "?"));
}

std::string measured_section(const RunFacts& run, const fit::MeasurementTable& all_bounces) {
  std::string md = "## What was measured\n\n";
  const json scans = run.start.value("scans", json::array());
  md += fmt::format("{} planned points in {} scans; {} measured (status ok), {} skipped, {} failed.\n\n",
                    value_text(run.start.value("num_points", json())), scans.size(), all_bounces.points.size(),
                    all_bounces.skipped_rows, all_bounces.failed_rows);
  md += "| scan | type | rays per point |\n|---|---|---|\n";
  for (const auto& scan : scans)
    md += fmt::format("| {} | {} | {} |\n", scan.value("name", "?"), scan.value("type", "?"),
                      value_text(scan.value("rays_per_point", json())));
  if (!all_bounces.status_counts.empty()) {
    md += "\n| status (not measured) | rows |\n|---|---|\n";
    for (const auto& [status, count] : all_bounces.status_counts) md += fmt::format("| {} | {} |\n", status, count);
  }
  return md + "\n";
}

fit::MeasurementTable read_results(const fs::path& results_csv, const std::string& quantity) {
  try {
    return fit::read_results_csv(results_csv, quantity);
  } catch (const std::exception& error) {
    throw ReportInputError(error.what());
  }
}

fit::FitReport fit_models(const fit::MeasurementTable& table, const ReportOptions& options,
                          const std::string& material) {
  fit::FitOptions fit_options;
  fit_options.starts = options.starts;
  if (!material.empty()) fit_options.material = material;
  try {
    return fit::fit_table(table, options.models, fit_options);
  } catch (const std::invalid_argument& error) {
    throw ReportInputError(error.what());
  } catch (const std::out_of_range& error) {
    throw ReportInputError(error.what());
  }
}

std::string fits_section(const RunFacts& run, const ReportOptions& options, const fit::MeasurementTable& all_bounces,
                         const fit::MeasurementTable& single_bounce, const fs::path& report_dir) {
  const fit::FitReport fit_all = fit_models(all_bounces, options, run.material);
  const fit::FitReport fit_single = fit_models(single_bounce, options, run.material);
  std::string md = "## Model fits\n\n";
  if (!run.material.empty())
    md += fmt::format("The sample's material ({}) is known, so the Fresnel index of the models that have one is held "
                      "at its value; `gonio fit {} --out DIR` fits it freely.\n\n",
                      run.material, (options.run_directory / "results.csv").string());
  md += "### All bounces (`brdf`)\n\n" + fit_section(fit_all, all_bounces, report_dir / "fit", "fit");
  md += "### Single bounce (`single_bounce_brdf`)\n\n" +
        fit_section(fit_single, single_bounce, report_dir / "fit-single-bounce", "fit-single-bounce");
  const std::string known_answer = known_answer_section(run.spec, run.material, fit_single);
  if (!known_answer.empty()) md += "### Known answer: α from the single-bounce data\n\n" + known_answer;
  md += "### How far each model is once multiple bounces are included\n\n" +
        multiple_bounce_section(fit_single, fit_all);
  return md;
}

std::string campaign_plots_section(const fs::path& run_directory, const fs::path& report_dir) {
  std::string md = "## Campaign plots\n\n";
  std::vector<fs::path> pngs;
  if (fs::is_directory(run_directory / "plots"))
    for (const auto& entry : fs::directory_iterator(run_directory / "plots"))
      if (entry.path().extension() == ".png") pngs.push_back(entry.path());
  std::sort(pngs.begin(), pngs.end());
  if (pngs.empty()) md += "The run directory has no plots/*.png (was gnuplot available?).\n\n";
  for (const auto& png : pngs)
    md += fmt::format("![{}]({})\n\n", png.filename().string(), fs::relative(png, fs::absolute(report_dir)).string());
  return md;
}

bool is_available(const ReportOptions& options, const std::string& command) {
  const auto& commands = options.available_commands;
  return std::find(commands.begin(), commands.end(), command) != commands.end();
}

std::string validation_section(const RunFacts& run, const ReportOptions& options, const fs::path& report_dir) {
  std::string md = "## Validation against Cook-Torrance G and Fresnel\n\n";
  if (!options.validation) return md + "Skipped (`--no-validation`).\n\n";
  ChildCommand child{"validate",
                     {"--sample", run.spec, "--rays", std::to_string(options.validation_rays), "--out",
                      (report_dir / "validation").string()},
                     report_dir / "validation",
                     "validation.md",
                     "validation"};
  if (!run.material.empty() && run.material != "none") {
    child.arguments.insert(child.arguments.end(), {"--material", run.material});
    const json wavelengths = run.sample.value("wavelengths_nm", json::array());
    for (const auto& wavelength : wavelengths)
      child.arguments.insert(child.arguments.end(), {"--wavelength", fmt::format("{}", wavelength.get<double>())});
  }
  return md + child_section(child, is_available(options, child.command));
}

// The convergence case that matches the sample, as `gonio convergence --case` names them.
std::string convergence_case_for(const std::string& spec) {
  if (spec.rfind("flat", 0) == 0) return "flat-conductor";
  if (spec.rfind("vgroove", 0) == 0) return "mirror-grating";
  return "vcavity";
}

std::string convergence_section(const RunFacts& run, const ReportOptions& options, const fs::path& report_dir) {
  std::string md = "## Convergence\n\n";
  if (!options.convergence) return md + "Skipped (`--no-convergence`).\n\n";
  const std::string name = options.convergence_case.empty() ? convergence_case_for(run.spec) : options.convergence_case;
  ChildCommand child{"convergence",
                     {"--case", name, "--out", (report_dir / "convergence").string()},
                     report_dir / "convergence",
                     "convergence-" + name + ".md",
                     "convergence"};
  if (!options.convergence_budgets.empty())
    child.arguments.insert(child.arguments.end(), {"--budgets", options.convergence_budgets});
  return md + child_section(child, is_available(options, child.command));
}

std::string reproduce_section(const RunFacts& run, const fs::path& run_directory) {
  return "## How to reproduce\n\n```sh\n" +
         fmt::format("gonio campaign {}\ngonio report {}\ngonio fit {} --material {} --out DIR\n```\n",
                     run.campaign.value("file", "?"), run_directory.string(),
                     (run_directory / "results.csv").string(), run.material.empty() ? "NAME" : run.material);
}

}  // namespace

fs::path write_report(const ReportOptions& options) {
  const fs::path& run_directory = options.run_directory;
  const fs::path report_file =
      options.report_file.empty() ? run_directory / "report" / "report.md" : options.report_file;
  const fs::path report_dir = report_file.parent_path().empty() ? fs::path(".") : report_file.parent_path();
  fs::create_directories(report_dir);
  const RunFacts run = run_facts(run_directory);
  const fit::MeasurementTable all_bounces = read_results(run_directory / "results.csv", "brdf");
  const fit::MeasurementTable single_bounce = read_results(run_directory / "results.csv", "single_bounce_brdf");

  std::string md = title_section(run, run_directory) + sample_section(run) + reference_section(run) +
                   measured_section(run, all_bounces);
  md += fits_section(run, options, all_bounces, single_bounce, report_dir);
  md += campaign_plots_section(run_directory, report_dir);
  md += validation_section(run, options, report_dir);
  md += convergence_section(run, options, report_dir);
  md += reproduce_section(run, run_directory);
  io::write_file_atomically(report_file, md);
  return report_file;
}

}  // namespace gonio::report
