#pragma once
// What the instrument's detector does on MEASURE: the one seam between the Modbus instrument and
// the physics. The real backend (ray tracing the configured sample and applying the instrument
// equation, src/tracer + src/measurement) is plugged in by `gonio serve`; tests use doubles.
#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace gonio::devices {

struct InstrumentConfig;

// Angles in degrees (conventions.h), at the instrument's actual positions when MEASURE started.
struct MeasurementRequest {
  double light_theta_deg, light_phi_deg, detector_theta_deg, detector_phi_deg, sample_rotation_deg;
  double wavelength_nm, aperture_half_angle_deg;
  std::uint32_t rays;
  std::uint64_t seed;
  // Set by STOP while the measurement runs: a backend that can stop early checks it and throws.
  const std::atomic<bool>* cancel = nullptr;
};

struct MeasurementResult {
  double detector_signal;  // detector power / incident beam power
  double brdf;             // 1/sr, f_r = Φ_det / (Φ_inc Ω cos θr)
  double brdf_stderr;      // 1/sr
  // Optional extras; NaN when a backend does not provide them.
  double cosine_corrected_brdf = std::numeric_limits<double>::quiet_NaN();  // Φ_det / (Φ_inc Ω)
  double single_bounce_brdf = std::numeric_limits<double>::quiet_NaN();
  double multiple_bounce_brdf = std::numeric_limits<double>::quiet_NaN();
  double single_bounce_brdf_stderr = std::numeric_limits<double>::quiet_NaN();
  double multiple_bounce_brdf_stderr = std::numeric_limits<double>::quiet_NaN();
  double solid_angle_sr = std::numeric_limits<double>::quiet_NaN();  // detector Ω
};

// A hemispherical exposure (MEASURE_HEMISPHERE): the whole hemisphere binned uniformly in θo on
// [0°, 90°] and φo on [0°, 360°) (φo in the instrument's frame, from its +x), cell
// k = θ bin · phi_bins + φ bin. Per bin, the BRDF averaged over the bin's projected solid angle:
//   f_bin = Φ_bin / (Φ_inc · Ω_bin · <cos θ>_bin),  Ω_bin <cos θ>_bin = Δφ (sin²θ₁ − sin²θ₀) / 2
// (exact bin solid angle, cosine averaged over the bin by solid angle), so a Lambertian sample
// reads ρ/π in every bin exactly, and Σ f_bin Ω_bin <cos θ>_bin is the hemispherical reflectance.
struct HemisphereTally {
  int theta_bins = 0, phi_bins = 0;
  std::vector<double> brdf, brdf_stderr;  // 1/sr, theta_bins × phi_bins each
  double reflectance = 0.0, reflectance_stderr = 0.0;  // Φ_hemisphere / Φ_inc
  double single_bounce_reflectance = std::numeric_limits<double>::quiet_NaN();
  double multiple_bounce_reflectance = std::numeric_limits<double>::quiet_NaN();
  double single_bounce_reflectance_stderr = std::numeric_limits<double>::quiet_NaN();
  double multiple_bounce_reflectance_stderr = std::numeric_limits<double>::quiet_NaN();

  std::size_t cells() const { return std::size_t(theta_bins) * std::size_t(phi_bins); }
  // The bin's projected solid angle Ω_bin <cos θ>_bin (sr), and its centre in degrees.
  double projected_solid_angle_sr(int theta_bin) const;
  double theta_centre_deg(int theta_bin) const { return (theta_bin + 0.5) * 90.0 / theta_bins; }
  double phi_centre_deg(int phi_bin) const { return (phi_bin + 0.5) * 360.0 / phi_bins; }
};

inline double HemisphereTally::projected_solid_angle_sr(int theta_bin) const {
  constexpr double kHalfPi = 1.57079632679489661923;
  const double s0 = std::sin(kHalfPi * theta_bin / theta_bins), s1 = std::sin(kHalfPi * (theta_bin + 1) / theta_bins);
  return 2.0 * kHalfPi * 2.0 / phi_bins * (s1 * s1 - s0 * s0) / 2.0;
}

class MeasurementBackend {
 public:
  virtual ~MeasurementBackend() = default;
  // May take seconds; called from the instrument's measurement worker, one call at a time.
  // Throws (any std::exception) when the measurement fails: the instrument raises alarm 4
  // (unless the request was cancelled: then nothing is raised and the result is discarded).
  virtual MeasurementResult measure(const MeasurementRequest& request) = 0;
  // MEASURE_HEMISPHERE: the light, sample and wavelength of `request` (its detector angles and
  // aperture are not used), tallied over theta_bins × phi_bins. Same threading and failure rules
  // as measure(). The default: this backend has no hemispherical detector (the MEASURE fails).
  virtual HemisphereTally measure_hemisphere(const MeasurementRequest& request, int theta_bins, int phi_bins) {
    (void)request, (void)theta_bins, (void)phi_bins;
    throw std::runtime_error("backend " + name() + " has no hemispherical detector");
  }
  // Wavelengths the sample's material is tabulated for; the wavelength register is checked
  // against it.
  virtual std::pair<double, double> wavelength_range_nm() const = 0;
  // Shown in logs and in Report Server ID, e.g. "tracer (vgroove, Au)".
  virtual std::string name() const = 0;
};

// How a server gets its backend from the instrument's configuration (sample, material, ...).
using MeasurementBackendFactory = std::function<std::unique_ptr<MeasurementBackend>(const InstrumentConfig&)>;

}  // namespace gonio::devices
