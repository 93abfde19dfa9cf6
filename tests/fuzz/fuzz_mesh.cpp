// Mesh files through OpenMesh (geometry/mesh_io.h), then the validation an imported microsurface
// must pass. OpenMesh reads only from files and picks the reader by extension, so the input is
// written to a scratch file named by GONIO_FUZZ_MESH_EXTENSION: tests/fuzz/CMakeLists.txt builds this
// file once per format (fuzz_mesh_obj, _ply, _stl, _off), each with its own corpus.
#include "fuzz_input.h"
#include "geometry/mesh_io.h"

#include <stdexcept>

#ifndef GONIO_FUZZ_MESH_EXTENSION
#error "define GONIO_FUZZ_MESH_EXTENSION (\".obj\", \".ply\", \".stl\" or \".off\")"
#endif

using namespace gonio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fuzz::scratch_file("mesh" GONIO_FUZZ_MESH_EXTENSION, fuzz::as_text(data, size));
  geometry::TriMesh mesh;
  try {
    mesh = geometry::read_mesh_file(file.string());
  } catch (const std::runtime_error&) {
    return 0;  // the documented way to refuse a file
  }
  GONIO_FUZZ_CHECK(mesh.n_faces() > 0);
  (void)geometry::mesh_bounds(mesh);
  // Every check a sample SPEC can ask for (mesh:PATH[,periodic=1][,heightfield=0]).
  for (const geometry::MeshRequirements requirements : {geometry::MeshRequirements{true, false},
                                                         geometry::MeshRequirements{true, true},
                                                         geometry::MeshRequirements{false, false}}) {
    try {
      geometry::validate_mesh(mesh, "fuzz", requirements);
    } catch (const std::runtime_error&) {
      // a fault found and named: what validation is for
    }
  }
  return 0;
}
