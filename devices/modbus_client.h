#pragma once
// The client library campaigns drive the instrument with (over TCP or RTU, the same calls):
// typed register access by name, commands with retries while the instrument is BUSY
// (exception 06), polling with timeouts, and home / move_to / measure helpers.
// Errors are exceptions whose message names the endpoint, the register (address and name) and
// the Modbus exception code and text. One client per thread (a modbus_t is not thread-safe).
#include "devices/instrument.h"
#include "devices/instrument_config.h"
#include "devices/measurement_backend.h"
#include "devices/registers.h"

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

typedef struct _modbus modbus_t;

namespace gonio::devices {

// Any failed exchange. exception_code is the Modbus exception (1..11), 0 for other failures.
class ModbusError : public std::runtime_error {
 public:
  ModbusError(const std::string& what, int exception_code)
      : std::runtime_error(what), exception_code_(exception_code) {}
  int exception_code() const { return exception_code_; }

 private:
  int exception_code_;
};

// The link is gone or the instrument did not answer in time: call reconnect() and retry.
class ConnectionError : public ModbusError {
 public:
  explicit ConnectionError(const std::string& what) : ModbusError(what, 0) {}
};

// MEASURE ended with alarm 4.
class MeasurementFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ClientOptions {
  std::chrono::milliseconds response_timeout{1000};
  int busy_retries = 100;  // attempts after the first one answered with exception 06
  std::chrono::milliseconds busy_retry_interval{20};
  // wait_until polls at once, then after poll_first_interval, doubling up to poll_max_interval:
  // an instant instrument is noticed within a fraction of a millisecond, a slow one costs a
  // status read every poll_max_interval.
  std::chrono::microseconds poll_first_interval{25};
  std::chrono::microseconds poll_max_interval{5000};
  int unit_id = 1;
  int rtu_baud = 115200;  // for RTU endpoints, 8N1
};

// The five axis positions, degrees, in AxisIndex order.
struct Pose {
  double light_theta_deg = 0, light_phi_deg = 0, detector_theta_deg = 0, detector_phi_deg = 0, sample_rotation_deg = 0;
};

// One read of the whole input table.
// The instrument's own snapshot as read back over the link, plus the backend's wavelength range.
struct InstrumentStatus : InstrumentSnapshot {
  double wavelength_min_nm = 0, wavelength_max_nm = 0;

  bool ready() const { return status & status_bit::ready; }
  bool moving() const { return status & status_bit::moving; }
  bool measuring() const { return status & status_bit::measuring; }
  bool result_valid() const { return status & status_bit::result_valid; }
  bool alarmed() const { return status & status_bit::alarm; }
  bool homed() const { return status & status_bit::homed; }
};

struct DetectorSettings {
  double wavelength_nm;
  std::uint32_t rays_per_exposure;
  double aperture_half_angle_deg;
  std::uint32_t seed;
};

// A hemispherical tally as read back over the link (HemisphereTally's grid, f32 precision) and
// the status read right after the result was ready.
struct HemisphereGrid {
  int theta_bins = 0, phi_bins = 0;
  std::vector<double> brdf, brdf_stderr;  // 1/sr, cell k = θ bin · phi_bins + φ bin
  InstrumentStatus status;                // result registers: brdf = ρ/π, detector_signal = ρ
  double at(int theta_bin, int phi_bin) const {
    return brdf[std::size_t(theta_bin) * std::size_t(phi_bins) + std::size_t(phi_bin)];
  }
};

// What the link cost so far: every request (its round trip, BUSY retries included) and the
// sleeps between status polls.
struct LinkStatistics {
  std::uint64_t requests = 0;
  double request_s = 0.0;     // inside libmodbus calls
  double poll_sleep_s = 0.0;  // sleeping between polls of wait_until

  LinkStatistics& operator+=(const LinkStatistics& other) {
    requests += other.requests;
    request_s += other.request_s;
    poll_sleep_s += other.poll_sleep_s;
    return *this;
  }
};

class InstrumentClient {
 public:
  // `endpoint` is "HOST:PORT" for TCP or a serial device path ("/dev/ttyUSB0", "/dev/pts/3") for RTU.
  explicit InstrumentClient(std::string endpoint, ClientOptions options = {});
  ~InstrumentClient();
  InstrumentClient(const InstrumentClient&) = delete;
  InstrumentClient& operator=(const InstrumentClient&) = delete;

