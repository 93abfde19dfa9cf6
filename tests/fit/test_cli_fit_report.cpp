// gonio fit and gonio report end to end on a small real campaign run (tests/campaign/small.toml:
// a gold V-cavity ensemble, every scan type, a skipped point and failed hemispherical points):
// the --json shape, bad input as exit status 2 with the file:line, and a report.md with every
// section and only image links that exist.
#include "common/run_gonio.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <unistd.h>

using gonio::testing::Captured;
using gonio::testing::run_gonio;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

const fs::path& run_directory() {
  static const fs::path directory = [] {
    const fs::path dir = fs::temp_directory_path() / ("gonio-test-fit-report-run-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const auto run = run_gonio(std::string("campaign ") + GONIO_SOURCE_DIR + "/tests/campaign/small.toml --out " +
                               dir.string());
    EXPECT_EQ(run.exit_code, 0) << run.output;
    return dir;
  }();
  return directory;
}

std::string read(const fs::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

TEST(CliFit, JsonHasTheModelsBestFirst) {
  const auto run = run_gonio("fit " + (run_directory() / "results.csv").string() +
                                 " --models lambert,cook-torrance,ward-aniso --material Au --json",
                             Captured::Stdout);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto json = nlohmann::json::parse(run.output);
  ASSERT_EQ(json.size(), 1u);
  const auto& models = json.at("models");
  ASSERT_EQ(models.size(), 8u);  // lambert, 6 cook-torrance variants, ward-aniso (the grid scan is out of plane)
  double previous = 0;
  for (const auto& model : models) {
    for (const char* key : {"name", "parameters", "parameter_stderr", "rms_error", "max_error", "reduced_chi2",
                            "albedo", "reciprocal"})
      EXPECT_TRUE(model.contains(key)) << key;
    EXPECT_TRUE(model["parameters"].is_object());
    EXPECT_EQ(model["parameters"].size(), model["parameter_stderr"].size());
    EXPECT_GE(model["reduced_chi2"].get<double>(), previous);
    previous = model["reduced_chi2"].get<double>();
  }
  // A V-cavity's lobe is explained better by every lobe model than by a constant.
  EXPECT_EQ(models.back()["name"], "lambert");
  EXPECT_EQ(models[1]["parameters"]["eta"], models[2]["parameters"]["eta"]);  // held at gold's index
  EXPECT_TRUE(models[1]["parameter_stderr"]["eta"].is_null());
}

TEST(CliFit, WritesTablesAndPlots) {
  const fs::path out = fs::temp_directory_path() / ("gonio-test-fit-out-" + std::to_string(::getpid()));
  fs::remove_all(out);
  const auto run =
      run_gonio("fit " + (run_directory() / "results.csv").string() + " --models lambert,ward --out " + out.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  // The table ranks the models as fit.json does, best first.
  const auto models = nlohmann::json::parse(read(out / "fit.json"))["models"];
  ASSERT_EQ(models.size(), 2u);
  EXPECT_LE(models[0]["reduced_chi2"].get<double>(), models[1]["reduced_chi2"].get<double>());
  EXPECT_THAT(read(out / "fit.md"), HasSubstr("| 1 | " + models[0]["name"].get<std::string>() + " |"));
  EXPECT_THAT(read(out / "fit.md"), HasSubstr("| 2 | " + models[1]["name"].get<std::string>() + " |"));
  EXPECT_TRUE(fs::exists(out / "plots" / "fit_residuals_550nm_rank_1.png"));
  EXPECT_TRUE(fs::exists(out / "plots" / "fit_in_plane_550nm_theta_i_45_phi_i_0_rot_0.png"));
}

TEST(CliFit, BadInputIsAUsageErrorNamingTheProblem) {
  const fs::path bad = fs::temp_directory_path() / ("gonio-test-fit-bad-" + std::to_string(::getpid()) + ".csv");
  std::ofstream(bad) << read(run_directory() / "results.csv")
                     << "30,0,20,180,0,550,nan,0.1,1,1,0,0.1,0,0.001,1000,ok\n";
  auto run = run_gonio("fit " + bad.string());
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.output, HasSubstr("column brdf: nan is not finite"));
  run = run_gonio("fit /nonexistent/results.csv");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.output, HasSubstr("cannot open"));
  run = run_gonio("fit " + (run_directory() / "results.csv").string() + " --models nope");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.output, HasSubstr("unknown model 'nope'"));
  run = run_gonio("fit " + (run_directory() / "results.csv").string() + " --models lambert --fix alpha=0.3");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.output, HasSubstr("no selected model has a parameter 'alpha'"));
  run = run_gonio("fit " + (run_directory() / "results.csv").string() + " --fix kd");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.output, HasSubstr("expected name=value"));
}

TEST(CliReport, HasEverySectionAndOnlyExistingImages) {
  const fs::path report = run_directory() / "report" / "report.md";
  fs::remove_all(report.parent_path());
  // The small run's sample is a V-groove grating, which `gonio validate` does not take: its
  // section must say so with the exit status, not vanish. Convergence on the cheapest case.
  const auto run = run_gonio("report " + run_directory().string() +
                             " --models lambert,cook-torrance,ward --validation-rays 20000 --convergence-case "
                             "flat-conductor --convergence-budgets 1000,4000");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const std::string text = read(report);
  for (const char* section :
       {"# Validation report — campaign `small`", "## Sample and instrument", "vcavity:distribution=beckmann,alpha=0.3",
        "## Reference standard", "lambertian reference standard", "## What was measured", "skipped:detector blocks",
        "## Model fits", "### All bounces (`brdf`)", "### Single bounce (`single_bounce_brdf`)",
        "### How far each model is once multiple bounces are included", "## Campaign plots",
        "## Validation against Cook-Torrance G and Fresnel", "## Convergence", "Ngan"})
    EXPECT_THAT(text, HasSubstr(section));
  // Each child section either embeds the command's Markdown or says why it is unavailable.
  const std::size_t validation = text.find("## Validation against"), convergence = text.find("## Convergence");
  const std::string validation_section = text.substr(validation, convergence - validation);
  EXPECT_THAT(validation_section, HasSubstr("exit status"));
  EXPECT_TRUE(validation_section.find("**Unavailable:**") != std::string::npos ||
              validation_section.find("validation/") != std::string::npos)
      << validation_section;
  const std::regex image(R"(!\[[^\]]*\]\(([^)]+)\))");
  int images = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), image); it != std::sregex_iterator(); ++it) {
    EXPECT_TRUE(fs::exists(report.parent_path() / (*it)[1].str())) << (*it)[1].str();
    ++images;
  }
  EXPECT_GE(images, 4);  // fit curves and residuals, and the campaign's in-plane and hemisphere plots
  EXPECT_THAT(text, HasSubstr("../plots/in_plane.png"));
}

TEST(CliReport, MissingRunDirectoryIsAUsageError) {
  const auto run = run_gonio("report /nonexistent/run");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.output, HasSubstr("run.jsonl: cannot open"));
}
