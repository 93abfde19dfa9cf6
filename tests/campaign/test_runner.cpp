// The campaign runner end to end: the embedded instrument over real Modbus TCP, SIGKILL then
// --resume, and the remote mode against `gonio serve`.
#include "campaign/journal.h"
#include "campaign/runner.h"
#include "common/embedded_instrument.h"
#include "common/scratch_files.h"

#include <gtest/gtest.h>

#include <csignal>
#include <fcntl.h>
#include <algorithm>
#include <chrono>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

using namespace gonio::campaign;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

fs::path fresh_directory(const std::string& name) { return gonio::testing::fresh_directory("runner-" + name); }
using gonio::testing::count_lines;
using gonio::testing::read_file;

// A gold V-groove campaign of in-plane points; `time_scale` sets how long the motors take.
fs::path write_campaign(const fs::path& dir, double time_scale) {
  const fs::path file = dir / "campaign.toml";
  std::ofstream(file) << "name = \"runner-test\"\nrays_per_point = 20000\nseed = 5\noutput_directory = \"unused\"\n"
                         "[sample]\nspec = \"vgroove:distribution=beckmann,alpha=0.3\"\nmaterial = \"Au\"\n"
                         "wavelengths_nm = [550]\n"
                         "[instrument]\ndetector_aperture_deg = 3.0\ntime_scale = "
                      << time_scale
                      << "\nguard_angle_deg = 5.0\n"
                         "[[scan]]\ntype = \"in-plane\"\ntheta_i = [0, 40]\ntheta_r_max = 80\ntheta_r_step = 10\n";
  return file;
}

int run_gonio(const std::vector<std::string>& arguments) {
  std::string command = GONIO_BINARY;
  for (const auto& argument : arguments) command += " '" + argument + "'";
  command += " > /dev/null 2>&1";
  return WEXITSTATUS(std::system(command.c_str()));
}


