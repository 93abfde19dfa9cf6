// The instrument's real detector: the tracer behind the MeasurementBackend seam.
#include "devices/detector/tracer_backend.h"

#include <gtest/gtest.h>

using namespace gonio;
using namespace gonio::devices;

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
      EXPECT_NEAR(rotated.brdf[std::size_t(t) * 12 + std::size_t((p + 3) % 12)], unrotated.brdf[std::size_t(t) * 12 + std::size_t(p)],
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
