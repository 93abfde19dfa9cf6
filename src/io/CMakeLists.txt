gonio_library(gonio_io DEPS fmt::fmt)
