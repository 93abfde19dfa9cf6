#pragma once
// The instrument's real detector: it ray traces the configured sample (src/tracer) and applies
// the instrument equation (src/measurement) at the instrument's actual positions.
//
// The sample stage rotates the sample by ψ about its normal, so in the sample's own frame the
// light and the detector sit at azimuths φ − ψ. The last light position's escaping rays are kept:
// a MEASURE that changes only the detector (the common case of a scan) is read from them without
// re-tracing, exactly as if traced again with the same seed. MEASURE_HEMISPHERE bins the same kept
// rays over the whole hemisphere (HemisphereTally, measurement_backend.h), so a hemispherical
// exposure and a MEASURE at the same light position and seed read one trace.
//
// The beam's divergence and spot come from the profile (InstrumentConfig::beam_*): mm are the
// tracer's sample units, so the spot diameter passes through unchanged.
#include "devices/instrument_config.h"
#include "devices/measurement_backend.h"
#include "geometry/microsurface.h"
#include "materials/material.h"
#include "measurement/measurement.h"
#include "tracer/embree_device.h"

#include <memory>
#include <optional>
#include <string>

namespace gonio::devices {

class TracerBackend final : public MeasurementBackend {
 public:
  // Builds the sample's scene once. Throws std::invalid_argument for a bad sample SPEC or
  // unknown material (material "none" or empty: perfect mirrors, F = 1, any wavelength).
  explicit TracerBackend(const InstrumentConfig& config);

  MeasurementResult measure(const MeasurementRequest& request) override;
  HemisphereTally measure_hemisphere(const MeasurementRequest& request, int theta_bins, int phi_bins) override;
  std::pair<double, double> wavelength_range_nm() const override;
  std::string name() const override;

  // How many MEASUREs were served from the kept trace (for tests and logs).
  std::uint64_t reused_traces() const { return reused_traces_; }
  // The settings of the last MEASURE or MEASURE_HEMISPHERE (beam included), for tests and logs.
  const measurement::MeasurementSettings& last_settings() const { return last_settings_; }

 private:
  struct LightKey {
    double light_theta_deg, light_phi_deg, wavelength_nm;
    std::uint32_t rays;
    std::uint64_t seed;
    bool operator==(const LightKey&) const = default;
  };

  // The settings of `request` and its light position's trace (traced now, or the kept one).
  const measurement::LightPositionTrace& trace_for(const MeasurementRequest& request);

  std::string sample_spec_;
  double beam_divergence_half_angle_deg_ = 0.0;
  double beam_spot_diameter_ = 0.0;  // sample units (mm)
  measurement::MeasurementSettings last_settings_;
  std::string material_name_;
  const materials::MaterialTable* material_ = nullptr;
  tracer::EmbreeDevice device_;
  geometry::Microsurface surface_;
  std::unique_ptr<tracer::TracedSample> sample_;
  std::optional<LightKey> kept_key_;
  measurement::LightPositionTrace kept_trace_;
  std::uint64_t reused_traces_ = 0;
};

// The factory `gonio serve` and the embedded instrument of `gonio campaign` use.
MeasurementBackendFactory tracer_backend_factory();

}  // namespace gonio::devices
