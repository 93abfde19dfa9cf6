// gonio convergence: error against run time on a reference case with closed-form truth
// (src/validation/convergence.h), plain Monte Carlo beside scrambled Sobol; writes
// DIR/convergence-NAME.md and DIR/convergence-NAME.png.
#include "cli/command.h"
#include "cli/option_ranges.h"
#include "validation/convergence.h"

#include <fmt/format.h>

#include <iostream>

namespace gonio::cli {
namespace {

struct ConvergenceOptions {
  std::string case_name;
  std::vector<std::uint64_t> budgets;
  std::uint64_t seed = 1;
  int threads = 0;
  std::string out = "out/convergence";
  bool json = false;
};

int run(const ConvergenceOptions& o) {
  validation::ConvergenceSettings settings;
  settings.budgets = o.budgets;
  settings.seed = o.seed;
  settings.threads = o.threads;
  validation::ConvergenceReport report;
  try {
    report = validation::run_convergence(o.case_name, settings);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  const auto written = validation::write_convergence_report(report, o.out);
  for (const auto& warning : written.warnings) std::cerr << "gonio convergence: warning: " << warning << "\n";
  if (o.json) {
    nlohmann::json j = validation::convergence_json(report);
    j["files"] = nlohmann::json::array();
    for (const auto& file : written.files) j["files"].push_back(file.string());
    print_json(j);
    return 0;
  }
  std::cout << report.case_name << ": " << report.description << "\n";
  std::cout << fmt::format("{:>12} {:>9} {:>9} {:>11} {:>11} {:>7} {:>7}\n", "estimator", "rays", "seconds", "rms rel",
                           "max rel", "mean z", "mean z2");
  for (const auto& r : report.rows)
    std::cout << fmt::format("{:>12} {:>9} {:>9.4f} {:>11.3e} {:>11.3e} {:>+7.2f} {:>7.2f}\n", r.estimator, r.rays,
                             r.seconds, r.rms_relative_error, r.max_relative_error, r.mean_z, r.mean_z2);
  for (const auto& estimator : report.estimators)
    std::cout << fmt::format("{:>12}: slope {:.3f}, time to 1 % RMS {:.4g} s\n", estimator,
                             report.fitted_slope.at(estimator), report.seconds_to_one_percent.at(estimator));
  std::cout << "report: " << written.files.front().string() << "\n";
  return 0;
}

CommandRegistration registration{
    "convergence",
    "Error against run time on a reference case (flat-conductor, vcavity, mirror-grating): plain Monte Carlo\n"
    "beside scrambled Sobol; writes DIR/convergence-NAME.md and .png",
    [](CLI::App& sub) -> Action {
      auto o = std::make_shared<ConvergenceOptions>();
      sub.add_option("--case", o->case_name, "flat-conductor | vcavity | mirror-grating")->required();
      sub.add_option("--budgets", o->budgets, "Ray budgets per light position, comma-separated (default per case)")
          ->delimiter(',')
          ->check(integer_in(1, kMaxRays));
      sub.add_option("--seed", o->seed, "Random seed (default 1)")->check(integer_in(0, kMaxSeed));
      sub.add_option("--threads", o->threads, "Threads (default 0: all cores)")->check(integer_in(0, kMaxThreads));
      sub.add_option("--out", o->out, "Output directory (default out/convergence)");
      sub.add_flag("--json", o->json, "Print the table as one JSON object");
      return [o] { return run(*o); };
    }};

}  // namespace
}  // namespace gonio::cli
