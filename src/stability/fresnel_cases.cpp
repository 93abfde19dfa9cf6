// Stability cases for the Fresnel equations (optics/fresnel.h).
#include "core/conventions.h"
#include "optics/fresnel.h"
#include "stability/stability_report.h"

#include <fmt/format.h>

namespace gonio::stability {
namespace {

using Metric = FormulaCheck::Metric;

// Angles of incidence: the extreme grid plus the angles where Fresnel is stiff for this index
// (Brewster's, and the critical angle ± a hair for η < 1).
std::vector<double> cosines_for(double eta) {
  std::vector<double> cosines;
  for (double theta : extreme_angles_deg()) cosines.push_back(std::cos(radians_from_degrees(theta)));
  cosines.push_back(std::cos(std::atan(eta)));  // Brewster
  if (eta < 1.0) {
    const double critical = std::asin(eta);
    for (double offset : {-1e-6, -1e-9, 0.0, 1e-9, 1e-6, 1e-3}) cosines.push_back(std::cos(critical + offset));
  }
  return cosines;
}

}  // namespace

void add_fresnel_checks(StabilityReport& report) {
  // Relative error everywhere: R near n ≈ 1 is ~1e-19 and must still be right (where a formula
  // cancels, it is rewritten rather than the tolerance loosened).
  constexpr double kTolerance = 1e-14;  // measured worst ≈ 1.4e-15
  FormulaCheck dielectric_R("fresnel_dielectric.R", Metric::Relative, kTolerance, 0, 1);
  FormulaCheck dielectric_Rs("fresnel_dielectric.Rs", Metric::Relative, kTolerance, 0, 1);
  FormulaCheck dielectric_Rp("fresnel_dielectric.Rp", Metric::Relative, kTolerance, 0, 1);
  FormulaCheck conductor_R("fresnel_conductor.R", Metric::Relative, kTolerance, 0, 1);
  FormulaCheck conductor_Rs("fresnel_conductor.Rs", Metric::Relative, kTolerance, 0, 1);
  FormulaCheck conductor_Rp("fresnel_conductor.Rp", Metric::Relative, kTolerance, 0, 1);
  FormulaCheck schlick("fresnel_schlick", Metric::Relative, kTolerance, 0, 1);

  const std::vector<double> etas = {1 + 1e-9, 1 + 1e-6, 1.0001, 1.01, 1.33, 1.5, 2.4, 4.0, 10.0, 100.0,
                                    1 / 1.5, 1 / 1.33, 1 / 2.4, 1 - 1e-6, 1 - 1e-9, 0.01};
  for (double eta : etas) {
    for (double c : cosines_for(eta)) {
      for (double side : {1.0, -1.0}) {  // light from outside, and from inside (η inverted)
        const double cos_i = side * c;
        const auto d = optics::fresnel_dielectric<double>(cos_i, eta);
        const auto q = optics::fresnel_dielectric<quad>(quad(cos_i), quad(eta));
        auto describe = [&] { return fmt::format("cos_i={:.17g} eta={:.17g}", cos_i, eta); };
        dielectric_R.record(d.R, q.R, describe);
        dielectric_Rs.record(d.Rs, q.Rs, describe);
        dielectric_Rp.record(d.Rp, q.Rp, describe);
      }
    }
  }

  const std::vector<double> ns = {1 + 1e-9, 1.0001, 0.01, 0.05, 0.2, 1.5, 3.0, 10.0, 100.0};
  const std::vector<double> ks = {0.0, 1e-9, 1e-6, 1e-3, 0.1, 1.0, 3.0, 10.0, 100.0, 1000.0};
  for (double n : ns) {
    for (double k : ks) {
      for (double c : cosines_for(n)) {
        const auto d = optics::fresnel_conductor<double>(c, {n, k});
        const auto q = optics::fresnel_conductor<quad>(quad(c), {quad(n), quad(k)});
        auto describe = [&] { return fmt::format("cos_i={:.17g} eta={:.17g}+{:.17g}i", c, n, k); };
        conductor_R.record(d.R, q.R, describe);
        conductor_Rs.record(d.Rs, q.Rs, describe);
        conductor_Rp.record(d.Rp, q.Rp, describe);
        const double f0 = optics::normal_incidence_reflectance<double>({n, k});
        const quad f0q = optics::normal_incidence_reflectance<quad>({quad(n), quad(k)});
        schlick.record(optics::fresnel_schlick<double>(c, f0), optics::fresnel_schlick<quad>(quad(c), f0q), describe);
      }
    }
  }
  for (const auto* check : {&dielectric_R, &dielectric_Rs, &dielectric_Rp, &conductor_R, &conductor_Rs,
                            &conductor_Rp, &schlick})
    report.formulas.push_back(check->result());
}

}  // namespace gonio::stability
