// Point planning: grid order, the presets' documented points, the guard's verdicts, seeds, and
// the dry-run estimate.
#include "campaign/plan.h"

#include "core/conventions.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace gonio::campaign {
namespace {

Campaign campaign_with(const std::string& scans, const std::string& extra = "") {
  return parse_campaign("rays_per_point = 100\nseed = 3\n" + extra +
                            "[sample]\nspec = \"flat\"\nmaterial = \"none\"\nwavelengths_nm = [550]\n" + scans,
                        "plan.toml");
}

std::vector<std::array<double, 6>> geometries(const Plan& plan) {
  std::vector<std::array<double, 6>> out;
  for (const PlannedPoint& p : plan.points) {
    const Geometry& g = p.geometry;
    out.push_back({g.theta_i_deg, g.phi_i_deg, g.theta_r_deg, g.phi_r_deg, g.sample_rotation_deg, g.wavelength_nm});
  }
  return out;
}

TEST(Plan, GridFirstAxisIsSlowestInTheOrderTheKeysAppear) {
  // theta_r written first: it is the slowest axis, although theta_i comes first alphabetically.
  const Plan plan = plan_campaign(campaign_with(
      "[[scan]]\ntype = \"grid\"\ntheta_r = [10, 20]\nphi_r = [180, 200]\ntheta_i = [30, 40, 50]\n"));
  const std::vector<std::array<double, 6>> expected{
      {30, 0, 10, 180, 0, 550}, {40, 0, 10, 180, 0, 550}, {50, 0, 10, 180, 0, 550},
      {30, 0, 10, 200, 0, 550}, {40, 0, 10, 200, 0, 550}, {50, 0, 10, 200, 0, 550},
      {30, 0, 20, 180, 0, 550}, {40, 0, 20, 180, 0, 550}, {50, 0, 20, 180, 0, 550},
      {30, 0, 20, 200, 0, 550}, {40, 0, 20, 200, 0, 550}, {50, 0, 20, 200, 0, 550}};
  EXPECT_EQ(geometries(plan), expected);
  for (std::size_t i = 0; i < plan.points.size(); ++i) EXPECT_EQ(plan.points[i].index, i);
}

TEST(Plan, GridDefaultWavelengthsAreTheSlowestAxis) {
  const Plan plan = plan_campaign(parse_campaign(
      "rays_per_point = 1\n[sample]\nspec = \"flat\"\nwavelengths_nm = [450, 650]\n"
      "[[scan]]\ntype = \"grid\"\ntheta_i = [0, 10]\ntheta_r = 40\n",
      "w.toml"));
  const std::vector<std::array<double, 6>> expected{
      {0, 0, 40, 180, 0, 450}, {10, 0, 40, 180, 0, 450}, {0, 0, 40, 180, 0, 650}, {10, 0, 40, 180, 0, 650}};
  EXPECT_EQ(geometries(plan), expected);
  EXPECT_EQ(plan.light_positions.size(), 4u);
}

TEST(Plan, ListKeepsItsOrderAndWrapsAngles) {
  const Plan plan =
      plan_campaign(campaign_with("[[scan]]\ntype = \"list\"\npoints = [{theta_i = 20, phi_i = -90, theta_r = 40, "
                                  "phi_r = 450, sample_rotation = 370},"
                                  " {theta_i = 10, theta_r = 0, wavelength_nm = 633}]\n"));
  const std::vector<std::array<double, 6>> expected{{20, 270, 40, 90, 10, 550}, {10, 0, 0, 180, 0, 633}};
  EXPECT_EQ(geometries(plan), expected);
}

TEST(Plan, InPlaneSweepsThroughTheNormalAndIncludesTheSpecular) {
  const Plan plan = plan_campaign(
      campaign_with("[[scan]]\ntype = \"in-plane\"\ntheta_i = [0, 32]\ntheta_r_max = 60\ntheta_r_step = 20\n"));
  // θi = 0: signed −60, −40, −20, 0, 20, 40, 60; θi = 32: the same plus the specular −32.
  const std::vector<std::array<double, 6>> expected{
      {0, 0, 60, 180, 0, 550},  {0, 0, 40, 180, 0, 550},  {0, 0, 20, 180, 0, 550},  {0, 0, 0, 180, 0, 550},
      {0, 0, 20, 0, 0, 550},    {0, 0, 40, 0, 0, 550},    {0, 0, 60, 0, 0, 550},    {32, 0, 60, 180, 0, 550},
      {32, 0, 40, 180, 0, 550}, {32, 0, 32, 180, 0, 550}, {32, 0, 20, 180, 0, 550}, {32, 0, 0, 180, 0, 550},
      {32, 0, 20, 0, 0, 550},   {32, 0, 40, 0, 0, 550},   {32, 0, 60, 0, 0, 550}};
  EXPECT_EQ(geometries(plan), expected);
  // θi = 0, θr = 0 is the retro direction: skipped with a reason, still listed.
  ASSERT_TRUE(plan.points[3].skip_reason);
  EXPECT_THAT(*plan.points[3].skip_reason, ::testing::HasSubstr("separation 0 deg < guard 5 deg"));
  EXPECT_EQ(plan.skipped_count(), 1u);
  // Light positions: one per θi, each serving its 7 or 8 detector positions.
  ASSERT_EQ(plan.light_positions.size(), 2u);
  EXPECT_EQ(plan.light_positions[0].points.size(), 7u);
  EXPECT_EQ(plan.light_positions[1].points.size(), 8u);
  EXPECT_EQ(plan.light_positions[1].theta_i_deg, 32);
  EXPECT_NE(plan.light_positions[0].seed, plan.light_positions[1].seed);
}

TEST(Plan, InPlaneSpecularFollowsTheLightAzimuth) {
  const Plan plan = plan_campaign(campaign_with(
      "[[scan]]\ntype = \"in-plane\"\ntheta_i = 30\nphi_i = 270\ntheta_r_max = 30\ntheta_r_step = 30\n"));
  const std::vector<std::array<double, 6>> expected{
      {30, 270, 30, 90, 0, 550}, {30, 270, 0, 90, 0, 550}, {30, 270, 30, 270, 0, 550}};
  EXPECT_EQ(geometries(plan), expected);
  EXPECT_FALSE(plan.points[0].skip_reason);  // specular
  EXPECT_TRUE(plan.points[2].skip_reason);   // retro: the detector would block the beam
}

TEST(Plan, HemisphereCoversTheGridOnceAtTheNormal) {
  const Plan plan = plan_campaign(campaign_with(
      "[[scan]]\ntype = \"hemisphere\"\ntheta_i = 45\ntheta_r_step = 30\nphi_r_step = 90\ntheta_r_max = 60\n"));
  // 1 normal + 2 rings × 4 azimuths.
  ASSERT_EQ(plan.points.size(), 9u);
  EXPECT_EQ(plan.points[0].geometry.theta_r_deg, 0);
  std::set<std::pair<double, double>> directions;
  for (std::size_t i = 1; i < 9; ++i)
    directions.insert({plan.points[i].geometry.theta_r_deg, plan.points[i].geometry.phi_r_deg});
  const std::set<std::pair<double, double>> expected{{30, 0}, {30, 90}, {30, 180}, {30, 270},
                                                     {60, 0}, {60, 90}, {60, 180}, {60, 270}};
  EXPECT_EQ(directions, expected);
  // The detector at (60, 0) is 15° from the light at (45, 0): allowed; none is within 5°.
  EXPECT_EQ(plan.skipped_count(), 0u);
  EXPECT_EQ(plan.light_positions.size(), 1u);
}

TEST(Plan, RetroIsAsCloseAsTheGuardAllowsPlusTheMargin) {
  const Plan plan = plan_campaign(campaign_with("[[scan]]\ntype = \"retro\"\ntheta_i = [2, 30]\nmargin = 1\n",
                                                "[instrument]\nguard_angle_deg = 4\n"));
  ASSERT_EQ(plan.points.size(), 2u);
  for (const PlannedPoint& p : plan.points) {
    EXPECT_FALSE(p.skip_reason);
    EXPECT_NEAR(light_detector_separation_deg(p.geometry), 5.0, 1e-9);
  }
  // θi = 30: towards the normal in the plane of incidence; θi = 2: past the normal.
  EXPECT_EQ(plan.points[1].geometry.theta_r_deg, 25.0);
  EXPECT_EQ(plan.points[1].geometry.phi_r_deg, 0.0);
  EXPECT_EQ(plan.points[0].geometry.theta_r_deg, 3.0);
  EXPECT_EQ(plan.points[0].geometry.phi_r_deg, 180.0);
}

TEST(Plan, MerlIsOneHemisphericalPointPerLightPosition) {
  const Plan plan = plan_campaign(
      campaign_with("[[scan]]\ntype = \"merl\"\ntheta_i = {start = 0, stop = 80, step = 20}\n"));
  ASSERT_EQ(plan.points.size(), 5u);
  for (const PlannedPoint& p : plan.points) {
    EXPECT_TRUE(p.hemispherical);
    EXPECT_FALSE(p.skip_reason);  // the detector is not an arm here: no separation check
  }
  EXPECT_EQ(plan.points[4].geometry.theta_i_deg, 80);
}

TEST(Plan, GuardPredicate) {
  Geometry g{30, 0, 30, 180, 0, 550};
  EXPECT_FALSE(guard_violation(g, 5));
  g = {30, 0, 27, 0, 0, 550};
  const auto blocked = guard_violation(g, 5);
  ASSERT_TRUE(blocked);
  EXPECT_THAT(*blocked, ::testing::HasSubstr("separation 3 deg < guard 5 deg"));
  g = {30, 0, 25, 0, 0, 550};
  EXPECT_FALSE(guard_violation(g, 5));  // exactly at the guard is allowed (separation ≥ guard)
  g = {30, 10, 30, 12, 0, 550};         // out of plane: separation sin(30°)·2° ≈ 1°
  EXPECT_TRUE(guard_violation(g, 5));
  g = {90, 0, 10, 0, 0, 550};
  EXPECT_THAT(guard_violation(g, 5).value_or(""), ::testing::HasSubstr("light at or below the horizon"));
  g = {10, 0, 95, 0, 0, 550};
  EXPECT_THAT(guard_violation(g, 5).value_or(""), ::testing::HasSubstr("detector at or below the horizon"));
  EXPECT_FALSE(guard_violation(g, 5, /*hemispherical=*/true));
  // Separation near 0 is accurate (atan2, not acos): 1e-4 degrees apart.
  g = {30, 0, 30 + 1e-4, 0, 0, 550};
  EXPECT_NEAR(light_detector_separation_deg(g), 1e-4, 1e-10);
}

TEST(Plan, SkippedPointsCarryTheirReasons) {
  const Plan plan =
      plan_campaign(campaign_with("[[scan]]\ntype = \"list\"\npoints = [{theta_i = 40, theta_r = 40, phi_r = 0}, "
                                  "{theta_i = 40, theta_r = 38, phi_r = 0},"
                                  " {theta_i = 40, theta_r = 40}]\n"));
  EXPECT_EQ(plan.skipped_count(), 2u);
  EXPECT_EQ(plan.measured_count(), 1u);
  const auto reasons = plan.skip_reasons();
  ASSERT_EQ(reasons.size(), 2u);
  EXPECT_EQ(reasons.begin()->second, 1u);
}

TEST(Plan, SeedsAreCounterBasedAndDistinct) {
  const Plan plan = plan_campaign(campaign_with("[[scan]]\ntype = \"hemisphere\"\ntheta_i = 45\ntheta_r_step = 5\n"));
  std::set<std::uint32_t> seeds;
  for (const PlannedPoint& p : plan.points) {
    EXPECT_EQ(p.seed, point_seed(3, p.index));
    seeds.insert(p.seed);
  }
  EXPECT_EQ(seeds.size(), plan.points.size());
  EXPECT_NE(point_seed(3, 0), point_seed(4, 0));
  EXPECT_NE(point_seed(3, 0), light_position_seed(3, 0));
  // Deterministic: planning twice gives the same points and seeds.
  const Plan again = plan_campaign(campaign_with("[[scan]]\ntype = \"hemisphere\"\ntheta_i = 45\ntheta_r_step = 5\n"));
  ASSERT_EQ(again.points.size(), plan.points.size());
  for (std::size_t i = 0; i < plan.points.size(); ++i) EXPECT_EQ(again.points[i].seed, plan.points[i].seed);
}

TEST(Plan, DurationEstimateFollowsDistancesSpeedsAndRays) {
  Campaign c = campaign_with(
      "[[scan]]\ntype = \"list\"\npoints = [{theta_i = 30, theta_r = 40, phi_r = 350}, {theta_i = 30, theta_r = 30},"
      " {theta_i = 30, theta_r = 31, phi_r = 0}]\n",
      "[instrument]\ntime_scale = 2\n");
  const Plan plan = plan_campaign(c);
  ASSERT_EQ(plan.skipped_count(), 1u);  // the third point is 1° from the light
  // Constant 10 deg/s on every axis.
  const MoveTime move = [](MotionAxis, double distance) { return distance / 10.0; };
  const DurationEstimate estimate = estimate_duration(plan, c.instrument, move, 1000.0);
  // From home to the first point the slowest axis is θr 0 → 40 (4 s; φr 0 → 350 goes the short
  // way, 10°); then φr 350 → 180 (170°, 17 s): 21 s at time scale 1, 10.5 s at 2.
  EXPECT_DOUBLE_EQ(estimate.motion_s, 10.5);
  // Both points share one light position: the instrument traces it once (100 rays at 1000/s).
  EXPECT_DOUBLE_EQ(estimate.exposure_s, 100 / 1000.0);
  EXPECT_EQ(estimate.moves, 2u);
  c.instrument.time_scale = 0;
  EXPECT_EQ(estimate_duration(plan, c.instrument, move, 1000.0).motion_s, 0.0);
}

}  // namespace
}  // namespace gonio::campaign
