// Fits of synthetic data generated from each model family recover its parameters: to tight
// tolerance without noise, and within the reported standard errors with 3 % Gaussian noise.
// A local minimum is not the answer: the defaults of every model are far from the true values.
#include "core/conventions.h"
#include "fit/fit.h"
#include "models/registry.h"
#include "synthetic_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace gonio;

namespace {

struct Case {
  std::string family;
  models::ChoiceValues choices;
  std::map<std::string, double> truth;  // fitted parameters
  std::map<std::string, double> fixed;  // held (e.g. the Fresnel index)
};

std::vector<Case> cases() {
  const std::map<std::string, double> gold = {{"eta", 0.4241}, {"kappa", 2.472}};  // Au 550 nm (J&C 1972)
  return {
      {"lambert", {}, {{"rho", 0.63}}, {}},
      {"phong", {}, {{"kd", 0.2}, {"ks", 0.45}, {"n", 35.0}}, {}},
      {"blinn-phong", {}, {{"kd", 0.15}, {"ks", 0.6}, {"n", 60.0}}, {}},
      {"cook-torrance", {{"distribution", "beckmann"}, {"fresnel", "exact"}},
       {{"kd", 0.1}, {"ks", 0.8}, {"alpha", 0.25}}, gold},
      {"cook-torrance", {{"distribution", "ggx"}, {"fresnel", "schlick"}},
       {{"kd", 0.05}, {"ks", 0.7}, {"alpha", 0.4}}, gold},
      {"ward", {}, {{"rho_d", 0.2}, {"rho_s", 0.3}, {"alpha", 0.15}}, {}},
      {"ward-balanced-aniso", {}, {{"rho_d", 0.1}, {"rho_s", 0.5}, {"alpha_x", 0.12}, {"alpha_y", 0.3}}, {}},
      // With one colour channel, metalness and colour nearly trade off (the fit reports them as not
      // constrained when both are free); the colour is held, as a measured albedo would give it.
      {"strauss", {}, {{"smoothness", 0.6}, {"metalness", 0.3}, {"transparency", 0.1}}, {{"colour", 0.7}}},
  };
}

std::string label(const Case& c) { return models::make_model(c.family, c.choices)->label(); }

fit::ModelFit fit_case(const Case& c, double relative_sigma, double* seconds = nullptr) {
  const auto model = models::make_model(c.family, c.choices);
  std::map<std::string, double> all = c.truth;
  all.insert(c.fixed.begin(), c.fixed.end());
  const auto table = gonio::testing::synthetic_table(*model, model->parameters_from(all), relative_sigma);
  fit::FitOptions options;
  options.fixed = c.fixed;
  options.log_sigma_floor = 1e-6;  // the stated σ alone, so χ² and the error bars can be checked
  const fit::ModelFit result = fit::fit_model(*model, table, options);
  if (seconds) *seconds = result.seconds;
  return result;
}

}  // namespace

TEST(FitSynthetic, NoiseFreeDataRecoversTheParametersOfEveryFamily) {
  for (const Case& c : cases()) {
    const fit::ModelFit result = fit_case(c, 0.0);
    std::cout << label(c) << ": " << result.seconds << " s, " << result.function_evaluations << " evaluations, "
              << result.starts_at_best << "/" << result.starts << " starts at the best, rms " << result.rms_error
              << "\n";
    EXPECT_LT(result.rms_error, 1e-6) << label(c);
    for (const auto& [name, truth] : c.truth)
      EXPECT_NEAR(result.value(name), truth, 1e-4 * std::max(1.0, truth)) << label(c) << " " << name;
    for (const auto& [name, value] : c.fixed) EXPECT_EQ(result.value(name), value) << label(c) << " " << name;
  }
}

TEST(FitSynthetic, NoisyDataRecoversTheParametersWithinTheirStandardErrors) {
  double sum_z2 = 0;
  int count = 0;
  for (const Case& c : cases()) {
    const fit::ModelFit result = fit_case(c, 0.03);
    EXPECT_GT(result.reduced_chi2, 0.6) << label(c);
    EXPECT_LT(result.reduced_chi2, 1.5) << label(c);
    for (const auto& [name, truth] : c.truth) {
      const double value = result.value(name), sigma = result.standard_error(name);
      ASSERT_TRUE(std::isfinite(sigma) && sigma > 0) << label(c) << " " << name << " sigma " << sigma;
      const double z = (value - truth) / sigma;
      std::cout << label(c) << " " << name << ": " << value << " ± " << sigma << " (true " << truth << ", z " << z
                << ")\n";
      EXPECT_LT(std::abs(z), 4.0) << label(c) << " " << name << ": " << value << " ± " << sigma << ", true " << truth;
      sum_z2 += z * z;
      ++count;
    }
  }
  // The error bars are honest on average, not only bounded: mean z² near 1 (χ²/ν with ν = count).
  std::cout << "mean z^2 = " << sum_z2 / count << " over " << count << " parameters\n";
  EXPECT_LT(sum_z2 / count, 2.5);
  EXPECT_GT(sum_z2 / count, 0.2);
}

