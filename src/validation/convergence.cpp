#include "validation/convergence.h"

#include "core/conventions.h"
#include "geometry/microsurface.h"
#include "io/files.h"
#include "io/gnuplot.h"
#include "materials/material.h"
#include "tracer/embree_device.h"
#include "tracer/sample_tracer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace gonio::validation {

namespace {

using measurement::DetectorPosition;
using measurement::MeasurementSettings;

struct LightCase {
  MeasurementSettings settings;  // beam, detectors, aperture, index; rays/seed/sampling set per row
  std::vector<double> truth;     // per detector
  bool single_bounce = false;    // compare the single-bounce BRDF (else the detector signal)
};

struct CaseDefinition {
  std::string description, spec;
  std::vector<LightCase> lights;
  std::vector<std::string> estimators;
};

std::complex<double> gold_at_550nm() { return materials::find_material("Au").index_at(550.0); }

DetectorPosition position_of(const glm::dvec3& w) {
  return {degrees_from_radians(theta_of(w)), degrees_from_radians(phi_of(w))};
}

CaseDefinition flat_conductor() {
  CaseDefinition c;
  c.spec = "flat";
  c.description = "flat gold (Au, 550 nm), divergent beam δ = 2°, detector β = 1.5° at the specular direction: "
                  "Φ_det/Φ_inc = (Ω_β/Ω_δ) × mean of the exact Fresnel R over the β-cone of incidence";
  c.estimators = {"random", "sobol"};
  const auto eta = gold_at_550nm();
  const double divergence = 2.0, aperture = 1.5;
  for (double theta_i : {0.0, 30.0, 60.0, 75.0}) {
    LightCase light;
    light.settings.beam = {theta_i, 0.0, divergence, 0.0};
    light.settings.detectors = {{theta_i, 180.0}};
    light.settings.aperture_half_angle_deg = aperture;
    light.settings.eta = {eta};
    const double beta = radians_from_degrees(aperture), delta = radians_from_degrees(divergence);
    const double mean_R = cone_average([&](const glm::dvec3& w) { return fresnel_reflectance(eta, w.z); },
                                       direction_from_degrees(theta_i, 0.0), beta);
    light.truth = {measurement::detector_solid_angle_sr(beta) / measurement::detector_solid_angle_sr(delta) * mean_R};
    c.lights.push_back(light);
  }
  return c;
}

CaseDefinition vcavity() {
  CaseDefinition c;
  c.spec = "vcavity:distribution=beckmann,alpha=0.3";
  c.description =
      "V-cavity, Beckmann α = 0.3, gold (Au, 550 nm), θi = 30°, in-plane detectors β = 2° every 10° over the "
      "lobe (signed θr −80°..20°): single-bounce BRDF = F(ωi·h) D G_vcavity / (4 cos θi cos θo) averaged over "
      "the detector cone";
  c.estimators = {"random", "sobol-entry", "sobol"};
  const auto eta = gold_at_550nm();
  const auto distribution = optics::make_distribution("beckmann", 0.3);
  LightCase light;
  const double theta_i = 30.0;
  light.settings.beam = {theta_i, 0.0};
  light.settings.aperture_half_angle_deg = 2.0;
  light.settings.eta = {eta};
  light.single_bounce = true;
  const glm::dvec3 wi = direction_from_degrees(theta_i, 0.0);
  for (double signed_theta = -80.0; signed_theta <= 20.0; signed_theta += 10.0) {
    const DetectorPosition position{std::abs(signed_theta), signed_theta < 0.0 ? 180.0 : 0.0};
    light.settings.detectors.push_back(position);
    light.truth.push_back(detector_average(
        [&](const glm::dvec3& wo) { return vcavity_single_bounce_brdf(*distribution, eta, wi, wo); }, position, 2.0));
  }
  c.lights.push_back(light);
  return c;
}

CaseDefinition mirror_grating() {
  CaseDefinition c;
  const double facet_angle = 30.0;
  c.spec = fmt::format("vgroove:angle={}", facet_angle);
  c.description =
      "symmetric V-groove grating, facet angle 30°, gold (Au, 550 nm), θi = 10° and 40° in the plane across the "
      "grooves: a detector (β = 0.5°) at each exit direction reads the closed-form exit energy "
      "(exact 2D paths between breakpoints, Π F over each path's bounces)";
  c.estimators = {"random", "sobol"};
  const auto eta = gold_at_550nm();
  for (double theta_i : {10.0, 40.0}) {
    LightCase light;
    light.settings.beam = {theta_i, 0.0};
    light.settings.aperture_half_angle_deg = 0.5;
    light.settings.eta = {eta};
    // Exits of the same direction (different bounce counts) land in the same detector.
    std::vector<std::pair<glm::dvec3, double>> directions;
    for (const GratingExit& exit :
         mirror_grating_exits(radians_from_degrees(facet_angle), radians_from_degrees(theta_i), eta)) {
      auto same = std::find_if(directions.begin(), directions.end(),
                               [&](const auto& d) { return glm::length(d.first - exit.direction) < 1e-9; });
      if (same == directions.end())
        directions.push_back({exit.direction, exit.energy});
      else
        same->second += exit.energy;
    }
    for (const auto& [direction, energy] : directions) {
      const DetectorPosition position = position_of(direction);
      if (position.theta_deg >= 85.0 || energy < 1e-3) continue;
      light.settings.detectors.push_back(position);
      light.truth.push_back(energy);
    }
    c.lights.push_back(light);
  }
  return c;
}

CaseDefinition case_named(const std::string& name) {
  if (name == "flat-conductor") return flat_conductor();
  if (name == "vcavity") return vcavity();
  if (name == "mirror-grating") return mirror_grating();
  std::string names;
  for (const auto& n : convergence_case_names()) names += (names.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown convergence case '" + name + "' (cases: " + names + ")");
}

void configure(MeasurementSettings& s, const std::string& estimator) {
  s.sampling = estimator == "random" ? measurement::Sampling::Random : measurement::Sampling::Sobol;
  s.sobol_cavities = estimator != "sobol-entry";
}

// log(error) = a + b log(t) by least squares; t at 1 %.
void fit_time_to_one_percent(ConvergenceReport& report) {
  for (const auto& estimator : report.estimators) {
    double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (const auto& row : report.rows)
      if (row.estimator == estimator && row.seconds > 0.0 && row.rms_relative_error > 0.0) {
        const double x = std::log(row.seconds), y = std::log(row.rms_relative_error);
        n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y;
      }
    double slope = std::nan(""), seconds = std::nan("");
    if (n >= 2 && n * sxx - sx * sx > 0.0) {
      slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
      const double intercept = (sy - slope * sx) / n;
      if (slope < 0.0) seconds = std::exp((std::log(0.01) - intercept) / slope);
    }
    report.fitted_slope[estimator] = slope;
    report.seconds_to_one_percent[estimator] = seconds;
  }
}

}  // namespace

std::vector<std::string> convergence_case_names() { return {"flat-conductor", "vcavity", "mirror-grating"}; }

std::vector<std::uint64_t> default_budgets(const std::string& case_name) {
  if (case_name == "flat-conductor") return {4000, 16000, 64000, 256000};
  if (case_name == "vcavity") return {10000, 40000, 160000, 640000};
  if (case_name == "mirror-grating") return {4000, 16000, 64000, 256000};
  case_named(case_name);  // throws naming the cases
  return {};
}

ConvergenceReport run_convergence(const std::string& case_name, const ConvergenceSettings& settings) {
  const CaseDefinition definition = case_named(case_name);
  const std::vector<std::uint64_t> budgets = settings.budgets.empty() ? default_budgets(case_name) : settings.budgets;
  for (std::uint64_t b : budgets)
    if (b < static_cast<std::uint64_t>(measurement::kDefaultReplicates))
      throw std::invalid_argument(fmt::format("convergence budget {} is below {} rays (the replicates)", b,
                                              measurement::kDefaultReplicates));
  ConvergenceReport report;
  report.case_name = case_name;
  report.description = definition.description;
  report.sample_spec = definition.spec;
  report.estimators = definition.estimators;
  report.threads = settings.threads;
  double load[1] = {0.0};
  if (::getloadavg(load, 1) == 1) report.load_average = load[0];

  const geometry::Microsurface surface = geometry::make_microsurface(definition.spec);
  tracer::EmbreeDevice device;
  const tracer::TracedSample sample(device, surface);
  for (std::size_t b = 0; b < budgets.size(); ++b)
    for (const auto& estimator : definition.estimators) {
      ConvergenceRow row;
      row.estimator = estimator;
      row.rays = budgets[b];
      double sum_e2 = 0.0, sum_z = 0.0, sum_z2 = 0.0;
      int scored = 0;
      for (const LightCase& light : definition.lights) {
        MeasurementSettings s = light.settings;
        s.rays = budgets[b];
        s.seed = settings.seed + 1000 * b;
        s.threads = settings.threads;
        configure(s, estimator);
        const auto result = measurement::measure(sample, s);
        row.seconds += result.seconds;
        for (std::size_t d = 0; d < result.readings.size(); ++d) {
          const auto& estimate =
              light.single_bounce ? result.readings[d].single_bounce_brdf : result.readings[d].signal;
          const double truth = light.truth[d];
          const double relative = (estimate.value - truth) / truth;
          sum_e2 += relative * relative;
          row.max_relative_error = std::max(row.max_relative_error, std::abs(relative));
          ++row.readings;
          if (estimate.standard_error > 0.0) {
            const double z = (estimate.value - truth) / estimate.standard_error;
            sum_z += z, sum_z2 += z * z, ++scored;
          }
        }
      }
      row.rms_relative_error = std::sqrt(sum_e2 / row.readings);
      row.mean_z = scored ? sum_z / scored : std::nan("");
      row.mean_z2 = scored ? sum_z2 / scored : std::nan("");
      report.rows.push_back(row);
    }
  fit_time_to_one_percent(report);
  return report;
}

nlohmann::json convergence_json(const ConvergenceReport& report) {
  nlohmann::json rows = nlohmann::json::array();
  auto number = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  for (const auto& r : report.rows)
    rows.push_back({{"estimator", r.estimator},
                    {"rays", r.rays},
                    {"seconds", r.seconds},
                    {"rms_relative_error", r.rms_relative_error},
                    {"max_relative_error", r.max_relative_error},
                    {"mean_z", number(r.mean_z)},
                    {"mean_z2", number(r.mean_z2)},
                    {"readings", r.readings}});
  nlohmann::json to_one_percent = nlohmann::json::object(), slopes = nlohmann::json::object();
  for (const auto& [estimator, seconds] : report.seconds_to_one_percent) to_one_percent[estimator] = number(seconds);
  for (const auto& [estimator, slope] : report.fitted_slope) slopes[estimator] = number(slope);
  return {{"case", report.case_name},
          {"description", report.description},
          {"sample", report.sample_spec},
          {"estimators", report.estimators},
          {"rows", rows},
          {"seconds_to_one_percent_rms", to_one_percent},
          {"fitted_slope", slopes},
          {"load_average", report.load_average},
          {"threads", report.threads}};
}

WrittenFiles write_convergence_report(const ConvergenceReport& report, const std::filesystem::path& directory) {
  std::filesystem::create_directories(directory);
  WrittenFiles written;
  const std::string stem = "convergence-" + report.case_name;

  // Data: one block per estimator (seconds, RMS, max); the 1/√t line through the first MC row.
  std::string data, clauses;
  int block = 0;
  for (const auto& estimator : report.estimators) {
    data += "# " + estimator + "\n";
    for (const auto& r : report.rows)
      if (r.estimator == estimator)
        data += fmt::format("{} {} {} {}\n", r.seconds, r.rms_relative_error, r.max_relative_error, r.rays);
    data += "\n\n";
    clauses += fmt::format("{}\"{}.dat\" index {} using 1:2 with linespoints pt 7 lw 2 title {}",
                           block == 0 ? "plot " : ", \\\n     ", stem, block, io::gnuplot_quote(estimator + " (RMS)"));
    ++block;
  }
  const ConvergenceRow* anchor = nullptr;
  for (const auto& r : report.rows)
    if (r.estimator == report.estimators.front() && r.seconds > 0.0) {
      anchor = &r;
      break;
    }
  if (anchor)
    clauses += fmt::format(", \\\n     {} * sqrt({} / x) with lines dt 2 lc rgb \"#808080\" title \"∝ 1/√t\"",
                           anchor->rms_relative_error, anchor->seconds);
  clauses += ", \\\n     0.01 with lines dt 3 lc rgb \"#c00000\" title \"1 %\"";
  add_plot(directory, stem, data,
           fmt::format("set title {}\n", io::gnuplot_quote("Error against wall time — " + report.case_name)) +
               "set xlabel \"wall time of the traces (s)\"\nset ylabel \"RMS relative error\"\n"
               "set logscale xy\nset format y \"10^{%L}\"\nset grid\nset key top right box opaque\n" +
               clauses + "\n",
           written);

  std::string md = fmt::format("# Convergence: {}\n\n{}\n\n", report.case_name, report.description);
  md += fmt::format("Sample `{}`; {} threads (0: all cores); machine 1-minute load average {:.2f} when measured. "
                    "Seconds are the wall time of the traces.\n\n",
                    report.sample_spec, report.threads, report.load_average);
  md += fmt::format(
      "Estimators: `random` = plain Monte Carlo (Philox), error bar from the per-ray variance; `sobol` = "
      "Owen-scrambled "
      "Sobol entry points (and V-cavity draws, and divergent-beam directions), error bar from {} independent "
      "randomizations; `sobol-entry` = Sobol entry points with the V-cavities drawn at random.\n\n",
      measurement::kDefaultReplicates);
  md += "| estimator | rays | seconds | RMS rel. error | max rel. error | mean z | mean z² | readings |\n";
  md += "|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : report.rows)
    md += fmt::format("| {} | {} | {:.4f} | {:.3e} | {:.3e} | {:+.2f} | {:.2f} | {} |\n", r.estimator, r.rays,
                      r.seconds, r.rms_relative_error, r.max_relative_error, r.mean_z, r.mean_z2, r.readings);
  md += "\n| estimator | fitted slope d log(error)/d log(t) | time to 1 % RMS (s) |\n|---|---:|---:|\n";
  for (const auto& estimator : report.estimators) {
    const double slope = report.fitted_slope.at(estimator), seconds = report.seconds_to_one_percent.at(estimator);
    md += fmt::format("| {} | {} | {} |\n", estimator, std::isfinite(slope) ? fmt::format("{:.3f}", slope) : "–",
                      std::isfinite(seconds) ? fmt::format("{:.4g}", seconds) : "–");
  }
  md += "\n(The time to 1 % comes from the fitted line; outside the measured range it is an extrapolation.)\n\n";
  if (written.warnings.empty())
    md += fmt::format("![error against time]({}.png)\n", stem);
  else
    md += "(plot not made: " + written.warnings.front() + ")\n";
  io::write_file_atomically(directory / (stem + ".md"), md);
  written.files.insert(written.files.begin(), directory / (stem + ".md"));
  return written;
}

}  // namespace gonio::validation
