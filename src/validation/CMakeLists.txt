# The analytic truths a virtual measurement is checked against, and the validation and
# convergence runs of `gonio validate` / `gonio convergence` (src/validation/README.md).
gonio_library(gonio_validation DEPS gonio_core gonio_numerics gonio_optics gonio_materials gonio_models gonio_geometry
              gonio_tracer gonio_measurement gonio_io fmt::fmt nlohmann_json::nlohmann_json)
