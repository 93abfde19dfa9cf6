#include "devices/registers.h"

#include <fmt/format.h>

namespace gonio::devices {

std::string_view table_name(RegisterTable table) { return table == RegisterTable::holding ? "holding" : "input"; }

std::string_view type_name(RegisterType type) {
  switch (type) {
    case RegisterType::u16: return "u16";
    case RegisterType::u32: return "u32";
    case RegisterType::f32: return "f32";
  }
  return "?";
}

std::string describe(const Register& reg) {
  if (reg.words() == 1) return fmt::format("{} register {} ({})", table_name(reg.table), reg.address, reg.name);
  return fmt::format("{} register {}-{} ({})", table_name(reg.table), reg.address, reg.address + 1, reg.name);
}

std::string_view exception_text(int exception_code) {
  switch (exception_code) {
    case 0x01: return "illegal function";
    case 0x02: return "illegal data address";
    case 0x03: return "illegal data value";
    case 0x04: return "server device failure";
    case 0x05: return "acknowledge";
    case 0x06: return "server device busy";
    case 0x08: return "memory parity error";
    case 0x0A: return "gateway path unavailable";
    case 0x0B: return "gateway target device failed to respond";
    default: return "unknown exception";
  }
}

}  // namespace gonio::devices
