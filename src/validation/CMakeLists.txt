# The analytic truths a virtual measurement is checked against, and the validation and
# convergence runs of `gonio validate` / `gonio convergence` (src/validation/README.md).
gonio_library(gonio_validation DEPS gonio_measurement gonio_models gonio_materials gonio_io gonio_geometry gonio_numerics
              fmt::fmt nlohmann_json::nlohmann_json)
