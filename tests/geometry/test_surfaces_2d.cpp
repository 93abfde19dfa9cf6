// 2D periodic microsurfaces: pyramid arrays, crossed V-grooves, the Gaussian heightfield.
#include "core/conventions.h"
#include "geometry/gaussian_heightfield.h"
#include "geometry/mesh_io.h"
#include "geometry/microsurface.h"
#include "geometry/ndf.h"
#include "geometry/pyramids.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace gonio::geometry {
namespace {

TEST(PyramidArray, FacesHaveTheFacetAngleInFourAzimuths) {
  for (bool inverted : {false, true})
    for (double angle_deg : {20.0, 54.7356, 85.0}) {
      const TriMesh tile = make_pyramid_tile(radians_from_degrees(angle_deg), inverted);
      std::set<long> azimuths_deg;
      for (auto face : tile.faces()) {
        const FacetGeometry facet = facet_geometry(tile, face);
        EXPECT_NEAR(degrees_from_radians(theta_of(facet.normal)), angle_deg, 1e-9);
        azimuths_deg.insert(std::lround(degrees_from_radians(phi_of(facet.normal))) % 360);
      }
      // Pyramid faces look outwards (azimuths 180, 270, 0, 90 for the edges y=0 ... ); pits inwards.
      EXPECT_EQ(azimuths_deg, (std::set<long>{0, 90, 180, 270}));
      EXPECT_NO_THROW(validate_mesh(tile, "pyramids", {.heightfield = true, .periodic = true}));
      EXPECT_NEAR(measure_rms_slope(tile), std::tan(radians_from_degrees(angle_deg)), 1e-9);
    }
  const TriMesh up = make_pyramid_tile(radians_from_degrees(30), false);
  const TriMesh pit = make_pyramid_tile(radians_from_degrees(30), true);
  EXPECT_NEAR(mesh_bounds(up).upper.z, 0.5 * std::tan(radians_from_degrees(30)), 1e-15);
  EXPECT_NEAR(mesh_bounds(pit).lower.z, -0.5 * std::tan(radians_from_degrees(30)), 1e-15);
  // The face over the edge y = 0 faces −y on a pyramid and +y in a pit.
  for (auto face : up.faces())
    if (facet_geometry(up, face).normal.y < -0.1) {
      EXPECT_NEAR(face_corners(up, face)[0].y, 0.0, 0.0);
    }
}

TEST(CrossedVGrooves, QuartersHaveDiagonalNormalsAtTheCombinedSlope) {
  for (double angle_deg : {30.0, 45.0, 80.0}) {
    const double tan_angle = std::tan(radians_from_degrees(angle_deg));
    const TriMesh tile = make_crossed_vgroove_tile(radians_from_degrees(angle_deg));
    EXPECT_EQ(tile.n_faces(), 8u);
    std::set<long> azimuths_deg;
    for (auto face : tile.faces()) {
      const FacetGeometry facet = facet_geometry(tile, face);
      // slopes (±tan θ, ±tan θ): normal angle atan(√2 tan θ), azimuth on a diagonal
      EXPECT_NEAR(theta_of(facet.normal), std::atan(std::sqrt(2.0) * tan_angle), 1e-12);
      EXPECT_NEAR(std::abs(facet.normal.x), std::abs(facet.normal.y), 1e-12);
      azimuths_deg.insert(std::lround(degrees_from_radians(phi_of(facet.normal))));
    }
    EXPECT_EQ(azimuths_deg, (std::set<long>{45, 135, 225, 315}));
    EXPECT_NO_THROW(validate_mesh(tile, "crossed", {.heightfield = true, .periodic = true}));
    EXPECT_NEAR(mesh_bounds(tile).lower.z, -tan_angle, 1e-12);  // both valleys at the centre
  }
}

TEST(GaussianHeightfield, MeasuredRmsSlopeIsTheRequestedSlope) {
  for (double slope : {0.05, 0.3, 1.0}) {
    const TriMesh mesh =
        make_gaussian_heightfield({.rms_slope = slope, .cells = 64, .correlation_length = 6, .seed = 3});
    EXPECT_NEAR(measure_rms_slope(mesh), slope, 1e-12 * slope);
    // Recomputed independently from the grid heights (forward differences of the two triangles
    // of each cell), without the face normals.
    const double step = 1.0;
    double sum = 0.0;
    for (auto face : mesh.faces()) {
      const auto c = face_corners(mesh, face);
      // Each triangle has one edge along x and one along y among its three edges.
      glm::dvec2 gradient{0.0};
      for (int e = 0; e < 3; ++e) {
        const glm::dvec3 edge = c[(e + 1) % 3] - c[e];
        if (std::abs(edge.y) < 1e-12) gradient.x = edge.z / edge.x;
        if (std::abs(edge.x) < 1e-12) gradient.y = edge.z / edge.y;
      }
      sum += 0.5 * step * step * glm::dot(gradient, gradient);
    }
    EXPECT_NEAR(std::sqrt(sum / (64.0 * 64.0)), slope, 1e-9 * slope);
  }
}

TEST(GaussianHeightfield, PeriodicBordersMatchExactlyAndSurfaceIsIsotropicGaussian) {
  const TriMesh mesh = make_gaussian_heightfield({.rms_slope = 0.4, .cells = 128, .correlation_length = 8, .seed = 1});
  EXPECT_EQ(mesh.n_vertices(), 129u * 129u);
  EXPECT_NO_THROW(validate_mesh(mesh, "gaussian", {.heightfield = true, .periodic = true}));
  // Bitwise: vertex (128, j) equals vertex (0, j), and (i, 128) equals (i, 0).
  auto z = [&](int i, int j) { return mesh.point(TriMesh::VertexHandle(j * 129 + i))[2]; };
  double mean = 0.0;
  for (int k = 0; k <= 128; ++k) {
    EXPECT_EQ(z(128, k), z(0, k));
    EXPECT_EQ(z(k, 128), z(k, 0));
  }
  for (int j = 0; j < 128; ++j)
    for (int i = 0; i < 128; ++i) mean += z(i, j) / (128.0 * 128.0);
  EXPECT_NEAR(mean, 0.0, 1e-12);  // no k = 0 mode
  // Isotropic: ⟨p²⟩ ≈ ⟨q²⟩ ≈ S²/2 (16 × 16 correlation areas: a few percent of scatter).
  double p2 = 0.0, q2 = 0.0, area = 0.0;
  for (auto face : mesh.faces()) {
    const FacetGeometry f = facet_geometry(mesh, face);
    const double projected = f.area * f.normal.z;
    p2 += projected * std::pow(f.normal.x / f.normal.z, 2);
    q2 += projected * std::pow(f.normal.y / f.normal.z, 2);
    area += projected;
  }
  EXPECT_NEAR(p2 / area / (0.4 * 0.4 / 2), 1.0, 0.2);
  EXPECT_NEAR(q2 / area / (0.4 * 0.4 / 2), 1.0, 0.2);
  // Gaussian slopes: the NDF is Beckmann with α = S (Heitz 2014 eq. 11) to within the sampling
  // noise of one tile, bin by bin where most of the area is.
  NdfHistogram::Binning binning;
  binning.theta_bins = 8;
  binning.theta_max_rad = radians_from_degrees(60);
  const auto histogram = measure_ndf(mesh, binning);
  const auto beckmann = optics::make_distribution("beckmann", 0.4);
  const auto expected = expected_projected_fractions(histogram, *beckmann);
  const auto measured = histogram.projected_fractions();
  for (int bin = 0; bin < histogram.bin_count(); ++bin)
    if (expected[bin] > 0.05) {
      EXPECT_NEAR(measured[bin] / expected[bin], 1.0, 0.2) << bin;
    }
}

TEST(GaussianHeightfield, DeterministicFromSeed) {
  const GaussianHeightfieldParameters parameters{.rms_slope = 0.2, .cells = 32, .correlation_length = 4, .seed = 8};
  const TriMesh a = make_gaussian_heightfield(parameters), b = make_gaussian_heightfield(parameters);
  auto other = parameters;
  other.seed = 9;
  const TriMesh c = make_gaussian_heightfield(other);
  bool differs = false;
  for (auto vertex : a.vertices()) {
    EXPECT_EQ(a.point(vertex), b.point(vertex));
    differs |= a.point(vertex) != c.point(vertex);
  }
  EXPECT_TRUE(differs);
}

}  // namespace
}  // namespace gonio::geometry
