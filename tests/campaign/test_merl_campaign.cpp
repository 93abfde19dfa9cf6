// The `merl` preset end to end: hemispherical exposures over Modbus (MEASURE_HEMISPHERE) for a θi
// sweep at three wavelengths, journaled, resumable, and exported as a dense MERL .binary that
// agrees with direct detector readings; the wavelength → channel rule and its load errors.
#include "campaign/outputs.h"
#include "campaign/runner.h"
#include "devices/detector/tracer_backend.h"
#include "common/campaign_error.h"
#include "common/embedded_instrument.h"
#include "common/scratch_files.h"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

using namespace gonio;
using namespace gonio::campaign;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

fs::path fresh_directory(const std::string& name) { return gonio::testing::fresh_directory("merl-" + name); }
using gonio::testing::count_lines;
using gonio::testing::read_file;

// An isotropic sample (MERL tables are isotropic): a random Gaussian heightfield of RMS slope 0.3.
constexpr const char* kIsotropicSample = "gaussian:slope=0.3,size=128,correlation=4";

// Gold at 650/550/450 nm (R, G, B), θi = 0, 20, 40, 60, 80: 15 hemispherical points of 18 × 36
// bins (5° × 10°).
fs::path write_merl_campaign(const fs::path& dir, double time_scale, const std::string& sample, std::uint64_t rays,
                             const std::string& wavelengths = "[450, 650, 550]") {
  const fs::path file = dir / "merl.toml";
  std::ofstream(file) << "name = \"merl-test\"\nrays_per_point = " << rays << "\nseed = 11\n"
                      << "[sample]\nspec = \"" << sample << "\"\nmaterial = \"Au\"\nwavelengths_nm = " << wavelengths
                      << "\n"
                      << "[instrument]\ntime_scale = " << time_scale << "\nbeam_divergence_deg = 0.25\n"
                      << "beam_spot_diameter_mm = 2.0\n"
                      << "[[scan]]\ntype = \"merl\"\ntheta_i = { start = 0, stop = 80, step = 20 }\n"
                         "theta_o_bins = 18\nphi_o_bins = 36\nhemisphere_plots = true\n";
  return file;
}

std::string parse_error(const std::string& text, const fs::path& file = "merl-errors.toml") {
  return gonio::testing::campaign_parse_error(text, file);
}

const std::string kHead = "rays_per_point = 100\n[sample]\nspec = \"vcavity\"\nmaterial = \"Au\"\n";

}  // namespace

TEST(MerlChannels, ThreeWavelengthsAreRgbLongestRedOneIsGrey) {
  auto channels = [](const std::string& text) {
    return std::get<MerlScan>(parse_campaign(text, "c.toml").scans.front().definition).channel_wavelengths_nm;
  };
  EXPECT_EQ(channels(kHead + "wavelengths_nm = [450, 650, 550]\n[[scan]]\ntype = \"merl\"\ntheta_i = [0, 40]\n"),
            (std::array<double, 3>{650, 550, 450}));
  EXPECT_EQ(channels(kHead + "[[scan]]\ntype = \"merl\"\ntheta_i = [0, 40]\nwavelength_nm = [700, 400, 500]\n"),
            (std::array<double, 3>{700, 500, 400}));
  EXPECT_EQ(channels(kHead + "wavelengths_nm = [600]\n[[scan]]\ntype = \"merl\"\ntheta_i = [0]\n"),
            (std::array<double, 3>{600, 600, 600}));
  // F = 1 (no material): grey whatever the count, from the first wavelength.
  EXPECT_EQ(channels("rays_per_point = 100\n[sample]\nspec = \"vcavity\"\nwavelengths_nm = [500, 600]\n"
                     "[[scan]]\ntype = \"merl\"\ntheta_i = [0]\n"),
            (std::array<double, 3>{500, 500, 500}));
  const MerlScan defaults = std::get<MerlScan>(
      parse_campaign(kHead + "[[scan]]\ntype = \"merl\"\ntheta_i = [0]\n", "c.toml").scans.front().definition);
  EXPECT_EQ(defaults.theta_o_bins, 45);
  EXPECT_EQ(defaults.phi_o_bins, 90);
}

