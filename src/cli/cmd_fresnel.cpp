// gonio fresnel: exact Fresnel reflectance of a smooth interface, from an index or a material table.
#include "cli/command.h"
#include "cli/option_ranges.h"
#include "core/conventions.h"
#include "materials/material.h"
#include "optics/fresnel.h"

#include <cmath>
#include <complex>
#include <iostream>
#include <memory>

namespace gonio::cli {
namespace {

struct FresnelOptions {
  double eta = 0.0, kappa = 0.0, theta_deg = 0.0, wavelength_nm = 0.0;
  std::string material;
  bool json = false, schlick = false;
  CLI::Option *eta_option = nullptr, *kappa_option = nullptr, *theta_option = nullptr, *material_option = nullptr,
              *wavelength_option = nullptr;
};

nlohmann::json complex_json(std::complex<double> z) { return {z.real(), z.imag()}; }


int run(const FresnelOptions& options) {
  const bool by_index = options.eta_option->count() > 0, by_material = options.material_option->count() > 0;
  if (by_index && by_material) throw UsageError("give either --eta (with --kappa) or --material, not both");
  if (!by_index && !by_material)
    throw UsageError("give the index with --eta N [--kappa K], or --material NAME --wavelength NM");
  if (options.theta_option->count() == 0)
    throw UsageError("--theta DEG is required (angle of incidence from the normal)");

  std::complex<double> eta;
  if (by_index) {
    if (options.wavelength_option->count()) throw UsageError("--wavelength only applies with --material");
    eta = {options.eta, options.kappa};
  } else {
    if (options.kappa_option->count())
      throw UsageError("--kappa only applies with --eta; a material's k comes from its table");
    if (options.wavelength_option->count() == 0) throw UsageError("--material needs --wavelength NM");
    try {
      eta = materials::find_material(options.material).index_at(options.wavelength_nm);
    } catch (const std::invalid_argument& e) {  // unknown material
      throw UsageError(e.what());
    } catch (const std::out_of_range& e) {  // wavelength outside the table
      throw UsageError(e.what());
    }
  }

  // cosθ as sin(90° − θ): exactly 0 at 90° and exactly 1 at 0° (cos(π/2) in double is 6e-17).
  const double cos_theta = std::sin(radians_from_degrees(90.0 - options.theta_deg));
  const bool dielectric = eta.imag() == 0.0;
  const auto terms =
      dielectric ? optics::fresnel_dielectric(cos_theta, eta.real()) : optics::fresnel_conductor(cos_theta, eta);

  nlohmann::json result{{"R", terms.R},
                        {"Rs", terms.Rs},
                        {"Rp", terms.Rp},
                        {"rs", complex_json(terms.rs)},
                        {"rp", complex_json(terms.rp)},
                        {"eta", eta.real()},
                        {"kappa", eta.imag()},
                        {"theta_deg", options.theta_deg},
                        {"formula", dielectric ? "dielectric" : "conductor"},
                        {"amplitude_convention", "Hecht: rs = (cos_i - eta cos_t)/(cos_i + eta cos_t), "
                                                 "rp = (eta cos_i - cos_t)/(eta cos_i + cos_t)"}};
  if (by_material) {
    const auto& table = materials::find_material(options.material);
    result["material"] = table.name();
    result["wavelength_nm"] = options.wavelength_nm;
    result["source"] = table.source();
  }
  double schlick = 0.0;
  if (options.schlick) {
    schlick = optics::fresnel_schlick(cos_theta, optics::normal_incidence_reflectance(eta));
    result["R_schlick"] = schlick;
  }

  if (options.json) {
    print_json(result);
  } else {
    std::cout.precision(10);
    std::cout << "R = " << terms.R << "  (Rs = " << terms.Rs << ", Rp = " << terms.Rp << ")";
    if (options.schlick) std::cout << "  Schlick R = " << schlick;
    std::cout << "  at theta = " << options.theta_deg << " deg, eta = " << eta.real() << " + " << eta.imag() << "i";
    if (by_material)
      std::cout << " (" << result["material"].get<std::string>() << " at " << options.wavelength_nm << " nm)";
    std::cout << "\n";
  }
  return 0;
}

CommandRegistration registration{
    "fresnel", "Exact Fresnel reflectance R, Rs, Rp of a smooth dielectric or conductor interface",
    [](CLI::App& sub) -> Action {
      auto options = std::make_shared<FresnelOptions>();
      sub.footer(
          "Exact Fresnel reflectance of a smooth interface (unpolarized R = (Rs + Rp)/2, and the amplitude\n"
          "coefficients rs, rp). The index is relative (transmitted / incident): --eta N --kappa K, or\n"
          "--material NAME --wavelength NM from the tables in configs/materials (override with\n"
          "GONIO_MATERIALS_DIR). kappa = 0 is a dielectric; --schlick adds Schlick's 1994 approximation.\n");
      options->eta_option = sub.add_option("--eta", options->eta, "Real part n of the relative index")
                                ->check(number_in(kRefractiveIndex));
      options->kappa_option =
          sub.add_option("--kappa", options->kappa, "Imaginary part k of the relative index (default 0)")
              ->check(number_in(kExtinctionIndex));
      options->theta_option =
          sub.add_option("--theta", options->theta_deg, "Angle of incidence from the normal, degrees [0, 90]")
              ->check(number_in({0.0, 90.0}));
      options->material_option =
          sub.add_option("--material", options->material, "Material table name (e.g. Au, Ag, Cu, Al)");
      options->wavelength_option =
          sub.add_option("--wavelength", options->wavelength_nm, "Vacuum wavelength, nm (with --material)")
              ->check(number_in(kWavelengthNm));
      sub.add_flag("--schlick", options->schlick, "Also print Schlick's approximation F0 + (1 - F0)(1 - cos)^5");
      sub.add_flag("--json", options->json, "Print one JSON object");
      return [options] { return run(*options); };
    }};

}  // namespace
}  // namespace gonio::cli
