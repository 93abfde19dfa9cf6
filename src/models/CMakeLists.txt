# The analytic BRDF models of the shading literature, behind one interface, and their registry.
gonio_library(gonio_models DEPS gonio_core gonio_numerics gonio_optics)
