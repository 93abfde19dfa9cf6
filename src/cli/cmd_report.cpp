// gonio report: one Markdown file with images, readable on its own, for one campaign run: the
// sample and instrument (run.jsonl start document), the reference standard, what was measured,
// the model fits (run in-process on results.csv: `brdf`, and `single_bounce_brdf` to show how far
// each model is once multiple bounces are included), the campaign's plots, and the validation
// against Cook-Torrance G / Fresnel and the convergence study, which `gonio validate` and
// `gonio convergence` write as child processes of this same binary. A section that cannot be
// produced says so and why (command missing, or its exit status and output); never silently.
#include "cli/command.h"
#include "cli/option_ranges.h"
#include "fit/fit.h"
#include "fit/fit_output.h"
#include "fit/measurement_table.h"
#include "geometry/microsurface.h"
#include "io/files.h"

#include <fmt/format.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>

namespace gonio::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ReportOptions {
  std::string run_dir;
  std::string out;
  std::string models;
  int starts = 8;
  bool no_validation = false;
  std::uint64_t validation_rays = 400000;  // 1e5 passes too; 4e5 halves the validation's error bars in ~20 s
  bool no_convergence = false;
  std::string convergence_case;
  std::string convergence_budgets;
};

// The start document of run.jsonl (its first line, ["start", {...}]).
json read_start_document(const fs::path& run_record) {
  std::ifstream in(run_record);
  if (!in) throw UsageError(run_record.string() + ": cannot open (is this a campaign output directory?)");
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    json document;
    try {
      document = json::parse(line);
    } catch (const json::exception& error) {
      throw UsageError(fmt::format("{}:{}: not JSON: {}", run_record.string(), number, error.what()));
    }
    if (document.is_array() && document.size() == 2 && document[0] == "start") return document[1];
  }
  throw UsageError(run_record.string() + ": no start document");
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

bool command_exists(const std::string& name) {
  for (const auto& command : command_registry())
    if (command.name == name) return true;
  return false;
}

// Single-quoted for /bin/sh.
std::string shell_quote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

struct ChildRun {
  int exit_status = -1;  // -1: could not run or died from a signal
  std::string command;
};

