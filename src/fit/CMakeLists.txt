gonio_library(gonio_fit DEPS gonio_models gonio_materials gonio_io Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt TBB::tbb)
