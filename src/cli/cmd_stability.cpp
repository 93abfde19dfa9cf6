// gonio stability: the numerical-stability report of every optics formula and analytic BRDF model
// (src/stability/stability_report.h).
#include "cli/command.h"
#include "stability/stability_report.h"

#include <iostream>

namespace gonio::cli {
namespace {

CommandRegistration registration{
    "stability",
    "Evaluate every optics formula and every analytic BRDF model variant in double against quad\n"
    "precision on an extreme grid; print, per formula, the cases, the largest error, the stated\n"
    "tolerance and the non-finite count (exit 1 if any fails)",
    [](CLI::App& sub) -> Action {
      auto json = std::make_shared<bool>(false);
      sub.add_flag("--json", *json, "Print one JSON object");
      return [json] {
        const auto report = stability::run_stability_report();
        if (*json) {
          print_json(report.to_json());
        } else {
          std::cout << report.to_table();
        }
        return report.passed() ? 0 : 1;
      };
    }};

}  // namespace
}  // namespace gonio::cli
