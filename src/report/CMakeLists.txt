# The validation report of a campaign run (`gonio report`): sections read from the run directory,
# model fits run in-process, validation and convergence embedded from child gonio commands.
gonio_library(gonio_report DEPS gonio_fit gonio_geometry gonio_io nlohmann_json::nlohmann_json fmt::fmt)
