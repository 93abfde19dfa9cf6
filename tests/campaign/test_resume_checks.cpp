// --resume against a journal that does not fit: another campaign file is refused naming both
// files and the journal; a journal with a line missing in its middle is continued (the point is
// measured again) with a warning naming the journal and the point.
#include "common/scratch_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path write_campaign(const fs::path& file, int seed) {
  std::ofstream(file) << "name = \"resume-checks\"\nrays_per_point = 500\nseed = " << seed
                      << "\n[sample]\nspec = \"vgroove:distribution=beckmann,alpha=0.3\"\nmaterial = \"Au\"\n"
                         "[instrument]\ntime_scale = 0\n"
                         "[[scan]]\ntype = \"in-plane\"\ntheta_i = [0, 40]\ntheta_r_max = 80\ntheta_r_step = 20\n";
  return file;
}

struct CampaignRun {
  int exit_code;
  std::string output;
};

CampaignRun campaign(const fs::path& file, const fs::path& out, bool resume) {
  const fs::path log = out.parent_path() / "log.txt";
  const std::string command = std::string(GONIO_BINARY) + " campaign '" + file.string() + "' --out '" + out.string() +
                              "'" + (resume ? " --resume" : "") + " > '" + log.string() + "' 2>&1";
  const int status = std::system(command.c_str());
  return {WEXITSTATUS(status), gonio::testing::read_file(log)};
}

TEST(ResumeChecks, AnotherCampaignFileIsRefusedNamingBothFilesAndTheJournal) {
  const fs::path dir = gonio::testing::fresh_directory("resume-other");
  const fs::path first = write_campaign(dir / "first.toml", 1), out = dir / "out";
  ASSERT_EQ(campaign(first, out, false).exit_code, 0);
  const fs::path second = write_campaign(dir / "second.toml", 2);
  const CampaignRun resumed = campaign(second, out, true);
  EXPECT_EQ(resumed.exit_code, 2) << resumed.output;
  EXPECT_THAT(resumed.output, HasSubstr((out / "journal.jsonl").string() + ": the campaign file given, " +
                                        second.string() + " (sha256 "));
  EXPECT_THAT(resumed.output, HasSubstr("is not the one this journal was written for, " + first.string()));
}

TEST(ResumeChecks, AGapInTheJournalIsMeasuredAgainWithAWarning) {
  const fs::path dir = gonio::testing::fresh_directory("resume-gap");
  const fs::path file = write_campaign(dir / "campaign.toml", 1), out = dir / "out";
  ASSERT_EQ(campaign(file, out, false).exit_code, 0);
  // Line 1 is the header, line 2 the reference measurement: delete the third point's line.
  const fs::path journal = out / "journal.jsonl";
  std::istringstream lines(gonio::testing::read_file(journal));
  std::string kept, line, deleted;
  for (int number = 1; std::getline(lines, line); ++number) (number == 5 ? deleted : kept) += line + "\n";
  std::ofstream(journal, std::ios::trunc) << kept;
  std::smatch index;
  ASSERT_TRUE(std::regex_search(deleted, index, std::regex(R"("index":(\d+))"))) << deleted;

  const CampaignRun resumed = campaign(file, out, true);
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_THAT(resumed.output, HasSubstr("warning: " + journal.string() + ": the journal has a gap: 1 point before its "
                                        "last recorded one is missing (point index " + index[1].str() + ";"));
  EXPECT_THAT(resumed.output, HasSubstr("1 measured now"));
  // Resuming again: nothing missing, no warning.
  EXPECT_THAT(campaign(file, out, true).output, ::testing::Not(HasSubstr("the journal has a gap")));
}

}  // namespace
