#pragma once
// Run options for tests that run campaigns in-process: the embedded instruments get the tracer's
// detector, as `gonio campaign` gives them.
#include "campaign/runner.h"
#include "devices/detector/tracer_backend.h"

namespace gonio::testing {

inline campaign::RunOptions tracer_run_options() {
  campaign::RunOptions options;
  options.embedded_backend = devices::tracer_backend_factory();
  return options;
}

}  // namespace gonio::testing
