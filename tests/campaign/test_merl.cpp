// MERL tables: the half/difference change of variables (Rusinkiewicz 1998), the cell layout, and
// a round trip of known BRDFs through the file and the reference reader's lookup (BRDFRead.cpp).
#include "campaign/merl.h"

#include "core/conventions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

namespace gonio::campaign::merl {
namespace {

glm::dvec3 random_upper_direction(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double cos_theta = u(rng), phi = 2.0 * kPi * u(rng);  // uniform on the hemisphere
  return direction_from_spherical(std::acos(cos_theta), phi);
}

void expect_near_vec(const glm::dvec3& a, const glm::dvec3& b, double tolerance) {
  EXPECT_NEAR(a.x, b.x, tolerance);
  EXPECT_NEAR(a.y, b.y, tolerance);
  EXPECT_NEAR(a.z, b.z, tolerance);
}

TEST(HalfDiff, KnownConfigurations) {
  // Specular pair: h is the normal, θd = θi (φh and so φd are arbitrary at θh = 0).
  HalfDiff a = half_diff_from_directions(direction_from_degrees(30, 0), direction_from_degrees(30, 180));
  EXPECT_NEAR(a.theta_half, 0.0, 1e-12);
  EXPECT_NEAR(a.theta_diff, radians_from_degrees(30), 1e-12);
  // Retro: h = ωi, θd = 0.
  a = half_diff_from_directions(direction_from_degrees(40, 70), direction_from_degrees(40, 70));
  EXPECT_NEAR(a.theta_half, radians_from_degrees(40), 1e-7);
  EXPECT_NEAR(a.phi_half, radians_from_degrees(70), 1e-12);
  EXPECT_NEAR(a.theta_diff, 0.0, 1e-7);
  // In the plane φ = 0 with ωo at the normal: h halfway, θh = θd = θi/2, and ωi lies on the
  // +x side of h, so φd = 0.
  a = half_diff_from_directions(direction_from_degrees(60, 0), direction_from_degrees(0, 0));
  EXPECT_NEAR(a.theta_half, radians_from_degrees(30), 1e-12);
  EXPECT_NEAR(a.phi_half, 0.0, 1e-12);
  EXPECT_NEAR(a.theta_diff, radians_from_degrees(30), 1e-12);
  EXPECT_NEAR(a.phi_diff, 0.0, 1e-12);
  // Out of the plane: ωi at (45°, 90°), ωo at (45°, 270°): h the normal, θd = 45°.
  a = half_diff_from_directions(direction_from_degrees(45, 90), direction_from_degrees(45, 270));
  EXPECT_NEAR(a.theta_half, 0.0, 1e-12);
  EXPECT_NEAR(a.theta_diff, radians_from_degrees(45), 1e-12);
}

TEST(HalfDiff, InverseRoundTrip) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 10000; ++i) {
    const glm::dvec3 wi = random_upper_direction(rng), wo = random_upper_direction(rng);
    const auto [wi2, wo2] = directions_from_half_diff(half_diff_from_directions(wi, wo));
    expect_near_vec(wi2, wi, 1e-9);
    expect_near_vec(wo2, wo, 1e-9);
  }
}

TEST(MerlLayout, IndexFormulas) {
  EXPECT_EQ(kCellCount, 1458000u);
  EXPECT_EQ(kFileBytes, 12u + 3u * 1458000u * 8u);
  EXPECT_EQ(cell_index(0, 0, 1), 1u);
  EXPECT_EQ(cell_index(0, 1, 0), 180u);
  EXPECT_EQ(cell_index(1, 0, 0), 180u * 90u);
  EXPECT_EQ(cell_index(89, 89, 179), kCellCount - 1);
  // sqrt mapping: θh bin i covers θh/(π/2) in [(i/90)², ((i+1)/90)²).
  EXPECT_EQ(theta_half_index(0.0), 0);
  EXPECT_EQ(theta_half_index(std::pow(10.0 / 90.0, 2) * kPi / 2 * (1 + 1e-12)), 10);
  EXPECT_EQ(theta_half_index(std::pow(10.0 / 90.0, 2) * kPi / 2 * (1 - 1e-12)), 9);
  EXPECT_EQ(theta_half_index(kPi / 2), 89);  // clamped
  EXPECT_EQ(theta_diff_index(radians_from_degrees(45.5)), 45);
  EXPECT_EQ(phi_diff_index(radians_from_degrees(90.5)), 90);
  EXPECT_EQ(phi_diff_index(radians_from_degrees(-89.5)), 90);  // φd + π
}

