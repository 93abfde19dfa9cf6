gonio_library(gonio_campaign DEPS gonio_core gonio_config gonio_io gonio_geometry gonio_materials gonio_devices
              tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt TBB::tbb)
