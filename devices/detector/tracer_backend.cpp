#include "devices/detector/tracer_backend.h"

#include "core/conventions.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace gonio::devices {

namespace {
bool is_perfect_mirror(const std::string& material) { return material.empty() || material == "none"; }

// φ − ψ wrapped to [0, 360).
double azimuth_in_sample_frame(double phi_deg, double sample_rotation_deg) {
  const double phi = std::fmod(phi_deg - sample_rotation_deg, 360.0);
  return phi < 0.0 ? phi + 360.0 : phi;
}
}  // namespace

TracerBackend::TracerBackend(const InstrumentConfig& config)
    : sample_spec_(config.sample_spec),
      beam_divergence_half_angle_deg_(config.beam_divergence_half_angle_deg),
      beam_spot_diameter_(config.beam_spot_diameter_mm),
      material_name_(config.material),
      surface_(geometry::make_microsurface(config.sample_spec)) {
  if (!is_perfect_mirror(material_name_)) material_ = &materials::find_material(material_name_);
  sample_ = std::make_unique<tracer::TracedSample>(device_, surface_);
}

const measurement::LightPositionTrace& TracerBackend::trace_for(const MeasurementRequest& request) {
  measurement::MeasurementSettings settings;
  settings.beam.theta_i_deg = request.light_theta_deg;
  settings.beam.phi_i_deg = azimuth_in_sample_frame(request.light_phi_deg, request.sample_rotation_deg);
  settings.beam.divergence_half_angle_deg = beam_divergence_half_angle_deg_;
  settings.beam.spot_diameter = beam_spot_diameter_;  // mm = sample units
  settings.detectors = {{request.detector_theta_deg,
                         azimuth_in_sample_frame(request.detector_phi_deg, request.sample_rotation_deg)}};
  settings.aperture_half_angle_deg = request.aperture_half_angle_deg;
  settings.rays = request.rays;
  settings.seed = request.seed;
  settings.cancel = request.cancel;
  if (material_) {
    settings.eta = {material_->index_at(request.wavelength_nm)};
    settings.wavelengths_nm = {request.wavelength_nm};
  }
  last_settings_ = settings;

  const LightKey key{settings.beam.theta_i_deg, settings.beam.phi_i_deg, request.wavelength_nm, request.rays,
                     request.seed};
  if (kept_key_ && *kept_key_ == key) {
    ++reused_traces_;
  } else {
    kept_key_.reset();  // a failed trace must not leave a stale key behind
    kept_trace_ = measurement::trace_light_position(*sample_, settings);
    kept_key_ = key;
  }
  return kept_trace_;
}

MeasurementResult TracerBackend::measure(const MeasurementRequest& request) {
  const measurement::LightPositionTrace& trace = trace_for(request);
  const auto reading =
      measurement::read_detectors(trace, last_settings_.detectors, last_settings_.aperture_half_angle_deg).front();

  MeasurementResult result;
  result.detector_signal = reading.signal.value;
  result.brdf = reading.brdf.value;
  result.brdf_stderr = reading.brdf.standard_error;
  result.cosine_corrected_brdf = reading.cosine_corrected_brdf.value;
  result.single_bounce_brdf = reading.single_bounce_brdf.value;
  result.multiple_bounce_brdf = reading.multiple_bounce_brdf.value;
  result.single_bounce_brdf_stderr = reading.single_bounce_brdf.standard_error;
  result.multiple_bounce_brdf_stderr = reading.multiple_bounce_brdf.standard_error;
  result.solid_angle_sr = reading.solid_angle_sr;
  return result;
}

namespace {

// Φ/Φ_inc of one bin and its standard uncertainty: the rule read_detectors applies to a cone.
measurement::Estimate bin_estimate(const measurement::LightPositionTrace& trace,
                                   const std::vector<std::vector<measurement::WeightSums>>& per_replicate,
                                   std::size_t bin) {
  std::vector<measurement::WeightSums> sums;
  for (const auto& replicate : per_replicate) sums.push_back(replicate[bin]);
  return measurement::fraction_estimate(trace, sums);
}

}  // namespace

