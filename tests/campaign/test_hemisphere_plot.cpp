// The polar hemisphere plot: every measured cell is a polygon in (φ, θ), zero readings go to the
// "nothing detected" data in their own colour, unmeasured cells to neither, and the light and
// specular markers sit at x = θ cos φ, y = θ sin φ.
#include "campaign/hemisphere_plot.h"

#include "common/scratch_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace gonio::campaign {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// θ = 0 (the normal), 30 and 60; φ = 0, 90, 180, 270. At θ = 60: φ 90 nothing detected, φ 270 not measured.
HemisphereMap small_map() {
  const double nan = std::nan("");
  HemisphereMap map;
  map.theta_deg = {0, 30, 60};
  map.phi_deg = {0, 90, 180, 270};
  map.brdf_per_sr = {0.5, 0.5, 0.5, 0.5,  //
                     0.2, 0.3, 2.0, 0.3,  //
                     0.01, 0.0, 0.4, nan};
  map.theta_half_step_deg = 15;
  map.phi_half_step_deg = 45;
  return map;
}

std::size_t cells_in(const std::string& data) {
  std::size_t cells = 0;
  for (std::size_t at = data.find("# cell "); at != std::string::npos; at = data.find("# cell ", at + 1)) ++cells;
  return cells;
}

class HemispherePlotTest : public ::testing::Test {
 protected:
  void SetUp() override { directory_ = gonio::testing::fresh_directory("hemisphere-plot"); }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  io::PlotJob job(const HemisphereMap& map) const {
    return hemisphere_plot(directory_, "map", "Hemisphere BRDF", map, HemisphereMarker{30, 60});
  }
  static const std::string& data(const io::PlotJob& job, const std::string& name) {
    for (const io::PlotDataFile& file : job.data)
      if (file.name == name) return file.text;
    throw std::runtime_error("no data file " + name);
  }
  std::filesystem::path directory_;
};

TEST_F(HemispherePlotTest, ZeroReadingsAreNothingDetectedAndUnmeasuredCellsAreLeftOut) {
  const io::PlotJob plot = job(small_map());
  const std::string& measured = data(plot, "map.dat");
  const std::string& nothing = data(plot, "map_nothing_detected.dat");
  EXPECT_THAT(nothing, HasSubstr("# cell 60 90 0\n"));
  EXPECT_THAT(measured, Not(HasSubstr("# cell 60 90 ")));
  EXPECT_THAT(measured, HasSubstr("# cell 30 180 2\n"));
  EXPECT_THAT(measured, HasSubstr("# cell 60 0 0.01\n"));
  EXPECT_THAT(measured + nothing, Not(HasSubstr("# cell 60 270 ")));  // not measured: blank
  EXPECT_EQ(cells_in(measured), 10u);
  EXPECT_EQ(cells_in(nothing), 1u);
  EXPECT_THAT(plot.commands, HasSubstr("\"map_nothing_detected.dat\" using 1:2 with filledcurves closed fc rgb \"" +
                                       std::string(kNothingDetectedColour) + "\" title \"nothing detected"));
  EXPECT_THAT(plot.commands, HasSubstr("\"map.dat\" using 1:2:3 with filledcurves closed fc palette z"));
  EXPECT_THAT(plot.commands, HasSubstr("set logscale cb\n"));
  EXPECT_THAT(plot.commands, HasSubstr("set polar\n"));
}

TEST_F(HemispherePlotTest, ACellIsAnAnnularSectorAndTheNormalCellsMeetAtTheCentre) {
  const std::string& measured = data(job(small_map()), "map.dat");
  // θ = 30, φ = 90 ± 45 in 2° chords: inner arc at θ 15 from φ 45, outer arc at θ 45 back to φ 45.
  const std::size_t cell = measured.find("# cell 30 90 0.3\n");
  ASSERT_NE(cell, std::string::npos);
  const std::string polygon = measured.substr(cell, measured.find("\n\n", cell) - cell);
  EXPECT_THAT(polygon, HasSubstr("\n45 15 0.3\n"));
  EXPECT_THAT(polygon, HasSubstr("\n135 15 0.3\n135 45 0.3\n"));
  EXPECT_TRUE(polygon.size() >= 4 && polygon.substr(polygon.size() - 10) == "\n45 45 0.3");
  EXPECT_THAT(measured, HasSubstr("# cell 0 0 0.5\n-45 0 0.5\n"));  // the normal's cells start at θ = 0
}

TEST_F(HemispherePlotTest, LightAndSpecularMarkersSitAtThetaCosPhiThetaSinPhi) {
  const io::PlotJob plot = job(small_map());
  // Light at θ 30, φ 60: (15, 25.98); specular at φ 240: (−15, −25.98).
  EXPECT_THAT(plot.commands, HasSubstr("set label 1 \"\" at 15,25.9808 point pointtype 6"));
  EXPECT_THAT(plot.commands, HasSubstr("set label 2 \"\" at -15,-25.9808 point pointtype 2"));
  EXPECT_THAT(plot.commands, HasSubstr("title \"light (θ_i = 30°, φ_i = 60°)\""));
  EXPECT_THAT(plot.commands, HasSubstr("title \"specular (θ_r = 30°, φ_r = 240°)\""));
}

TEST_F(HemispherePlotTest, WithoutZeroReadingsThereIsNoNothingDetectedEntry) {
  HemisphereMap map = small_map();
  map.brdf_per_sr[9] = 0.02;
  EXPECT_THAT(job(map).commands, Not(HasSubstr("nothing detected")));
}

TEST_F(HemispherePlotTest, GnuplotDrawsIt) {
  const io::PlotStatus status = io::render(job(small_map()));
  EXPECT_TRUE(status.rendered()) << status.message();
  EXPECT_GT(std::filesystem::file_size(directory_ / "map.png"), 10000u);
}

}  // namespace
}  // namespace gonio::campaign