// `/proc/self/exe ARGS`, stdout and stderr into `log`.
ChildRun run_self(const std::vector<std::string>& arguments, const fs::path& log) {
  ChildRun run;
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  run.command = error ? std::string("gonio") : self.string();
  for (const auto& argument : arguments) run.command += " " + shell_quote(argument);
  const int status = std::system((run.command + " > " + shell_quote(log.string()) + " 2>&1").c_str());
  run.exit_status = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string tail_of(const std::string& text, std::size_t lines) {
  std::size_t position = text.size();
  for (std::size_t n = 0; n <= lines && position > 0; ++n) position = text.rfind('\n', position - 1);
  return position == std::string::npos ? text : text.substr(position + 1);
}

// A child's Markdown embedded: headings one level down, relative links prefixed by its folder.
std::string embedded_markdown(const std::string& markdown, const std::string& folder) {
  std::string text = std::regex_replace(markdown, std::regex(R"(\]\((?!https?:|/|#)([^)]+)\))"), "](" + folder + "/$1)");
  text = std::regex_replace(text, std::regex(R"((^|\n)#)"), "$1###");
  return text;
}

// A section from a child command: its Markdown and PNGs, or why it is not there.
std::string child_section(const std::string& command, const std::vector<std::string>& arguments,
                          const fs::path& directory, const std::string& markdown_name, const std::string& folder) {
  if (!command_exists(command))
    return fmt::format("**Unavailable:** this gonio has no `{}` command (not built into this binary), so this "
                       "section could not be produced.\n\n",
                       command);
  fs::create_directories(directory);
  const fs::path log = directory / (command + ".log");
  std::vector<std::string> full = {command};
  full.insert(full.end(), arguments.begin(), arguments.end());
  const ChildRun run = run_self(full, log);
  std::string shown = "gonio";
  for (const auto& argument : full) shown += " " + shell_quote(argument);
  std::string text = fmt::format("Produced by `{}` (exit status {}; output in [{}]({})).\n\n", shown, run.exit_status,
                                 folder + "/" + log.filename().string(), folder + "/" + log.filename().string());
  const fs::path markdown = directory / markdown_name;
  if (run.exit_status != 0)
    text += fmt::format("**{}:** `gonio {}` exited with status {}{}. Last lines of its output:\n\n```\n{}\n```\n\n",
                        run.exit_status == 1 && fs::exists(markdown) ? "Agreement check failed" : "Unavailable",
                        command, run.exit_status, run.exit_status == -1 ? " (could not run, or died from a signal)" : "",
                        tail_of(read_text(log), 15));
  if (fs::exists(markdown)) {
    text += embedded_markdown(read_text(markdown), folder) + "\n";
  } else if (run.exit_status == 0) {
    text += fmt::format("**Unavailable:** `gonio {}` succeeded but wrote no {}.\n\n", command, markdown_name);
  }
  return text;
}

// The convergence case that matches the sample, as `gonio convergence --case` names them.
std::string convergence_case_for(const std::string& spec) {
  if (spec.rfind("flat", 0) == 0) return "flat-conductor";
  if (spec.rfind("vgroove", 0) == 0) return "mirror-grating";
  return "vcavity";
}

std::string fit_section(const fit::FitReport& report, const fit::MeasurementTable& table, const fs::path& directory,
                        const std::string& folder) {
  const fit::FitPlots plots = fit::write_fit_outputs(directory, report, table);
  std::vector<std::string> links;
  for (const auto& png : plots.pngs) links.push_back(folder + "/plots/" + png.filename().string());
  std::string text = fit::fit_markdown(report, links, "####");
  for (const auto& warning : plots.warnings) text += "> plot warning: " + warning + "\n\n";
  text += fmt::format("Full table: [{0}/fit.json]({0}/fit.json), [{0}/fit.md]({0}/fit.md).\n\n", folder);
  return text;
}

// For each model: the fit to single-bounce data against the fit to all bounces.
std::string multiple_bounce_section(const fit::FitReport& single, const fit::FitReport& all) {
  std::string text =
      "The analytic models are single-scattering models (or empirical lobes). The table compares each model's best "
      "fit to `single_bounce_brdf` (light reflected once: what Cook-Torrance with the V-cavity G describes exactly "
      "for a V-cavity sample) with its best fit to `brdf` (all bounces): the growth of χ²_ν and of the rms error is "
      "how far the model still is from the data once multiple bounces are included.\n\n";
  for (std::size_t w = 0; w < all.wavelengths.size() && w < single.wavelengths.size(); ++w) {
    text += fmt::format("At {} nm:\n\n| model | χ²_ν single bounce | χ²_ν all bounces | rms e single | rms e all | "
                        "max rel. all |\n|---|---|---|---|---|---|\n",
                        all.wavelengths[w].wavelength_nm);
    for (const auto& fit_all : all.wavelengths[w].fits)
      for (const auto& fit_single : single.wavelengths[w].fits)
        if (fit_single.label == fit_all.label)
          text += fmt::format("| {} | {:.4g} | {:.4g} | {:.3g} | {:.3g} | {:.3g} |\n", fit_all.label,
                              fit_single.reduced_chi2, fit_all.reduced_chi2, fit_single.rms_error, fit_all.rms_error,
                              fit_all.max_relative_error);
    text += "\n";
  }
  return text;
}

// The known-answer table for a V-cavity sample with known D and α: the single-bounce BRDF is exactly
// Cook-Torrance with the V-cavity G (Heitz 2014), so the fits of the models with that D and G must
// give back α within their reported uncertainty. "" for any other sample or without a known
// material (an unknown index would leave F to the fit).
std::string known_answer_section(const std::string& spec, const std::string& material, const fit::FitReport& single) {
  if (spec.rfind("vcavity:", 0) != 0 || material.empty()) return "";
  const geometry::Microsurface surface = geometry::make_microsurface(spec);
  if (!surface.distribution || !surface.distribution->is_isotropic()) return "";
  const std::string distribution = surface.distribution->name();
  const double true_alpha = surface.distribution->alpha_x();
  const std::vector<std::string> labels = {"cook-torrance(distribution=" + distribution + ", fresnel=exact)",
                                           "microfacet(distribution=" + distribution + ", masking=vcavity)"};
  std::string text = fmt::format(
      "The sample is Heitz's V-cavity ensemble with the {} distribution, α = {}, and its material ({}) is known: its "
      "single-bounce BRDF is exactly Cook-Torrance with the V-cavity G, so these fits to `single_bounce_brdf` must "
      "give back α within their reported uncertainty (|z| < 3).\n\n"
      "| λ (nm) | model | fitted α | true α | z | χ²_ν | recovered |\n|---|---|---|---|---|---|---|\n",
      distribution, true_alpha, material);
  int rows = 0;
  for (const auto& wavelength : single.wavelengths)
    for (const auto& fit : wavelength.fits)
      if (std::find(labels.begin(), labels.end(), fit.label) != labels.end()) {
        const double alpha = fit.value("alpha"), sigma = fit.standard_error("alpha");
        const double z = (alpha - true_alpha) / sigma;
        // A σ as large as α itself passes any α: that is no measurement, and is said so.
        const bool determined = std::isfinite(sigma) && sigma < 0.1 * true_alpha;
        const char* verdict = !determined ? "undetermined (σ ≥ 10 % of α: more rays per point)"
                              : std::abs(z) < 3.0 ? "yes"
                                                  : "**no**";
        text += fmt::format("| {} | {} | {:.5g} ± {:.2g} | {} | {:+.2f} | {:.3g} | {} |\n", wavelength.wavelength_nm,
                            fit.label, alpha, sigma, true_alpha, z, fit.reduced_chi2, verdict);
        ++rows;
      }
  if (rows == 0) text += "| | (neither model was among the fitted `--models`) | | | | | |\n";
  return text + "\n";
}

int write_report(const ReportOptions& options) {
  const fs::path run_dir = options.run_dir;
  const fs::path report_file = options.out.empty() ? run_dir / "report" / "report.md" : fs::path(options.out);
  const fs::path report_dir = report_file.parent_path().empty() ? fs::path(".") : report_file.parent_path();
  fs::create_directories(report_dir);
  const json start = read_start_document(run_dir / "run.jsonl");
  const json sample = start.value("sample", json::object());
  const std::string spec = sample.value("spec", "");
  const std::string material = sample.value("material", "");
  const json campaign = start.value("campaign", json::object());

  std::string md = fmt::format("# Validation report — campaign `{}`\n\n", campaign.value("name", "?"));
  md += fmt::format("Run `{}`, started {}, gonio {}. Run directory: `{}`.\n\n", start.value("uid", "?"),
                    start.contains("time") ? utc_time(start["time"].get<double>()) : "?",
                    start.value("software", json::object()).value("gonio", "?"), fs::absolute(run_dir).string());

  // Sample and instrument.
  md += "## Sample and instrument\n\n| | |\n|---|---|\n";
  md += fmt::format("| sample | `{}` |\n| material | {} |\n| wavelengths (nm) | {} |\n", spec,
                    material == "none" ? "none (Fresnel factor 1)" : material,
                    value_text(sample.value("wavelengths_nm", json::array())));
  const json instrument = start.value("instrument", json::object()), metadata = start.value("metadata", json::object());
  for (const auto& [key, value] : instrument.items())
    md += fmt::format("| instrument: {} | {} |\n", key, value_text(value));
  md += fmt::format("| campaign file | `{}` (sha256 {}) |\n", campaign.value("file", "?"), campaign.value("sha256", "?"));
  md += fmt::format("| seeds | {} |\n", value_text(start.value("seeds", json::object())));
  for (const auto& [key, value] : metadata.items())
    md += fmt::format("| {} | {} |\n", key, value_text(value));
  md += "\n";

  // Reference standard.
  md += "## Reference standard\n\n";
  const json references = start.value("references", json::array());
  if (references.empty()) {
    md += "No reference standard was recorded for this run.\n\n";
  } else {
    md += "| kind | θi | θr | λ (nm) | measured BRDF | expected | z |\n|---|---|---|---|---|---|---|\n";
    for (const auto& reference : references)
      md += fmt::format("| {} | {} | {} | {} | {} ± {} | {} | {} |\n", reference.value("kind", "?"),
                        value_text(reference.value("theta_i", json())), value_text(reference.value("theta_r", json())),
                        value_text(reference.value("wavelength_nm", json())), value_text(reference.value("brdf", json())),
                        value_text(reference.value("brdf_stderr", json())),
                        value_text(reference.value("expected_brdf", json())),
                        value_text(reference.value("z_score", json())));
    md += fmt::format("\nInstrument: {}.\n\n", references[0].value("instrument", "?"));
  }

  // What was measured.
  fit::MeasurementTable all_bounces, single_bounce;
  try {
    all_bounces = fit::read_results_csv(run_dir / "results.csv", "brdf");
    single_bounce = fit::read_results_csv(run_dir / "results.csv", "single_bounce_brdf");
  } catch (const std::exception& error) {
    throw UsageError(error.what());
  }
  md += "## What was measured\n\n";
  md += fmt::format("{} planned points in {} scans; {} measured (status ok), {} skipped, {} failed.\n\n",
                    value_text(start.value("num_points", json())), start.value("scans", json::array()).size(),
                    all_bounces.points.size(), all_bounces.skipped_rows, all_bounces.failed_rows);
  md += "| scan | type | rays per point |\n|---|---|---|\n";
  const json scans = start.value("scans", json::array());
  for (const auto& scan : scans)
    md += fmt::format("| {} | {} | {} |\n", scan.value("name", "?"), scan.value("type", "?"),
                      value_text(scan.value("rays_per_point", json())));
  if (!all_bounces.status_counts.empty()) {
    md += "\n| status (not measured) | rows |\n|---|---|\n";
    for (const auto& [status, count] : all_bounces.status_counts) md += fmt::format("| {} | {} |\n", status, count);
  }
  md += "\n";

  // The fits.
  fit::FitOptions fit_options;
  fit_options.starts = options.starts;
  if (!material.empty()) fit_options.material = material;
  fit::FitReport fit_all, fit_single;
  try {
    fit_all = fit::fit_table(all_bounces, options.models, fit_options);
    fit_single = fit::fit_table(single_bounce, options.models, fit_options);
  } catch (const std::invalid_argument& error) {
    throw UsageError(error.what());
  } catch (const std::out_of_range& error) {
    throw UsageError(error.what());
  }
  md += "## Model fits\n\n";
  if (!material.empty())
    md += fmt::format("The sample's material ({}) is known, so the Fresnel index of the models that have one is held "
                      "at its value; `gonio fit {} --out DIR` fits it freely.\n\n",
                      material, (run_dir / "results.csv").string());
  md += "### All bounces (`brdf`)\n\n" + fit_section(fit_all, all_bounces, report_dir / "fit", "fit");
  md += "### Single bounce (`single_bounce_brdf`)\n\n" +
        fit_section(fit_single, single_bounce, report_dir / "fit-single-bounce", "fit-single-bounce");
  const std::string known_answer = known_answer_section(spec, material, fit_single);
  if (!known_answer.empty()) md += "### Known answer: α from the single-bounce data\n\n" + known_answer;
  md += "### How far each model is once multiple bounces are included\n\n" + multiple_bounce_section(fit_single, fit_all);

  // The campaign's own plots.
  md += "## Campaign plots\n\n";
  std::vector<fs::path> campaign_pngs;
  if (fs::is_directory(run_dir / "plots"))
    for (const auto& entry : fs::directory_iterator(run_dir / "plots"))
      if (entry.path().extension() == ".png") campaign_pngs.push_back(entry.path());
  std::sort(campaign_pngs.begin(), campaign_pngs.end());
  if (campaign_pngs.empty()) md += "The run directory has no plots/*.png (was gnuplot available?).\n\n";
  for (const auto& png : campaign_pngs) {
    const std::string link = fs::relative(png, fs::absolute(report_dir)).string();
    md += fmt::format("![{}]({})\n\n", png.filename().string(), link);
  }

  // Validation against Cook-Torrance G and Fresnel.
  md += "## Validation against Cook-Torrance G and Fresnel\n\n";
  if (options.no_validation) {
    md += "Skipped (`--no-validation`).\n\n";
  } else {
    std::vector<std::string> arguments = {"--sample", spec, "--rays", std::to_string(options.validation_rays), "--out",
                                          (report_dir / "validation").string()};
    if (!material.empty() && material != "none") {
      arguments.insert(arguments.end(), {"--material", material});
      const json wavelengths = sample.value("wavelengths_nm", json::array());
      for (const auto& wavelength : wavelengths)
        arguments.insert(arguments.end(), {"--wavelength", fmt::format("{}", wavelength.get<double>())});
    }
    md += child_section("validate", arguments, report_dir / "validation", "validation.md", "validation");
  }

  // Convergence.
  md += "## Convergence\n\n";
  if (options.no_convergence) {
    md += "Skipped (`--no-convergence`).\n\n";
  } else {
    const std::string name = options.convergence_case.empty() ? convergence_case_for(spec) : options.convergence_case;
    std::vector<std::string> arguments = {"--case", name, "--out", (report_dir / "convergence").string()};
    if (!options.convergence_budgets.empty()) arguments.insert(arguments.end(), {"--budgets", options.convergence_budgets});
    md += child_section("convergence", arguments, report_dir / "convergence", "convergence-" + name + ".md",
                        "convergence");
  }

  md += "## How to reproduce\n\n```sh\n";
  md += fmt::format("gonio campaign {}\ngonio report {}\ngonio fit {} --material {} --out DIR\n```\n",
                    campaign.value("file", "?"), run_dir.string(), (run_dir / "results.csv").string(),
                    material.empty() ? "NAME" : material);
  io::write_file_atomically(report_file, md);
  std::cout << "wrote " << report_file.string() << "\n";
  return 0;
}

CommandRegistration registration{
    "report", "Assemble one Markdown validation report (with images) for a campaign run directory",
    [](CLI::App& sub) -> Action {
      auto options = std::make_shared<ReportOptions>();
      sub.add_option("RUN_DIR", options->run_dir, "Campaign output directory (results.csv, run.jsonl, plots/)")
          ->required();
      sub.add_option("--out", options->out, "Report file (default RUN_DIR/report/report.md)");
      sub.add_option("--models", options->models, "Models to fit (as gonio fit --models; default every variant)");
      sub.add_option("--starts", options->starts, "Fit starts per model (as gonio fit --starts)")
          ->check(integer_in(1, kMaxFitStarts));
      sub.add_flag("--no-validation", options->no_validation, "Leave out the gonio validate section");
      sub.add_option("--validation-rays", options->validation_rays, "Rays per light position for gonio validate (default 400000)")
          ->check(integer_in(1, kMaxRays));
      sub.add_flag("--no-convergence", options->no_convergence, "Leave out the gonio convergence section");
      sub.add_option("--convergence-case", options->convergence_case,
                     "Case for gonio convergence (default from the sample: vcavity, flat-conductor, mirror-grating)");
      sub.add_option("--convergence-budgets", options->convergence_budgets, "Ray budgets passed to gonio convergence --budgets");
      return [options] { return write_report(*options); };
    }};

}  // namespace
}  // namespace gonio::cli