TEST(FitSynthetic, WrongModelRanksBelowTheTrueOne) {
  // Data from Cook-Torrance (Beckmann) in gold: Lambert cannot explain a highlight.
  const Case truth = cases()[3];
  const auto model = models::make_model(truth.family, truth.choices);
  std::map<std::string, double> all = truth.truth;
  all.insert(truth.fixed.begin(), truth.fixed.end());
  const auto table = gonio::testing::synthetic_table(*model, model->parameters_from(all), 0.03);
  fit::FitOptions options;
  options.material = "Au";
  const fit::FitReport report = fit::fit_table(table, "lambert,cook-torrance,phong", options);
  ASSERT_EQ(report.wavelengths.size(), 1u);
  const auto& fits = report.wavelengths[0].fits;
  ASSERT_EQ(fits.size(), 8u);  // lambert, 6 cook-torrance variants, phong
  EXPECT_EQ(fits.front().label, model->label());
  EXPECT_EQ(fits.back().label, "lambert");
  EXPECT_GT(fits.back().reduced_chi2, 100 * fits.front().reduced_chi2);
  for (std::size_t i = 1; i < fits.size(); ++i) EXPECT_LE(fits[i - 1].reduced_chi2, fits[i].reduced_chi2);
  // The material fixes eta and kappa at gold's index at 550 nm.
  EXPECT_NEAR(fits.front().value("eta"), 0.4241, 1e-3);
  EXPECT_TRUE(fits.front().parameters[3].fixed);
  EXPECT_TRUE(std::isnan(fits.front().standard_error("eta")));
}

TEST(FitSynthetic, PerfectMirrorIndexHasUnitReflectance) {
  // --material none holds Cook-Torrance's index at 0.01 + 1000i: F within 1e-4 of 1.
  const auto model = models::make_model("cook-torrance", {{"distribution", "beckmann"}, {"fresnel", "exact"}});
  const auto f1 = models::make_model("microfacet", {{"distribution", "beckmann"}, {"masking", "vcavity"}});
  const std::complex<double> index = fit::fixed_index_for("none", 550);
  const std::vector<double> p = {0.0, 1.0, 0.3, index.real(), index.imag()};
  for (double theta_i : {0.0, 45.0, 80.0, 89.0})
    for (double theta_o : {0.0, 30.0, 70.0, 89.0}) {
      const glm::dvec3 wi = direction_from_degrees(theta_i, 0), wo = direction_from_degrees(theta_o, 180);
      const double reference = f1->evaluate(std::vector<double>{0.3}, wi, wo);
      EXPECT_NEAR(model->evaluate(p, wi, wo), reference, 1e-4 * reference) << theta_i << " " << theta_o;
    }
}

TEST(FitSynthetic, ModelSelectionDropsAnisotropicModelsForInPlaneData) {
  fit::MeasurementTable in_plane;
  for (double theta_r = 0; theta_r <= 60; theta_r += 10)
    in_plane.points.push_back(fit::measured_point(30, 0, theta_r, 180, 0, 550, 0.3, 0.01));
  const fit::ModelSelection all = fit::select_models("", in_plane);
  for (const auto& model : all.models) EXPECT_TRUE(model->isotropic()) << model->label();
  EXPECT_EQ(all.models.size() + all.notes.size(), models::all_model_variants().size());
  EXPECT_THROW(fit::select_models("ward-aniso", in_plane), std::invalid_argument);
  EXPECT_THROW(fit::select_models("no-such-model", in_plane), std::invalid_argument);
  const auto one = fit::select_models("cook-torrance(distribution=ggx, fresnel=exact), lambert", in_plane);
  ASSERT_EQ(one.models.size(), 2u);
  EXPECT_EQ(one.models[0]->label(), "lambert");  // registry order
  // A second plane azimuth (sample rotated by 90°) constrains anisotropy.
  in_plane.points.push_back(fit::measured_point(30, 0, 30, 180, 90, 550, 0.3, 0.01));
  EXPECT_TRUE(fit::constrains_anisotropy(in_plane));
}
