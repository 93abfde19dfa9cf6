// gonio report: the validation report of one campaign run (src/report/README.md). This command
// parses the command line; the report library writes the report.
#include "cli/command.h"
#include "cli/option_ranges.h"
#include "report/report.h"

#include <iostream>

namespace gonio::cli {
namespace {

// The report's options, with the command line's own spellings of what it takes as strings and flags.
struct ReportArguments {
  report::ReportOptions options;
  std::string run_dir, out;
  bool no_validation = false, no_convergence = false;
};

int run_report(ReportArguments arguments) {
  report::ReportOptions& options = arguments.options;
  options.run_directory = arguments.run_dir;
  options.report_file = arguments.out;
  options.validation = !arguments.no_validation;
  options.convergence = !arguments.no_convergence;
  for (const CommandInfo& command : command_registry()) options.available_commands.push_back(command.name);
  try {
    std::cout << "wrote " << report::write_report(options).string() << "\n";
  } catch (const report::ReportInputError& error) {
    throw UsageError(error.what());
  }
  return 0;
}

CommandRegistration registration{
    "report", "Assemble one Markdown validation report (with images) for a campaign run directory",
    [](CLI::App& sub) -> Action {
      auto arguments = std::make_shared<ReportArguments>();
      report::ReportOptions& options = arguments->options;
      sub.add_option("RUN_DIR", arguments->run_dir, "Campaign output directory (results.csv, run.jsonl, plots/)")
          ->required();
      sub.add_option("--out", arguments->out, "Report file (default RUN_DIR/report/report.md)");
      sub.add_option("--models", options.models, "Models to fit (as gonio fit --models; default every variant)");
      sub.add_option("--starts", options.starts, "Fit starts per model (as gonio fit --starts)")
          ->check(integer_in(1, kMaxFitStarts));
      sub.add_flag("--no-validation", arguments->no_validation, "Leave out the gonio validate section");
      sub.add_option("--validation-rays", options.validation_rays,
                     "Rays per light position for gonio validate (default 400000)")
          ->check(integer_in(1, kMaxRays));
      sub.add_flag("--no-convergence", arguments->no_convergence, "Leave out the gonio convergence section");
      sub.add_option("--convergence-case", options.convergence_case,
                     "Case for gonio convergence (default from the sample: vcavity, flat-conductor, mirror-grating)");
      sub.add_option("--convergence-budgets", options.convergence_budgets,
                     "Ray budgets passed to gonio convergence --budgets");
      return [arguments] { return run_report(*arguments); };
    }};

}  // namespace
}  // namespace gonio::cli
