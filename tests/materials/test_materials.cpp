// Complex-index tables: coverage, interpolation, lookup, and the errors a user sees.
#include "materials/material.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace gonio::materials {
namespace {

// A scratch directory of table files for one test, removed afterwards.
class ScratchDirectory {
 public:
  explicit ScratchDirectory(const std::string& name)
      : path_(std::filesystem::temp_directory_path() / ("gonio-materials-" + name + "-" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path_);
  }
  ~ScratchDirectory() { std::filesystem::remove_all(path_); }
  std::string write(const std::string& file, const std::string& text) const {
    const auto file_path = path_ / file;
    std::ofstream(file_path) << text;
    return file_path.string();
  }
  std::string path() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

// Sets GONIO_MATERIALS_DIR for the lifetime of the object.
struct MaterialsDirectoryOverride {
  explicit MaterialsDirectoryOverride(const std::string& directory) {
    ::setenv("GONIO_MATERIALS_DIR", directory.c_str(), 1);
  }
  ~MaterialsDirectoryOverride() { ::unsetenv("GONIO_MATERIALS_DIR"); }
};

const char* kValidTable =
    "# source: a test table\n"
    "wavelength_nm,n,k\n"
    "400,1.0,2.0\n"
    "500,2.0,4.0\n"
    "600,4.0,8.0\n";

TEST(Materials, TheFourMetalsAreAvailableAndCoverTheVisible) {
  const auto names = available_materials();
  for (const char* metal : {"Ag", "Al", "Au", "Cu"}) {
    ASSERT_NE(std::find(names.begin(), names.end(), metal), names.end()) << metal;
    const MaterialTable& table = find_material(metal);
    EXPECT_EQ(table.name(), metal);
    EXPECT_LE(table.min_wavelength_nm(), 380.0) << metal;
    EXPECT_GE(table.max_wavelength_nm(), 780.0) << metal;
    for (double wavelength_nm = 380.0; wavelength_nm <= 780.0; wavelength_nm += 5.0) {
      const auto eta = table.index_at(wavelength_nm);
      EXPECT_GT(eta.real(), 0.0) << metal << " " << wavelength_nm;
      EXPECT_GT(eta.imag(), 1.0) << metal << " " << wavelength_nm;  // metals in the visible: k well above 1
    }
  }
}

TEST(Materials, EachTableNamesItsPublishedSource) {
  EXPECT_NE(find_material("Au").source().find("Johnson"), std::string::npos);
  EXPECT_NE(find_material("Au").source().find("10.1103/PhysRevB.6.4370"), std::string::npos);
  EXPECT_NE(find_material("Ag").source().find("Christy"), std::string::npos);
  EXPECT_NE(find_material("Cu").source().find("Phys. Rev. B 6, 4370"), std::string::npos);
  EXPECT_NE(find_material("Al").source().find("Rakić"), std::string::npos);
  EXPECT_NE(find_material("Al").source().find("10.1364/AO.34.004755"), std::string::npos);
}

TEST(Materials, TableValuesAsPublished) {
  // Johnson & Christy 1972, Table I, gold at 2.26 eV (548.6 nm): n = 0.43, k = 2.455 (as in the
  // refractiveindex.info transcription); Rakić 1995, aluminium at 563.57 nm: n = 1.0728, k = 6.7839.
  EXPECT_EQ(find_material("Au").index_at(548.6), std::complex<double>(0.43, 2.455));
  EXPECT_EQ(find_material("Al").index_at(563.57), std::complex<double>(1.0728, 6.7839));
  EXPECT_EQ(find_material("Ag").index_at(548.6), std::complex<double>(0.06, 3.586));
  EXPECT_EQ(find_material("Cu").index_at(548.6), std::complex<double>(1.02, 2.577));
}

TEST(Materials, InterpolationIsExactAtTheSamplesAndLinearBetween) {
  for (const char* metal : {"Ag", "Al", "Au", "Cu"}) {
    const MaterialTable& table = find_material(metal);
    const auto& samples = table.samples();
    for (std::size_t i = 0; i < samples.size(); ++i) {
      EXPECT_EQ(table.index_at(samples[i].wavelength_nm), std::complex<double>(samples[i].n, samples[i].k))
          << metal << " row " << i;
      if (i + 1 < samples.size()) {
        const double middle = 0.5 * (samples[i].wavelength_nm + samples[i + 1].wavelength_nm);
        const auto eta = table.index_at(middle);
        EXPECT_NEAR(eta.real(), 0.5 * (samples[i].n + samples[i + 1].n), 1e-12 * (1 + samples[i].n)) << metal;
        EXPECT_NEAR(eta.imag(), 0.5 * (samples[i].k + samples[i + 1].k), 1e-12 * (1 + samples[i].k)) << metal;
      }
    }
  }
  const MaterialTable table("test", "test", {{400, 1, 2}, {500, 2, 4}, {600, 4, 8}});
  EXPECT_DOUBLE_EQ(table.index_at(425).real(), 1.25);
  EXPECT_DOUBLE_EQ(table.index_at(575).imag(), 7.0);
}

TEST(Materials, WavelengthOutsideTheTableIsAnErrorNamingMaterialAndRange) {
  const MaterialTable& gold = find_material("Au");
  try {
    gold.index_at(5000.0);
    FAIL() << "no exception";
  } catch (const std::out_of_range& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("Au"), std::string::npos) << message;
    EXPECT_NE(message.find("5000"), std::string::npos) << message;
    EXPECT_NE(message.find("187.9"), std::string::npos) << message;  // table range 187.9 to 1937 nm
    EXPECT_NE(message.find("1937"), std::string::npos) << message;
  }
  EXPECT_THROW(gold.index_at(100.0), std::out_of_range);
  EXPECT_THROW(gold.index_at(std::nan("")), std::out_of_range);
}

TEST(Materials, LookupIsCaseInsensitiveAndCached) {
  const MaterialTable& upper = find_material("AU");
  const MaterialTable& lower = find_material("au");
  EXPECT_EQ(&upper, &lower);
  EXPECT_EQ(lower.name(), "Au");
}

TEST(Materials, UnknownMaterialListsTheAvailableOnes) {
  try {
    find_material("Unobtainium");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("Unobtainium"), std::string::npos) << message;
    EXPECT_NE(message.find("Ag, Al, Au, Cu"), std::string::npos) << message;
  }
}

