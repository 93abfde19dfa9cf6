#include "devices/register_bank.h"

#include "devices/register_codec.h"

#include <fmt/format.h>
#include <modbus.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace gonio::devices {
namespace {

void put(std::uint16_t* image, const Register& reg, double value) {
  if (reg.type == RegisterType::f32) {
    const auto words = encode_f32(static_cast<float>(value));
    std::copy(words.begin(), words.end(), image + reg.address);
  } else if (reg.type == RegisterType::u32) {
    const auto words = encode_u32(static_cast<std::uint32_t>(value));
    std::copy(words.begin(), words.end(), image + reg.address);
  } else {
    image[reg.address] = static_cast<std::uint16_t>(value);
  }
}

double get(const std::uint16_t* image, const Register& reg) {
  if (reg.type == RegisterType::f32) return decode_f32(image + reg.address);
  if (reg.type == RegisterType::u32) return decode_u32(image + reg.address);
  return image[reg.address];
}

constexpr std::array<Register, axis_count> kTargets{holding::light_theta_target, holding::light_phi_target,
                                                    holding::detector_theta_target, holding::detector_phi_target,
                                                    holding::sample_rotation_target};
constexpr std::array<Register, axis_count> kActuals{input::light_theta_actual, input::light_phi_actual,
                                                    input::detector_theta_actual, input::detector_phi_actual,
                                                    input::sample_rotation_actual};

bool overlaps(const Register& reg, int address, int count) {
  return reg.address < address + count && address < reg.address + reg.words();
}

}  // namespace

std::optional<BankError> RegisterBank::check_block(RegisterTable table, int address, int count, int max_count) const {
  const char* table_name = table == RegisterTable::holding ? "holding" : "input";
  if (count < 1 || count > max_count)
    return BankError{ModbusException::illegal_data_value,
                     fmt::format("{} registers: quantity {} is outside [1, {}]", table_name, count, max_count)};
  for (int a = address; a < address + count; ++a) {
    const Register* reg = find_register(table, a);
    if (!reg)
      return BankError{ModbusException::illegal_data_address, fmt::format("{} register {} is not mapped", table_name, a)};
    if (table == RegisterTable::holding && reg->address >= holding::fault_first && !fault_injection_)
      return BankError{ModbusException::illegal_data_address,
                       fmt::format("{} is off: fault injection needs a server started with --fault-injection",
                                   describe(*reg))};
    if (reg->address < address || reg->address + reg->words() > address + count)
      return BankError{ModbusException::illegal_data_address,
                       fmt::format("block {}-{} splits the 32-bit {}", address, address + count - 1, describe(*reg))};
  }
  return std::nullopt;
}

void RegisterBank::holding_image(std::uint16_t* image) const {
  const InstrumentSettings s = instrument_.settings();
  for (int i = 0; i < axis_count; ++i) put(image, kTargets[i], s.target_deg[i]);
  put(image, holding::wavelength_nm, s.wavelength_nm);
  put(image, holding::rays_per_exposure, s.rays_per_exposure);
  put(image, holding::detector_aperture_deg, s.aperture_half_angle_deg);
  put(image, holding::command, static_cast<std::uint16_t>(instrument_.last_command()));
  put(image, holding::time_scale, s.time_scale);
  put(image, holding::measurement_seed, s.measurement_seed);
  put(image, holding::hemisphere_theta_bins, s.hemisphere_theta_bins);
  put(image, holding::hemisphere_phi_bins, s.hemisphere_phi_bins);
  put(image, holding::fault_delay_next_reply_ms, faults_.delay_next_reply_ms);
  put(image, holding::fault_drop_next_requests, faults_.drop_next_requests);
  put(image, holding::fault_exception_code, faults_.exception_code);
  put(image, holding::fault_exception_count, faults_.exception_count);
  put(image, holding::fault_fail_next_measurements, instrument_.pending_measurement_failures());
}

