// The instrument's real detector: the tracer behind the MeasurementBackend seam.
#include "devices/detector/tracer_backend.h"
#include "devices/modbus_client.h"
#include "test_doubles.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <thread>

using namespace gonio;
using namespace gonio::devices;
using namespace std::chrono_literals;

namespace {
MeasurementRequest request_at(double light_theta, double light_phi, double detector_theta, double detector_phi,
                              double rotation = 0.0) {
  return {light_theta, light_phi, detector_theta, detector_phi, rotation, 550.0, 5.0, 200000, 7};
}
}  // namespace

TEST(TracerBackend, LambertianReferenceReadsAlbedoOverPi) {
  InstrumentConfig config;
  config.sample_spec = "lambertian:albedo=0.5";
  config.material = "none";
  TracerBackend backend(config);
  const auto result = backend.measure(request_at(30, 0, 40, 180));
  const double expected = 0.5 / 3.141592653589793 * (1 + std::cos(5.0 * 3.141592653589793 / 180)) / 2;
  EXPECT_NEAR(result.brdf, expected, 4.5 * result.brdf_stderr);
  EXPECT_GT(result.brdf_stderr, 0.0);
  EXPECT_NEAR(result.cosine_corrected_brdf, result.brdf * std::cos(40.0 * 3.141592653589793 / 180), 1e-12);
  EXPECT_NEAR(result.detector_signal, result.cosine_corrected_brdf * result.solid_angle_sr, 1e-12);
  EXPECT_NE(backend.name().find("lambertian"), std::string::npos);
}

TEST(TracerBackend, ADetectorMoveReusesTheLightPositionsTrace) {
  InstrumentConfig config;
  config.sample_spec = "vgroove:angle=30";
  config.material = "Au";
  TracerBackend backend(config);
  const auto first = backend.measure(request_at(20, 0, 40, 180));
  const auto again = backend.measure(request_at(20, 0, 40, 180));
  EXPECT_EQ(backend.reused_traces(), 1u);
  EXPECT_EQ(first.brdf, again.brdf);  // same seed, same rays: identical reading
  backend.measure(request_at(20, 0, 10, 180));
  EXPECT_EQ(backend.reused_traces(), 2u);
  backend.measure(request_at(25, 0, 10, 180));  // the light moved: a new trace
  EXPECT_EQ(backend.reused_traces(), 2u);
  const auto range = backend.wavelength_range_nm();
  EXPECT_LE(range.first, 380.0);
  EXPECT_GE(range.second, 780.0);
}

// Rotating the stage by ψ and the arms by ψ leaves the geometry relative to the sample unchanged.
TEST(TracerBackend, SampleRotationActsOnTheSampleFrame) {
  InstrumentConfig config;
  config.sample_spec = "vgroove:angle=20";
  config.material = "none";
  TracerBackend backend(config);
  const auto unrotated = backend.measure(request_at(30, 0, 30, 180));
  const auto rotated = backend.measure(request_at(30, 70, 30, 250, 70));
  EXPECT_NEAR(rotated.brdf, unrotated.brdf, 1e-9 * unrotated.brdf);
}

TEST(TracerBackend, BadConfigurationIsRefusedByName) {
  InstrumentConfig config;
  config.sample_spec = "vgroove:angel=30";
  EXPECT_THROW(TracerBackend backend(config), std::invalid_argument);
  config.sample_spec = "flat";
  config.material = "Unobtainium";
  EXPECT_ANY_THROW(TracerBackend backend(config));
}

// The hemispherical tally: f_bin = Φ_bin / (Φ_inc Ω_bin <cos θ>_bin) is exactly ρ/π for a diffuser in
// every bin (no finite-aperture factor), the bins' fractions sum to the hemispherical reflectance,
// and it reads the same kept trace as a MEASURE.
TEST(TracerBackend, HemisphereOfADiffuserReadsAlbedoOverPiInEveryBin) {
  InstrumentConfig config;
  config.sample_spec = "lambertian:albedo=0.5";
  config.material = "none";
  TracerBackend backend(config);
  const auto request = request_at(30, 0, 40, 180);
  const HemisphereTally tally = backend.measure_hemisphere(request, 9, 12);
  ASSERT_EQ(tally.cells(), 108u);
  double sum_of_fractions = 0.0, worst_z = 0.0;
  for (int t = 0; t < 9; ++t)
    for (int p = 0; p < 12; ++p) {
      const std::size_t cell = std::size_t(t) * 12 + std::size_t(p);
      ASSERT_GT(tally.brdf_stderr[cell], 0.0);
      worst_z = std::max(worst_z, std::abs(tally.brdf[cell] - 0.5 / kPi) / tally.brdf_stderr[cell]);
      sum_of_fractions += tally.brdf[cell] * tally.projected_solid_angle_sr(t);
    }
  EXPECT_LT(worst_z, 4.5);  // 108 bins, each within 4.5 σ
  EXPECT_NEAR(tally.reflectance, 0.5, 5 * tally.reflectance_stderr + 1e-12);
  EXPECT_NEAR(sum_of_fractions, tally.reflectance, 1e-9);
  double projected_total = 0.0;
  for (int t = 0; t < 9; ++t) projected_total += 12 * tally.projected_solid_angle_sr(t);
  EXPECT_NEAR(projected_total, kPi, 1e-12);  // the bins tile the hemisphere's projected solid angle
  backend.measure(request);
  EXPECT_EQ(backend.reused_traces(), 1u);
}

