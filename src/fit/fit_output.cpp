#include "fit/fit_output.h"

#include "core/conventions.h"
#include "io/files.h"
#include "io/gnuplot.h"
#include "models/registry.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace gonio::fit {
namespace {

nlohmann::json number_or_null(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }

std::string format_number(double value) { return std::isfinite(value) ? fmt::format("{:.4g}", value) : "n/a"; }

std::string wavelength_stem(double wavelength_nm) { return fmt::format("{:g}nm", wavelength_nm); }

// Δφ = φr − φi in [0, 360).
double relative_azimuth_deg(const MeasuredPoint& point) {
  const double d = std::fmod(point.phi_r_deg - point.phi_i_deg, 360.0);
  return d < 0 ? d + 360.0 : d;
}

// In the plane of incidence: signed θr (< 0 on the specular side, Δφ = 180°) as the campaign
// plots draw it; NaN out of the plane.
double signed_theta_r_deg(const MeasuredPoint& point) {
  const double d = relative_azimuth_deg(point);
  if (point.theta_r_deg == 0.0 || std::abs(d) < 1e-6 || std::abs(d - 360.0) < 1e-6) return point.theta_r_deg;
  if (std::abs(d - 180.0) < 1e-6) return -point.theta_r_deg;
  return std::nan("");
}

}  // namespace

nlohmann::json model_fit_json(const ModelFit& fit) {
  nlohmann::json parameters = nlohmann::json::object(), errors = nlohmann::json::object();
  nlohmann::json fixed = nlohmann::json::array(), at_bound = nlohmann::json::array();
  for (const auto& estimate : fit.parameters) {
    parameters[estimate.name] = estimate.value;
    errors[estimate.name] = number_or_null(estimate.standard_error);
    if (estimate.fixed) fixed.push_back(estimate.name);
    if (estimate.at_bound) at_bound.push_back(estimate.name);
  }
  nlohmann::json albedo = nlohmann::json::array();
  for (const auto& [theta, value] : fit.albedo)
    albedo.push_back({{"theta_i_deg", theta}, {"albedo", number_or_null(value)}});
  nlohmann::json choices = nlohmann::json::object();
  for (const auto& [name, value] : fit.choices) choices[name] = value;
  return {{"name", fit.label},
          {"family", fit.family},
          {"choices", choices},
          {"wavelength_nm", fit.wavelength_nm},
          {"parameters", parameters},
          {"parameter_stderr", errors},
          {"fixed_parameters", fixed},
          {"parameters_at_bound", at_bound},
          {"rms_error", fit.rms_error},
          {"max_error", fit.max_error},
          {"rms_relative_error", number_or_null(fit.rms_relative_error)},
          {"max_relative_error", number_or_null(fit.max_relative_error)},
          {"reduced_chi2", fit.reduced_chi2},
          {"chi2", fit.chi2},
          {"points", fit.points},
          {"free_parameters", fit.free_parameters},
          {"albedo", albedo},
          {"reciprocal", fit.reciprocal},
          {"energy_bounded", fit.energy_bounded},
          {"isotropic", fit.isotropic},
          {"starts", fit.starts},
          {"starts_at_best", fit.starts_at_best},
          {"seconds", fit.seconds}};
}

nlohmann::json models_json(const FitReport& report) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& wavelength : report.wavelengths)
    for (const auto& fit : wavelength.fits) list.push_back(model_fit_json(fit));
  return {{"models", list}};
}

nlohmann::json report_json(const FitReport& report) {
  nlohmann::json per_wavelength = nlohmann::json::array();
  for (const auto& wavelength : report.wavelengths) {
    nlohmann::json fits = nlohmann::json::array();
    for (const auto& fit : wavelength.fits) fits.push_back(model_fit_json(fit));
    per_wavelength.push_back({{"wavelength_nm", wavelength.wavelength_nm},
                              {"points", wavelength.points},
                              {"seconds", wavelength.seconds},
                              {"models", fits}});
  }
  nlohmann::json fixed = nlohmann::json::object();
  for (const auto& [name, value] : report.options.fixed) fixed[name] = value;
  return {{"source", report.source},
          {"quantity", report.quantity},
          {"metric", metric_description(report.options)},
          {"log_sigma_floor", report.options.log_sigma_floor},
          {"starts", report.options.starts},
          {"fixed", fixed},
          {"material", report.options.material},
          {"skipped_rows", report.skipped_rows},
          {"failed_rows", report.failed_rows},
          {"notes", report.notes},
          {"wavelengths", per_wavelength},
          {"models", models_json(report)["models"]}};
}

