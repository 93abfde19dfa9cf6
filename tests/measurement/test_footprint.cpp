// Beam footprint on a finite sample: under-filled (all of the beam reaches the sample) and
// over-filled (the footprint, growing as 1/cos θi, spills over the sample's edges).
#include "geometry/microsurface.h"
#include "measurement/measurement.h"
#include "tracer/embree_device.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

using namespace gonio;
using namespace gonio::measurement;

namespace {
// A flat 2 × 2 square mirror as a finite (non-periodic) mesh file.
std::string write_flat_square() {
  const auto file =
      std::filesystem::temp_directory_path() / ("gonio-flat-square-" + std::to_string(::getpid()) + ".obj");
  std::ofstream(file) << "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n";
  return file.string();
}
}  // namespace

TEST(Footprint, UnderFilledSampleReflectsTheWholeBeam) {
  tracer::EmbreeDevice device;
  const auto surface = geometry::make_microsurface("mesh:" + write_flat_square());
  tracer::TracedSample sample(device, surface);
  MeasurementSettings settings;
  settings.beam = {60.0, 0.0, 0.0, 0.5};  // spot 0.5: footprint 0.5 × 1.0 on a 2 × 2 sample
  settings.detectors = {{60.0, 180.0}};
  settings.rays = 20000;
  const auto result = measure(sample, settings);
  EXPECT_EQ(result.fill, "under-filled");
  EXPECT_NEAR(result.intercepted_fraction, 1.0, 1e-12);
  EXPECT_NEAR(result.readings[0].signal.value, 1.0, 1e-12);  // F = 1 mirror, all into the specular detector
}

TEST(Footprint, OverFilledSampleInterceptsTheAreaRatio) {
  tracer::EmbreeDevice device;
  const auto surface = geometry::make_microsurface("mesh:" + write_flat_square());
  tracer::TracedSample sample(device, surface);
  MeasurementSettings settings;
  const double theta_i = 60.0, spot = 4.0;
  settings.beam = {theta_i, 0.0, 0.0, spot};  // footprint 4 × 8 ellipse over a 2 × 2 sample
  settings.detectors = {{theta_i, 180.0}};
  settings.rays = 200000;
  settings.sampling = Sampling::Random;
  const auto result = measure(sample, settings);
  EXPECT_EQ(result.fill, "over-filled");
  // The sample (area 4) lies inside the footprint ellipse (area π d²/(4 cos θi)).
  const double footprint_area = kPi * spot * spot / 4.0 / std::cos(radians_from_degrees(theta_i));
  const double expected = 4.0 / footprint_area;
  const double sigma = std::sqrt(expected * (1 - expected) / settings.rays);
  EXPECT_NEAR(result.intercepted_fraction, expected, 5 * sigma);
  EXPECT_NEAR(result.readings[0].signal.value, result.intercepted_fraction, 1e-12);
  EXPECT_NEAR(result.readings[0].signal.value, expected, 5 * result.readings[0].signal.standard_error + 1e-12);
}
