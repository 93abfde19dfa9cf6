// The known-answer fit end to end: the shipped vcavity-validation campaign (Heitz's V-cavity ensemble,
// Beckmann α = 0.3, F = 1, 1° detector) run on the embedded instrument over Modbus, its
// results.csv read back, and Cook-Torrance (Beckmann, whose G is the V-cavity G) fitted to the
// single-bounce column: α must come back within its reported uncertainty, ks at 1.
// The far tails of the lobe hold detectors that saw no ray; read as 0 ± 0 they would pull the fit
// to a narrower lobe (α = 0.2915 ± 0.0011, 8σ off). The detection limit (measurement_table.h)
// is what makes the answer right, and the second half of the test shows it.
#include "common/run_gonio.h"
#include "common/scratch_files.h"
#include "fit/fit.h"
#include "fit/measurement_table.h"
#include "models/registry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace gonio;

TEST(CampaignKnownAnswer, CookTorranceRecoversAlphaFromTheVCavityValidationCampaign) {
  const auto dir = gonio::testing::fresh_directory("campaign-known-answer");
  const auto run = gonio::testing::run_gonio(std::string("campaign ") + GONIO_SOURCE_DIR +
                                             "/configs/campaigns/vcavity-validation.toml --out " + dir.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const fit::MeasurementTable table = fit::read_results_csv(dir / "results.csv", "single_bounce_brdf");
  std::size_t zero_readings = 0;
  for (const auto& point : table.points) {
    EXPECT_GT(point.detection_limit, 0.0) << "line " << point.line;
    zero_readings += point.value == 0.0 ? 1 : 0;
  }
  ASSERT_GT(zero_readings, 10u);  // the situation this test is about

  const auto model = models::make_model("cook-torrance", {{"distribution", "beckmann"}, {"fresnel", "exact"}});
  fit::FitOptions options;
  options.material = "none";
  options.fixed = {{"kd", 0.0}};
  const fit::ModelFit fit = fit::fit_model(*model, table, options);
  const double alpha = fit.value("alpha"), sigma = fit.standard_error("alpha");
  std::cout << table.points.size() << " points (" << zero_readings << " with no hit): alpha = " << alpha << " ± "
            << sigma << ", ks = " << fit.value("ks") << ", chi2_red " << fit.reduced_chi2 << "\n";
  ASSERT_TRUE(std::isfinite(sigma));
  EXPECT_LT(sigma, 0.005);
  EXPECT_LT(std::abs(alpha - 0.3), 3 * sigma);
  EXPECT_GT(fit.value("ks"), 0.98);  // F = 1 and D G/(4 cos cos) is the whole single-bounce BRDF
  EXPECT_LT(fit.reduced_chi2, 2.0);

  // The same data with the empty detectors taken at 0 ± 0: the fit is biased.
  fit::MeasurementTable without_limit = table;
  for (auto& point : without_limit.points) point.detection_limit = 0.0;
  const fit::ModelFit biased = fit::fit_model(*model, without_limit, options);
  std::cout << "without the detection limit: alpha = " << biased.value("alpha") << " ± "
            << biased.standard_error("alpha") << "\n";
  EXPECT_GT(std::abs(biased.value("alpha") - 0.3), 3 * biased.standard_error("alpha"));

  // gonio report states the same known answer.
  const auto report = gonio::testing::run_gonio(
      "report " + dir.string() +
      " --no-validation --no-convergence --models 'cook-torrance(distribution=beckmann, fresnel=exact)'");
  ASSERT_EQ(report.exit_code, 0) << report.output;
  const std::string markdown = gonio::testing::read_file(dir / "report" / "report.md");
  EXPECT_NE(markdown.find("### Known answer: α from the single-bounce data"), std::string::npos);
  const auto row = markdown.find("| 550 | cook-torrance(distribution=beckmann, fresnel=exact) |");
  ASSERT_NE(row, std::string::npos) << markdown;
  const std::string line = markdown.substr(row, markdown.find('\n', row) - row);
  EXPECT_NE(line.find("| yes |"), std::string::npos) << line;
}
