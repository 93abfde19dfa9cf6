// Hostile or careless campaign files: absurd angles and names that would leave the output
// directory are errors at their line, not a wrong geometry or a write elsewhere.
#include "campaign/campaign.h"
#include "common/campaign_error.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace gonio::campaign {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kSample = "rays_per_point = 10\n[sample]\nspec = \"flat\"\n";  // lines 1-3

std::string error_of(const std::string& text, const std::string& file = "inputs.toml") {
  return gonio::testing::campaign_parse_error(text, file);
}

TEST(CampaignInputs, AzimuthsBeyondATurnEitherSideAreErrorsWithTheirLine) {
  EXPECT_THAT(error_of(kSample + "[[scan]]\ntype = \"in-plane\"\ntheta_i = 30\nphi_i = 1e308\n"),
              StartsWith("inputs.toml:7: 'phi_i' = 1e+308 is out of range [-360, 720]"));
  EXPECT_THAT(error_of(kSample + "[[scan]]\ntype = \"grid\"\ntheta_i = 30\ntheta_r = 10\nphi_r = [0, -400]\n"),
              StartsWith("inputs.toml:8: 'phi_r' = -400 is out of range [-360, 720]"));
  EXPECT_THAT(
      error_of(kSample + "[[scan]]\ntype = \"list\"\npoints = [{theta_i = 1, theta_r = 2, sample_rotation = 1e9}]\n"),
      StartsWith("inputs.toml:6: 'sample_rotation' = 1000000000 is out of range [-360, 720]"));
  EXPECT_THAT(error_of(kSample + "[[scan]]\ntype = \"in-plane\"\ntheta_i = nan\n"),
              StartsWith("inputs.toml:6: 'theta_i' = nan is out of range [0, 90)"));
  EXPECT_THAT(error_of(kSample + "[[scan]]\ntype = \"in-plane\"\ntheta_i = 30\nphi_i = inf\n"),
              StartsWith("inputs.toml:7: 'phi_i' = inf is out of range"));
  // The edges of the range are allowed.
  EXPECT_EQ(error_of(kSample + "[[scan]]\ntype = \"grid\"\ntheta_i = 30\ntheta_r = 10\nphi_r = [-360, 720]\n"),
            "(no error)");
}

TEST(CampaignInputs, NamesThatCannotBeADirectoryAreErrorsWithTheirLine) {
  for (const char* name : {"../../x", "a/b", "..", ".hidden", "x..y", "", "tab\there", "name with spaces"}) {
    const std::string error = error_of("rays_per_point = 10\nname = \"" + std::string(name) +
                                       "\"\n[sample]\nspec = \"flat\"\n"
                                       "[[scan]]\ntype = \"in-plane\"\ntheta_i = 30\n");
    EXPECT_THAT(error, StartsWith("inputs.toml:2: name '")) << name;
    EXPECT_THAT(error, HasSubstr("cannot be a directory name")) << name;
  }
  EXPECT_THAT(error_of("rays_per_point = 10\nname = \"" + std::string(101, 'a') + "\"\n"),
              HasSubstr("longer than 100"));
  EXPECT_EQ(error_of("name = \"Gold_v2.1-final\"\n" + kSample + "[[scan]]\ntype = \"in-plane\"\ntheta_i = 30\n"),
            "(no error)");
  // The default name, the file's stem, is checked the same way.
  EXPECT_THAT(error_of(kSample + "[[scan]]\ntype = \"in-plane\"\ntheta_i = 30\n", "dir/my campaign.toml"),
              StartsWith("dir/my campaign.toml:1: the campaign's name defaults to the file's stem 'my campaign'"));
}

}  // namespace
}  // namespace gonio::campaign
