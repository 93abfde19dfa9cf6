# The mock instrument: axes and motion, the Modbus register map, server and client.
# No dependency on the tracer: the measurement is a MeasurementBackend plugged in by the caller
# (gonio serve; gonio campaign through campaign::RunOptions), so the instrument builds and tests
# on its own.
gonio_library(gonio_devices DEPS gonio_core gonio_config PkgConfig::MODBUS Threads::Threads
              spdlog::spdlog fmt::fmt tomlplusplus::tomlplusplus)
add_subdirectory(detector)
