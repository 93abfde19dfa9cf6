# TOML files with errors that say where (FILE:LINE:COL for syntax, FILE:LINE for a value): the one
# reader under the campaign files and the instrument profile. Depends on nothing of Gonio's, so
# devices (which depends only on core) may use it.
gonio_library(gonio_config DEPS tomlplusplus::tomlplusplus fmt::fmt)