// `gonio serve` as a child process with its log in `log`; returns its pid and port.
std::pair<pid_t, std::string> start_server(const fs::path& profile, const fs::path& log) {
  const pid_t server = fork();
  if (server == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    execl(GONIO_BINARY, GONIO_BINARY, "serve", "--config", profile.c_str(), "--port", "0", "--time-scale", "0",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < deadline) {
    std::smatch port;
    const std::string text = read_file(log);
    if (std::regex_search(text, port, std::regex(R"(listening on 127\.0\.0\.1:(\d+))"))) return {server, port[1].str()};
    std::this_thread::sleep_for(20ms);
  }
  return {server, ""};
}

// The default instrument profile with the campaigns' sample.
fs::path write_profile(const fs::path& dir) {
  std::string profile = read_file(fs::path(GONIO_SOURCE_DIR) / "configs" / "instrument.toml");
  profile = std::regex_replace(profile, std::regex(R"(sample_spec\s*=\s*"[^"]*")"),
                               "sample_spec = \"vgroove:distribution=beckmann,alpha=0.3\"");
  std::ofstream(dir / "instrument.toml") << profile;
  return dir / "instrument.toml";
}

// Starts `gonio campaign FILE --out OUT [extra...]` and returns its pid once `lines` points are journaled.
pid_t start_campaign_and_wait(const fs::path& file, const fs::path& out, std::size_t lines,
                              const std::vector<std::string>& extra = {}) {
  const pid_t child = fork();
  if (child == 0) {
    std::vector<const char*> argv{GONIO_BINARY, "campaign", file.c_str(), "--out", out.c_str()};
    for (const auto& argument : extra) argv.push_back(argument.c_str());
    argv.push_back(nullptr);
    execv(GONIO_BINARY, const_cast<char* const*>(argv.data()));
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < deadline &&
         (!fs::exists(out / "journal.jsonl") || count_lines(out / "journal.jsonl") < lines))
    std::this_thread::sleep_for(5ms);
  return child;
}

}  // namespace

TEST(CampaignRunner, SmallCampaignEndToEndOverModbus) {
  const fs::path dir = fresh_directory("e2e");
  const Campaign campaign = load_campaign(write_campaign(dir, 0));
  RunOptions options = gonio::testing::tracer_run_options();
  options.output_directory = dir / "out";
  const RunSummary summary = run_campaign(campaign, options);
  EXPECT_EQ(summary.exit_status, "success") << summary.reason;
  EXPECT_EQ(summary.failed, 0u);
  // Signed θr −80 … 80 by 10 for two θi, minus the detector positions on the source.
  const Plan plan = plan_campaign(campaign);
  EXPECT_EQ(summary.measured, plan.measured_count());
  EXPECT_GT(summary.skipped, 0u);
  const std::string csv = read_file(dir / "out" / "results.csv");
  EXPECT_EQ(count_lines(dir / "out" / "results.csv"), plan.points.size() + 1);
  // The specular direction of θi = 40° on gold V-grooves carries a clear signal.
  EXPECT_NE(csv.find(",ok"), std::string::npos);
  EXPECT_NE(csv.find("skipped:"), std::string::npos);
  const std::string record = read_file(dir / "out" / "run.jsonl");
  EXPECT_EQ(record.rfind("[\"start\"", 0), 0u);
  EXPECT_NE(record.find("lambertian reference standard"), std::string::npos);
  EXPECT_NE(record.find("[\"stop\""), std::string::npos);
  // A second run into the same directory refuses to overwrite the journal.
  EXPECT_THROW(run_campaign(campaign, options), std::runtime_error);
}

// The runner has no detector of its own: without a backend for its embedded instruments it refuses
// before the journal is created.
TEST(CampaignRunner, RefusesToRunWithoutAnEmbeddedBackend) {
  const fs::path dir = fresh_directory("no-backend");
  const Campaign campaign = load_campaign(write_campaign(dir, 0));
  RunOptions options;
  options.output_directory = dir / "out";
  EXPECT_THROW(run_campaign(campaign, options), std::logic_error);
  EXPECT_FALSE(fs::exists(dir / "out" / "journal.jsonl"));
}

// SIGKILL at an arbitrary moment, then --resume: the same results as an uninterrupted run.
TEST(CampaignRunner, KilledCampaignResumesToTheSameResults) {
  const fs::path dir = fresh_directory("resume");
  const fs::path file = write_campaign(dir, 20);  // motors at 20× real time: the run takes seconds
  ASSERT_EQ(run_gonio({"campaign", file.string(), "--out", (dir / "whole").string()}), 0);

  const fs::path killed = dir / "killed";
  const pid_t child = start_campaign_and_wait(file, killed, 6);  // a few points journaled, then no warning
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the campaign finished before it could be killed";
  EXPECT_FALSE(fs::exists(killed / "results.csv"));

  ASSERT_EQ(run_gonio({"campaign", file.string(), "--out", killed.string(), "--resume"}), 0);
  EXPECT_EQ(read_file(killed / "results.csv"), read_file(dir / "whole" / "results.csv"));
}

TEST(CampaignRunner, RemoteModeDrivesGonioServe) {
  const fs::path dir = fresh_directory("remote");
  const fs::path file = write_campaign(dir, 0);
  // The served instrument carries the same sample as the campaign.
  const fs::path log = dir / "serve.log";
  const auto [server, port] = start_server(write_profile(dir), log);
  ASSERT_FALSE(port.empty()) << read_file(log);
  const int status = run_gonio({"campaign", file.string(), "--out", (dir / "remote").string(), "--connect",
                                "127.0.0.1:" + port});
  kill(server, SIGTERM);
  waitpid(server, nullptr, 0);
  ASSERT_EQ(status, 0) << read_file(log);
  ASSERT_EQ(run_gonio({"campaign", file.string(), "--out", (dir / "local").string()}), 0);
  // Same sample, same seeds: the remote instrument measures what the embedded one does.
  EXPECT_EQ(read_file(dir / "remote" / "results.csv"), read_file(dir / "local" / "results.csv"));
}

TEST(CampaignRunner, SampleErrorsNameTheCampaignFileAndLine) {
  const fs::path dir = fresh_directory("errors");
  const fs::path file = dir / "bad.toml";
  std::ofstream(file) << "rays_per_point = 100\noutput_directory = \"x\"\n[sample]\nspec = \"vgroove:angel=30\"\n"
                         "[[scan]]\ntype = \"in-plane\"\ntheta_i = [0]\n";
  const Campaign campaign = load_campaign(file);
  try {
    validate_campaign_against_instrument(campaign, plan_campaign(campaign));
    FAIL() << "a bad SPEC key was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string() + ":4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("angel"), std::string::npos) << e.what();
  }
}

// SIGINT finishes the current point and stops cleanly; --resume completes the same results.
TEST(CampaignRunner, SigintStopsCleanlyAndResumeCompletes) {
  const fs::path dir = fresh_directory("sigint");
  const fs::path file = write_campaign(dir, 20);
  const fs::path out = dir / "out";
  const pid_t child = start_campaign_and_wait(file, out, 4);
  kill(child, SIGINT);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);  // aborted on request
  EXPECT_NE(read_file(out / "run.jsonl").find("\"abort\""), std::string::npos);
  const std::size_t journaled = count_lines(out / "journal.jsonl");
  ASSERT_EQ(run_gonio({"campaign", file.string(), "--out", out.string(), "--resume"}), 0);
  EXPECT_GT(count_lines(out / "journal.jsonl"), journaled);
  ASSERT_EQ(run_gonio({"campaign", file.string(), "--out", (dir / "whole").string()}), 0);
  EXPECT_EQ(read_file(out / "results.csv"), read_file(dir / "whole" / "results.csv"));
}