std::string fit_markdown(const FitReport& report, const std::vector<std::string>& image_links,
                         const std::string& heading) {
  std::string text;
  text += fmt::format("Fitted quantity: `{}` from `{}` ({} rows skipped, {} failed, not fitted).\n\n", report.quantity,
                      report.source, report.skipped_rows, report.failed_rows);
  if (!report.options.material.empty())
    text += fmt::format("Fresnel index held at the material `{}` (eta, kappa fixed where a model has them).\n\n",
                        report.options.material);
  for (const auto& [name, value] : report.options.fixed) text += fmt::format("Held: `{} = {}`.\n\n", name, value);
  text += metric_description(report.options) + "\n\n";
  for (const auto& wavelength : report.wavelengths) {
    text += fmt::format("{} Ranking at {} nm ({} points, {:.2f} s)\n\n", heading, wavelength.wavelength_nm,
                        wavelength.points, wavelength.seconds);
    std::string albedo_header;
    if (!wavelength.fits.empty())
      for (const auto& [theta, value] : wavelength.fits.front().albedo)
        albedo_header += fmt::format(" A({:g}°) |", theta);
    text += "| rank | model | parameters (± standard error) | reduced χ² | rms e | max e | rms rel. | max rel. |" +
            albedo_header + " reciprocal | starts at best |\n";
    text += "|---|---|---|---|---|---|---|---|";
    for (std::size_t i = 0; !wavelength.fits.empty() && i < wavelength.fits.front().albedo.size(); ++i) text += "---|";
    text += "---|---|\n";
    int rank = 0;
    for (const auto& fit : wavelength.fits) {
      std::string parameters;
      for (const auto& p : fit.parameters) {
        parameters += parameters.empty() ? "" : ", ";
        if (p.fixed)
          parameters += fmt::format("{} = {:.4g} (held)", p.name, p.value);
        else if (std::isfinite(p.standard_error))
          parameters += fmt::format("{} = {:.4g} ± {:.2g}", p.name, p.value, p.standard_error);
        else
          parameters += fmt::format("{} = {:.4g} ({})", p.name, p.value, p.at_bound ? "at bound" : "unconstrained");
      }
      std::string albedo;
      for (const auto& [theta, value] : fit.albedo) albedo += " " + format_number(value) + " |";
      text += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} |{} {} | {}/{} |\n", ++rank, fit.label, parameters,
                          format_number(fit.reduced_chi2), format_number(fit.rms_error), format_number(fit.max_error),
                          format_number(fit.rms_relative_error), format_number(fit.max_relative_error), albedo,
                          fit.reciprocal ? "yes" : "no", fit.starts_at_best, fit.starts);
    }
    text += "\n";
  }
  for (const auto& note : report.notes) text += "- " + note + "\n";
  if (!report.notes.empty()) text += "\n";
  for (const auto& link : image_links) text += fmt::format("![{}]({})\n\n", link, link);
  return text;
}

