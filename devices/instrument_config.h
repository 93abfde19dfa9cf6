#pragma once
// The instrument profile: axes, guard, sample, detector defaults and the Modbus endpoint, read
// from a TOML file (configs/instrument.toml is the default). Every error names file:line and the
// key; unknown keys are errors, so a typo never silently falls back to a default.
#include "devices/axis.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

namespace gonio::devices {

// Axis order everywhere (config, registers, Instrument): light θ, light φ, detector θ,
// detector φ, sample rotation.
enum AxisIndex : int { light_theta = 0, light_phi, detector_theta, detector_phi, sample_rotation, axis_count };
inline constexpr std::array<const char*, axis_count> kAxisNames{"light_theta", "light_phi", "detector_theta",
                                                                 "detector_phi", "sample_rotation"};

struct ModbusEndpointConfig {
  std::string bind_address = "127.0.0.1";
  int port = 1502;
  int unit_id = 1;
  int max_connections = 8;
  double idle_timeout_s = 300.0;  // a connection silent this long is closed (0: never)
  int rtu_baud = 115200;          // for --rtu DEVICE (8N1)
};

struct InstrumentConfig {
  std::string name = "gonio mock goniometer";
  double guard_min_separation_deg = 5.0;  // minimum angle between light and detector directions
  double time_scale = 1.0;                // 1 real time, N N-times faster, 0 instant
  std::array<AxisConfig, axis_count> axes;
  // The sample as the tracer's SPEC (geometry/microsurface.h) and the material name of configs/materials/.
  std::string sample_spec = "vgroove:distribution=beckmann,alpha=0.3";
  std::string material = "Au";
  // Power-on values of the detector registers.
  double wavelength_nm = 550.0;
  double aperture_half_angle_deg = 2.0;
  std::uint32_t rays_per_exposure = 100000;
  std::uint32_t seed = 1;
  // The most rays one exposure may trace: the escaping rays of a light position are kept (about
  // 25 bytes each) so that later detector positions read them without tracing again.
  std::uint32_t max_rays_per_exposure = 10'000'000;
  // The light source's beam. Divergence: half-angle of the cone of directions around ωi (0:
  // collimated). Spot: diameter on the sample in mm; the tracer's sample units are mm (a mesh's
  // coordinates are read as millimetres), so it reaches measurement::Beam::spot_diameter as is;
  // 0 means the beam exactly fills the sample, and periodic samples ignore it (the tile repeats).
  double beam_divergence_half_angle_deg = 0.0;  // [0, 10]
  double beam_spot_diameter_mm = 0.0;           // ≥ 0
  ModbusEndpointConfig modbus;
  std::string source;  // file it was read from, for logs
};

// Reads and validates a profile; throws std::runtime_error "FILE:LINE: key: what was wrong".
InstrumentConfig load_instrument_config(const std::filesystem::path& file);

// configs/instrument.toml of the source tree: the profile `gonio serve` uses without --config.
std::filesystem::path default_instrument_config_path();

}  // namespace gonio::devices
