#pragma once
// The mock goniometer itself, independent of Modbus: five axes moving in simulated time, homing,
// the collision/occlusion guard, alarms, and MEASURE on a worker thread through a
// MeasurementBackend. Thread-safe: the Modbus server thread and the measurement worker share it.
#include "devices/axis.h"
#include "devices/instrument_config.h"
#include "devices/measurement_backend.h"
#include "devices/registers.h"

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace gonio::devices {

// Why a write or command was refused: the Modbus exception to answer with, the alarm it raises
// (none for plain bad values), and a sentence for the log.
struct Refusal {
  ModbusException exception;
  AlarmCode alarm;
  std::string reason;
};

// What the holding registers hold: targets and detector settings.
struct InstrumentSettings {
  std::array<double, axis_count> target_deg{};
  double wavelength_nm = 0.0;
  std::uint32_t rays_per_exposure = 0;
  double aperture_half_angle_deg = 0.0;
  double time_scale = 1.0;
  std::uint32_t measurement_seed = 0;
  int hemisphere_theta_bins = tally::default_theta_bins;  // MEASURE_HEMISPHERE's grid
  int hemisphere_phi_bins = tally::default_phi_bins;
};

// What the input registers show.
struct InstrumentSnapshot {
  std::uint16_t status = 0;  // status_bit::*
  AlarmCode alarm = AlarmCode::none;
  std::array<double, axis_count> actual_deg{};
  MeasurementResult result{0.0, 0.0, 0.0};
  std::uint32_t measurement_count = 0;
  std::uint32_t result_seed = 0;
  double simulated_time_s = 0.0;
  ResultKind result_kind = ResultKind::none;   // of the result registers (none until the first)
  int tally_theta_bins = 0, tally_phi_bins = 0;  // the held tally's grid; 0 unless result_kind is hemisphere
  double measurement_time_s = 0.0;    // real time the backend spent on the last result
  double backend_build_time_s = 0.0;  // real time building the backend took
};

// Simulated seconds: real elapsed time × time scale, re-based whenever the scale changes; at
// scale 0 it only advances when the instrument jumps it over a move (instant motion).
class SimulatedClock {
 public:
  explicit SimulatedClock(double time_scale);
  double now_s() const;
  double scale() const { return scale_; }
  void set_scale(double time_scale);
  void advance(double seconds) { base_s_ += seconds; }

 private:
  using steady = std::chrono::steady_clock;
  double scale_;
  double base_s_ = 0.0;
  steady::time_point base_real_;
};

class Instrument {
 public:
  // `backend_build_time_s`: how long building `backend` took, reported in the status block.
  Instrument(InstrumentConfig config, std::unique_ptr<MeasurementBackend> backend, double backend_build_time_s = 0.0);
  ~Instrument();
  Instrument(const Instrument&) = delete;
  Instrument& operator=(const Instrument&) = delete;

  const InstrumentConfig& config() const { return config_; }
  std::string backend_name() const { return backend_->name(); }
  std::pair<double, double> wavelength_range_nm() const { return wavelength_range_nm_; }

  InstrumentSettings settings() const;
  // Validates every field of `next` (targets against limits and the horizon, wavelength against
  // the backend's range, rays in [1, max_rays_per_exposure], aperture in (0, 10], time scale ≥ 0, the hemisphere grid
  // within tally::max_theta_bins × max_phi_bins and max_cells) and applies all of them, or none: the first violation is
  // returned (and its alarm raised).
  std::optional<Refusal> update_settings(const InstrumentSettings& next);

  std::optional<Refusal> command(std::uint16_t code);
  Command last_command() const;

  InstrumentSnapshot snapshot() const;
  // The last result's hemispherical tally, or nullptr while measuring or when the last result is
  // not a valid hemispherical one (never measured, a plain MEASURE since, failed or discarded).
  std::shared_ptr<const HemisphereTally> tally() const;
  bool measuring() const;

  // Fault injection: the next `count` MEASUREs fail (alarm 4) without calling the backend.
  void fail_next_measurements(std::uint16_t count);
  std::uint16_t pending_measurement_failures() const;

  // Angle between the light and detector directions, in degrees (the guard's quantity).
  static double separation_deg(double light_theta_deg, double light_phi_deg, double detector_theta_deg,
                               double detector_phi_deg);

 private:
  std::optional<Refusal> refuse(ModbusException exception, AlarmCode alarm, std::string reason);  // lock held
  std::optional<Refusal> check_target(int axis, double deg) const;                                 // lock held
  void update_motion_state(double now_s) const;                                                     // lock held
  bool any_axis_moving(double now_s) const;                                                         // lock held
  void start_motion(double now_s);                                                                  // lock held
  void worker_loop();

  InstrumentConfig config_;
  std::unique_ptr<MeasurementBackend> backend_;
  std::pair<double, double> wavelength_range_nm_;

  mutable std::mutex mutex_;
  SimulatedClock clock_;
  std::array<Axis, axis_count> axes_;
  InstrumentSettings settings_;
  Command last_command_ = Command::none;
  AlarmCode alarm_ = AlarmCode::none;
  mutable bool homing_ = false;
  mutable bool homed_ = false;
  bool measuring_ = false;
  // Set by STOP while measuring: the backend's MeasurementRequest::cancel, and the worker's sign
  // to discard whatever the backend returns.
  std::atomic<bool> measurement_cancelled_{false};
  bool result_valid_ = false;
  MeasurementResult result_{0.0, 0.0, 0.0};
  std::uint32_t measurement_count_ = 0;
  std::uint32_t result_seed_ = 0;
  double measurement_time_s_ = 0.0;
  double backend_build_time_s_ = 0.0;
  std::uint16_t injected_failures_ = 0;
  ResultKind result_kind_ = ResultKind::none;
  std::shared_ptr<const HemisphereTally> tally_;  // set with a valid hemispherical result

  // The measurement worker: one pending request at a time.
  struct PendingMeasurement {
    MeasurementRequest request;
    bool hemisphere = false;
    int theta_bins = 0, phi_bins = 0;
  };
  std::condition_variable work_ready_;
  std::optional<PendingMeasurement> pending_request_;
  bool pending_injected_failure_ = false;
  bool shutting_down_ = false;
  std::thread worker_;
};

std::string_view command_name(std::uint16_t code);
std::string_view alarm_name(AlarmCode alarm);

}  // namespace gonio::devices