// The instrument dies mid-campaign: the runner retries, then fails with a clear message and an
// intact journal; with the instrument back, --resume completes.
TEST(CampaignRunner, LostInstrumentFailsCleanlyAndResumes) {
  const fs::path dir = fresh_directory("lost");
  const fs::path file = write_campaign(dir, 20);
  const fs::path profile = write_profile(dir);
  const auto [server, port] = start_server(profile, dir / "serve.log");
  ASSERT_FALSE(port.empty());
  const fs::path out = dir / "out";
  // Motion at 20× real time on the served instrument too.
  const pid_t campaign_process = start_campaign_and_wait(file, out, 5, {"--connect", "127.0.0.1:" + port});
  kill(server, SIGKILL);
  waitpid(server, nullptr, 0);
  int status = 0;
  waitpid(campaign_process, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string record = read_file(out / "run.jsonl");
  EXPECT_NE(record.find("\"fail\""), std::string::npos);
  EXPECT_NE(record.find("lost the instrument"), std::string::npos) << record.substr(record.size() - 400);
  const std::size_t journaled = count_lines(out / "journal.jsonl");
  EXPECT_GE(journaled, 5u);

  const auto [second_server, second_port] = start_server(profile, dir / "serve2.log");
  ASSERT_FALSE(second_port.empty());
  const int resumed = run_gonio({"campaign", file.string(), "--out", out.string(), "--resume", "--connect",
                                 "127.0.0.1:" + second_port});
  kill(second_server, SIGTERM);
  waitpid(second_server, nullptr, 0);
  ASSERT_EQ(resumed, 0);
  EXPECT_GT(count_lines(out / "journal.jsonl"), journaled);
  EXPECT_EQ(read_file(out / "results.csv").find("failed:"), std::string::npos);
}

// The journal's group commit (journal.h): a SIGKILL at any moment loses no written point and
// repeats none, and a power loss, which can cost the points after the last fsync, costs nothing
// but their time: resumed, they are measured again with the same seeds. Killed at moments drawn
// at random (printed, so a failure can be replayed), then a tail cut off as a power loss would;
// every resume must end in the bytes of the uninterrupted run.
TEST(CampaignRunner, KillsAtRandomMomentsAndALostTailResumeToTheSameBytes) {
  const fs::path dir = fresh_directory("random-kills");
  const fs::path file = write_campaign(dir, 0);
  ASSERT_EQ(run_gonio({"campaign", file.string(), "--out", (dir / "whole").string()}), 0);
  const auto points_of = [](const fs::path& journal) {
    JournalContents contents = load_journal(journal);
    std::string text;
    for (auto& [index, result] : contents.results) {
      result.time_unix_s = 0.0;
      text += to_json(result).dump() + "\n";
    }
    return text;
  };

  const fs::path out = dir / "killed";
  std::random_device seed_source;
  std::mt19937 random(seed_source());
  bool started = false;
  std::string kills;  // the moments drawn, for the failure message
  for (int kill_number = 0; kill_number < 3; ++kill_number) {
    const int delay_ms = std::uniform_int_distribution<int>(50, 600)(random);
    std::vector<const char*> argv{GONIO_BINARY, "campaign", file.c_str(), "--out", out.c_str()};
    if (started) argv.push_back("--resume");
    argv.push_back(nullptr);
    const pid_t child = fork();
    if (child == 0) {
      execv(GONIO_BINARY, const_cast<char* const*>(argv.data()));
      _exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    kill(child, SIGKILL);
    waitpid(child, nullptr, 0);
    started = started || fs::exists(out / "journal.jsonl");
    kills += " " + std::to_string(delay_ms) + " ms";
  }
  ASSERT_TRUE(started) << "no run lived long enough to create its journal";
  // A power loss: the points written after the last fsync are gone (their lines, whole).
  const std::string journal = read_file(out / "journal.jsonl");
  std::size_t keep = journal.size();
  for (int line = 0; line < 3 && keep > 0; ++line) {
    const std::size_t previous = journal.rfind('\n', keep - 2);
    if (previous == std::string::npos) break;  // keep the header
    keep = previous + 1;
  }
  fs::resize_file(out / "journal.jsonl", keep);

  ASSERT_EQ(run_gonio({"campaign", file.string(), "--out", out.string(), "--resume"}), 0);
  EXPECT_EQ(read_file(out / "results.csv"), read_file(dir / "whole" / "results.csv")) << "killed after" << kills;
  EXPECT_EQ(points_of(out / "journal.jsonl"), points_of(dir / "whole" / "journal.jsonl")) << "killed after" << kills;
}
