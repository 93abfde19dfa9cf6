// Mesh files: round trips through all four formats, and every validation fault's error.
#include "geometry/gaussian_heightfield.h"
#include "geometry/mesh_io.h"
#include "geometry/microsurface.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

namespace gonio::geometry {
namespace {

using ::testing::HasSubstr;

class MeshFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = std::filesystem::temp_directory_path() /
                 ("gonio_mesh_io_" + std::to_string(::getpid()) + "_" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(directory_);
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  std::string path(const std::string& name) const { return (directory_ / name).string(); }
  std::string write_text(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
    return path(name);
  }

  // The error `make_microsurface("mesh:PATH,...")` throws.
  static std::string import_error(const std::string& spec) {
    try {
      make_microsurface(spec);
    } catch (const std::exception& error) {
      return error.what();
    }
    return "(no error)";
  }

  std::filesystem::path directory_;
};

// Max over the vertices of `a` of the distance to the nearest vertex of `b` (vertex order may change).
double max_vertex_distance(const TriMesh& a, const TriMesh& b) {
  double worst = 0.0;
  for (auto va : a.vertices()) {
    double nearest = std::numeric_limits<double>::infinity();
    for (auto vb : b.vertices()) nearest = std::min(nearest, glm::distance(to_glm(a.point(va)), to_glm(b.point(vb))));
    worst = std::max(worst, nearest);
  }
  return worst;
}

TEST_F(MeshFiles, RoundTripThroughEveryFormat) {
  const TriMesh original =
      make_gaussian_heightfield({.rms_slope = 0.5, .cells = 16, .correlation_length = 3, .seed = 9});
  for (const char* extension : {".obj", ".ply", ".off", ".stl", ".OBJ"}) {
    const std::string file = path(std::string("tile") + extension);
    write_mesh_file(original, file);
    const TriMesh read = read_mesh_file(file);
    EXPECT_EQ(read.n_faces(), original.n_faces()) << extension;
    EXPECT_EQ(read.n_vertices(), original.n_vertices()) << extension;  // STL: corners merged back
    // OpenMesh 9 writes float32 positions in every format: 2^-24 relative, coordinates ≤ 16.
    const double tolerance = 16 * 0x1p-24;
    EXPECT_LT(max_vertex_distance(original, read), tolerance) << extension;
    EXPECT_LT(max_vertex_distance(read, original), tolerance) << extension;
    EXPECT_NO_THROW(validate_mesh(read, file, {.heightfield = true, .periodic = true})) << extension;
    // Faces keep facing up (winding preserved).
    for (auto face : read.faces()) EXPECT_GT(facet_geometry(read, face).normal.z, 0.0) << extension;
  }
}

TEST_F(MeshFiles, AsciiStlIsReadAndItsCornersMerged) {
  const std::string file =
      write_text("square.stl",
                 "solid square\n"
                 " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 1 1 0\n"
                 "  endloop\n endfacet\n"
                 " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 1 0\n   vertex 0 1 0\n"
                 "  endloop\n endfacet\n"
                 "endsolid square\n");
  const Microsurface surface = make_microsurface("mesh:" + file + ",periodic=1");
  EXPECT_EQ(surface.mesh.n_faces(), 2u);
  EXPECT_EQ(surface.mesh.n_vertices(), 4u);  // the soup's 6 corners, merged
  EXPECT_EQ(surface.tile_size, glm::dvec2(1.0));
}

TEST_F(MeshFiles, ImportedMeshBecomesAMicrosurface) {
  const std::string file = path("pyramids.ply");
  write_mesh_file(make_microsurface("pyramids:angle=40").mesh, file);
  const Microsurface surface = make_microsurface("mesh:" + file + ",periodic=1");
  EXPECT_EQ(surface.kind, Microsurface::Kind::Mesh);
  EXPECT_TRUE(surface.periodic);
  EXPECT_EQ(surface.mesh.n_faces(), 4u);
  EXPECT_NEAR(surface.tile_size.x, 1.0, 1e-15);
  EXPECT_NEAR(surface.z_max, 0.5 * std::tan(40 * 3.14159265358979323846 / 180), 1e-7);  // float32 file
}

TEST_F(MeshFiles, FileNotFoundAndUnknownExtension) {
  const std::string missing = path("missing.obj");
  EXPECT_THAT(import_error("mesh:" + missing), HasSubstr(missing + ": not found"));
  const std::string unknown = write_text("tile.xyz", "1 2 3\n");
  EXPECT_THAT(import_error("mesh:" + unknown), HasSubstr("unknown extension '.xyz'"));
  EXPECT_THAT(import_error("mesh:" + unknown), HasSubstr(unknown));
  EXPECT_THROW(write_mesh_file(make_microsurface("flat").mesh, path("tile.dae")), std::invalid_argument);
  EXPECT_THAT(import_error("mesh:"), HasSubstr("needs a path"));
}

TEST_F(MeshFiles, NonFiniteCoordinate) {
  // Binary PLY: a NaN is just 4 bytes (text files: TextNonFiniteVertexIsRefusedNotDropped).
  const std::string file = path("nan.ply");
  {
    std::ofstream out(file, std::ios::binary);
    out << "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
           "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float positions[9] = {nan, 0, 0, 1, 0, 0, 1, 1, 0};
    out.write(reinterpret_cast<const char*>(positions), sizeof positions);
    const std::uint8_t corners = 3;
    const std::int32_t indices[3] = {0, 1, 2};
    out.write(reinterpret_cast<const char*>(&corners), 1);
    out.write(reinterpret_cast<const char*>(indices), sizeof indices);
  }
  const std::string error = import_error("mesh:" + file);
  EXPECT_THAT(error, HasSubstr(file));
  EXPECT_THAT(error, HasSubstr("vertex 0 has a non-finite coordinate"));
  // The same fault in memory, for meshes that never were a file.
  TriMesh mesh = make_microsurface("flat").mesh;
  mesh.point(TriMesh::VertexHandle(2))[2] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(validate_mesh(mesh, "in memory", {}), std::runtime_error);
}

TEST_F(MeshFiles, TextNonFiniteVertexIsRefusedNotDropped) {
  // A square of two faces and a third face on vertex 4, whose z is not finite: OpenMesh alone
  // drops that face (or, in OFF, reads 0 and loses its place) and the rest imports silently.
  struct Case {
    std::string name, text, message;
  };
  const std::vector<Case> cases{
      {"nan.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n# apex\nv 2 2 nan\nf 1 2 3\nf 1 3 4\nf 2 5 3\n",
       "vertex 4 (line 6) has a non-finite coordinate (2, 2, nan)"},
      {"inf.off", "OFF\n5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 2 inf\n3 0 1 2\n3 0 2 3\n3 1 4 2\n",
       "vertex 4 (line 7) has a non-finite coordinate (2, 2, inf)"},
      {"nan.ply",
       "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 3\nproperty list uchar int vertex_indices\nend_header\n"
       "0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 2 -nan\n3 0 1 2\n3 0 2 3\n3 1 4 2\n",
       "vertex 4 (line 14) has a non-finite coordinate (2, 2, "},
      {"nan.stl",
       "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nendloop\nendfacet\n"
       "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 1 0\nvertex 0 1 nan\nendloop\nendfacet\nendsolid s\n",
       "vertex 5 (line 13) has a non-finite coordinate (0, 1, nan)"},
      {"word.obj", "v 0 0 0\nv 1 0 zero\nv 1 1 0\nf 1 2 3\n", "vertex 1 (line 2): 'zero' is not a number"},
  };
  for (const Case& bad : cases) {
    const std::string file = write_text(bad.name, bad.text);
    const std::string error = import_error("mesh:" + file);
    EXPECT_THAT(error, HasSubstr("mesh file " + file + ": " + bad.message)) << bad.name;
  }
}

TEST_F(MeshFiles, DegenerateTriangle) {
  const std::string file = write_text("degenerate.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n2 0 0\n0 1 0\n3 0 1 2\n3 0 1 3\n");
  const std::string error = import_error("mesh:" + file);
  EXPECT_THAT(error, HasSubstr(file));
  EXPECT_THAT(error, HasSubstr("face 0 is degenerate"));
}

TEST_F(MeshFiles, Overhang) {
  // The third triangle folds back over the square (consistently wound, but its normal points down).
  const std::string file =
      write_text("overhang.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 0.5\nf 1 2 3\nf 1 3 4\nf 2 5 3\n");
  const std::string error = import_error("mesh:" + file);
  EXPECT_THAT(error, HasSubstr(file));
  EXPECT_THAT(error, HasSubstr("face 2 overhangs"));
  // Allowed when no heightfield is assumed.
  EXPECT_NO_THROW(make_microsurface("mesh:" + file + ",heightfield=0"));
}

TEST_F(MeshFiles, OverlapInProjection) {
  // Two stacked copies of the unit square: every face faces up, but the xy projection covers twice.
  const std::string file = write_text("stacked.obj",
                                      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                                      "f 1 2 3\nf 1 3 4\nf 5 6 7\nf 5 7 8\n");
  EXPECT_THAT(import_error("mesh:" + file), HasSubstr("faces overlap in the xy projection"));
}

TEST_F(MeshFiles, NonPeriodicBorders) {
  // The plane z = 0.25 x is a fine mesh, but not a tile: the borders x = 0 and x = 1 differ.
  const std::string file = write_text("ramp.obj", "v 0 0 0\nv 1 0 0.25\nv 1 1 0.25\nv 0 1 0\nf 1 2 3\nf 1 3 4\n");
  EXPECT_NO_THROW(make_microsurface("mesh:" + file));
  const std::string error = import_error("mesh:" + file + ",periodic=1");
  EXPECT_THAT(error, HasSubstr(file));
  EXPECT_THAT(error, HasSubstr("periodic borders do not match"));
  EXPECT_THAT(error, HasSubstr("x = 0"));
}

TEST_F(MeshFiles, HoleInPeriodicTile) {
  // A square fan around its centre with one of four triangles missing.
  const std::string file =
      write_text("hole.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 0\nf 1 2 5\nf 2 3 5\nf 3 4 5\n");
  const std::string error = import_error("mesh:" + file + ",periodic=1");
  EXPECT_THAT(error, HasSubstr(file));
  EXPECT_THAT(error, HasSubstr("periodic tile"));
}

TEST_F(MeshFiles, MalformedFile) {
  const std::string file = write_text("garbage.off", "this is not an OFF file\n");
  EXPECT_THAT(import_error("mesh:" + file), HasSubstr(file));
}

// What OpenMesh trusts is checked first: it would abort (an OBJ face vertex without a vertex
// index), write out of bounds (a PLY property before any element), loop forever (a PLY header
// without end_header, or with a format version other than 1.0) or reserve memory for a garbage
// count (OFF). Each is refused with its line.
TEST_F(MeshFiles, MalformedStructureOpenMeshTrusts) {
  struct Case {
    const char* name;
    const char* text;
    const char* fault;  // the message after "PATH:"
  };
  const Case cases[] = {
      {"texcoord.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf /1 2 3\n", "5: face vertex '/1' has no vertex index"},
      {"normal.obj", "v 0 0 0\nvn 0 0 1\n  f //1 1 1\n", "3: face vertex '//1'"},
      {"property.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n", "3: not a PLY header line"},
      {"header.ply", "ply\nformat ascii 1.0\nelement vertex 3\nend_header", "4: the end_header line has no line end"},
      {"version.ply", "ply\nformat binary_little_endian 1.es\nend_header\n", "2: not a PLY header line"},
      {"huge.ply", "ply\nformat ascii 1.0\nelement vertex 4000000000\nend_header\n",
       "3: 4000000000 is more than the file's"},
      {"counts.off", "OFF\n", "1: the file ends before the counts"},
      {"negative.off", "OFF\n3 -1 0\n0 0 0\n1 0 0\n0 1 0\n", "2: '-1' is not a non-negative integer"},
      {"corners.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n", "6: '-3' is not a non-negative integer"},
      {"index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "6: face 0: vertex index out of range (3 vertices)"},
      {"binary.off", "OFF BINARY\n", "1: binary OFF is not supported"},
  };
  for (const Case& c : cases) {
    const std::string file = write_text(c.name, c.text);
    EXPECT_THAT(import_error("mesh:" + file), HasSubstr(file + ":" + c.fault)) << c.name;
  }
}

}  // namespace
}  // namespace gonio::geometry
