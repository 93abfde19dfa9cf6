# Complex refractive-index tables (configs/materials/) and their interpolation.
gonio_library(gonio_materials)
