// A plot job becomes a PNG, or a status saying gnuplot is missing or failed (with its exit code and
// last output lines); the data files and the script are written in every case.
#include "io/gnuplot.h"

#include "common/scratch_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace gonio::io {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

using gonio::testing::read_file;

class GnuplotTest : public ::testing::Test {
 protected:
  void SetUp() override { directory_ = gonio::testing::fresh_directory("gnuplot"); }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  PlotJob line_plot(const std::string& stem) const {
    return PlotJob{directory_, stem, {{stem + ".dat", "0 1\n1 4\n2 9\n"}},
                   plot_commands(stem), png_terminal(320, 240)};
  }
  static std::string plot_commands(const std::string& stem) {
    return "plot \"" + stem + ".dat\" using 1:2 with lines notitle\n";
  }
  std::filesystem::path directory_;
};

TEST(GnuplotQuoteTest, QuotesEscapeQuotesAndBackslashes) {
  EXPECT_EQ(gnuplot_quote("a \"b\" \\c"), "\"a \\\"b\\\" \\\\c\"");
}

TEST_F(GnuplotTest, AGoodJobIsAPngBesideItsDataAndScript) {
  const PlotStatus status = render(line_plot("curve"));
  ASSERT_TRUE(status.rendered()) << status.message();
  EXPECT_EQ(status.png, directory_ / "curve.png");
  EXPECT_EQ(status.message(), "");
  EXPECT_THAT(read_file(directory_ / "curve.png"), StartsWith("\x89PNG\r\n\x1a\n"));
  EXPECT_EQ(read_file(directory_ / "curve.dat"), "0 1\n1 4\n2 9\n");
  const std::string script = read_file(directory_ / "curve.gp");
  EXPECT_THAT(script, StartsWith(png_terminal(320, 240)));
  EXPECT_THAT(script, HasSubstr("set output \"curve.png\"\nplot \"curve.dat\""));
}

TEST_F(GnuplotTest, AFailingScriptReportsItsExitCodeAndOutput) {
  PlotJob job = line_plot("bad");
  job.commands = "this is not gnuplot\n";
  std::ofstream(directory_ / "bad.png") << "a PNG from an earlier run";
  const PlotStatus status = render(job);
  EXPECT_EQ(status.outcome, PlotOutcome::gnuplot_failed);
  EXPECT_NE(status.exit_code, 0);
  EXPECT_THAT(status.output_tail, HasSubstr("invalid command"));
  EXPECT_THAT(status.message(), HasSubstr("bad.gp"));
  EXPECT_THAT(status.message(), HasSubstr("exit code " + std::to_string(status.exit_code)));
  EXPECT_FALSE(std::filesystem::exists(directory_ / "bad.png"));  // the stale one is gone
  EXPECT_THAT(read_file(directory_ / "gnuplot.log"), HasSubstr("invalid command"));
}

TEST_F(GnuplotTest, AScriptThatWritesNoPngFails) {
  PlotJob job = line_plot("elsewhere");
  job.commands = "set terminal dumb\nset output \"elsewhere.txt\"\n" + job.commands;
  const PlotStatus status = render(job);
  EXPECT_EQ(status.outcome, PlotOutcome::gnuplot_failed);
  EXPECT_THAT(status.message(), HasSubstr("no PNG"));
}

TEST_F(GnuplotTest, AMissingExecutableIsReportedAndTheFilesAreStillWritten) {
  const PlotStatus status = render(line_plot("curve"), (directory_ / "no-such-gnuplot").string());
  EXPECT_EQ(status.outcome, PlotOutcome::gnuplot_missing);
  EXPECT_THAT(status.message(), HasSubstr("gnuplot could not be started"));
  EXPECT_THAT(status.message(), HasSubstr("curve.gp"));
  EXPECT_TRUE(std::filesystem::exists(directory_ / "curve.gp"));
  EXPECT_TRUE(std::filesystem::exists(directory_ / "curve.dat"));
  EXPECT_FALSE(std::filesystem::exists(directory_ / "curve.png"));
}

TEST_F(GnuplotTest, GnuplotMissingFromPathIsOneWarningForAllJobs) {
  const std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  setenv("PATH", (directory_ / "no-bin").c_str(), 1);
  const std::vector<PlotStatus> statuses = render_all({line_plot("a"), line_plot("b"), line_plot("c")});
  setenv("PATH", path.c_str(), 1);
  ASSERT_EQ(statuses.size(), 3u);
  for (const PlotStatus& status : statuses) EXPECT_EQ(status.outcome, PlotOutcome::gnuplot_missing);
  EXPECT_EQ(statuses[2].script, directory_ / "c.gp");
  EXPECT_TRUE(std::filesystem::exists(directory_ / "c.gp"));
  EXPECT_TRUE(rendered_pngs(statuses).empty());
  const std::vector<std::string> warnings = plot_warnings(statuses);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("gnuplot could not be started"));
}

TEST_F(GnuplotTest, RenderAllKeepsJobOrderAndWarnsPerFailure) {
  PlotJob bad = line_plot("bad");
  bad.commands = "plot \"no-such-file.dat\"\n";
  const std::vector<PlotStatus> statuses = render_all({line_plot("first"), bad, line_plot("last")});
  EXPECT_EQ(rendered_pngs(statuses), (std::vector<std::filesystem::path>{directory_ / "first.png",
                                                                         directory_ / "last.png"}));
  const std::vector<std::string> warnings = plot_warnings(statuses);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("bad.gp"));
}

}  // namespace
}  // namespace gonio::io
