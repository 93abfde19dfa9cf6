// gonio validate: the validation set for one sample (src/validation/validate.h):
// simulated readings against the analytic truths, a Markdown report with PNG plots in --out DIR
// (DIR/validation.md), exit status 1 when a check fails.
#include "cli/command.h"
#include "cli/option_ranges.h"
#include "cli/sample_arguments.h"
#include "validation/validate.h"

#include <fmt/format.h>

#include <iostream>

namespace gonio::cli {
namespace {

struct ValidateOptions {
  SampleArguments sample;
  std::uint64_t rays = 400000;
  std::uint64_t seed = 1;
  int threads = 0;
  double aperture_deg = 2.0;
  std::string out = "out/validation";
  double inject_error = 0.0;
  bool json = false;
};

int run(const ValidateOptions& o) {
  const FacetIndex index = resolve_facet_index(o.sample, 1);
  if (index.eta.size() > 1) throw UsageError("gonio validate takes one wavelength");
  validation::ValidationSettings settings;
  if (!index.eta.empty()) settings.eta = index.eta.front();
  if (!o.sample.material.empty())
    settings.index_label =
        fmt::format("{} at {} nm (η = {:.4g} + {:.4g}i)", o.sample.material, index.wavelengths_nm.front(),
                    index.eta.front().real(), index.eta.front().imag());
  settings.rays = o.rays;
  settings.seed = o.seed;
  settings.threads = o.threads;
  settings.aperture_half_angle_deg = o.aperture_deg;
  settings.inject_error = o.inject_error;
  if (o.rays < 1000) throw UsageError("--rays must be at least 1000");
  make_sample(o.sample);  // a bad SPEC is a usage error
  validation::ValidationReport report;
  try {
    report = validation::run_validation(o.sample.sample, settings);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  const auto written = validation::write_validation_report(report, o.out);
  for (const auto& warning : written.warnings) std::cerr << "gonio validate: warning: " << warning << "\n";
  if (o.json) {
    nlohmann::json j = validation::validation_json(report);
    j["files"] = nlohmann::json::array();
    for (const auto& file : written.files) j["files"].push_back(file.string());
    print_json(j);
  } else {
    std::cout << fmt::format("{}: {} ({} rays, {:.1f} s)\n", report.sample_spec, report.passed() ? "PASSED" : "FAILED",
                             report.rays, report.seconds);
    for (const auto& c : report.checks)
      std::cout << fmt::format("  [{}] {}\n         {}\n", c.passed ? "pass" : "FAIL", c.name, c.result);
    std::cout << "report: " << (std::filesystem::path(o.out) / "validation.md").string() << "\n";
  }
  return report.passed() ? 0 : 1;
}

CommandRegistration registration{
    "validate",
    "Validate the simulated BRDF of a sample (vcavity:, gaussian:, flat) against Cook-Torrance, Smith and\n"
    "Fresnel; writes DIR/validation.md with PNG plots; exit status 1 if a check fails",
    [](CLI::App& sub) -> Action {
      auto o = std::make_shared<ValidateOptions>();
      add_sample_options(sub, o->sample);
      sub.add_option("--rays", o->rays, "Rays per light position (default 400000)")->check(integer_in(1, kMaxRays));
      sub.add_option("--seed", o->seed, "Random seed (default 1)")->check(integer_in(0, kMaxSeed));
      sub.add_option("--threads", o->threads, "Threads (default 0: all cores)")->check(integer_in(0, kMaxThreads));
      sub.add_option("--aperture", o->aperture_deg, "Detector aperture half-angle, degrees (0, 10] (default 2)")
          ->check(number_in(kApertureDeg));
      sub.add_option("--out", o->out, "Output directory (default out/validation)");
      sub.add_option("--inject-error", o->inject_error,
                     "Scale the analytic side by (1 + X), to see the checks fail (testing)")
          ->check(number_in({-1.0, 10.0}))
          ->group("");
      sub.add_flag("--json", o->json, "Print the report as one JSON object");
      return [o] { return run(*o); };
    }};

}  // namespace
}  // namespace gonio::cli
