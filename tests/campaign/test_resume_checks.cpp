// --resume against a journal that does not fit: another campaign file is refused naming both
// files and the journal.
#include "common/scratch_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>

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

}  // namespace