TEST(MerlChannels, OtherWavelengthCountsAndBadGridsAreLoadErrorsWithTheirLine) {
  std::string e = parse_error(kHead + "wavelengths_nm = [450, 650]\n[[scan]]\ntype = \"merl\"\ntheta_i = [0]\n");
  EXPECT_NE(e.find("merl-errors.toml:5: a merl scan needs 3 wavelengths (R, G, B, the longest red) or 1 (grey), got 2"),
            std::string::npos) << e;
  e = parse_error(kHead + "[[scan]]\ntype = \"merl\"\ntheta_i = [0]\nwavelength_nm = [400, 500, 600, 700]\n");
  EXPECT_NE(e.find("merl-errors.toml:8: a merl scan needs 3 wavelengths"), std::string::npos) << e;
  e = parse_error(kHead + "wavelengths_nm = [450, 450, 650]\n[[scan]]\ntype = \"merl\"\ntheta_i = [0]\n");
  EXPECT_NE(e.find(":5: a merl scan's three wavelengths (R, G, B) must differ"), std::string::npos) << e;
  e = parse_error(kHead + "[[scan]]\ntype = \"merl\"\ntheta_i = [0]\ntheta_o_bins = 90\nphi_o_bins = 180\n");
  EXPECT_NE(e.find(":8: theta_o_bins x phi_o_bins = 90 x 180 = 16200 cells, more than the instrument's tally block"),
            std::string::npos) << e;
  e = parse_error(kHead + "[[scan]]\ntype = \"merl\"\ntheta_i = [0]\nphi_o_bins = 0\n");
  EXPECT_NE(e.find(":8: 'phi_o_bins' = 0 is out of range [1, 360]"), std::string::npos) << e;
  e = parse_error(kHead + "[[scan]]\ntype = \"merl\"\ntheta_i = [0]\nphi_i = [0, 90]\n");
  EXPECT_NE(e.find(":8: 'phi_i' of a merl scan must be 0"), std::string::npos) << e;
  e = parse_error(kHead + "[[scan]]\ntype = \"merl\"\ntheta_i = [0, 20, 0]\n");
  EXPECT_NE(e.find(":7: 'theta_i' of a merl scan lists a value twice"), std::string::npos) << e;
  e = parse_error(kHead + "[[scan]]\ntype = \"merl\"\ntheta_i = [0]\n[[scan]]\ntype = \"merl\"\ntheta_i = [10]\n");
  EXPECT_NE(e.find("a campaign has at most one merl scan"), std::string::npos) << e;
}

