// gonio validate and gonio convergence end to end: the report files they promise (the contract
// `gonio report` relies on), a failing exit status when the analytic side is deliberately wrong,
// and an error that falls with the budget.
#include "common/run_gonio.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <unistd.h>

using gonio::testing::Captured;
using gonio::testing::run_gonio;

namespace {
std::filesystem::path fresh_directory(const std::string& name) {
  const auto directory = std::filesystem::temp_directory_path() / ("gonio-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(directory);
  return directory;
}
const std::string kVCavity = "--sample vcavity:distribution=beckmann,alpha=0.4 --material Au --wavelength 550";
}  // namespace

TEST(ValidateCommand, VCavityPassesAndWritesTheReport) {
  const auto out = fresh_directory("validate");
  const auto run = run_gonio("validate " + kVCavity + " --rays 200000 --json --out " + out.string(), Captured::Stdout);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto j = nlohmann::json::parse(run.output);
  EXPECT_TRUE(j["passed"].get<bool>());
  EXPECT_NEAR(j["cook_torrance_1981_factor"].get<double>(), 4.0, 1e-12);
  EXPECT_GE(j["checks"].size(), 5u);
  for (const char* file : {"validation.md", "brdf.png", "geometry_term.png", "zscores.png", "fresnel_angle.png"})
    EXPECT_TRUE(std::filesystem::exists(out / file)) << file;
  std::filesystem::remove_all(out);
}

TEST(ValidateCommand, FailsWhenTheAnalyticSideIsWrong) {
  const auto out = fresh_directory("validate-wrong");
  const auto run = run_gonio("validate " + kVCavity + " --rays 60000 --inject-error 0.15 --out " + out.string());
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("FAIL"), std::string::npos) << run.output;
  std::ifstream md(out / "validation.md");
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("**FAILED**"), std::string::npos);
  std::filesystem::remove_all(out);
}

TEST(ValidateCommand, FlatGoldFollowsTheFresnelCurve) {
  const auto out = fresh_directory("validate-flat");
  const auto run =
      run_gonio("validate --sample flat --material Au --wavelength 550 --json --out " + out.string(), Captured::Stdout);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_TRUE(nlohmann::json::parse(run.output)["passed"].get<bool>());
  EXPECT_TRUE(std::filesystem::exists(out / "fresnel.png"));
  std::filesystem::remove_all(out);
}

TEST(ValidateCommand, RejectsASampleWithoutAValidationSet) {
  const auto run = run_gonio("validate --sample pyramids:angle=30 --out /tmp/gonio-never");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("pyramids"), std::string::npos);
}

TEST(ConvergenceCommand, VCavityErrorFallsWithTheBudget) {
  const auto out = fresh_directory("convergence");
  const auto run =
      run_gonio("convergence --case vcavity --budgets 4000,64000 --json --out " + out.string(), Captured::Stdout);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto j = nlohmann::json::parse(run.output);
  EXPECT_TRUE(std::filesystem::exists(out / "convergence-vcavity.md"));
  EXPECT_TRUE(std::filesystem::exists(out / "convergence-vcavity.png"));
  for (const auto& estimator : j["estimators"]) {
    double first = -1, last = -1;
    for (const auto& row : j["rows"])
      if (row["estimator"] == estimator) (first < 0 ? first : last) = row["rms_relative_error"].get<double>();
    EXPECT_LT(last, first) << estimator;
  }
  std::filesystem::remove_all(out);
}

TEST(ConvergenceCommand, UnknownCaseIsAUsageError) {
  const auto run = run_gonio("convergence --case nonsense");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.output.find("mirror-grating"), std::string::npos) << run.output;
}