FitPlots write_fit_plots(const std::filesystem::path& directory, const FitReport& report,
                         const MeasurementTable& table, std::size_t best_models) {
  FitPlots plots;
  std::filesystem::create_directories(directory);
  std::vector<io::PlotJob> jobs;
  for (const auto& wavelength : report.wavelengths) {
    const MeasurementTable subset = at_wavelength(table, wavelength.wavelength_nm);
    const std::size_t shown = std::min(best_models, wavelength.fits.size());
    std::vector<std::unique_ptr<models::BrdfModel>> shown_models;
    for (std::size_t m = 0; m < shown; ++m)
      shown_models.push_back(models::make_model(wavelength.fits[m].family, wavelength.fits[m].choices));
    const std::string stem = wavelength_stem(wavelength.wavelength_nm);

    // In-plane curves: one PNG per light position (θi, φi, ψ) with in-plane points.
    std::map<std::tuple<double, double, double>, std::vector<std::size_t>> planes;
    for (std::size_t k = 0; k < subset.points.size(); ++k) {
      const auto& point = subset.points[k];
      if (std::isfinite(signed_theta_r_deg(point)))
        planes[{point.theta_i_deg, point.phi_i_deg, point.sample_rotation_deg}].push_back(k);
    }
    for (const auto& [light, indices] : planes) {
      if (indices.size() < 3) continue;
      const auto [theta_i, phi_i, rotation] = light;
      const std::string name =
          fmt::format("fit_in_plane_{}_theta_i_{:g}_phi_i_{:g}_rot_{:g}", stem, theta_i, phi_i, rotation);
      std::string data = "# signed_theta_r_deg value stderr (data)\n";
      double lowest = HUGE_VAL, highest = 0;  // the y range follows the data, not a model's far tail
      for (std::size_t k : indices)
        if (subset.points[k].value > 0) {
          lowest = std::min(lowest, subset.points[k].value);
          highest = std::max(highest, subset.points[k].value);
        }
      if (!(highest > 0)) continue;
      for (std::size_t k : indices)
        if (subset.points[k].value > 0)
          data += fmt::format("{} {} {}\n", signed_theta_r_deg(subset.points[k]), subset.points[k].value,
                              subset.points[k].standard_error);
      data += "\n\n";
      std::string plot = fmt::format("plot \"{}.dat\" index 0 using 1:2:3 with yerrorbars pointtype 7 pointsize 0.6 "
                                     "lc rgb \"black\" title \"data ({})\"",
                                     name, report.quantity);
      for (std::size_t m = 0; m < shown; ++m) {
        const auto brdf = shown_models[m]->bind(wavelength.fits[m].parameter_values());
        data += fmt::format("# {}\n", wavelength.fits[m].label);
        const glm::dvec3 wi = direction_from_degrees(theta_i, phi_i - rotation);
        for (double s = -89.0; s <= 89.0; s += 0.5) {
          const glm::dvec3 wo = direction_from_degrees(std::abs(s), (s < 0 ? phi_i + 180.0 : phi_i) - rotation);
          const double f = brdf->evaluate(wi, wo);
          if (f > 0) data += fmt::format("{} {}\n", s, f);
        }
        data += "\n\n";
        plot += fmt::format(", \\\n     \"{}.dat\" index {} using 1:2 with lines linewidth 2 title {}", name, m + 1,
                            io::gnuplot_quote(fmt::format("#{} {} (χ²_ν {:.3g})", m + 1, wavelength.fits[m].label,
                                                          wavelength.fits[m].reduced_chi2)));
      }
      jobs.push_back(io::PlotJob{
          directory,
          name,
          {{name + ".dat", data}},
          fmt::format("set title {}\n",
                      io::gnuplot_quote(fmt::format("{} and the best fits — θi = {:g}°, φi = {:g}°, {:g} nm",
                                                    report.quantity, theta_i, phi_i, wavelength.wavelength_nm))) +
              "set xlabel \"signed θ_r (deg)   (< 0: specular side)\"\nset ylabel \"BRDF (1/sr)\"\n"
              "set logscale y\nset format y \"10^{%L}\"\nset grid\nset xrange [-90:90]\nset xtics 15\n"
              "set key bottom center box opaque font \",9\"\n" +
              fmt::format("set yrange [{}:{}]\n", lowest / 100.0, highest * 5.0) + plot + "\n"});
    }

    // Residual maps: r = e/s at each point over (Δφ, θr), one panel per θi.
    std::set<double> thetas;
    for (const auto& point : subset.points) thetas.insert(point.theta_i_deg);
    const std::size_t panels = thetas.size();
    const std::size_t columns = std::min<std::size_t>(3, panels), rows = (panels + columns - 1) / columns;
    for (std::size_t m = 0; m < shown; ++m) {
      const ModelFit& fit = wavelength.fits[m];
      const std::string name = fmt::format("fit_residuals_{}_rank_{}", stem, m + 1);
      std::string data, script;
      script += "set palette defined (-5 \"#2040c0\", 0 \"#f0f0f0\", 5 \"#c02020\")\nset cbrange [-5:5]\n"
                "set xrange [-10:370]\nset yrange [0:90]\nset xtics 90\nset ytics 30\nset grid\n"
                "set xlabel \"φr − φi (deg)\"\nset ylabel \"θr (deg)\"\nset cblabel \"r = e/s\"\n";
      script += fmt::format("set multiplot layout {},{} title {}\n", rows, columns,
                            io::gnuplot_quote(fmt::format("Normalized residuals, #{} {} (χ²_ν {:.3g})", m + 1,
                                                          fit.label, fit.reduced_chi2)));
      std::size_t block = 0;
      for (double theta_i : thetas) {
        data += fmt::format("# theta_i {}\n# dphi_deg theta_r_deg residual\n", theta_i);
        for (std::size_t k = 0; k < subset.points.size(); ++k)
          if (subset.points[k].theta_i_deg == theta_i)
            data += fmt::format("{} {} {}\n", relative_azimuth_deg(subset.points[k]), subset.points[k].theta_r_deg,
                                std::clamp(fit.residuals[k], -5.0, 5.0));
        data += "\n\n";
        script += fmt::format("set title \"θi = {:g}°\"\nplot \"{}.dat\" index {} using 1:2:3 with points pointtype 7 "
                              "pointsize 1.3 palette notitle\n",
                              theta_i, name, block++);
      }
      script += "unset multiplot\n";
      jobs.push_back(io::PlotJob{directory, name, {{name + ".dat", data}}, script,
                                 io::png_terminal(int(420 * columns + 60), int(360 * rows + 60), 10)});
    }
  }
  const std::vector<io::PlotStatus> statuses = io::render_all(jobs);
  plots.pngs = io::rendered_pngs(statuses);
  plots.warnings = io::plot_warnings(statuses);
  return plots;
}

FitPlots write_fit_outputs(const std::filesystem::path& directory, const FitReport& report,
                           const MeasurementTable& table) {
  std::filesystem::create_directories(directory);
  FitPlots plots = write_fit_plots(directory / "plots", report, table);
  std::vector<std::string> links;
  for (const auto& png : plots.pngs) links.push_back("plots/" + png.filename().string());
  std::string markdown = "# Model fits\n\n" + fit_markdown(report, links, "##");
  for (const auto& warning : plots.warnings) markdown += "> plot warning: " + warning + "\n\n";
  io::write_file_atomically(directory / "fit.md", markdown);
  io::write_file_atomically(directory / "fit.json", report_json(report).dump(2) + "\n");
  return plots;
}

}  // namespace gonio::fit
