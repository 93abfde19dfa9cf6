// Every numeric option has a range: negative, overflowing, NaN and absurd values are usage
// errors (exit 2) naming the option, never a crash, a wrapped integer or a silent default.
// Each case fails while the command line is parsed, so nothing is traced.
#include "common/run_gonio.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace gonio::testing {
namespace {

using ::testing::HasSubstr;

struct Case {
  std::string arguments;
  std::string option;  // the message must name it
};

void expect_usage_errors(const std::vector<Case>& cases) {
  for (const Case& bad : cases) {
    const GonioRun run = run_gonio(bad.arguments);
    EXPECT_EQ(run.exit_code, 2) << bad.arguments << "\n" << run.output;
    EXPECT_THAT(run.output, HasSubstr(": error: ")) << bad.arguments;
    EXPECT_THAT(run.output, HasSubstr(bad.option)) << bad.arguments << "\n" << run.output;
  }
}

const std::string kTrace = "trace --sample flat --theta-i 30 --rays 100";
const std::string kMeasure = "measure --sample flat --theta-i 30 --theta-r 30 --phi-r 180 --rays 1000";

TEST(CliOptionRanges, IntegersOutOfRangeAreUsageErrors) {
  expect_usage_errors({
      {kTrace + " --threads 100000", "--threads: 100000 is outside [0, 1024]"},  // segfaulted in TBB
      {kTrace + " --threads -1", "--threads"},
      {"trace --sample flat --theta-i 30 --rays -5", "--rays: -5 is outside [1, 4294967295]"},  // was 2^64 − 5
      {"trace --sample flat --theta-i 30 --rays 18446744073709551616", "--rays: 18446744073709551616 is outside"},
      {"trace --sample flat --theta-i 30 --rays 0", "--rays"},
      {"trace --sample flat --theta-i 30 --rays 1e5", "--rays: '1e5' is not a whole number"},
      {kTrace + " --seed -1", "--seed"},
      {kTrace + " --max-bounces 0", "--max-bounces"},
      {kMeasure + " --replicates 1", "--replicates"},
      {kMeasure + " --replicates 99999999999", "--replicates"},
      {kMeasure + " --threads 4294967297", "--threads"},  // wraps to 1 as an int
      {"validate --sample flat --rays -1", "--rays"},
      {"convergence --case vcavity --budgets 1000,-5", "--budgets"},
      {"fit results.csv --starts -1", "--starts"},
      {"report run --starts 0", "--starts"},
      {"report run --validation-rays -400000", "--validation-rays"},
      {"serve --port 70000", "--port"},
  });
}

TEST(CliOptionRanges, NaNAndAbsurdNumbersAreUsageErrors) {
  expect_usage_errors({
      {kMeasure + " --spot nan", "--spot: nan is not a finite number"},  // gave BRDF 0 ± 0
      {kMeasure + " --spot -1", "--spot: -1 is outside [0, 1000000]"},
      {kMeasure + " --aperture inf", "--aperture"},
      {kMeasure + " --divergence nan", "--divergence"},
      {kMeasure + " --phi-i 1e308", "--phi-i: 1e308 is outside [-360, 720]"},
      {"measure --sample flat --theta-i 30 --theta-r nan --phi-r 0", "--theta-r"},
      {"measure --sample flat --theta-i 30 --in-plane 1e-9", "--in-plane: 1e-9 is outside [0.1, 90]"},
      {"measure --sample flat --theta-i nan --theta-r 10 --phi-r 0", "--theta-i"},
      {kTrace + " --phi-i nan", "--phi-i"},
      {kTrace + " --eta nan", "--eta"},
      {kTrace + " --eta 1.5 --kappa -inf", "--kappa"},
      {kTrace + " --material Au --wavelength nan", "--wavelength"},
      {"fit results.csv --sigma-floor nan", "--sigma-floor"},  // gave chi2/nu = nan
      {"serve --time-scale nan", "--time-scale"},              // silently became 1
      {"serve --time-scale -2", "--time-scale"},
      {"albedo --theta nan", "--theta"},
      {"albedo --theta 30 --alpha nan", "--alpha"},
      {"model lambert --theta-i 10 --phi-i nan --theta-o 10 --phi-o 0", "--phi-i"},
      {"model ward --alpha nan --theta-i 10 --phi-i 0 --theta-o 10 --phi-o 0", "--alpha nan is not a finite number"},
      {"fresnel --eta nan --theta 10", "--eta"},
      {"fresnel --eta 1.5 --theta nan", "--theta"},
      {"validate --sample flat --aperture 0", "--aperture"},
  });
}

TEST(CliOptionRanges, ValuesAtTheLimitsAreAccepted) {
  const GonioRun run =
      run_gonio(kTrace + " --threads 2 --seed 9223372036854775807 --phi-i -360 --json", Captured::Stdout);
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("\"rays\": 100"));
}

}  // namespace
}  // namespace gonio::testing
