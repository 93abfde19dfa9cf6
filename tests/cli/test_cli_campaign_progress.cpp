// Progress of `gonio campaign` in a log (stderr not a terminal, as in CI): a line every 10 s and
// one for the last point, not one line per point.
#include "common/run_gonio.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

TEST(CampaignProgress, ALogGetsPeriodicLinesNotOnePerPoint) {
  const auto out = std::filesystem::temp_directory_path() / ("gonio_progress_" + std::to_string(getpid()));
  const auto run =
      gonio::testing::run_gonio("campaign " GONIO_SOURCE_DIR "/tests/campaign/small.toml --out " + out.string(),
                                gonio::testing::Captured::Stderr);
  std::filesystem::remove_all(out);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  std::vector<std::string> progress;
  std::istringstream lines(run.output);
  for (std::string line; std::getline(lines, line);)
    if (line.find(" points, ") != std::string::npos) progress.push_back(line);
  ASSERT_FALSE(progress.empty()) << run.output;
  EXPECT_LE(progress.size(), 4u) << run.output;  // 48 points in a few seconds: the first, the last
  EXPECT_EQ(progress.back().rfind("48/48 points, ", 0), 0u) << progress.back();
  EXPECT_NE(progress.back().find("points/s"), std::string::npos) << progress.back();
  EXPECT_NE(progress.back().find("light at ("), std::string::npos) << progress.back();
}