void RegisterBank::input_image(std::uint16_t* image) const {
  const InstrumentSnapshot s = instrument_.snapshot();
  put(image, input::status, s.status);
  put(image, input::alarm_code, static_cast<std::uint16_t>(s.alarm));
  for (int i = 0; i < axis_count; ++i) put(image, kActuals[i], s.actual_deg[i]);
  put(image, input::detector_signal, s.result.detector_signal);
  put(image, input::brdf, s.result.brdf);
  put(image, input::brdf_stderr, s.result.brdf_stderr);
  put(image, input::measurement_count, s.measurement_count);
  put(image, input::cosine_corrected_brdf, s.result.cosine_corrected_brdf);
  put(image, input::single_bounce_brdf, s.result.single_bounce_brdf);
  put(image, input::multiple_bounce_brdf, s.result.multiple_bounce_brdf);
  put(image, input::single_bounce_brdf_stderr, s.result.single_bounce_brdf_stderr);
  put(image, input::multiple_bounce_brdf_stderr, s.result.multiple_bounce_brdf_stderr);
  put(image, input::solid_angle_sr, s.result.solid_angle_sr);
  put(image, input::simulated_clock_ms, std::fmod(std::floor(s.simulated_time_s * 1000.0), 4294967296.0));
  constexpr double kMaxU32 = 4294967295.0;  // µs: 71 minutes; a longer time reads as the maximum
  put(image, input::measurement_time_us, std::min(std::round(s.measurement_time_s * 1e6), kMaxU32));
  put(image, input::backend_build_time_us, std::min(std::round(s.backend_build_time_s * 1e6), kMaxU32));
  const auto [wl_min, wl_max] = instrument_.wavelength_range_nm();
  put(image, input::wavelength_min_nm, wl_min);
  put(image, input::wavelength_max_nm, wl_max);
  put(image, input::result_seed, s.result_seed);
  put(image, input::result_kind, static_cast<std::uint16_t>(s.result_kind));
  put(image, input::tally_theta_bins, s.tally_theta_bins);
  put(image, input::tally_phi_bins, s.tally_phi_bins);
}

std::optional<BankError> RegisterBank::read_tally(int address, int count, std::uint16_t* out) const {
  if (count < 1 || count > MODBUS_MAX_READ_REGISTERS)
    return BankError{ModbusException::illegal_data_value,
                     fmt::format("input registers: quantity {} is outside [1, {}]", count, MODBUS_MAX_READ_REGISTERS)};
  const bool stderr_plane = address >= tally::brdf_stderr_base;
  const int base = stderr_plane ? tally::brdf_stderr_base : tally::brdf_base;
  const char* plane = stderr_plane ? "brdf_stderr" : "brdf";
  const int offset = address - base;
  if (offset >= 2 * tally::max_cells || offset + count > 2 * tally::max_cells)
    return BankError{ModbusException::illegal_data_address,
                     fmt::format("input registers {}-{} leave the tally block's {} plane ({}-{})", address,
                                 address + count - 1, plane, base, base + 2 * tally::max_cells - 1)};
  if (offset % 2 != 0 || count % 2 != 0)
    return BankError{ModbusException::illegal_data_address,
                     fmt::format("block {}-{} splits a 32-bit tally cell ({} plane cells start at even offsets from {})",
                                 address, address + count - 1, plane, base)};
  if (instrument_.measuring())
    return BankError{ModbusException::server_busy, "tally block: a measurement is running"};
  const std::shared_ptr<const HemisphereTally> held = instrument_.tally();
  if (!held)
    return BankError{ModbusException::illegal_data_address,
                     fmt::format("input registers {}-{}: no hemispherical result is held (MEASURE_HEMISPHERE first)",
                                 address, address + count - 1)};
  const int first_cell = offset / 2, cells = count / 2;
  if (first_cell + cells > static_cast<int>(held->cells()))
    return BankError{ModbusException::illegal_data_address,
                     fmt::format("input registers {}-{}: cells {}-{} are past the held {} x {} tally ({} cells, {} "
                                 "plane {}-{})",
                                 address, address + count - 1, first_cell, first_cell + cells - 1, held->theta_bins,
                                 held->phi_bins, held->cells(), plane, base, base + 2 * int(held->cells()) - 1)};
  const std::vector<double>& values = stderr_plane ? held->brdf_stderr : held->brdf;
  for (int k = 0; k < cells; ++k) {
    const auto words = encode_f32(static_cast<float>(values[std::size_t(first_cell + k)]));
    out[2 * k] = words[0];
    out[2 * k + 1] = words[1];
  }
  return std::nullopt;
}

