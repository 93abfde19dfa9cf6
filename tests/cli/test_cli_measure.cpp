// gonio measure through the binary: JSON shape, one-trace arrays, and bad input.
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "common/run_gonio.h"

#include <array>
#include <cstdio>
#include <string>

namespace {
using gonio::testing::GonioRun;
using gonio::testing::run_gonio;
}  // namespace

// A flat gold mirror: the specular detector sees exactly R(θi) (Au at 550 nm, θ = 45°).
TEST(CliMeasure, FlatConductorReadsFresnelAtTheSpecularDetector) {
  const GonioRun fresnel = run_gonio("fresnel --material Au --wavelength 550 --theta 45 --json");
  ASSERT_EQ(fresnel.exit_code, 0) << fresnel.output;
  const double R = nlohmann::json::parse(fresnel.output)["R"];
  const GonioRun measured = run_gonio(
      "measure --sample flat --theta-i 45 --theta-r 45 --phi-r 180 --rays 2000 --material Au --wavelength 550 --json");
  ASSERT_EQ(measured.exit_code, 0) << measured.output;
  const auto json = nlohmann::json::parse(measured.output);
  for (const char* key : {"brdf", "brdf_stderr", "cosine_corrected_brdf", "single_bounce_brdf", "multiple_bounce_brdf",
                          "solid_angle_sr", "rays", "seconds"})
    EXPECT_TRUE(json.contains(key)) << key;
  EXPECT_NEAR(json["detector_signal"].get<double>(), R, 1e-14);
  EXPECT_EQ(json["multiple_bounce_brdf"].get<double>(), 0.0);
  EXPECT_NEAR(json["brdf"].get<double>(),
              R / (json["solid_angle_sr"].get<double>() * std::cos(45.0 * 3.14159265358979323846 / 180)), 1e-9);
}

TEST(CliMeasure, SeveralDetectorsComeFromOneTraceAsAnArray) {
  const GonioRun measured =
      run_gonio("measure --sample vgroove:angle=20 --theta-i 30 --in-plane 10 --rays 20000 --json");
  ASSERT_EQ(measured.exit_code, 0) << measured.output;
  const auto json = nlohmann::json::parse(measured.output);
  ASSERT_TRUE(json.is_array());
  EXPECT_EQ(json.size(), 17u);  // signed θr = −80, −70, …, 80
  for (const auto& reading : json) EXPECT_EQ(reading["rays"].get<int>(), 20000);
}

TEST(CliMeasure, BadInputIsAUsageError) {
  for (const char* arguments : {"measure --sample flat --theta-i 95 --theta-r 10 --phi-r 0",
                                "measure --sample flat --theta-i 10 --theta-r 10",
                                "measure --sample flat --theta-i 10",
                                "measure --sample flat --theta-i 10 --theta-r 10 --phi-r 0 --aperture 20",
                                "measure --sample nope --theta-i 10 --theta-r 10 --phi-r 0",
                                "measure --sample flat --theta-i 10 --theta-r 10 --phi-r 0 --material Au",
                                "measure --sample flat --theta-i 10 --theta-r 10 --phi-r 0 --sampling halton"}) {
    const GonioRun result = run_gonio(arguments);
    EXPECT_EQ(result.exit_code, 2) << arguments << "\n" << result.output;
    EXPECT_NE(result.output.find("error"), std::string::npos) << arguments;
  }
}
