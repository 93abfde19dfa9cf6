# Embree ray tracing of microsurfaces: paths, Fresnel per bounce, energy accounting.
gonio_library(gonio_tracer DEPS gonio_core gonio_optics gonio_geometry embree TBB::tbb)
# Without errno semantics std::sqrt is one instruction, so the batch Fresnel loop vectorizes
# (conductor_reflectance.cpp); nothing there reads errno. No contraction into FMA, which a
# -march with FMA would otherwise allow, so every clone rounds as the scalar form does.
set_source_files_properties(conductor_reflectance.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-ffp-contract=off")