std::optional<BankError> RegisterBank::read(RegisterTable table, int address, int count, std::uint16_t* out) {
  if (table == RegisterTable::input && address >= tally::brdf_base) return read_tally(address, count, out);
  if (auto error = check_block(table, address, count, MODBUS_MAX_READ_REGISTERS)) return error;
  std::array<std::uint16_t, std::max(holding::table_size, input::table_size)> image{};
  if (table == RegisterTable::holding)
    holding_image(image.data());
  else
    input_image(image.data());
  std::copy(image.begin() + address, image.begin() + address + count, out);
  return std::nullopt;
}

std::optional<BankError> RegisterBank::write(int address, int count, const std::uint16_t* values) {
  if (auto error = check_block(RegisterTable::holding, address, count, MODBUS_MAX_WRITE_REGISTERS)) return error;
  std::array<std::uint16_t, holding::table_size> image{};
  holding_image(image.data());
  std::copy(values, values + count, image.begin() + address);

  InstrumentSettings next = instrument_.settings();
  for (int i = 0; i < axis_count; ++i)
    if (overlaps(kTargets[i], address, count)) next.target_deg[i] = get(image.data(), kTargets[i]);
  if (overlaps(holding::wavelength_nm, address, count)) next.wavelength_nm = get(image.data(), holding::wavelength_nm);
  if (overlaps(holding::rays_per_exposure, address, count))
    next.rays_per_exposure = static_cast<std::uint32_t>(get(image.data(), holding::rays_per_exposure));
  if (overlaps(holding::detector_aperture_deg, address, count))
    next.aperture_half_angle_deg = get(image.data(), holding::detector_aperture_deg);
  if (overlaps(holding::time_scale, address, count)) next.time_scale = get(image.data(), holding::time_scale);
  if (overlaps(holding::measurement_seed, address, count))
    next.measurement_seed = static_cast<std::uint32_t>(get(image.data(), holding::measurement_seed));
  if (overlaps(holding::hemisphere_theta_bins, address, count))
    next.hemisphere_theta_bins = image[holding::hemisphere_theta_bins.address];
  if (overlaps(holding::hemisphere_phi_bins, address, count))
    next.hemisphere_phi_bins = image[holding::hemisphere_phi_bins.address];
  if (overlaps(holding::fault_exception_code, address, count)) {
    const auto code = image[holding::fault_exception_code.address];
    if (code > 0x0B)
      return BankError{ModbusException::illegal_data_value,
                       fmt::format("{}: {} is not a Modbus exception code", describe(holding::fault_exception_code), code)};
  }
  if (auto refusal = instrument_.update_settings(next)) {
    // Name the register the refused value came from (the first one of the block that changed).
    return BankError{refusal->exception, fmt::format("write {}-{}: {}", address, address + count - 1, refusal->reason)};
  }
  faults_.delay_next_reply_ms = image[holding::fault_delay_next_reply_ms.address];
  faults_.drop_next_requests = image[holding::fault_drop_next_requests.address];
  faults_.exception_code = image[holding::fault_exception_code.address];
  faults_.exception_count = image[holding::fault_exception_count.address];
  if (overlaps(holding::fault_fail_next_measurements, address, count))
    instrument_.fail_next_measurements(image[holding::fault_fail_next_measurements.address]);
  if (overlaps(holding::command, address, count)) {
    const std::uint16_t code = image[holding::command.address];
    if (auto refusal = instrument_.command(code))
      return BankError{refusal->exception, fmt::format("{} = {} ({}): {}", describe(holding::command), code,
                                                       command_name(code), refusal->reason)};
  }
  return std::nullopt;
}

}  // namespace gonio::devices