HemisphereTally TracerBackend::measure_hemisphere(const MeasurementRequest& request, int theta_bins, int phi_bins) {
  if (theta_bins < 1 || phi_bins < 1)
    throw std::invalid_argument(fmt::format("hemisphere grid {} x {}: bin counts must be ≥ 1", theta_bins, phi_bins));
  const measurement::LightPositionTrace& trace = trace_for(request);
  HemisphereTally tally;
  tally.theta_bins = theta_bins;
  tally.phi_bins = phi_bins;
  const std::size_t cells = tally.cells();
  // Bins [0, cells): the grid; then the whole hemisphere, its single- and multiple-bounce parts.
  const std::size_t all = cells, single = cells + 1, multiple = cells + 2;
  const double rotation_rad = radians_from_degrees(request.sample_rotation_deg);
  std::vector<std::vector<measurement::WeightSums>> per_replicate;
  for (const measurement::EscapedRays& replicate : trace.replicates) {
    std::vector<measurement::WeightSums> sums(cells + 3);
    for (std::size_t e = 0; e < replicate.directions.size(); ++e) {
      const glm::dvec3 d(replicate.directions[e]);  // sample frame; escaping rays have z > 0
      const double theta = std::acos(std::clamp(d.z, -1.0, 1.0));
      // The tally is in the instrument's frame: the sample frame turned back by the stage's ψ.
      double phi = std::atan2(d.y, d.x) + rotation_rad;
      phi = std::fmod(phi, 2.0 * kPi);
      if (phi < 0.0) phi += 2.0 * kPi;
      const int theta_bin = std::clamp(int(theta / (0.5 * kPi) * theta_bins), 0, theta_bins - 1);
      const int phi_bin = std::clamp(int(phi / (2.0 * kPi) * phi_bins), 0, phi_bins - 1);
      const double weight = replicate.weights[e * trace.wavelengths];  // one wavelength per request
      sums[std::size_t(theta_bin) * std::size_t(phi_bins) + std::size_t(phi_bin)].add(weight);
      sums[all].add(weight);
      sums[replicate.bounces[e] == 1 ? single : multiple].add(weight);
    }
    per_replicate.push_back(std::move(sums));
  }
  tally.brdf.resize(cells);
  tally.brdf_stderr.resize(cells);
  for (int t = 0; t < theta_bins; ++t) {
    const double projected_sr = tally.projected_solid_angle_sr(t);
    for (int p = 0; p < phi_bins; ++p) {
      const std::size_t cell = std::size_t(t) * std::size_t(phi_bins) + std::size_t(p);
      const measurement::Estimate fraction = bin_estimate(trace, per_replicate, cell);
      tally.brdf[cell] = fraction.value / projected_sr;
      tally.brdf_stderr[cell] = fraction.standard_error / projected_sr;
    }
  }
  const measurement::Estimate reflectance = bin_estimate(trace, per_replicate, all);
  tally.reflectance = reflectance.value;
  tally.reflectance_stderr = reflectance.standard_error;
  const measurement::Estimate single_bounce = bin_estimate(trace, per_replicate, single);
  const measurement::Estimate multiple_bounce = bin_estimate(trace, per_replicate, multiple);
  tally.single_bounce_reflectance = single_bounce.value;
  tally.single_bounce_reflectance_stderr = single_bounce.standard_error;
  tally.multiple_bounce_reflectance = multiple_bounce.value;
  tally.multiple_bounce_reflectance_stderr = multiple_bounce.standard_error;
  return tally;
}

std::pair<double, double> TracerBackend::wavelength_range_nm() const {
  if (!material_) return {0.0, std::numeric_limits<double>::max()};
  return {material_->min_wavelength_nm(), material_->max_wavelength_nm()};
}

std::string TracerBackend::name() const {
  return "tracer (" + sample_spec_ + ", " + (material_ ? material_->name() : std::string("F = 1")) + ")";
}

MeasurementBackendFactory tracer_backend_factory() {
  return [](const InstrumentConfig& config) -> std::unique_ptr<MeasurementBackend> {
    return std::make_unique<TracerBackend>(config);
  };
}

}  // namespace gonio::devices
