// gonio mesh: writes the mesh of a generated (or imported) sample, one periodic tile of it.
#include "cli/command.h"
#include "core/conventions.h"
#include "geometry/mesh_io.h"
#include "geometry/microsurface.h"

#include <iostream>
#include <memory>

namespace gonio::cli {
namespace {

struct MeshOptions {
  std::string sample, out;
  bool json = false;
};

// "lambertian and vcavity": the kinds gonio mesh refuses.
std::string kinds_without_mesh() {
  std::vector<std::string> names;
  for (const geometry::MicrosurfaceKind& kind : geometry::microsurface_registry())
    if (!kind.has_mesh) names.push_back(kind.name);
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i)
    text += (i == 0 ? "" : i + 1 == names.size() ? " and " : ", ") + names[i];
  return text;
}

int write_sample_mesh(const MeshOptions& options) {
  try {
    geometry::mesh_format_of(options.out);
  } catch (const std::invalid_argument& error) {
    throw UsageError(std::string("--out: ") + error.what());
  }
  geometry::Microsurface surface;
  try {
    surface = geometry::make_microsurface(options.sample);
  } catch (const std::exception& error) {  // a bad SPEC, or a mesh:PATH that fails validation
    throw UsageError(std::string("--sample: ") + error.what());
  }
  if (surface.kind == geometry::Microsurface::Kind::VCavity)
    throw UsageError("--sample " + options.sample +
                     ": a V-cavity ensemble has no single mesh (every ray meets its own cavity drawn from D); "
                     "the canonical groove it transforms per ray is the tile of vgroove:angle=45");
  if (surface.kind == geometry::Microsurface::Kind::Lambertian)
    throw UsageError("--sample " + options.sample +
                     ": lambertian is an ideal diffuse reference, not a geometry (its surface is the tile of 'flat')");
  geometry::write_mesh_file(surface.mesh, options.out);

  const double rotation_deg = degrees_from_radians(surface.azimuth_rotation_rad);
  if (options.json) {
    print_json({{"file", options.out},
                {"sample", options.sample},
                {"faces", surface.mesh.n_faces()},
                {"vertices", surface.mesh.n_vertices()},
                {"periodic", surface.periodic},
                {"tile_min", {surface.tile_min.x, surface.tile_min.y}},
                {"tile_size", {surface.tile_size.x, surface.tile_size.y}},
                {"z_min", surface.z_min},
                {"z_max", surface.z_max},
                {"azimuth_rotation_deg", rotation_deg}});
    return 0;
  }
  std::cout << "wrote " << options.out << ": " << surface.mesh.n_faces() << " faces, " << surface.mesh.n_vertices()
            << " vertices";
  if (surface.periodic)
    std::cout << ", periodic tile " << surface.tile_size.x << " x " << surface.tile_size.y << " from ("
              << surface.tile_min.x << ", " << surface.tile_min.y << ")";
  std::cout << ", z in [" << surface.z_min << ", " << surface.z_max << "]\n";
  if (rotation_deg != 0.0)
    std::cout << "the mesh is in the tile frame; the sample frame is it rotated by " << rotation_deg
              << " deg about z (groove axis)\n";
  return 0;
}

CommandRegistration registration{
    "mesh", "Write the mesh of a sample (one periodic tile) as OBJ, PLY, STL or OFF",
    [](CLI::App& sub) -> Action {
      auto options = std::make_shared<MeshOptions>();
      sub.add_option("--sample", options->sample,
                     "Sample SPEC: " + geometry::microsurface_usage(true) + " (" + kinds_without_mesh() +
                         " have no mesh; geometry/README.md)")
          ->required();
      sub.add_option("--out", options->out, "Output file; the format follows the extension (.obj .ply .stl .off)")
          ->required();
      sub.add_flag("--json", options->json, "Print one JSON object");
      return [options] { return write_sample_mesh(*options); };
    }};

}  // namespace
}  // namespace gonio::cli