// The tally is in the instrument's frame: turning the stage and the light by ψ turns the map by ψ.
TEST(TracerBackend, HemisphereTallyIsInTheInstrumentFrame) {
  InstrumentConfig config;
  config.sample_spec = "vgroove:angle=20";
  config.material = "none";
  TracerBackend backend(config);
  const HemisphereTally unrotated = backend.measure_hemisphere(request_at(30, 0, 0, 0), 6, 12);
  const HemisphereTally rotated = backend.measure_hemisphere(request_at(30, 90, 0, 0, 90), 6, 12);  // 3 φ bins
  for (int t = 0; t < 6; ++t)
    for (int p = 0; p < 12; ++p)
      EXPECT_NEAR(rotated.brdf[std::size_t(t) * 12 + std::size_t((p + 3) % 12)],
                  unrotated.brdf[std::size_t(t) * 12 + std::size_t(p)],
                  1e-9 + 1e-6 * unrotated.brdf[std::size_t(t) * 12 + std::size_t(p)]);
}

// The profile's beam reaches the tracer: divergence as is, the spot's mm as sample units.
TEST(TracerBackend, BeamProfileReachesTheMeasurementSettings) {
  InstrumentConfig config;
  config.sample_spec = "lambertian:albedo=0.5";
  config.material = "none";
  config.beam_divergence_half_angle_deg = 0.75;
  config.beam_spot_diameter_mm = 2.5;
  TracerBackend backend(config);
  backend.measure(request_at(30, 0, 40, 180));
  EXPECT_EQ(backend.last_settings().beam.divergence_half_angle_deg, 0.75);
  EXPECT_EQ(backend.last_settings().beam.spot_diameter, 2.5);
  backend.measure_hemisphere(request_at(20, 0, 40, 180), 3, 3);
  EXPECT_EQ(backend.last_settings().beam.divergence_half_angle_deg, 0.75);
  EXPECT_EQ(backend.last_settings().beam.theta_i_deg, 20.0);
}

// STOP cancels a running exposure: the tracer checks the instrument's cancel flag once per block
// of rays, so the instrument is idle again within milliseconds, not after the whole trace.
TEST(TracerBackend, StopCancelsARunningMeasurementWithinMilliseconds) {
  InstrumentConfig config = devices::testing::test_config(0.0);
  config.sample_spec = "vgroove:distribution=beckmann,alpha=0.3";
  config.material = "Au";
  devices::testing::RunningServer s(config, devices::testing::loopback_options(), tracer_backend_factory());
  InstrumentClient client(s.endpoint());
  client.home(2s);
  client.move_to({30, 0, 40, 180, 0}, 2s);
  client.write_u32(holding::rays_per_exposure, config.max_rays_per_exposure);  // seconds of tracing
  client.command(Command::measure);
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(client.read_status().measuring()) << "the exposure ended before STOP: give it more rays";
  const auto stop_sent = std::chrono::steady_clock::now();
  client.stop();
  InstrumentStatus st = client.read_status();
  while (st.measuring() && std::chrono::steady_clock::now() - stop_sent < 10s) st = client.read_status();
  const auto latency = std::chrono::steady_clock::now() - stop_sent;
  std::printf("STOP to idle: %.1f ms\n", std::chrono::duration<double, std::milli>(latency).count());
  EXPECT_LT(latency, 200ms);  // 100 ms is the requirement; the margin is for a loaded machine
  EXPECT_FALSE(st.result_valid());
  EXPECT_EQ(st.alarm, AlarmCode::none) << "a cancelled exposure is not a failure";
  EXPECT_EQ(st.measurement_count, 0u);
  // The instrument measures again as usual afterwards.
  client.write_u32(holding::rays_per_exposure, 20000);
  EXPECT_EQ(client.measure(10s).measurement_count, 1u);
}

TEST(TracerBackend, RaysPerExposureAboveTheProfilesLimitAreRefused) {
  InstrumentConfig config = devices::testing::test_config(0.0);
  config.max_rays_per_exposure = 1'000'000;
  devices::testing::RunningServer s(config, devices::testing::loopback_options(),
                                    devices::testing::lambertian_factory());
  InstrumentClient client(s.endpoint());
  client.write_u32(holding::rays_per_exposure, 1'000'000);
  try {
    client.write_u32(holding::rays_per_exposure, 1'000'001);
    FAIL() << "accepted";
  } catch (const ModbusError& e) {
    EXPECT_EQ(e.exception_code(), 3);
    EXPECT_NE(std::string(e.what()).find("holding register 12-13 (rays_per_exposure)"), std::string::npos) << e.what();
  }
  EXPECT_EQ(client.read_u32(holding::rays_per_exposure), 1'000'000u);
}
