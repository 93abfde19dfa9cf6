// A Sobol estimate converges faster than 1/√N on a smooth case, so any systematic error in the
// measurement shows as a floor its error bar no longer covers. Flat gold under a 2° divergent beam
// with a 1.5° detector at the specular direction (closed form: validation/truths.h) at 2^20 rays:
// the error must stay within a few error bars and far below 1e-5. (A float direction tested with
// w·d ≥ cos β left 3e-5 there with error bars of 1e-7, measurement/detector.h.)
#include "validation/convergence.h"

#include <gtest/gtest.h>

#include <iostream>

using namespace gonio;

TEST(ErrorFloor, SobolErrorBarCoversTheErrorOfTheFlatConductorAtAMillionRays) {
  validation::ConvergenceSettings settings;
  settings.budgets = {1u << 20};
  const auto report = validation::run_convergence("flat-conductor", settings);
  bool found = false;
  for (const auto& row : report.rows) {
    if (row.estimator != "sobol") continue;
    found = true;
    std::cout << row.readings << " readings: rms rel. error " << row.rms_relative_error << ", mean z² " << row.mean_z2
              << "\n";
    EXPECT_LT(row.rms_relative_error, 1e-5);
    EXPECT_LT(row.mean_z2, 16.0);
  }
  EXPECT_TRUE(found);
}
