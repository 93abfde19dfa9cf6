// A write that fails mid-run (here a file-size limit, as a full disk would) is reported by the
// file that failed: the journal's write first, then the outputs that could not follow it.
#include "common/scratch_files.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>

namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(RunnerWriteFailure, AFailedJournalWriteIsReportedAsTheJournal) {
  const auto dir = gonio::testing::fresh_directory("write-failure");
  const auto campaign = dir / "campaign.toml";
  std::ofstream(campaign) << "name = \"write-failure\"\nrays_per_point = 2000\nseed = 5\n"
                             "[sample]\nspec = \"vgroove:distribution=beckmann,alpha=0.3\"\nmaterial = \"Au\"\n"
                             "[instrument]\ntime_scale = 0\n"
                             "[[scan]]\ntype = \"in-plane\"\ntheta_i = [0, 40]\ntheta_r_max = 80\ntheta_r_step = 10\n";
  const auto out = dir / "out", log = dir / "log.txt";
  // Files may grow to 8 blocks of 512 bytes (sh's ulimit -f): the journal outgrows that after a
  // few points, and run.jsonl is larger than the journal. SIGXFSZ ignored: write() fails (EFBIG).
  const std::string command = fmt::format("ulimit -f 8; trap '' XFSZ; exec {} campaign '{}' --out '{}' > '{}' 2>&1",
                                          GONIO_BINARY, campaign.string(), out.string(), log.string());
  const int status = std::system(("sh -c \"" + command + "\"").c_str());
  const std::string output = gonio::testing::read_file(log);
  EXPECT_EQ(WEXITSTATUS(status), 1) << output;  // a failed run, not a usage error
  EXPECT_THAT(output,
              HasSubstr("reason: " + (out / "journal.jsonl").string() + ": journal write failed: File too large"));
  EXPECT_THAT(output, HasSubstr("then the outputs could not be written either: " + (out / "run.jsonl.tmp").string()));
  EXPECT_FALSE(std::filesystem::exists(out / "run.jsonl.tmp")) << "a failed atomic write leaves no temporary";
  EXPECT_THAT(output, Not(HasSubstr("error: " + (out / "run.jsonl.tmp").string())));
}

}  // namespace
