#pragma once
// The register map (register_map.h) applied to an Instrument: turns register blocks into typed
// settings and commands and back, and decides the Modbus exception for every bad access. Knows nothing of
// sockets or libmodbus, so the server (TCP and RTU alike) is only framing around it.
#include "devices/instrument.h"
#include "devices/register_map.h"

#include <cstdint>
#include <optional>
#include <string>

namespace gonio::devices {

struct BankError {
  ModbusException exception;
  std::string reason;  // for the log: names the register
};

class RegisterBank {
 public:
  // `fault_injection`: whether holding registers 100-104 are mapped (else exception 02).
  explicit RegisterBank(Instrument& instrument, bool fault_injection = false)
      : instrument_(instrument), fault_injection_(fault_injection) {}

  // FC03 / FC04: `count` registers from `address` into `out`. Input addresses from
  // tally::brdf_base on are the hemispherical tally block (registers.h).
  std::optional<BankError> read(RegisterTable table, int address, int count, std::uint16_t* out);
  // FC06 / FC16 (holding registers): all values are validated before any is applied; a command
  // in the block runs after the other registers of the block are applied.
  std::optional<BankError> write(int address, int count, const std::uint16_t* values);

  ReplyFaults& faults() { return faults_; }
  bool fault_injection() const { return fault_injection_; }
  Instrument& instrument() { return instrument_; }

 private:
  std::optional<BankError> check_block(RegisterTable table, int address, int count, int max_count) const;
  std::optional<BankError> read_tally(int address, int count, std::uint16_t* out) const;
  // Every register of the table, from its row's read accessor: holding::table_size or
  // input::table_size registers.
  void holding_image(std::uint16_t* image) const;
  void input_image(std::uint16_t* image) const;

  Instrument& instrument_;
  bool fault_injection_;
  ReplyFaults faults_;
};

}  // namespace gonio::devices
