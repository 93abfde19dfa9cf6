// Instrument profiles (devices/instrument_config.h, configs/instrument.toml): TOML syntax, known
// keys, ranges. What the loader accepts must be what the header promises.
#include "devices/instrument_config.h"
#include "fuzz_input.h"

#include <cmath>
#include <stdexcept>

using namespace gonio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  devices::InstrumentConfig config;
  try {
    config = devices::load_instrument_config(fuzz::scratch_file("instrument.toml", fuzz::as_text(data, size)));
  } catch (const std::runtime_error&) {
    return 0;  // the documented way to refuse a file
  }
  GONIO_FUZZ_CHECK(config.guard_min_separation_deg >= 0.0 && config.guard_min_separation_deg <= 90.0);
  GONIO_FUZZ_CHECK(std::isfinite(config.time_scale) && config.time_scale >= 0.0);
  GONIO_FUZZ_CHECK(config.beam_divergence_half_angle_deg >= 0.0 && config.beam_divergence_half_angle_deg <= 10.0);
  GONIO_FUZZ_CHECK(std::isfinite(config.beam_spot_diameter_mm) && config.beam_spot_diameter_mm >= 0.0);
  return 0;
}
