// gonio trace on the command line: the JSON object and its keys, the energy identity, usage errors.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/run_gonio.h"

#include <array>
#include <cstdio>
#include <string>

namespace {

using gonio::testing::GonioRun;

GonioRun run_trace(const std::string& arguments) { return gonio::testing::run_gonio("trace " + arguments); }

}  // namespace

TEST(CliTrace, JsonHasTheKeysAndTheEnergyAddsUp) {
  const GonioRun r = run_trace("--sample vgroove:angle=60 --theta-i 0 --rays 5000 --threads 2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  for (const char* key :
       {"rays", "seconds", "rays_per_second", "escaped", "absorbed", "truncated", "bounce_energy", "used"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["rays"], 5000);
  EXPECT_EQ(j["escaped"].get<double>(), 1.0);
  // 60° mirror grooves at normal incidence: everything after exactly 3 bounces.
  ASSERT_EQ(j["bounce_energy"].size(), 3u);
  EXPECT_EQ(j["bounce_energy"][2].get<double>(), 1.0);
  EXPECT_EQ(j["used"]["fresnel"], false);
  EXPECT_EQ(j["used"]["wavelengths"], 1);
  EXPECT_EQ(j["used"]["periodic_tile"], true);
  EXPECT_EQ(j["used"]["embree_scene_flags"], "robust");
  EXPECT_EQ(j["used"]["threads"], 2);
}

TEST(CliTrace, MaterialWithSeveralWavelengthsGivesArraysAndTheIdentityHolds) {
  const GonioRun r = run_trace(
      "--sample vgroove:angle=80 --theta-i 30 --phi-i 10 --rays 4000 --material Au --wavelength 450 "
      "--wavelength 650 --max-bounces 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j["escaped"].size(), 2u);
  for (int w = 0; w < 2; ++w) {
    const double sum = j["escaped"][w].get<double>() + j["absorbed"][w].get<double>() + j["truncated"][w].get<double>();
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }
  EXPECT_GT(j["truncated"][0].get<double>(), 0.0);
  EXPECT_EQ(j["used"]["fresnel"], true);
  EXPECT_EQ(j["used"]["wavelengths"], 2);
  // Gold absorbs blue (450 nm) more than red (650 nm).
  EXPECT_GT(j["absorbed"][0].get<double>(), j["absorbed"][1].get<double>());
}

TEST(CliTrace, BadInputIsAUsageErrorNamingTheProblem) {
  GonioRun r = run_trace("--sample vgroove:angle=45 --theta-i 95 --rays 10");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--theta-i"), std::string::npos) << r.output;
  r = run_trace("--sample nosuchsample --theta-i 10 --rays 10");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("nosuchsample"), std::string::npos) << r.output;
  r = run_trace("--sample flat --theta-i 10 --rays 10 --material Unobtainium --wavelength 500");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = run_trace("--sample flat --theta-i 10 --rays 10 --material Au");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--wavelength"), std::string::npos) << r.output;
  r = run_trace("--sample flat --theta-i 10 --rays 10 --material Au --wavelength 500 --eta 1.5");
  EXPECT_EQ(r.exit_code, 2) << r.output;
}