// Every cell's centre, turned into directions and back through the reference formulas, lands in
// the same cell: writer and reader agree on the layout.
TEST(MerlLayout, CellCentresMapBackToTheirCells) {
  std::size_t mismatches = 0;
  for (std::size_t cell = 0; cell < kCellCount; ++cell) {
    const auto [wi, wo] = directions_from_half_diff(cell_centre(cell));
    const HalfDiff a = half_diff_from_directions(wi, wo);
    if (cell_index(theta_half_index(a.theta_half), theta_diff_index(a.theta_diff), phi_diff_index(a.phi_diff)) != cell)
      ++mismatches;
  }
  EXPECT_EQ(mismatches, 0u);
}

class MerlFile : public ::testing::Test {
 protected:
  void SetUp() override {
    // tmpfs where there is one: the 35 MB fsync of the atomic write is then free.
    const std::filesystem::path directory = std::filesystem::is_directory("/dev/shm")
                                                ? std::filesystem::path("/dev/shm")
                                                : std::filesystem::temp_directory_path();
    file_ = directory / ("gonio_test_merl_" +
                         std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + ".binary");
  }
  void TearDown() override { std::filesystem::remove(file_); }
  MerlTable round_trip(const MerlTable& table) const {
    table.write(file_);
    EXPECT_EQ(std::filesystem::file_size(file_), 12u + 3u * 1458000u * 8u);
    return MerlTable::read(file_);
  }
  std::filesystem::path file_;
};

TEST_F(MerlFile, LambertianRoundTrip) {
  const double albedo_over_pi = 0.3 / kPi;
  const MerlTable read = round_trip(MerlTable::from_function([&](const glm::dvec3&, const glm::dvec3&) {
    return Rgb{albedo_over_pi, albedo_over_pi, albedo_over_pi};
  }));
  EXPECT_EQ(read.measured_count(), kCellCount);
  // Header as the reference reader expects it.
  std::ifstream in(file_, std::ios::binary);
  std::int32_t dims[3];
  in.read(reinterpret_cast<char*>(dims), sizeof dims);
  EXPECT_EQ(dims[0], 90);
  EXPECT_EQ(dims[1], 90);
  EXPECT_EQ(dims[2], 180);
  EXPECT_DOUBLE_EQ(read.stored(0, 0), albedo_over_pi * 1500.0);
  EXPECT_DOUBLE_EQ(read.stored(2, 0), albedo_over_pi * 1500.0 / 1.66);
  std::mt19937_64 rng(2);
  for (int i = 0; i < 20000; ++i) {
    const glm::dvec3 wi = random_upper_direction(rng), wo = random_upper_direction(rng);
    const Rgb value = read.lookup(theta_of(wi), phi_of(wi), theta_of(wo), phi_of(wo));
    for (double v : value) ASSERT_NEAR(v, albedo_over_pi, 1e-15);
  }
}

// An isotropic lobe in half/difference angles (a Blinn-like peak, a Fresnel-like rise with θd and
// a φd term with the reciprocity period π), different per channel.
Rgb lobe(const HalfDiff& a) {
  const double peak = std::pow(std::cos(a.theta_half), 200.0);
  const double rise = 1.0 + std::pow(1.0 - std::cos(a.theta_diff), 5.0);
  const double azimuthal = 1.0 + 0.2 * std::cos(2.0 * a.phi_diff);
  const double f = 0.05 + 30.0 * peak * rise * azimuthal;
  return {f, 0.8 * f, 0.5 * f};
}

TEST_F(MerlFile, AnalyticLobeRoundTrip) {
  const MerlTable read = round_trip(MerlTable::from_function(
      [](const glm::dvec3& wi, const glm::dvec3& wo) { return lobe(half_diff_from_directions(wi, wo)); }));
  std::mt19937_64 rng(3);
  double worst_cell = 0.0, sum_relative = 0.0;
  const int samples = 20000;
  for (int i = 0; i < samples; ++i) {
    const glm::dvec3 wi = random_upper_direction(rng), wo = random_upper_direction(rng);
    const Rgb value = read.lookup(theta_of(wi), phi_of(wi), theta_of(wo), phi_of(wo));
    // Exactly the lobe at the centre of the cell the reference index formula picks …
    const HalfDiff a = half_diff_from_directions(wi, wo);
    const std::size_t cell =
        cell_index(theta_half_index(a.theta_half), theta_diff_index(a.theta_diff), phi_diff_index(a.phi_diff));
    const Rgb at_centre = lobe(cell_centre(cell));
    for (int c = 0; c < 3; ++c)
      worst_cell = std::max(worst_cell, std::abs(value[std::size_t(c)] / at_centre[std::size_t(c)] - 1.0));
    // … and close to the lobe at the direction itself (the table's resolution).
    sum_relative += std::abs(value[0] / lobe(a)[0] - 1.0);
  }
  EXPECT_LT(worst_cell, 1e-9);  // neighbouring cells differ by far more
  EXPECT_LT(sum_relative / samples, 0.01);
}

