# Microsurfaces as OpenMesh triangle meshes: generators, import/export, validation, NDF.
gonio_library(gonio_geometry DEPS gonio_core gonio_numerics gonio_optics OpenMeshCore)
