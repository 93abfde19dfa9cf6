// The cap on a plan's points: a scan (or all scans together) over kMaxPlanPoints is an error at
// the [[scan]] line naming the product, found by counting before anything is allocated.
#include "campaign/plan.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

namespace gonio::campaign {
namespace {

using ::testing::HasSubstr;

// Line 1 rays, line 2-3 the sample, line 4 the first [[scan]].
Campaign campaign_with(const std::string& scans) {
  return parse_campaign("rays_per_point = 1\n[sample]\nspec = \"flat\"\n" + scans, "limits.toml");
}

std::string plan_error(const Campaign& campaign) {
  try {
    (void)plan_campaign(campaign);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(PlanLimits, AGridJustOverTheLimitIsAnErrorNamingTheProduct) {
  // 1001 × 1001 = 1002001 points: just over the million.
  const std::string error = plan_error(campaign_with(
      "[[scan]]\nname = \"x\"\ntype = \"grid\"\ntheta_i = {start = 0, stop = 80, step = 0.08}\n"
      "theta_r = {start = 0, stop = 80, step = 0.08}\n"));
  EXPECT_THAT(error, HasSubstr("limits.toml:4: scan 'x' has 1001 theta_i × 1001 theta_r = 1002001 points"));
  EXPECT_THAT(error, HasSubstr("over the limit of 1000000 points"));
}

TEST(PlanLimits, AnAbsurdGridFailsBeforeAllocating) {
  // 89001 × 89001 = 7.9e9 points: counted, never expanded.
  const std::string error = plan_error(campaign_with(
      "[[scan]]\nname = \"x\"\ntype = \"grid\"\ntheta_i = {start = 0, stop = 89, step = 0.001}\n"
      "theta_r = {start = 0, stop = 89, step = 0.001}\n"));
  EXPECT_THAT(error, HasSubstr("limits.toml:4: scan 'x' has 89001 theta_i × 89001 theta_r = 7921178001 points"));
}

TEST(PlanLimits, ATinyInPlaneStepFailsBeforeAllocating) {
  const std::string error =
      plan_error(campaign_with("[[scan]]\nname = \"fine\"\ntype = \"in-plane\"\ntheta_i = 30\ntheta_r_step = 1e-6\n"));
  EXPECT_THAT(error, HasSubstr("limits.toml:4: scan 'fine' has 1 light position × up to 17000000"));
  EXPECT_THAT(error, HasSubstr("detector positions (theta_r_step 1e-06) = 17000000"));
  EXPECT_THAT(error, HasSubstr("points, over the limit of 1000000 points"));
  // A step so small that k·step would overflow an int is counted too.
  EXPECT_THAT(plan_error(campaign_with("[[scan]]\ntype = \"in-plane\"\ntheta_i = 30\ntheta_r_step = 1e-300\n")),
              HasSubstr("over the limit"));
}

TEST(PlanLimits, AFineHemisphereIsCountedPerLightPosition) {
  // 3 × (1 + 850 × 3600) points.
  const std::string error = plan_error(campaign_with(
      "[[scan]]\ntype = \"hemisphere\"\ntheta_i = [10, 20, 30]\ntheta_r_step = 0.1\n"));
  EXPECT_THAT(error, HasSubstr("3 light positions × 3060001 detector positions (1 + 850 theta_r × 3600 phi_r)"));
}

TEST(PlanLimits, ScansTogetherOverTheLimitAreAnError) {
  // Each 501 × 1001 = 501501 points is allowed; both together are not.
  const std::string scan =
      "[[scan]]\ntype = \"grid\"\ntheta_i = {start = 0, stop = 50, step = 0.1}\n"
      "theta_r = {start = 0, stop = 80, step = 0.08}\n";
  EXPECT_THAT(plan_error(campaign_with(scan + scan)),
              HasSubstr("limits.toml:4: the scans have 501501 + 501501 = 1003002 points together, over the limit"));
}

TEST(PlanLimits, CountsAgreeWithThePlan) {
  const Campaign campaign = campaign_with(
      "[[scan]]\ntype = \"in-plane\"\ntheta_i = [0, 12, 33]\ntheta_r_step = 5\n"
      "[[scan]]\ntype = \"hemisphere\"\ntheta_i = 10\nphi_i = [0, 90]\ntheta_r_step = 7\nphi_r_step = 11\n"
      "[[scan]]\ntype = \"grid\"\ntheta_i = [10, 20]\ntheta_r = [30, 40, 50]\n");
  const Plan plan = plan_campaign(campaign);
  for (std::size_t s = 0; s < campaign.scans.size(); ++s) {
    const auto planned =
        std::count_if(plan.points.begin(), plan.points.end(), [&](const PlannedPoint& p) { return p.scan == s; });
    EXPECT_EQ(count_scan_points(campaign.scans[s]).points, double(planned)) << campaign.scans[s].name;
  }
}

}  // namespace
}  // namespace gonio::campaign
