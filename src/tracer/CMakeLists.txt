# Embree ray tracing of microsurfaces: paths, Fresnel per bounce, energy accounting.
gonio_library(gonio_tracer DEPS gonio_optics gonio_materials gonio_geometry embree TBB::tbb)
# Without errno semantics std::sqrt is one instruction, so the batch Fresnel loop vectorizes
# (conductor_reflectance.cpp); nothing there reads errno.
set_source_files_properties(conductor_reflectance.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
