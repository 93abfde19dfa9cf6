// The known-answer fit: the tracer's single-bounce BRDF of Heitz's V-cavity ensemble
// (Beckmann, α = 0.3) in gold at 550 nm is exactly Cook-Torrance with the V-cavity G (Heitz 2014,
// JCGT 3(2)), so fitting cook-torrance(beckmann, exact) to it must recover α within the reported
// uncertainty — with gold's index held, and with the index free. With multiple bounces included
// (the `brdf` column) the same model fits measurably worse: that gap is what the report shows.
#include "common/traced_sample.h"
#include "fit/fit.h"
#include "measurement/measurement.h"
#include "materials/material.h"
#include "models/registry.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iostream>

using namespace gonio;

namespace {

constexpr double kTrueAlpha = 0.3;

struct SimulatedTables {
  fit::MeasurementTable single_bounce, all_bounces;
  double seconds = 0;
};

// In-plane curves at θi = 0°, 30°, 60° and an out-of-plane ring at θi = θr = 40°.
SimulatedTables simulate(std::uint64_t rays) {
  const auto started = std::chrono::steady_clock::now();
  gonio::testing::TracedSampleFixture fixture("vcavity:distribution=beckmann,alpha=0.3");
  SimulatedTables tables;
  tables.single_bounce.source = tables.all_bounces.source = "vcavity beckmann 0.3, Au 550 nm";
  tables.single_bounce.quantity = "single_bounce_brdf";
  tables.all_bounces.quantity = "brdf";
  auto measure_light = [&](double theta_i, const std::vector<measurement::DetectorPosition>& detectors) {
    measurement::MeasurementSettings settings;
    settings.beam = {theta_i, 0.0};
    settings.detectors = detectors;
    settings.aperture_half_angle_deg = 1.0;
    settings.rays = rays;
    settings.seed = 2014;
    settings.eta = {materials::find_material("Au").index_at(550.0)};
    settings.wavelengths_nm = {550.0};
    for (const auto& reading : measurement::measure(fixture.sample, settings).readings) {
      const double theta_r = reading.position.theta_deg, phi_r = reading.position.phi_deg;
      // A detector that saw nothing is as uncertain as one detected ray (fit/measurement_table.h).
      const double limit = fit::detection_limit(static_cast<double>(rays), reading.solid_angle_sr,
                                                std::cos(radians_from_degrees(theta_r)));
      auto point = [&](const measurement::Estimate& f) {
        fit::MeasuredPoint p = fit::measured_point(theta_i, 0, theta_r, phi_r, 0, 550, f.value, f.standard_error);
        p.detection_limit = limit;
        return p;
      };
      tables.single_bounce.points.push_back(point(reading.single_bounce_brdf));
      tables.all_bounces.points.push_back(point(reading.brdf));
    }
  };
  for (double theta_i : {0.0, 30.0, 60.0}) {
    std::vector<measurement::DetectorPosition> detectors;
    for (double theta_r = 0; theta_r <= 80; theta_r += 5) {
      if (std::abs(theta_r - theta_i) >= 5) detectors.push_back({theta_r, 0});  // not at the retro direction
      if (theta_r > 0) detectors.push_back({theta_r, 180});
    }
    measure_light(theta_i, detectors);
  }
  std::vector<measurement::DetectorPosition> ring;
  for (double phi_r = 20; phi_r <= 340; phi_r += 20) ring.push_back({40, phi_r});
  measure_light(40, ring);
  tables.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return tables;
}

const SimulatedTables& tables() {
  static const SimulatedTables simulated = simulate(400000);
  return simulated;
}

const auto& cook_torrance() {
  static const auto model = models::make_model("cook-torrance", {{"distribution", "beckmann"}, {"fresnel", "exact"}});
  return *model;
}

void print(const char* what, const fit::ModelFit& fit) {
  std::cout << what << ": " << fit.label << " chi2_red " << fit.reduced_chi2 << ", rms e " << fit.rms_error << ", "
            << fit.seconds << " s:";
  for (const auto& p : fit.parameters)
    std::cout << " " << p.name << " = " << p.value << (p.fixed ? " (held)" : " ± " + std::to_string(p.standard_error));
  std::cout << "\n";
}

}  // namespace

TEST(VCavityKnownAnswer, CookTorranceRecoversAlphaFromSingleBounceDataInGold) {
  std::cout << "simulated " << tables().single_bounce.points.size() << " readings in " << tables().seconds << " s\n";
  fit::FitOptions options;
  options.material = "Au";
  options.fixed = {{"kd", 0.0}};  // no diffuse term in a single reflection
  const fit::ModelFit fit = fit::fit_model(cook_torrance(), tables().single_bounce, options);
  print("single bounce, index held", fit);
  const double alpha = fit.value("alpha"), sigma = fit.standard_error("alpha");
  ASSERT_TRUE(std::isfinite(sigma));
  EXPECT_LT(sigma, 0.01);  // a real measurement of α, not a wide error bar that anything fits in
  EXPECT_LT(std::abs(alpha - kTrueAlpha), 3 * sigma) << alpha << " ± " << sigma;
  EXPECT_NEAR(fit.value("ks"), 1.0, 0.03);  // F D G is the whole single-bounce BRDF
  EXPECT_LT(fit.reduced_chi2, 3.0);          // the right model explains the data to its noise
}

TEST(VCavityKnownAnswer, CookTorranceRecoversAlphaWithTheIndexFree) {
  fit::FitOptions options;
  options.fixed = {{"kd", 0.0}, {"ks", 1.0}};
  const fit::ModelFit fit = fit::fit_model(cook_torrance(), tables().single_bounce, options);
  print("single bounce, index free", fit);
  const double alpha = fit.value("alpha"), sigma = fit.standard_error("alpha");
  ASSERT_TRUE(std::isfinite(sigma));
  EXPECT_LT(std::abs(alpha - kTrueAlpha), 3 * sigma) << alpha << " ± " << sigma;
  // The index is weakly constrained by F(θd) over 0-60°; where the fit claims an uncertainty, gold's
  // index must lie within it.
  const std::complex<double> gold = materials::find_material("Au").index_at(550.0);
  for (const auto& [name, truth] : {std::pair{"eta", gold.real()}, std::pair{"kappa", gold.imag()}}) {
    const double value = fit.value(name), error = fit.standard_error(name);
    if (std::isfinite(error)) {
      EXPECT_LT(std::abs(value - truth), 4 * error) << name << " " << value << " ± " << error;
    }
  }
}

TEST(VCavityKnownAnswer, MultipleBouncesMakeTheSingleScatteringModelFitWorse) {
  fit::FitOptions options;
  options.material = "Au";
  options.fixed = {{"kd", 0.0}};
  const fit::ModelFit single = fit::fit_model(cook_torrance(), tables().single_bounce, options);
  const fit::ModelFit all = fit::fit_model(cook_torrance(), tables().all_bounces, options);
  print("all bounces", all);
  EXPECT_GT(all.reduced_chi2, 2 * single.reduced_chi2);
  EXPECT_GT(all.rms_error, single.rms_error);
}
