#include "validation/validate.h"

#include "core/conventions.h"
#include "geometry/microsurface.h"
#include "io/files.h"
#include "io/gnuplot.h"
#include "numerics/chi_square.h"
#include "optics/masking.h"
#include "tracer/embree_device.h"
#include "tracer/sample_tracer.h"

#include <fmt/format.h>

#include <algorithm>
#include <functional>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace gonio::validation {

bool ValidationReport::passed() const {
  return !checks.empty() && std::all_of(checks.begin(), checks.end(), [](const Check& c) { return c.passed; });
}

namespace {

using measurement::DetectorPosition;
using measurement::Estimate;

// A reading gets a z-score only with enough detector hits that its replicate error bar means
// something (replicates of a handful of hits each have a skewed spread).
constexpr std::uint64_t kMinimumHits = 200;
// Pass criteria of the statistical checks (stated in the report).
constexpr double kMaxAbsZ = 5.0;       // replicate t-statistics have heavier tails than a normal
// Mean z² of n calibrated readings is χ²_n / n: 1 on average, spread ~√(2/n). A check fails above
// its 99.9 % quantile, so a correct model fails one check in a thousand whatever n (2.10 for 25
// readings, 3.74 for 6).
constexpr double kMeanZ2FalseFailure = 1e-3;
constexpr int kMinimumScoredReadings = 10;  // of the V-cavity BRDF check
// The reason a check could not conclude, for its result line ("" when there are enough readings).
std::string too_few_readings(int scored, int needed) {
  if (scored >= needed) return "";
  return fmt::format(" — too few readings with ≥ {} detector hits ({} < {}): raise --rays or --aperture", kMinimumHits,
                     scored, needed);
}
double max_mean_z2(int readings) {
  if (readings < 1) return 0.0;
  double low = 0.0, high = 100.0;  // bracket of χ²/n; P[χ²_n ≥ 100 n] is far below 1e-3
  for (int step = 0; step < 60; ++step) {
    const double middle = 0.5 * (low + high);
    (numerics::chi_square_p_value(middle * readings, readings) > kMeanZ2FalseFailure ? low : high) = middle;
  }
  return high;
}
constexpr double kRejectMeanZ2 = 25.0;  // a wrong model must miss by far more

struct ZStats {
  int count = 0;
  double sum_z2 = 0.0, max_abs_z = 0.0;
  double mean_z2() const { return count ? sum_z2 / count : 0.0; }
};
ZStats z_stats(const std::vector<Comparison>& points) {
  ZStats s;
  for (const auto& p : points)
    if (p.scored) ++s.count, s.sum_z2 += p.z * p.z, s.max_abs_z = std::max(s.max_abs_z, std::abs(p.z));
  return s;
}

double z_of(const Estimate& simulated, double analytic) {
  return simulated.standard_error > 0.0 ? (simulated.value - analytic) / simulated.standard_error : 0.0;
}

// Detector positions of one light position: in-plane every 10° (not within 6° of the retro
// direction, where a real detector blocks the beam and the V-cavity G has its kink), every 2° within
// 8° of the specular direction (so that a narrow lobe, α ≈ 0.05, still has ten readings with
// signal), and a few out of the plane. Signed θ: negative on the specular side (φ = 180°).
std::vector<DetectorPosition> detector_set(double theta_i_deg) {
  std::vector<double> signed_thetas;
  for (double signed_theta = -80.0; signed_theta <= 80.0; signed_theta += 10.0) signed_thetas.push_back(signed_theta);
  for (double offset = -8.0; offset <= 8.0; offset += 2.0) signed_thetas.push_back(-theta_i_deg + offset);
  std::sort(signed_thetas.begin(), signed_thetas.end());
  std::vector<DetectorPosition> positions;
  for (std::size_t k = 0; k < signed_thetas.size(); ++k) {
    const double signed_theta = signed_thetas[k];
    if (std::abs(signed_theta - theta_i_deg) < 6.0 || std::abs(signed_theta) > 85.0) continue;
    if (k > 0 && std::abs(signed_theta - signed_thetas[k - 1]) < 1e-9) continue;  // listed twice
    positions.push_back({std::abs(signed_theta), signed_theta < 0.0 ? 180.0 : 0.0});
  }
  for (double phi : {90.0, 135.0, 225.0})
    for (double theta : {20.0, 40.0, 60.0}) positions.push_back({theta, phi});
  return positions;
}

measurement::MeasurementSettings settings_for(const ValidationSettings& v, double theta_i_deg,
                                              std::vector<DetectorPosition> detectors, const FacetIndex& eta) {
  measurement::MeasurementSettings s;
  s.beam.theta_i_deg = theta_i_deg;
  s.detectors = std::move(detectors);
  s.aperture_half_angle_deg = v.aperture_half_angle_deg;
  if (eta) s.eta = {*eta};
  s.rays = v.rays;
  s.seed = v.seed;
  s.threads = v.threads;
  return s;
}

// Escaped energy by bounce class of a traced light position.
LightEnergy energy_of(const measurement::LightPositionTrace& trace, double theta_i_deg) {
  LightEnergy e{theta_i_deg};
  for (const auto& replicate : trace.replicates)
    for (std::size_t k = 0; k < replicate.bounces.size(); ++k)
      (replicate.bounces[k] == 1 ? e.single_bounce : e.multiple_bounce) += replicate.weights[k * trace.wavelengths];
  e.single_bounce /= static_cast<double>(trace.rays);
  e.multiple_bounce /= static_cast<double>(trace.rays);
  return e;
}

// The microfacet comparison shared by the V-cavity and the Gaussian heightfield: one trace per θi,
// every reading against `model` (its G), the extracted G against both G's.
void compare_microfacet(const tracer::TracedSample& sample, const optics::MicrofacetDistribution& distribution,
                        optics::MaskingModel model, const ValidationSettings& v, const std::vector<double>& thetas_i,
                        ValidationReport& report) {
  const double scale = 1.0 + v.inject_error;
  for (double theta_i : thetas_i) {
    const auto settings = settings_for(v, theta_i, detector_set(theta_i), v.eta);
    const auto trace = measurement::trace_light_position(sample, settings);
    const auto readings = measurement::read_detectors(trace, settings.detectors, settings.aperture_half_angle_deg);
    report.rays += trace.rays;
    report.energy.push_back(energy_of(trace, theta_i));
    const glm::dvec3 wi = direction_from_degrees(theta_i, 0.0);
    for (const auto& r : readings) {
      auto average = [&](auto&& f) { return detector_average(f, r.position, v.aperture_half_angle_deg); };
      auto G_of = [&](optics::MaskingModel m, const glm::dvec3& wo) {
        return optics::masking_shadowing(m, distribution, wi, wo, glm::normalize(wi + wo));
      };
      const double fd =
          average([&](const glm::dvec3& wo) { return fresnel_distribution_term(distribution, v.eta, wi, wo); });
      const double with_model = average([&](const glm::dvec3& wo) {
        return fresnel_distribution_term(distribution, v.eta, wi, wo) * G_of(model, wo);
      });
      const double with_vcavity = average([&](const glm::dvec3& wo) {
        return fresnel_distribution_term(distribution, v.eta, wi, wo) * G_of(optics::MaskingModel::VCavity, wo);
      });
      Comparison c;
      c.theta_i_deg = theta_i;
      c.theta_r_deg = r.position.theta_deg;
      c.phi_r_deg = r.position.phi_deg;
      c.in_plane = r.position.phi_deg == 0.0 || r.position.phi_deg == 180.0;
      c.signed_theta_r_deg = r.position.phi_deg == 180.0 ? -r.position.theta_deg : r.position.theta_deg;
      c.simulated = r.single_bounce_brdf;
      c.multiple = r.multiple_bounce_brdf;
      c.analytic = scale * with_model;
      c.scored = r.hits >= kMinimumHits && fd > 0.0;
      c.z = z_of(c.simulated, c.analytic);
      if (fd > 0.0) {
        c.extracted_G = {c.simulated.value / fd, c.simulated.standard_error / fd};
        c.model_G = scale * with_model / fd;
        c.vcavity_G = with_vcavity / fd;
      }
      report.brdf.push_back(c);
    }
  }
}

void vcavity_checks(const tracer::TracedSample& sample, const optics::MicrofacetDistribution& distribution,
                    const ValidationSettings& v, ValidationReport& report) {
  compare_microfacet(sample, distribution, optics::MaskingModel::VCavity, v, {0.0, 30.0, 60.0}, report);
  const ZStats all = z_stats(report.brdf);
  std::vector<Comparison> in_plane, out_of_plane;
  for (const auto& c : report.brdf) (c.in_plane ? in_plane : out_of_plane).push_back(c);
  const ZStats zi = z_stats(in_plane), zo = z_stats(out_of_plane);
  report.checks.push_back(
      {"V-cavity single-bounce BRDF = F(ωi·h) D G_vcavity / (4 cos θi cos θo)",
       fmt::format("every scored reading |z| < {} and mean z² < {:.3f}, the 99.9 % quantile of χ²_n/n (readings with "
                   "≥ {} detector hits)",
                   kMaxAbsZ, max_mean_z2(all.count), kMinimumHits),
       fmt::format("{} readings: mean z² = {:.3f}, max |z| = {:.2f}; in plane {} (mean z² {:.3f}), out of plane {} "
                   "(mean z² {:.3f}){}",
                   all.count, all.mean_z2(), all.max_abs_z, zi.count, zi.mean_z2(), zo.count, zo.mean_z2(),
                   too_few_readings(all.count, kMinimumScoredReadings)),
       all.count >= kMinimumScoredReadings && all.max_abs_z < kMaxAbsZ && all.mean_z2() < max_mean_z2(all.count)});

  // The 1981 π-form is a constant factor above: the simulation must reject it.
  report.cook_torrance_1981_factor = cook_torrance_1981_factor(distribution.name(), distribution.alpha_x());
  double sum_z2_1981 = 0.0;
  int n1981 = 0;
  for (const auto& c : report.brdf)
    if (c.scored) {
      const double z = z_of(c.simulated, report.cook_torrance_1981_factor * c.analytic);
      sum_z2_1981 += z * z, ++n1981;
    }
  report.checks.push_back(
      {"The Cook-Torrance 1981 π-form (D without 1/π, π instead of 4) does not match",
       fmt::format("f_1981 / f_modern is one constant (evaluated through the model registry) and its mean z² > {}",
                   kRejectMeanZ2),
       fmt::format("f_1981 / f_modern = {:.6g}; mean z² against the 1981 form = {:.4g}",
                   report.cook_torrance_1981_factor, n1981 ? sum_z2_1981 / n1981 : 0.0),
       n1981 > 0 && sum_z2_1981 / n1981 > kRejectMeanZ2});

  // Extracted G (the same readings, divided by F D/(4 cos cos)): its error in G units.
  double max_dG = 0.0, sum_dG2 = 0.0;
  int nG = 0;
  for (const auto& c : report.brdf)
    if (c.scored && c.model_G > 0.05) {
      const double dG = c.extracted_G.value - c.model_G;
      max_dG = std::max(max_dG, std::abs(dG)), sum_dG2 += dG * dG, ++nG;
    }
  report.checks.push_back(
      {"Extracted G = f1 / (F D/(4 cos θi cos θo)) equals G_vcavity",
       fmt::format("same readings as the BRDF check (mean z² < {:.3f}); G errors reported", max_mean_z2(all.count)),
       fmt::format("{} readings with G > 0.05: RMS |G_extracted − G_vcavity| = {:.4f}, max {:.4f}", nG,
                   nG ? std::sqrt(sum_dG2 / nG) : 0.0, max_dG),
       nG > 0 && all.mean_z2() < max_mean_z2(all.count)});

  // The highlight follows F at the microfacet angle. Shown with glass whatever the sample's index:
  // at θi = 70° its F(θi) = 0.175 is 1.4-4× its F(ωi·h) away from the specular direction (a
  // metal's F varies far less, and a mirror's not at all).
  ValidationSettings fv = v;
  fv.eta = std::complex<double>(1.5, 0.0);
  report.fresnel_angle_index_label = "glass, η = 1.5";
  const double theta_i = 70.0;
  const glm::dvec3 wi = direction_from_degrees(theta_i, 0.0);
  // Detectors where the lobe has signal, whatever α: a narrow lobe puts nothing at 10°-50°, a broad
  // one little anywhere. Each candidate's share of the rays comes from the closed form; the light
  // position gets 4× the rays of the others, more (up to 16×) until three candidates are predicted
  // twice the hits a reading needs to be scored, and keeps the candidates that are. Those within 3°
  // of the specular direction are left out (there ωi·h = cos θi and both F agree).
  std::vector<DetectorPosition> candidates;
  for (double theta = 10.0; theta <= 85.0; theta += 5.0)
    if (std::abs(theta - theta_i) >= 3.0) candidates.push_back({theta, 180.0});
  for (double theta : {20.0, 40.0, 60.0}) candidates.push_back({theta, 150.0});
  std::vector<double> hit_fraction;  // of the rays, per candidate
  for (const DetectorPosition& position : candidates) {
    const measurement::Detector detector(position, v.aperture_half_angle_deg);
    hit_fraction.push_back(
        detector.solid_angle_sr() * detector.cos_theta_r() *
        detector_average([&](const glm::dvec3& wo) { return vcavity_single_bounce_brdf(distribution, {}, wi, wo); },
                         position, v.aperture_half_angle_deg));
  }
  std::vector<double> sorted_fractions = hit_fraction;
  std::sort(sorted_fractions.begin(), sorted_fractions.end(), std::greater<>());
  const double wanted_hits = 2.0 * kMinimumHits;
  const double rays_for_three = sorted_fractions[2] > 0.0 ? std::ceil(wanted_hits / sorted_fractions[2]) : 0.0;
  fv.rays = static_cast<std::uint64_t>(std::clamp(rays_for_three, 4.0 * v.rays, 16.0 * v.rays));
  std::vector<DetectorPosition> positions;
  for (std::size_t k = 0; k < candidates.size(); ++k)
    if (static_cast<double>(fv.rays) * hit_fraction[k] >= wanted_hits) positions.push_back(candidates[k]);
  if (positions.empty()) positions.push_back(candidates.front());  // reported as too few readings
  const auto settings = settings_for(fv, theta_i, positions, fv.eta);
  const auto result = measurement::measure(sample, settings);
  report.rays += result.rays;
  const double scale = 1.0 + v.inject_error;
  double z2_micro = 0.0, z2_theta = 0.0;
  int nf = 0;
  for (const auto& r : result.readings) {
    Comparison c;
    c.theta_i_deg = theta_i, c.theta_r_deg = r.position.theta_deg, c.phi_r_deg = r.position.phi_deg;
    c.in_plane = r.position.phi_deg == 180.0;
    c.signed_theta_r_deg = -r.position.theta_deg;
    c.simulated = r.single_bounce_brdf;
    c.multiple = r.multiple_bounce_brdf;
    c.analytic =
        scale *
        detector_average([&](const glm::dvec3& wo) { return vcavity_single_bounce_brdf(distribution, fv.eta, wi, wo); },
                         r.position, v.aperture_half_angle_deg);
    c.alternative = detector_average(
        [&](const glm::dvec3& wo) {
          return vcavity_single_bounce_brdf_fresnel_at_theta_i(distribution, fv.eta, wi, wo);
        },
        r.position, v.aperture_half_angle_deg);
    c.scored = r.hits >= kMinimumHits;
    c.z = z_of(c.simulated, c.analytic);
    if (c.scored) {
      const double zt = z_of(c.simulated, c.alternative);
      z2_micro += c.z * c.z, z2_theta += zt * zt, ++nf;
    }
    report.fresnel_angle.push_back(c);
  }
  report.checks.push_back(
      {"The V-cavity highlight follows F at the microfacet angle ωi·h, not at θi",
       fmt::format("at θi = {}° ({}): F(ωi·h) model mean z² < {:.3f} (99.9 % quantile of χ²_n/n), F(θi) model mean "
                   "z² > {}",
                   theta_i, report.fresnel_angle_index_label, max_mean_z2(nf), kRejectMeanZ2),
       fmt::format("{} readings: mean z² = {:.3f} with F(ωi·h), {:.4g} with F(θi){}", nf, nf ? z2_micro / nf : 0.0,
                   nf ? z2_theta / nf : 0.0, too_few_readings(nf, 3)),
       nf >= 3 && z2_micro / nf < max_mean_z2(nf) && z2_theta / nf > kRejectMeanZ2});

  // The multiple-bounce energy: what Cook-Torrance leaves out (information, always "passed").
  std::string energies;
  for (const auto& e : report.energy)
    energies += fmt::format("{}θi = {}°: single {:.4f}, multiple {:.4f}", energies.empty() ? "" : "; ", e.theta_i_deg,
                            e.single_bounce, e.multiple_bounce);
  report.checks.push_back({"Multiple-bounce part reported separately (the energy Cook-Torrance leaves out)",
                           "reported, no criterion (escaped energy fractions of the incident beam)", energies, true});
}

// α of the Gaussian heightfield's Beckmann NDF: its RMS slope (the `slope` key of the SPEC).
double gaussian_rms_slope(const std::string& spec) {
  const auto at = spec.find("slope=");
  if (at == std::string::npos) throw std::invalid_argument("sample '" + spec + "' has no slope");
  return std::stod(spec.substr(at + 6));
}

// Honest criterion. The tile is one finite random surface: its facet distribution is Beckmann only
// up to the sampling fluctuations of its few hundred correlation areas, and the extracted G divides
// by the ideal Beckmann D, so single readings scatter by tens of percent (measured: RMS 0.26 for the
// default 128-cell tile, 0.11 for a 512-cell one — the scatter of D, not of G). Those fluctuations
// average out over many directions, so the pass criterion is on the mean over the readings:
// |mean G_extracted − mean G_Smith| < kGaussianMeanTolerance. Smith is expected to be close, not
// exact (it assumes uncorrelated heights). The V-cavity G is reported beside it.
constexpr double kGaussianMeanTolerance = 0.03;

void gaussian_checks(const tracer::TracedSample& sample, const std::string& spec, const ValidationSettings& v,
                     ValidationReport& report) {
  const double slope = gaussian_rms_slope(spec);
  const auto distribution = optics::make_distribution("beckmann", slope);
  report.distribution_label = fmt::format("Beckmann, α = RMS slope = {}", slope);
  compare_microfacet(sample, *distribution, optics::MaskingModel::SmithCorrelated, v, {0.0, 30.0, 60.0}, report);
  double d_smith = 0.0, d_vcavity = 0.0, mean_extracted = 0.0, mean_smith = 0.0, mean_vcavity = 0.0;
  int n = 0;
  for (auto& c : report.brdf) {
    c.scored = c.scored && c.model_G > 0.05;
    if (!c.scored) continue;
    d_smith += std::pow(c.extracted_G.value - c.model_G, 2);
    d_vcavity += std::pow(c.extracted_G.value - c.vcavity_G, 2);
    mean_extracted += c.extracted_G.value, mean_smith += c.model_G, mean_vcavity += c.vcavity_G;
    ++n;
  }
  if (n > 0) mean_extracted /= n, mean_smith /= n, mean_vcavity /= n;
  const double rms_smith = n ? std::sqrt(d_smith / n) : 0.0, rms_vcavity = n ? std::sqrt(d_vcavity / n) : 0.0;
  const ZStats z = z_stats(report.brdf);
  report.checks.push_back(
      {"Extracted G of the Gaussian heightfield ≈ Smith (height-correlated)",
       fmt::format("|mean G_extracted − mean G_Smith| < {} over the readings with ≥ {} hits and G > 0.05 (close, not "
                   "exact: one finite random tile whose D departs from the ideal Beckmann by tens of percent per "
                   "direction; the mean over directions averages that out)",
                   kGaussianMeanTolerance, kMinimumHits),
       fmt::format("{} readings: mean G extracted {:.4f}, Smith {:.4f}, V-cavity {:.4f}; per-reading RMS ΔG vs Smith "
                   "{:.3f}, vs V-cavity {:.3f}; BRDF mean z² vs Smith {:.3g} (the tile's D)",
                   n, mean_extracted, mean_smith, mean_vcavity, rms_smith, rms_vcavity, z.mean_z2()),
       n >= 10 && std::abs(mean_extracted - mean_smith) < kGaussianMeanTolerance});
}

void flat_checks(const tracer::TracedSample& sample, const ValidationSettings& v, ValidationReport& report) {
  double max_error = 0.0;
  const double scale = 1.0 + v.inject_error;
  for (double theta_i = 0.0; theta_i <= 85.0; theta_i += 5.0) {
    ValidationSettings small = v;
    small.rays = std::min<std::uint64_t>(v.rays, 4096);
    const auto settings = settings_for(small, theta_i, {{theta_i, 180.0}}, v.eta);
    const auto result = measurement::measure(sample, settings);
    report.rays += result.rays;
    const auto& r = result.readings.front();
    Comparison c;
    c.theta_i_deg = theta_i, c.theta_r_deg = theta_i, c.phi_r_deg = 180.0, c.in_plane = true;
    c.signed_theta_r_deg = -theta_i;
    c.simulated = r.signal;  // Φ_det/Φ_inc = f Ω cos θr: the specular reflectance
    c.analytic = scale * fresnel_reflectance(v.eta, std::cos(radians_from_degrees(theta_i)));
    max_error = std::max(max_error, std::abs(c.simulated.value - c.analytic));
    report.brdf.push_back(c);
  }
  report.checks.push_back({"Flat sample: specular reflectance f Ω cos θr against θi = exact Fresnel R(θi)",
                           "|R_simulated − R_Fresnel| ≤ 1e-9 at every θi (a flat mirror has no sampling noise)",
                           fmt::format("{} angles 0°..85°: max |ΔR| = {:.3g}", report.brdf.size(), max_error),
                           max_error <= 1e-9});
}

}  // namespace