TEST_F(MerlFile, SamplesFillTheirCellsOnly) {
  std::vector<MerlTable::Sample> samples;
  const glm::dvec3 wi = direction_from_degrees(30, 0), wo = direction_from_degrees(30, 180);
  samples.push_back({wi, wo, {0.1, 0.2, 0.3}});
  samples.push_back({wi, wo, {0.3, 0.4, 0.5}});  // same cell: averaged
  samples.push_back({direction_from_degrees(60, 0), direction_from_degrees(10, 90), {1.0, 1.0, 1.0}});
  const MerlTable read = round_trip(MerlTable::from_samples(samples));
  EXPECT_EQ(read.measured_count(), 2u);
  const Rgb value = read.lookup(radians_from_degrees(30), 0, radians_from_degrees(30), kPi);
  EXPECT_NEAR(value[0], 0.2, 1e-15);
  EXPECT_NEAR(value[1], 0.3, 1e-15);
  EXPECT_NEAR(value[2], 0.4, 1e-15);
  // Unmeasured cells read negative through the reference lookup.
  const Rgb empty = read.lookup(radians_from_degrees(50), 0, radians_from_degrees(20), 1.0);
  EXPECT_LT(empty[0], 0.0);
  EXPECT_DOUBLE_EQ(read.stored(1, 0), -1.0);
}

TEST_F(MerlFile, WrongFilesAreRefused) {
  std::ofstream(file_, std::ios::binary) << "too short";
  EXPECT_THROW(MerlTable::read(file_), std::runtime_error);
  EXPECT_THROW(MerlTable::read(file_.string() + ".missing"), std::runtime_error);
}

TEST(Tabulated, ConstantTalliesGiveADenseConstantTable) {
  TabulatedIsotropicBrdf tally({0, 20, 40, 60, 80}, 18, 36);
  for (std::size_t n = 0; n < 5; ++n)
    for (int t = 0; t < 18; ++t)
      for (int p = 0; p < 36; ++p) tally.at(n, t, p) = 0.3 / kPi;
  const MerlTable table = merl_from_tallies(tally, tally, tally);
  EXPECT_EQ(table.measured_count(), kCellCount);  // grazing cells filled from the nearest tally
  const Rgb value = table.lookup(0.3, 0.1, 1.2, 2.5);
  EXPECT_NEAR(value[1], 0.3 / kPi, 1e-15);
}

TEST(Tabulated, InterpolatesLinearlyAndIsRotationInvariant) {
  // f = θi/100 + θo-bin-centre/1000 + 0·φ: linear, so interpolation between centres is exact.
  TabulatedIsotropicBrdf tally({0, 30, 60}, 9, 12);
  for (std::size_t n = 0; n < 3; ++n)
    for (int t = 0; t < 9; ++t)
      for (int p = 0; p < 12; ++p) tally.at(n, t, p) = tally.theta_i_nodes_deg()[n] / 100.0 + (t * 10.0 + 5.0) / 1000.0;
  const double f = tally(direction_from_degrees(45, 0), direction_from_degrees(37.5, 123));
  EXPECT_NEAR(f, 0.45 + 0.0375, 1e-12);
  // Isotropy: rotating both directions about the normal changes nothing.
  const double rotated = tally(direction_from_degrees(45, 77), direction_from_degrees(37.5, 200));
  EXPECT_NEAR(rotated, f, 1e-12);
  // Clamped beyond the last centre and node.
  EXPECT_NEAR(tally(direction_from_degrees(70, 0), direction_from_degrees(89, 0)), 0.6 + 0.085, 1e-12);
  // Empty bins are left out; all-empty gives NaN.
  TabulatedIsotropicBrdf empty({0}, 2, 2);
  EXPECT_TRUE(std::isnan(empty(direction_from_degrees(10, 0), direction_from_degrees(10, 180))));
  EXPECT_THROW(TabulatedIsotropicBrdf({30, 10}, 2, 2), std::invalid_argument);
}

}  // namespace
}  // namespace gonio::campaign::merl
