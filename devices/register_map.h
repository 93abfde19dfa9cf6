#pragma once
// THE register map: one row per register, binding its address, type, name and unit (the
// Register of registers.h) to how it is read from the instrument and, for a read-write register,
// how a written value is decoded. The bank's read image, its write decoding, find_register, the
// printed list (`gonio serve --list-registers`) and the check of REGISTERS.md all walk these rows.
#include "devices/instrument.h"
#include "devices/registers.h"

#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace gonio::devices {

// Server-side fault injection set through the magic holding registers 100-103.
struct ReplyFaults {
  std::uint16_t delay_next_reply_ms = 0;
  std::uint16_t drop_next_requests = 0;
  std::uint16_t exception_code = 0;
  std::uint16_t exception_count = 0;
};

// What the holding registers show, taken from the instrument once per request.
struct HoldingState {
  InstrumentSettings settings;
  Command last_command = Command::none;
  ReplyFaults faults;
  std::uint16_t failing_measurements = 0;  // fault injection: MEASUREs left to fail
};

// What the input registers show (the status block), taken once per request.
struct InputState {
  InstrumentSnapshot snapshot;
  double wavelength_min_nm = 0.0, wavelength_max_nm = 0.0;
};

// What a write block decodes into before anything is applied: the settings and faults as they
// are with the written registers changed, and the one-shot actions the block asks for.
struct HoldingWrite {
  InstrumentSettings settings;
  ReplyFaults faults;
  std::optional<std::uint16_t> fail_next_measurements;
  std::optional<std::uint16_t> command;
  std::optional<std::string> refusal;  // set by the register whose value is refused (exception 03)
};

template <class State>
struct RegisterRow {
  Register reg;
  double (*read)(const State& state);  // the value the register shows (u32 and u16 exactly as integers)
  // Decodes a written value into `write` (or sets write.refusal). nullptr: the register is read-only.
  void (*write)(HoldingWrite& write, double value) = nullptr;

  bool writable() const { return write != nullptr; }
};

// The rows in address order: holding addresses < holding::table_size, input < input::table_size.
std::span<const RegisterRow<HoldingState>> holding_rows();
std::span<const RegisterRow<InputState>> input_rows();

// The register that covers `address` in `table`, or nullptr for a hole / past the end.
const Register* find_register(RegisterTable table, int address);

// The map as text, one register a line: table, addresses, name, type, access, unit.
std::string register_list_text();

}  // namespace gonio::devices