ValidationReport run_validation(const std::string& sample_spec, const ValidationSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  const geometry::Microsurface surface = geometry::make_microsurface(sample_spec);
  tracer::EmbreeDevice device;
  const tracer::TracedSample sample(device, surface);
  ValidationReport report;
  report.sample_spec = sample_spec;
  report.settings = settings;
  if (report.settings.index_label.empty())
    report.settings.index_label = settings.eta ? fmt::format("η = {} + {}i", settings.eta->real(), settings.eta->imag())
                                               : "perfect mirror (F = 1)";
  using Kind = geometry::Microsurface::Kind;
  if (surface.kind == Kind::VCavity) {
    report.sample_kind = "vcavity";
    report.distribution_label =
        fmt::format("{}, α = {}", surface.distribution->name(), surface.distribution->alpha_x());
    vcavity_checks(sample, *surface.distribution, report.settings, report);
  } else if (sample_spec.rfind("gaussian:", 0) == 0) {
    report.sample_kind = "gaussian";
    gaussian_checks(sample, sample_spec, report.settings, report);
  } else if (surface.kind == Kind::Flat) {
    report.sample_kind = "flat";
    flat_checks(sample, report.settings, report);
  } else {
    throw std::invalid_argument("validation applies to vcavity:, gaussian: and flat samples, not '" + sample_spec +
                                "'");
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

nlohmann::json validation_json(const ValidationReport& report) {
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& c : report.checks)
    checks.push_back({{"name", c.name}, {"criterion", c.criterion}, {"result", c.result}, {"passed", c.passed}});
  auto points_json = [](const std::vector<Comparison>& points) {
    nlohmann::json array = nlohmann::json::array();
    for (const auto& p : points)
      array.push_back({{"theta_i", p.theta_i_deg},
                       {"theta_r", p.theta_r_deg},
                       {"phi_r", p.phi_r_deg},
                       {"simulated", p.simulated.value},
                       {"simulated_stderr", p.simulated.standard_error},
                       {"multiple_bounce", p.multiple.value},
                       {"analytic", p.analytic},
                       {"z", p.z},
                       {"scored", p.scored},
                       {"extracted_G", p.extracted_G.value},
                       {"extracted_G_stderr", p.extracted_G.standard_error},
                       {"model_G", p.model_G},
                       {"vcavity_G", p.vcavity_G},
                       {"fresnel_at_theta_i", p.alternative}});
    return array;
  };
  nlohmann::json energy = nlohmann::json::array();
  for (const auto& e : report.energy)
    energy.push_back(
        {{"theta_i", e.theta_i_deg}, {"single_bounce", e.single_bounce}, {"multiple_bounce", e.multiple_bounce}});
  return {{"sample", report.sample_spec},
          {"kind", report.sample_kind},
          {"distribution", report.distribution_label},
          {"index", report.settings.index_label},
          {"rays_per_light_position", report.settings.rays},
          {"rays", report.rays},
          {"aperture_half_angle_deg", report.settings.aperture_half_angle_deg},
          {"seed", report.settings.seed},
          {"seconds", report.seconds},
          {"cook_torrance_1981_factor", report.cook_torrance_1981_factor},
          {"passed", report.passed()},
          {"checks", checks},
          {"readings", points_json(report.brdf)},
          {"fresnel_angle_readings", points_json(report.fresnel_angle)},
          {"escaped_energy", energy}};
}

void add_plot(const std::filesystem::path& directory, const std::string& stem, const std::string& data,
              const std::string& commands, WrittenFiles& written) {
  const io::PlotStatus status = io::render(io::PlotJob{directory, stem, {{stem + ".dat", data}}, commands});
  if (status.rendered())
    written.files.push_back(status.png);
  else
    written.warnings.push_back(status.message());
}

namespace {

std::string table_of(const std::vector<Comparison>& points, bool with_G, const std::string& model_G_name) {
  std::string md = "| θi | θr | φr | simulated single | ± σ | analytic | z | multiple-bounce |" +
                   std::string(with_G ? fmt::format(" G extracted | ± σ | {} | G_vcavity |", model_G_name) : "") + "\n";
  md += "|---:|---:|---:|---:|---:|---:|---:|---:|" + std::string(with_G ? "---:|---:|---:|---:|" : "") + "\n";
  for (const auto& p : points) {
    md += fmt::format("| {} | {} | {} | {:.5g} | {:.2g} | {:.5g} | {} | {:.3g} |", p.theta_i_deg, p.theta_r_deg,
                      p.phi_r_deg, p.simulated.value, p.simulated.standard_error, p.analytic,
                      p.scored ? fmt::format("{:+.2f}", p.z) : std::string("–"), p.multiple.value);
    if (with_G)
      md += fmt::format(" {:.4f} | {:.2g} | {:.4f} | {:.4f} |", p.extracted_G.value, p.extracted_G.standard_error,
                        p.model_G, p.vcavity_G);
    md += "\n";
  }
  return md;
}

}  // namespace

WrittenFiles write_validation_report(const ValidationReport& report, const std::filesystem::path& directory) {
  std::filesystem::create_directories(directory);
  WrittenFiles written;
  const bool microfacet = report.sample_kind != "flat";
  const std::string model_G_name = report.sample_kind == "gaussian" ? "G_Smith" : "G_vcavity (model)";

  // BRDF curves: in-plane, one block per θi.
  if (microfacet) {
    std::string data;
    std::string clauses;
    int block = 0;
    std::vector<double> block_thetas;
    for (double theta_i : {0.0, 30.0, 60.0}) {
      std::string rows;
      for (const auto& p : report.brdf)
        if (p.in_plane && p.theta_i_deg == theta_i)
          rows += fmt::format("{} {} {} {} {} {} {} {}\n", p.signed_theta_r_deg, p.simulated.value,
                              p.simulated.standard_error, p.analytic,
                              p.scored ? fmt::format("{}", p.extracted_G.value) : "NaN", p.extracted_G.standard_error,
                              p.model_G, p.vcavity_G);
      if (rows.empty()) continue;
      block_thetas.push_back(theta_i);
      data += fmt::format("# theta_i {}\n{}\n\n", theta_i, rows);
      clauses += fmt::format(
          "{}\"brdf.dat\" index {} using 1:2:3 with yerrorbars pt 7 ps 0.6 lc {} title \"simulated, θi = {}°\", "
          "\"brdf.dat\" index {} using 1:4 with lines lc {} title \"analytic\"",
          block == 0 ? "plot " : ", \\\n     ", block, block + 1, theta_i, block, block + 1);
      ++block;
    }
    add_plot(directory, "brdf", data,
             fmt::format("set title {}\n",
                         io::gnuplot_quote("Single-bounce BRDF in the plane of incidence — " + report.sample_spec)) +
                 "set xlabel \"signed θ_r (deg)   (< 0: specular side)\"\nset ylabel \"BRDF (1/sr)\"\n"
                 "set logscale y\nset format y \"10^{%L}\"\nset grid\nset key top left box opaque\n" +
                 clauses + "\n",
             written);
    std::string G_clauses;
    for (int b = 0; b < block; ++b)
      G_clauses += fmt::format(
          "{}\"brdf.dat\" index {} using 1:5:6 with yerrorbars pt 7 ps 0.6 lc {} title \"extracted G, θi = {}°\", "
          "\"brdf.dat\" index {} using 1:7 with lines lc {} title {}{}",
          b == 0 ? "plot " : ", \\\n     ", b, b + 1, block_thetas[b], b, b + 1,
          io::gnuplot_quote(report.sample_kind == "gaussian" ? "Smith G" : "V-cavity G"),
          report.sample_kind == "gaussian"
              ? fmt::format(", \"brdf.dat\" index {} using 1:8 with lines dt 2 lc {} title \"V-cavity G\"", b, b + 1)
              : std::string());
    add_plot(
        directory, "geometry_term", data,
        fmt::format("set title {}\n",
                    io::gnuplot_quote("Extracted G = f_1 / (F D / (4 cos θi cos θo)) — " + report.sample_spec)) +
            "set xlabel \"signed θ_r (deg)   (< 0: specular side)\"\nset ylabel \"G\"\nset yrange [0:1.2]\nset grid\n"
            "set key bottom center box opaque\n" +
            G_clauses + "\n",
        written);
    // z-score histogram against the unit normal.
    std::vector<int> counts(20, 0);
    int scored = 0;
    for (const auto& p : report.brdf)
      if (p.scored) ++scored, ++counts[std::clamp(static_cast<int>(std::floor((p.z + 5.0) / 0.5)), 0, 19)];
    std::string histogram;
    for (int k = 0; k < 20; ++k) histogram += fmt::format("{} {}\n", -5.0 + 0.5 * k + 0.25, counts[k]);
    add_plot(
        directory, "zscores", histogram,
        fmt::format("set title {}\n", io::gnuplot_quote(fmt::format("z-scores of {} readings", scored))) +
            "set xlabel \"z = (simulated − analytic) / σ\"\nset ylabel \"readings per 0.5\"\nset grid\nset style fill "
            "solid 0.5\n"
            "set xrange [-5:5]\n" +
            fmt::format(
                "plot \"zscores.dat\" using 1:2 with boxes title \"readings\", {} * 0.5 * exp(-x*x/2) / sqrt(2*pi) "
                "with lines lw 2 title \"unit normal\"\n",
                scored),
        written);
  } else {
    std::string data;
    for (const auto& p : report.brdf) data += fmt::format("{} {} {}\n", p.theta_i_deg, p.simulated.value, p.analytic);
    add_plot(directory, "fresnel", data,
             fmt::format("set title {}\n",
                         io::gnuplot_quote("Flat sample: specular reflectance, " + report.settings.index_label)) +
                 "set xlabel \"θ_i (deg)\"\nset ylabel \"R\"\nset grid\nset key top left box opaque\n"
                 "plot \"fresnel.dat\" using 1:3 with lines lw 2 title \"exact Fresnel\", \"fresnel.dat\" using 1:2 "
                 "with points "
                 "pt 7 title \"simulated f Ω cos θ_r\"\n",
             written);
  }
  if (!report.fresnel_angle.empty()) {
    std::string data;
    for (const auto& p : report.fresnel_angle)
      if (p.in_plane)
        data += fmt::format("{} {} {} {} {}\n", p.signed_theta_r_deg, p.simulated.value, p.simulated.standard_error,
                            p.analytic, p.alternative);
    add_plot(directory, "fresnel_angle", data,
             fmt::format("set title {}\n", io::gnuplot_quote("V-cavity highlight at θi = 70°: F(ωi·h) vs F(θi), " +
                                                             report.fresnel_angle_index_label)) +
                 "set xlabel \"signed θ_r (deg)\"\nset ylabel \"single-bounce BRDF (1/sr)\"\nset logscale y\nset grid\n"
                 "set key top left box opaque\n"
                 "plot \"fresnel_angle.dat\" using 1:2:3 with yerrorbars pt 7 title \"simulated\", "
                 "\"fresnel_angle.dat\" using 1:4 "
                 "with linespoints title \"F(ωi·h) D G / (4 cos cos)\", \"fresnel_angle.dat\" using 1:5 with "
                 "linespoints dt 2 "
                 "title \"F(θi) D G / (4 cos cos)\"\n",
             written);
  }

  // The Markdown report.
  std::string md =
      fmt::format("# Validation: {}\n\n**{}** — {} of {} checks passed.\n\n", report.sample_spec,
                  report.passed() ? "PASSED" : "FAILED",
                  std::count_if(report.checks.begin(), report.checks.end(), [](const Check& c) { return c.passed; }),
                  report.checks.size());
  md += "## Settings\n\n";
  md += fmt::format("- sample: `{}` ({}{})\n", report.sample_spec, report.sample_kind,
                    report.distribution_label.empty() ? "" : ", " + report.distribution_label);
  md += fmt::format("- facet index: {}\n", report.settings.index_label);
  md += fmt::format("- rays per light position: {}, seed {}, Owen-scrambled Sobol sampling, {} replicates\n",
                    report.settings.rays, report.settings.seed, measurement::kDefaultReplicates);
  md += fmt::format("- detector aperture half-angle β = {}° (the analytic side is averaged over the same cone)\n",
                    report.settings.aperture_half_angle_deg);
  md += fmt::format("- rays traced in all: {}, wall time {:.2f} s\n", report.rays, report.seconds);
  if (report.settings.inject_error != 0.0)
    md += fmt::format("- **analytic side deliberately scaled by {:+g} % (--inject-error)**\n",
                      100.0 * report.settings.inject_error);
  if (report.sample_kind == "vcavity")
    md += fmt::format(
        "- Cook & Torrance 1981 wrote F D G / (π cos θi cos θo) with a D lacking the 1/π: the π-form is {:.6g} × "
        "the modern F D G / (4 cos θi cos θo)\n",
        report.cook_torrance_1981_factor);
  md += "\n## Checks\n\n| check | criterion | result | verdict |\n|---|---|---|---|\n";
  for (const auto& c : report.checks)
    md += fmt::format("| {} | {} | {} | {} |\n", c.name, c.criterion, c.result, c.passed ? "pass" : "**FAIL**");
  md += "\n## Readings\n\n";
  md +=
      report.sample_kind == "flat"
          ? "Simulated = Φ_det/Φ_inc at the specular detector (= f Ω cos θr), analytic = exact Fresnel R(θi).\n\n"
          : "Single-bounce BRDF (1/sr) per detector; z = (simulated − analytic)/σ (– : fewer than 200 detector hits, "
            "not scored). G extracted = simulated / (F D/(4 cos θi cos θo)), both averaged over the detector cone.\n\n";
  md += table_of(report.brdf, microfacet, model_G_name);
  if (!report.fresnel_angle.empty()) {
    md +=
        fmt::format("\n## Fresnel at the microfacet angle ({})\n\n`analytic` uses F(ωi·h); the F(θi) model gives:\n\n",
                    report.fresnel_angle_index_label);
    md += "| θr | φr | simulated | ± σ | F(ωi·h) model | F(θi) model |\n|---:|---:|---:|---:|---:|---:|\n";
    for (const auto& p : report.fresnel_angle)
      md += fmt::format("| {} | {} | {:.5g} | {:.2g} | {:.5g} | {:.5g} |\n", p.theta_r_deg, p.phi_r_deg,
                        p.simulated.value, p.simulated.standard_error, p.analytic, p.alternative);
  }
  if (!report.energy.empty()) {
    md += "\n## Escaped energy by bounce count\n\n| θi | single bounce | multiple bounces |\n|---:|---:|---:|\n";
    for (const auto& e : report.energy)
      md += fmt::format("| {} | {:.4f} | {:.4f} |\n", e.theta_i_deg, e.single_bounce, e.multiple_bounce);
  }
  md += "\n## Plots\n\n";
  for (const auto& file : written.files)
    md += fmt::format("![{}]({})\n", file.stem().string(), file.filename().string());
  for (const auto& warning : written.warnings) md += fmt::format("- (plot not made: {})\n", warning);
  io::write_file_atomically(directory / "validation.md", md);
  written.files.insert(written.files.begin(), directory / "validation.md");
  return written;
}

}  // namespace gonio::validation
