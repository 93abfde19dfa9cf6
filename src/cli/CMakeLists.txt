# The gonio executable: every cmd_*.cpp here is a subcommand (compiled into the executable, not
# a library, so their static registrations are never dropped by the linker).
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(gonio ${cli_sources})
target_link_libraries(gonio PRIVATE gonio_core gonio_numerics gonio_optics gonio_materials gonio_models gonio_stability
                      gonio_tracer gonio_measurement gonio_campaign gonio_geometry gonio_devices gonio_detector gonio_io gonio_fit gonio_validation gonio_report
                      CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
set_target_properties(gonio PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