// The whole path: Modbus hemispherical exposures → journal → merl.binary, read back by the
// reference reader's index formula (MerlTable::read + lookup).
TEST(MerlCampaign, DenseTableAgreesWithDirectReadings) {
  const fs::path dir = fresh_directory("dense");
  const Campaign campaign = load_campaign(write_merl_campaign(dir, 0, kIsotropicSample, 40000));
  RunOptions options = gonio::testing::tracer_run_options();
  options.output_directory = dir / "out";
  const auto started = std::chrono::steady_clock::now();
  const RunSummary summary = run_campaign(campaign, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  ASSERT_EQ(summary.exit_status, "success") << summary.reason;
  EXPECT_EQ(summary.measured, 15u);
  EXPECT_EQ(summary.failed, 0u);
  std::cout << "merl campaign: 15 hemispherical points in " << seconds << " s, " << summary.merl_measured_cells
            << " of " << merl::kCellCount << " cells measured\n";

  // Dense: every cell whose interpolation finds a tally (all of them: the tallies have no empty
  // bins and the θ edges are clamped) holds a value.
  ASSERT_EQ(summary.merl_binary, dir / "out" / "merl.binary");
  const merl::MerlTable table = merl::MerlTable::read(summary.merl_binary);
  EXPECT_EQ(table.measured_count(), summary.merl_measured_cells);
  EXPECT_GE(double(table.measured_count()) / double(merl::kCellCount), 0.99);

  // Direct readings (a 5° detector, 100k rays, the same sample) at θi = 40° (a tally node) and a
  // few outgoing directions, at 650 nm (red) and 450 nm (blue): the table holds the 5° × 10° bin
  // average, interpolated between bin centres, at the MERL cell centre (≤ 1° away): agreement
  // within 4 combined standard uncertainties plus 15 % for binning and interpolation.
  devices::InstrumentConfig config;
  config.sample_spec = kIsotropicSample;
  config.material = "Au";
  devices::TracerBackend direct(config);
  const Plan plan = plan_campaign(campaign);
  const JournalContents journal = load_journal(dir / "out" / "journal.jsonl");
  // The journaled uncertainty of the θi = 40° tally bin that holds (θo, φo).
  auto bin_stderr = [&](double wavelength, double theta_o, double phi_o) {
    for (const auto& [index, result] : journal.results)
      if (plan.points[index].geometry.theta_i_deg == 40.0 && plan.points[index].geometry.wavelength_nm == wavelength)
        return result.extra["hemisphere"]["brdf_stderr"][std::size_t(theta_o / 5.0) * 36 + std::size_t(phi_o / 10.0)]
            .get<double>();
    ADD_FAILURE() << "no tally at 40° and " << wavelength << " nm";
    return 0.0;
  };
  struct Direction {
    double theta_o_deg, phi_o_deg;
  };
  for (const Direction d : {Direction{40, 180}, Direction{25, 150}, Direction{30, 90}}) {
    const auto rgb = table.lookup(radians_from_degrees(40.0), 0.0, radians_from_degrees(d.theta_o_deg),
                                  radians_from_degrees(d.phi_o_deg));
    for (auto [channel, wavelength] : {std::pair{0, 650.0}, std::pair{2, 450.0}}) {
      const auto reading = direct.measure({40.0, 0.0, d.theta_o_deg, d.phi_o_deg, 0.0, wavelength, 5.0, 100000, 3});
      const double table_stderr = bin_stderr(wavelength, d.theta_o_deg, d.phi_o_deg);
      const double tolerance = 4.0 * std::hypot(reading.brdf_stderr, table_stderr) + 0.15 * reading.brdf;
      EXPECT_GT(reading.brdf, 0.01);
      EXPECT_NEAR(rgb[std::size_t(channel)], reading.brdf, tolerance)
          << "θo " << d.theta_o_deg << "° φo " << d.phi_o_deg << "° at " << wavelength << " nm";
      std::cout << "  θi 40 θo " << d.theta_o_deg << " φo " << d.phi_o_deg << " " << wavelength << " nm: table "
                << rgb[std::size_t(channel)] << " direct " << reading.brdf << " ± " << reading.brdf_stderr << "\n";
    }
  }
  // Gold reflects more red than blue.
  const auto specular = table.lookup(radians_from_degrees(40.0), 0.0, radians_from_degrees(40.0), kPi);
  EXPECT_GT(specular[0], 1.2 * specular[2]);

  // results.csv: one ok row per light position, brdf = ρ/π with ρ the hemispherical reflectance.
  const std::string csv = read_file(dir / "out" / "results.csv");
  EXPECT_EQ(count_lines(dir / "out" / "results.csv"), 16u);
  EXPECT_EQ(csv.find("failed:"), std::string::npos);
  for (const auto& [index, result] : journal.results) {
    ASSERT_EQ(result.status, "ok");
    const double reflectance = result.extra["hemisphere"]["reflectance"].get<double>();
    EXPECT_NEAR(result.measured.brdf, reflectance / kPi, 1e-6 * reflectance);
    EXPECT_GT(reflectance, 0.3);
    EXPECT_LT(reflectance, 1.0);
    EXPECT_NEAR(result.measured.solid_angle_sr, 2 * kPi, 1e-5);
    EXPECT_EQ(result.extra["hemisphere"]["brdf"].size(), 648u);
  }
  // The beam profile reaches the run record, and a hemisphere map per light position is plotted.
  const std::string record = read_file(dir / "out" / "run.jsonl");
  EXPECT_NE(record.find("\"beam_divergence_deg\":0.25"), std::string::npos);
  EXPECT_NE(record.find("\"beam_spot_diameter_mm\":2.0"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "out" / "plots" / "merl_hemisphere_ti40_pi0_rot0_650nm.dat"));
  EXPECT_TRUE(fs::exists(dir / "out" / "plots" / "merl_hemisphere_ti40_pi0_rot0_650nm.gp"));

  // The export is the journal's: rebuilt from it, the same table.
  const auto rebuilt = merl_table_from_results(campaign, plan, journal.results);
  ASSERT_TRUE(rebuilt);
  for (std::size_t cell = 0; cell < merl::kCellCount; cell += 997)
    ASSERT_EQ(rebuilt->stored(1, cell), table.stored(1, cell));
}

// SIGKILL in the middle of a merl scan, then --resume: the same merl.binary and results.csv as
// an uninterrupted run with the same seed.
TEST(MerlCampaign, KilledMerlScanResumesToTheSameTable) {
  const fs::path dir = fresh_directory("resume");
  const fs::path file = write_merl_campaign(dir, 40, "vcavity:distribution=beckmann,alpha=0.3", 5000,
                                            "[550]");  // grey, 5 points; motors at 40×
  const Campaign campaign = load_campaign(file);
  RunOptions whole = gonio::testing::tracer_run_options();
  whole.output_directory = dir / "whole";
  ASSERT_EQ(run_campaign(campaign, whole).exit_status, "success");

  const fs::path killed = dir / "killed";
  const pid_t child = fork();
  if (child == 0) {
    execl(GONIO_BINARY, GONIO_BINARY, "campaign", file.c_str(), "--out", killed.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < deadline &&
         (!fs::exists(killed / "journal.jsonl") ||
          count_lines(killed / "journal.jsonl") < 4))  // header, reference, 2 points
    std::this_thread::sleep_for(2ms);
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the campaign finished before it could be killed";
  EXPECT_FALSE(fs::exists(killed / "merl.binary"));

  RunOptions resume = gonio::testing::tracer_run_options();
  resume.output_directory = killed;
  resume.resume = true;
  const RunSummary resumed = run_campaign(campaign, resume);
  ASSERT_EQ(resumed.exit_status, "success") << resumed.reason;
  EXPECT_GE(resumed.already_done, 2u);
  EXPECT_GT(resumed.measured, 0u);
  EXPECT_EQ(resumed.already_done + resumed.measured, 5u);
  EXPECT_EQ(read_file(killed / "results.csv"), read_file(dir / "whole" / "results.csv"));
  EXPECT_TRUE(read_file(killed / "merl.binary") == read_file(dir / "whole" / "merl.binary"));
}
