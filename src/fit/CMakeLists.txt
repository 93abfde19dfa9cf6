gonio_library(gonio_fit DEPS gonio_core gonio_materials gonio_models gonio_io Eigen3::Eigen TBB::tbb
              nlohmann_json::nlohmann_json fmt::fmt)
