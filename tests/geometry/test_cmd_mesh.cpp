// gonio mesh: writes a generated sample's tile, reports it, and refuses samples without a mesh.
#include "geometry/mesh_io.h"
#include "geometry/microsurface.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <sys/wait.h>

#include "common/run_gonio.h"

namespace gonio::geometry {
namespace {

using ::testing::HasSubstr;

using gonio::testing::GonioRun;
using gonio::testing::run_gonio;

class CmdMesh : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = std::filesystem::temp_directory_path() / ("gonio_cmd_mesh_" + std::to_string(::getpid()));
    std::filesystem::create_directories(directory_);
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }
  std::string path(const std::string& name) const { return (directory_ / name).string(); }
  std::filesystem::path directory_;
};

TEST_F(CmdMesh, WritesTheTileAndSaysWhat) {
  const std::string out = path("grating.ply");
  const GonioRun run = run_gonio("mesh --sample vgroove:angle=60,axis=0 --out " + out);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("wrote " + out + ": 4 faces, 6 vertices, periodic tile 1 x 1"));
  EXPECT_THAT(run.output, HasSubstr("rotated by -90 deg"));
  const TriMesh mesh = read_mesh_file(out);
  EXPECT_EQ(mesh.n_faces(), 4u);
  EXPECT_NO_THROW(validate_mesh(mesh, out, {.heightfield = true, .periodic = true}));
}

TEST_F(CmdMesh, JsonReport) {
  const std::string out = path("pits.stl");
  const GonioRun run = run_gonio("mesh --sample pyramids:angle=45,inverted=1 --out " + out + " --json");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto json = nlohmann::json::parse(run.output);
  EXPECT_EQ(json["faces"], 4);
  EXPECT_EQ(json["vertices"], 5);
  EXPECT_EQ(json["periodic"], true);
  EXPECT_NEAR(json["z_min"].get<double>(), -0.5, 1e-12);
  EXPECT_EQ(read_mesh_file(out).n_faces(), 4u);
}

TEST_F(CmdMesh, RefusesSamplesWithoutAMeshAndBadArguments) {
  GonioRun run = run_gonio("mesh --sample vcavity:distribution=ggx,alpha=0.3 --out " + path("a.obj"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.output, HasSubstr("no single mesh"));
  run = run_gonio("mesh --sample lambertian:albedo=0.5 --out " + path("a.obj"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.output, HasSubstr("not a geometry"));
  run = run_gonio("mesh --sample vgroove:angle=95 --out " + path("a.obj"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.output, HasSubstr("key 'angle'"));
  run = run_gonio("mesh --sample flat --out " + path("a.dae"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.output, HasSubstr("unknown extension '.dae'"));
  EXPECT_FALSE(std::filesystem::exists(path("a.obj")));
}

// The help lists the SPEC forms of every kind with a mesh, from the registry, and names the others.
TEST(CmdMeshHelp, ListsEveryKindOfTheRegistry) {
  const GonioRun run = run_gonio("mesh --help");
  EXPECT_EQ(run.exit_code, 0) << run.output;
  for (const MicrosurfaceKind& kind : microsurface_registry())
    EXPECT_THAT(run.output, HasSubstr(kind.has_mesh ? kind.usage : kind.name)) << kind.name;
  EXPECT_THAT(run.output, HasSubstr("lambertian and vcavity have no mesh"));
}

}  // namespace
}  // namespace gonio::geometry
