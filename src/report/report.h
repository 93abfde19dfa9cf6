#pragma once
// The validation report of one campaign run: one Markdown file with images, readable on its own.
// It holds the sample and instrument (run.jsonl start document), the reference standard, what was
// measured, the model fits (run in-process on results.csv: `brdf`, and `single_bounce_brdf` to
// show how far each model is once multiple bounces are included), the campaign's plots, and the
// validation against Cook-Torrance G / Fresnel and the convergence study, which `gonio validate`
// and `gonio convergence` write as child processes of this same binary. A section that cannot be
// produced says so and why (command missing, or its exit status and output); never silently.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace gonio::report {

struct ReportOptions {
  std::filesystem::path run_directory;  // a campaign output directory: results.csv, run.jsonl, plots/
  std::filesystem::path report_file;    // empty: RUN_DIRECTORY/report/report.md
  std::string models;                   // as `gonio fit --models`; empty: every variant
  int starts = 8;                       // fit starts per model
  bool validation = true;
  std::uint64_t validation_rays = 400000;  // 1e5 passes too; 4e5 halves the validation's error bars in ~20 s
  bool convergence = true;
  std::string convergence_case;     // empty: the case that matches the sample
  std::string convergence_budgets;  // passed to `gonio convergence --budgets` when not empty
  // The commands this binary has (a child section for a command not listed says it is unavailable).
  std::vector<std::string> available_commands;
};

// Bad input: no run record, a malformed results.csv, unknown models. The message names the file.
struct ReportInputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Writes the report (and its fit/, fit-single-bounce/, validation/, convergence/ folders beside
// it) and returns the report file's path.
std::filesystem::path write_report(const ReportOptions& options);

}  // namespace gonio::report