  const std::string& endpoint() const { return endpoint_; }
  const LinkStatistics& statistics() const { return statistics_; }
  // Drop the link and open it again (after a ConnectionError).
  void reconnect();

  std::uint16_t read_u16(const Register& reg);
  std::uint32_t read_u32(const Register& reg);
  float read_f32(const Register& reg);
  void write_u16(const Register& reg, std::uint16_t value);
  void write_u32(const Register& reg, std::uint32_t value);
  void write_f32(const Register& reg, float value);
  // Raw blocks (what the typed calls use): FC03/FC04 and FC16.
  std::vector<std::uint16_t> read_registers(RegisterTable table, int address, int count);
  void write_registers(int address, const std::vector<std::uint16_t>& values);
  std::string report_server_id();

  InstrumentStatus read_status();
  // Writes the command register, retrying while the instrument answers BUSY.
  void command(Command cmd);
  // Polls the status until `done` holds; throws ConnectionError-free std::runtime_error on timeout.
  InstrumentStatus wait_until(const std::function<bool(const InstrumentStatus&)>& done,
                              std::chrono::milliseconds timeout, const std::string& what);

  InstrumentStatus home(std::chrono::milliseconds timeout);
  void write_targets(const Pose& pose);
  InstrumentStatus move_to(const Pose& pose, std::chrono::milliseconds timeout);
  void configure_detector(const DetectorSettings& settings);
  // MEASURE at the current position and wait for the result (throws MeasurementFailed on alarm 4).
  InstrumentStatus measure(std::chrono::milliseconds timeout);
  // One point in the fewest requests: the seed, then targets, detector settings and MOVE as one
  // block (holding 0-16), wait in position, MEASURE, wait for the result. `timeout` bounds each wait.
  InstrumentStatus measure_at(const Pose& pose, const DetectorSettings& settings, std::chrono::milliseconds timeout);
  // The same for MEASURE_HEMISPHERE (seed and grid in one block, holding 19-22), then the tally.
  HemisphereGrid measure_hemisphere_at(const Pose& pose, const DetectorSettings& settings, int theta_bins,
                                       int phi_bins, std::chrono::milliseconds timeout);
  // MEASURE_HEMISPHERE over theta_bins × phi_bins at the current position (the detector arm is not
  // used), wait for the result and read the tally block (read_tally).
  HemisphereGrid measure_hemisphere(int theta_bins, int phi_bins, std::chrono::milliseconds timeout);
  // The held tally: its grid from the status, then both planes in chunks of ≤ 124 registers (FC04).
  HemisphereGrid read_tally();
  void stop() { command(Command::stop); }
  void reset_alarm() { command(Command::reset_alarm); }
  void set_time_scale(double time_scale) { write_f32(holding::time_scale, static_cast<float>(time_scale)); }

 private:
  void open();
  void close();
  // Runs one libmodbus call (returns < 0 on failure), retrying on BUSY; on failure throws the
  // error for `what` (e.g. "write holding register 16 (command) = 1 (MOVE)").
  void transact(const std::function<int()>& call, const std::string& what);
  void check_type(const Register& reg, RegisterType type) const;
  // Writes a block of holding registers that ends with the command register, retrying while
  // BUSY; a refusal names the alarm it raised (as command() does).
  void write_command_block(int address, std::vector<std::uint16_t> words, Command cmd);
  // MOVE to `pose` with the detector settings in the same block; returns the in-position status.
  InstrumentStatus move_with_settings(const Pose& pose, const DetectorSettings& settings,
                                      std::chrono::milliseconds timeout);
  // MEASURE or MEASURE_HEMISPHERE, then wait for measurement_count to move past `before` (or alarm 4).
  InstrumentStatus run_measurement(Command cmd, std::uint32_t before, std::chrono::milliseconds timeout);
  // Both planes of the tally that `status` (read after the result was ready) describes.
  HemisphereGrid read_tally_planes(const InstrumentStatus& status);

  std::string endpoint_;
  ClientOptions options_;
  modbus_t* ctx_ = nullptr;
  LinkStatistics statistics_;
};

}  // namespace gonio::devices
