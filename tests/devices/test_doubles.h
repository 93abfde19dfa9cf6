#pragma once
// Test doubles for the devices tests: an analytic Lambertian detector (no tracer) that can be
// made slow or failing, and an in-process server on an ephemeral loopback port.
#include "core/conventions.h"
#include "devices/measurement_backend.h"
#include "devices/modbus_server.h"

#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <thread>

namespace gonio::devices::testing {

// A perfect diffuser of albedo ρ: f = ρ/π. Over a detector cone of half-angle β around θr the
// projected solid angle is exactly π sin²β cos θr, so Φ_det/Φ_inc = ρ sin²β cos θr, and the
// instrument equation f = Φ_det / (Φ_inc Ω cos θr) with Ω = 2π(1 − cos β) gives ρ(1 + cos β)/(2π).
class LambertianTestBackend : public MeasurementBackend {
 public:
  explicit LambertianTestBackend(double albedo = 0.8, std::chrono::milliseconds delay = std::chrono::milliseconds(0))
      : albedo_(albedo), delay_(delay) {}
  MeasurementResult measure(const MeasurementRequest& r) override {
    std::this_thread::sleep_for(delay_);
    const double beta = radians_from_degrees(r.aperture_half_angle_deg);
    const double cos_r = std::cos(radians_from_degrees(r.detector_theta_deg));
    const double omega = 2.0 * kPi * (1.0 - std::cos(beta));
    const double signal = albedo_ * std::sin(beta) * std::sin(beta) * cos_r;
    MeasurementResult result{signal, signal / (omega * cos_r), 0.0};
    result.cosine_corrected_brdf = signal / omega;
    result.single_bounce_brdf = result.brdf;
    result.multiple_bounce_brdf = 0.0;
    result.solid_angle_sr = omega;
    return result;
  }
  // Every bin of a diffuser reads ρ/π exactly (the bin BRDF is averaged over its projected solid
  // angle); the hemispherical reflectance is ρ.
  HemisphereTally measure_hemisphere(const MeasurementRequest&, int theta_bins, int phi_bins) override {
    std::this_thread::sleep_for(delay_);
    HemisphereTally tally;
    tally.theta_bins = theta_bins;
    tally.phi_bins = phi_bins;
    tally.brdf.assign(tally.cells(), albedo_ / kPi);
    tally.brdf_stderr.assign(tally.cells(), 0.0);
    tally.reflectance = albedo_;
    tally.single_bounce_reflectance = albedo_;
    tally.multiple_bounce_reflectance = 0.0;
    return tally;
  }
  std::pair<double, double> wavelength_range_nm() const override { return {300.0, 1000.0}; }
  std::string name() const override { return "lambertian-test-double"; }

 private:
  double albedo_;
  std::chrono::milliseconds delay_;
};

inline MeasurementBackendFactory lambertian_factory(std::chrono::milliseconds delay = std::chrono::milliseconds(0)) {
  return [delay](const InstrumentConfig&) { return std::make_unique<LambertianTestBackend>(0.8, delay); };
}

// A small, fast instrument: θ axes 0..85°, 90°/s, 360°/s² unless the test says otherwise.
inline InstrumentConfig test_config(double time_scale = 10.0) {
  InstrumentConfig c;
  c.name = "test goniometer";
  c.time_scale = time_scale;
  c.guard_min_separation_deg = 5.0;
  for (int i = 0; i < axis_count; ++i) {
    AxisConfig& a = c.axes[i];
    a.name = kAxisNames[i];
    a.continuous = !(i == light_theta || i == detector_theta);
    a.min_deg = a.continuous ? 0.0 : 0.0;
    a.max_deg = a.continuous ? 0.0 : 85.0;
    a.max_velocity_deg_s = 90.0;
    a.acceleration_deg_s2 = 360.0;
    a.home_deg = (i == light_theta || i == detector_theta) ? 30.0 : (i == detector_phi ? 180.0 : 0.0);
    a.start_deg = 0.0;
  }
  c.source = "test_config()";
  return c;
}

inline ServerOptions loopback_options() {
  ServerOptions o;
  o.bind_address = "127.0.0.1";
  o.port = 0;  // ephemeral: tests run in parallel
  o.max_connections = 8;
  return o;
}

// loopback_options() with the fault-injection registers mapped (gonio serve --fault-injection).
inline ServerOptions fault_injection_options() {
  ServerOptions o = loopback_options();
  o.fault_injection = true;
  return o;
}

// A server on its own thread for the duration of a test.
struct RunningServer {
  explicit RunningServer(InstrumentConfig config = test_config(), ServerOptions options = loopback_options(),
                         MeasurementBackendFactory factory = lambertian_factory())
      : server(config, factory, options) {
    server.start();
  }
  ~RunningServer() { server.stop(); }
  std::string endpoint() const { return "127.0.0.1:" + std::to_string(server.port()); }
  ModbusServer server;
};

}  // namespace gonio::devices::testing
