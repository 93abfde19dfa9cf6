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

bool overlaps(const Register& reg, int address, int count) {
  return reg.address < address + count && address < reg.address + reg.words();
}

}  // namespace

std::optional<BankError> RegisterBank::check_block(RegisterTable table, int address, int count, int max_count) const {
  if (count < 1 || count > max_count)
    return BankError{ModbusException::illegal_data_value,
                     fmt::format("{} registers: quantity {} is outside [1, {}]", table_name(table), count, max_count)};
  for (int a = address; a < address + count; ++a) {
    const Register* reg = find_register(table, a);
    if (!reg)
      return BankError{ModbusException::illegal_data_address,
                       fmt::format("{} register {} is not mapped", table_name(table), a)};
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
  const HoldingState state{instrument_.settings(), instrument_.last_command(), faults_,
                           instrument_.pending_measurement_failures()};
  for (const auto& row : holding_rows()) put(image, row.reg, row.read(state));
}

void RegisterBank::input_image(std::uint16_t* image) const {
  const auto [wavelength_min_nm, wavelength_max_nm] = instrument_.wavelength_range_nm();
  const InputState state{instrument_.snapshot(), wavelength_min_nm, wavelength_max_nm};
  for (const auto& row : input_rows()) put(image, row.reg, row.read(state));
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
    return BankError{
        ModbusException::illegal_data_address,
        fmt::format("block {}-{} splits a 32-bit tally cell ({} plane cells start at even offsets from {})", address,
                    address + count - 1, plane, base)};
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

  // Decode every register the block touches, then apply: settings (all or none), faults, actions.
  HoldingWrite next{instrument_.settings(), faults_, std::nullopt, std::nullopt, std::nullopt};
  for (const auto& row : holding_rows()) {
    if (!overlaps(row.reg, address, count)) continue;
    if (!row.writable())
      return BankError{ModbusException::illegal_data_address, fmt::format("{} is read-only", describe(row.reg))};
    row.write(next, get(image.data(), row.reg));
    if (next.refusal)
      return BankError{ModbusException::illegal_data_value, fmt::format("{}: {}", describe(row.reg), *next.refusal)};
  }
  if (auto refusal = instrument_.update_settings(next.settings)) {
    // Name the register the refused value came from (the first one of the block that changed).
    return BankError{refusal->exception, fmt::format("write {}-{}: {}", address, address + count - 1, refusal->reason)};
  }
  faults_ = next.faults;
  if (next.fail_next_measurements) instrument_.fail_next_measurements(*next.fail_next_measurements);
  if (next.command) {
    const std::uint16_t code = *next.command;
    if (auto refusal = instrument_.command(code))
      return BankError{refusal->exception, fmt::format("{} = {} ({}): {}", describe(holding::command), code,
                                                       command_name(code), refusal->reason)};
  }
  return std::nullopt;
}

}  // namespace gonio::devices
