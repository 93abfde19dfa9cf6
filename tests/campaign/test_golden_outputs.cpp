// The bytes a campaign produces, pinned: tests/campaign/small.toml (every scan type, a merl scan
// among them) run on the embedded instrument gives exactly these results.csv, journal records
// (their wall-clock times aside) and merl.binary. A change to the physics, the protocol or the
// export that alters one number fails here; one that only makes a run faster does not.
#include "campaign/checksum.h"
#include "campaign/journal.h"
#include "campaign/runner.h"
#include "common/embedded_instrument.h"
#include "common/scratch_files.h"

#include <gtest/gtest.h>

using namespace gonio::campaign;
namespace fs = std::filesystem;

namespace {

// The journal's measured content: every record with its wall-clock times zeroed, in file order.
std::string journal_without_times(const fs::path& file) {
  JournalContents contents = load_journal(file);
  std::string text;
  for (auto& [index, result] : contents.results) {
    result.time_unix_s = 0.0;
    text += to_json(result).dump() + "\n";
  }
  for (nlohmann::json reference : contents.references) {
    reference.erase("time_unix_s");
    reference.erase("instrument");  // names the gonio version
    text += reference.dump() + "\n";
  }
  return text;
}

}  // namespace

TEST(GoldenOutputs, SmallCampaignGivesThePinnedBytes) {
  const fs::path dir = gonio::testing::fresh_directory("golden-outputs");
  const Campaign campaign = load_campaign(fs::path(GONIO_SOURCE_DIR) / "tests" / "campaign" / "small.toml");
  RunOptions options = gonio::testing::tracer_run_options();
  options.output_directory = dir;
  const RunSummary summary = run_campaign(campaign, options);
  ASSERT_EQ(summary.exit_status, "success") << summary.reason;

  EXPECT_EQ(sha256_hex(gonio::testing::read_file(dir / "results.csv")),
            "f6d704f822725e1971b32308a0858a610dd8946baa9e04f25ca1db17971be5f5");
  EXPECT_EQ(sha256_hex(journal_without_times(dir / "journal.jsonl")),
            "ad694558ad7a96d3887874e5f99026829440a4db19102b25daa32c33c924e7df");
  EXPECT_EQ(sha256_hex(gonio::testing::read_file(dir / "merl.binary")),
            "35d3e81d5ca885b5949fc8944c917493fb2808180d85886ffe025dd25394143d");
}
