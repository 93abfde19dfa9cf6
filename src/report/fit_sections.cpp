#include "report/fit_sections.h"

#include "fit/fit_output.h"
#include "geometry/microsurface.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace gonio::report {

std::string fit_section(const fit::FitReport& report, const fit::MeasurementTable& table,
                        const std::filesystem::path& directory, const std::string& folder) {
  const fit::FitPlots plots = fit::write_fit_outputs(directory, report, table);
  std::vector<std::string> links;
  for (const auto& png : plots.pngs) links.push_back(folder + "/plots/" + png.filename().string());
  std::string text = fit::fit_markdown(report, links, "####");
  for (const auto& warning : plots.warnings) text += "> plot warning: " + warning + "\n\n";
  text += fmt::format("Full table: [{0}/fit.json]({0}/fit.json), [{0}/fit.md]({0}/fit.md).\n\n", folder);
  return text;
}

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

std::string known_answer_section(const std::string& spec, const std::string& material,
                                 const fit::FitReport& single) {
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

}  // namespace gonio::report
