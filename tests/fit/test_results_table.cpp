// Reading results.csv for a fit: the real columns, skipped and failed rows counted, and clear
// errors naming file:line and the column for missing columns, empty files, rows without ok
// status, NaN or non-numeric values and angles out of range.
#include "fit/measurement_table.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

using namespace gonio;
using ::testing::HasSubstr;

namespace {

const char* kHeader =
    "theta_i,phi_i,theta_r,phi_r,sample_rotation,wavelength_nm,brdf,brdf_stderr,cosine_corrected_brdf,"
    "single_bounce_brdf,multiple_bounce_brdf,solid_angle_sr,rays,status\n";

std::filesystem::path write_csv(const std::string& name, const std::string& text) {
  const auto directory = std::filesystem::temp_directory_path() / "gonio-test-fit-table";
  std::filesystem::create_directories(directory);
  const auto file = directory / name;
  std::ofstream(file) << text;
  return file;
}

std::string error_of(const std::filesystem::path& file, const std::string& quantity = "brdf") {
  try {
    fit::read_results_csv(file, quantity);
  } catch (const std::exception& error) {
    return error.what();
  }
  return "(no error)";
}

}  // namespace

TEST(ResultsTable, ReadsOkRowsAndCountsTheOthers) {
  const auto file = write_csv("good.csv", std::string(kHeader) +
                                              "30,0,20,180,0,550,2,0.1,1.8793852415718,1.5,0.5,0.001,1000,ok\n"
                                              "30,0,40,0,90,550,0.5,0.05,0.38302222155949,0.5,0,0.001,1000,ok\n"
                                              "60,0,58,0,0,550,,,,,,,0,skipped:detector blocks the beam\n"
                                              "0,0,0,0,0,550,,,,,,,5000,\"failed:hemispherical, not over Modbus\"\n");
  const fit::MeasurementTable table = fit::read_results_csv(file);
  ASSERT_EQ(table.points.size(), 2u);
  EXPECT_EQ(table.skipped_rows, 1u);
  EXPECT_EQ(table.failed_rows, 1u);
  EXPECT_EQ(table.points[0].value, 2.0);
  EXPECT_EQ(table.points[0].standard_error, 0.1);
  EXPECT_EQ(table.points[0].line, 2u);
  EXPECT_NEAR(table.points[0].wo.x, -std::sin(20 * M_PI / 180), 1e-15);  // φr = 180: −x
  // Sample rotation ψ = 90°: the detector at φr = 0 sits at φ = −90° in the sample frame.
  EXPECT_NEAR(table.points[1].wo.y, -std::sin(40 * M_PI / 180), 1e-15);
  // Single-bounce σ by counting statistics: σ(brdf) √(1.5/2).
  const auto single = fit::read_results_csv(file, "single_bounce_brdf");
  EXPECT_NEAR(single.points[0].standard_error, 0.1 * std::sqrt(0.75), 1e-15);
  EXPECT_EQ(single.points[0].value, 1.5);
}

TEST(ResultsTable, MissingColumnsAreNamed) {
  const auto file =
      write_csv("missing.csv", "theta_i,phi_i,theta_r,phi_r,wavelength_nm,brdf,status\n30,0,20,180,550,2,ok\n");
  const std::string error = error_of(file);
  EXPECT_THAT(error, HasSubstr("missing.csv:1"));
  EXPECT_THAT(error, HasSubstr("sample_rotation"));
  EXPECT_THAT(error, HasSubstr("brdf_stderr"));
  EXPECT_THAT(error_of(file, "single_bounce_brdf"), HasSubstr("single_bounce_brdf"));
}

TEST(ResultsTable, EmptyFilesAndFilesWithoutOkRowsAreErrors) {
  EXPECT_THAT(error_of(write_csv("empty.csv", "")), HasSubstr("empty.csv:1: empty file"));
  EXPECT_THAT(error_of(write_csv("header.csv", kHeader)), HasSubstr("header.csv:1: no data rows"));
  EXPECT_THAT(error_of(write_csv("skipped.csv", std::string(kHeader) + "60,0,58,0,0,550,,,,,,,0,skipped:guard\n")),
              HasSubstr("no row with status ok (1 skipped, 0 failed)"));
  EXPECT_THAT(error_of("/nonexistent/results.csv"), HasSubstr("cannot open"));
}

TEST(ResultsTable, NanAndNonNumericValuesNameLineAndColumn) {
  const std::string good = "30,0,20,180,0,550,2,0.1,1.9,1.5,0.5,0.001,1000,ok\n";
  EXPECT_THAT(
      error_of(write_csv("nan.csv", std::string(kHeader) + good + "30,0,30,180,0,550,nan,0.1,1,1,0,0.001,1000,ok\n")),
      HasSubstr("nan.csv:3: column brdf: nan is not finite"));
  EXPECT_THAT(error_of(write_csv("text.csv", std::string(kHeader) + "30,0,abc,180,0,550,2,0.1,1,1,0,0.001,1000,ok\n")),
              HasSubstr("text.csv:2: column theta_r: 'abc' is not a number"));
  EXPECT_THAT(error_of(write_csv("blank.csv", std::string(kHeader) + "30,0,20,180,0,550,,0.1,1,1,0,0.001,1000,ok\n")),
              HasSubstr("blank.csv:2: column brdf: '' is not a number"));
  EXPECT_THAT(error_of(write_csv("short.csv", std::string(kHeader) + "30,0,20\n")), HasSubstr("short.csv:2: 3 fields"));
  EXPECT_THAT(
      error_of(write_csv("negative.csv", std::string(kHeader) + "30,0,20,180,0,550,-1,0.1,1,1,0,0.001,1000,ok\n")),
      HasSubstr("negative.csv:2: column brdf: negative value -1"));
}

TEST(ResultsTable, AnglesOutOfRangeAreErrors) {
  EXPECT_THAT(
      error_of(write_csv("theta_i.csv", std::string(kHeader) + "90,0,20,180,0,550,2,0.1,1,1,0,0.001,1000,ok\n")),
      HasSubstr("theta_i.csv:2: column theta_i: 90 deg is outside [0, 90)"));
  EXPECT_THAT(
      error_of(write_csv("theta_r.csv", std::string(kHeader) + "30,0,95,180,0,550,2,0.1,1,1,0,0.001,1000,ok\n")),
      HasSubstr("column theta_r: 95 deg is outside [0, 90]"));
  EXPECT_THAT(error_of(write_csv("phi.csv", std::string(kHeader) + "30,-5,20,180,0,550,2,0.1,1,1,0,0.001,1000,ok\n")),
              HasSubstr("column phi_i: -5 deg is outside [0, 360]"));
}

TEST(ResultsTable, UnknownQuantityIsRejected) {
  EXPECT_THROW(fit::read_results_csv(write_csv("q.csv", kHeader), "rays"), std::invalid_argument);
}