TEST(Materials, DirectoryComesFromTheEnvironmentWhenSet) {
  ScratchDirectory directory("env");
  directory.write("Glassy.csv", kValidTable);
  MaterialsDirectoryOverride override_directory(directory.path());
  EXPECT_EQ(materials_directory(), directory.path());
  EXPECT_EQ(available_materials(), std::vector<std::string>{"Glassy"});
  EXPECT_EQ(find_material("glassy").index_at(500), std::complex<double>(2.0, 4.0));
  EXPECT_THROW(find_material("Au"), std::invalid_argument);
}

// The message of the error that loading `text` as a table raises.
std::string load_error(const std::string& text) {
  ScratchDirectory directory("bad");
  const std::string path = directory.write("Bad.csv", text);
  try {
    load_material_file(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Materials, BadFilesAreErrorsNamingFileAndLine) {
  const std::string header = "# source: test\nwavelength_nm,n,k\n";
  EXPECT_NE(load_error(header + "400,1,2\n500,1,x\n").find("Bad.csv:4: 'x' is not a number"), std::string::npos);
  EXPECT_NE(load_error(header + "400,1,2\n500,1\n").find("Bad.csv:4: expected 3"), std::string::npos);
  EXPECT_NE(load_error(header + "400,1,2\n400,1,2\n").find("Bad.csv:4: wavelength 400 nm does not increase"),
            std::string::npos);
  EXPECT_NE(load_error(header + "400,1,2\n500,-1,2\n").find("Bad.csv:4: n = -1"), std::string::npos);
  EXPECT_NE(load_error(header + "400,1,2\n500,1,-2\n").find("Bad.csv:4: k = -2"), std::string::npos);
  EXPECT_NE(load_error("# source: test\nlambda,n,k\n").find("Bad.csv:2: expected the header line"), std::string::npos);
  EXPECT_NE(load_error("wavelength_nm,n,k\n400,1,2\n500,1,2\n").find("no '# source"), std::string::npos);
  EXPECT_NE(load_error(header + "400,1,2\n").find("at least two rows"), std::string::npos);
  EXPECT_NE(load_error(header + "400,1,2\n500,1,2 3\n").find("Bad.csv:4:"), std::string::npos);
  EXPECT_THROW(load_material_file("/nonexistent/Nope.csv"), std::runtime_error);
}

TEST(Materials, TablesBuiltInCodeAreValidatedToo) {
  EXPECT_THROW(MaterialTable("x", "s", {{500, 1, 1}}), std::invalid_argument);
  EXPECT_THROW(MaterialTable("x", "s", {{500, 1, 1}, {400, 1, 1}}), std::invalid_argument);
  EXPECT_THROW(MaterialTable("x", "s", {{400, 0, 1}, {500, 1, 1}}), std::invalid_argument);
}

}  // namespace
}  // namespace gonio::materials
