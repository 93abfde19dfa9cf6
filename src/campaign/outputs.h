#pragma once
// What a campaign leaves in its output directory, all rebuilt from the plan and the journal (so a
// resumed run writes the same files as an uninterrupted one):
//   results.csv     one row per planned point that is finished or skipped (columns: README.md)
//   run.jsonl       the run record as Bluesky event-model documents, one ["name", {...}] per line
//   plots/          in-plane and hemisphere PNGs, with their .dat data and .gp gnuplot scripts
#include "campaign/campaign.h"
#include "campaign/journal.h"
#include "campaign/plan.h"

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace gonio::campaign {

// The exact columns of results.csv, in order.
const std::vector<std::string>& results_csv_columns();

// results.csv as text: rows in point-index order for every planned point that is skipped or has a
// result; unfinished points have no row. Numbers are written in shortest round-trip form; the
// measured columns are empty when status is not "ok".
std::string results_csv(const Plan& plan, const std::map<std::size_t, PointResult>& results);

// How the run ended, for the run record's stop document.
struct RunOutcome {
  std::string exit_status = "success";  // "success", "abort" or "fail" (Bluesky's words)
  std::string reason;                   // empty on success
  double stop_time_unix_s = 0.0;        // 0: now
};

// The run record as text (JSON lines): start, descriptor, one event per results.csv row, stop.
std::string run_record(const Campaign& campaign, const Plan& plan, const JournalContents& journal,
                       const RunOutcome& outcome);

// Plot files written and warnings (e.g. gnuplot missing: the data and scripts are still written).
struct PlotReport {
  std::vector<std::filesystem::path> pngs;
  std::vector<std::string> warnings;
};

// The in-plane plot (BRDF against signed θr, one curve with error bars per light position of the
// in-plane scans, log y; signed θr < 0 is the specular side) and one hemisphere map per light
// position of the hemisphere scans, into `directory` (created). Runs `gnuplot` as a child process.
PlotReport write_plots(const std::filesystem::path& directory, const Plan& plan, const Campaign& campaign,
                       const std::map<std::size_t, PointResult>& results);

struct OutputReport {
  std::filesystem::path results_csv, run_record;
  PlotReport plots;
};

// results.csv and run.jsonl (atomically) and plots/ in `directory`.
OutputReport write_outputs(const std::filesystem::path& directory, const Campaign& campaign, const Plan& plan,
                           const JournalContents& journal, const RunOutcome& outcome);

}  // namespace gonio::campaign
