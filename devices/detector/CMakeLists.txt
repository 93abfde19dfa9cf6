# The instrument's real detector: the tracer and the instrument equation behind the
# MeasurementBackend seam. Its own library so that the Modbus instrument builds and tests alone.
gonio_library(gonio_detector DEPS gonio_core gonio_devices gonio_geometry gonio_materials gonio_tracer gonio_measurement
              fmt::fmt)
