#pragma once
// Synthetic measurement tables generated from an analytic model: the geometry of a small campaign
// (in-plane curves at four θi plus an out-of-plane ring), noise-free or with multiplicative
// Gaussian noise of stated relative σ (deterministic seed).
#include "fit/measurement_table.h"
#include "models/brdf_model.h"

#include <random>

namespace gonio::testing {

inline fit::MeasurementTable synthetic_table(const models::BrdfModel& model, const std::vector<double>& parameters,
                                             double relative_sigma, std::uint64_t seed = 7) {
  fit::MeasurementTable table;
  table.source = "synthetic:" + model.label();
  table.quantity = "brdf";
  const auto brdf = model.bind(parameters);
  std::mt19937_64 generator(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto add = [&](double theta_i, double theta_r, double phi_r) {
    fit::MeasuredPoint point = fit::measured_point(theta_i, 0.0, theta_r, phi_r, 0.0, 550.0, 0.0, 0.0);
    const double f = brdf->evaluate(point.wi, point.wo);
    point.value = relative_sigma > 0 ? f * (1.0 + relative_sigma * normal(generator)) : f;
    point.value = std::max(point.value, 0.0);
    point.standard_error = relative_sigma * f;
    table.points.push_back(point);
  };
  for (double theta_i : {0.0, 20.0, 40.0, 60.0})
    for (double theta_r = 0.0; theta_r <= 80.0; theta_r += 5.0) {
      add(theta_i, theta_r, 180.0);
      if (theta_r > 0) add(theta_i, theta_r, 0.0);
    }
  for (double phi_r = 10.0; phi_r < 360.0; phi_r += 20.0) add(40.0, 40.0, phi_r);
  return table;
}

}  // namespace gonio::testing
