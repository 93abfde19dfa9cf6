# The numerical-stability report: every optics formula in double against quad precision on an
# extreme grid (stability_report.h).
gonio_library(gonio_stability DEPS gonio_core gonio_optics gonio_models fmt::fmt nlohmann_json::nlohmann_json)
