#pragma once
// Fitting the analytic models of src/models to a measurement table by nonlinear least squares.
//
// The error metric (Ngan, Durand & Matusik 2005, "Experimental Analysis of BRDF Models", EGSR,
// §4: cosine-weighted and in log space, so the highlight does not outweigh the rest of the lobe):
//
//   e_k = ln(1 + f_data,k cos θr,k) − ln(1 + f_model,k cos θr,k)
//
// weighted by the measurement uncertainty carried into that space,
//
//   r_k = e_k / s_k,   s_k = sqrt( (σ_k cos θr,k / (1 + f_data,k cos θr,k))² + floor² ),
//
// where σ_k is the standard error of f_data,k, at least the detection limit of the point (one
// detected ray, measurement_table.h) added in quadrature, and `floor` (FitOptions::log_sigma_floor, default
// 1e-3, i.e. 0.1 % of 1 + f cos θr) keeps points with zero or tiny uncertainty (a detector that saw
// nothing, noise-free synthetic data) from dominating. The fit minimizes χ² = Σ r_k².
//
// Reported per model: rms_error and max_error are √mean e_k² and max |e_k| (unweighted, in the
// metric's log space); rms/max_relative_error are the same for (f_model − f_data)/f_data over the
// points with f_data > 0; reduced χ² = χ² / (N − free parameters).
//
// Parameter uncertainty: the covariance is (JᵀJ)⁻¹ · max(1, χ²_red), J = ∂r/∂p at the optimum in
// the model's own parameters (central differences). Without misfit (χ²_red ≤ 1) it is the plain
// propagation of the stated σ; with misfit it is inflated by χ²_red (as when the σ are
// underestimated), so a wrong model does not claim precise parameters. A parameter at a bound,
// held fixed, or in a direction the data does not constrain (JᵀJ singular there) has no standard
// error (NaN).
//
// Solver: Eigen's Levenberg-Marquardt (MINPACK lmder) on unbounded variables x, with each bounded
// parameter a smooth function of x: p = lo + (hi − lo)·s(x), s the logistic function, or the same
// in log p for parameters spanning decades (alpha, exponents, the index). Several starts: the
// model's defaults, then a Halton sequence over the box (in the same linear/log coordinates),
// max(FitOptions::starts, 4 × free parameters) in all;
// the best χ² is reported, with how many starts reached it.
#include "fit/measurement_table.h"
#include "models/brdf_model.h"

#include <complex>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace gonio::fit {

struct FitOptions {
  // Parameters held at a value instead of fitted, by name, for every model that has them.
  std::map<std::string, double> fixed;
  // The sample's known material (configs/materials name, or "none" for F = 1): holds eta and kappa
  // at its index at the data's wavelength (fixed_index_for). Empty: the index is fitted.
  std::string material;
  // Starts per model: max(starts, 4 × free parameters): the defaults + Halton points.
  int starts = 8;
  double log_sigma_floor = 1e-3;
  int max_function_evaluations = 2000;  // per start
  std::vector<double> albedo_theta_i_deg = {0, 30, 60, 80};
};

// The metric of one point: e and the weight s (see above).
double log_error(double data, double model, double cos_theta_r);
double log_sigma(const MeasuredPoint& point, double floor);

struct ParameterEstimate {
  std::string name;
  double value = 0;
  double standard_error = 0;  // NaN when fixed, at a bound or not identifiable
  bool fixed = false;
  bool at_bound = false;
};

struct ModelFit {
  std::string label;   // e.g. "cook-torrance(distribution=beckmann, fresnel=exact)"
  std::string family;  // e.g. "cook-torrance"
  models::ChoiceValues choices;  // make_model(family, choices) rebuilds the model
  std::vector<ParameterEstimate> parameters;
  double wavelength_nm = 0;
  std::size_t points = 0;
  std::size_t free_parameters = 0;
  double chi2 = 0, reduced_chi2 = 0;
  double rms_error = 0, max_error = 0;                    // log space (metric)
  double rms_relative_error = 0, max_relative_error = 0;  // (f_model − f_data)/f_data, f_data > 0
  std::vector<std::pair<double, double>> albedo;          // (θi deg, directional albedo)
  bool reciprocal = false, energy_bounded = false, isotropic = true;
  int starts = 0, starts_at_best = 0;  // starts run, and those within 1e-6 of the best χ²
  int function_evaluations = 0;
  double seconds = 0;
  std::vector<double> model_values;  // f_model at each point of the table, in order
  std::vector<double> residuals;     // r_k, in order

  double value(const std::string& parameter) const;           // std::invalid_argument if absent
  double standard_error(const std::string& parameter) const;  // idem
  std::vector<double> parameter_values() const;
};

// The complex index eta + i kappa that FitOptions::material holds at a wavelength: the table's
// n + ik, or for "none" (a perfect mirror, F = 1) 0.01 + 1000i, whose exact Fresnel reflectance is
// above 1 − 1e-4 at every angle. std::invalid_argument / std::out_of_range naming the material.
std::complex<double> fixed_index_for(const std::string& material, double wavelength_nm);

// Fits one model to the points (one wavelength). Throws std::invalid_argument if a fixed value is
// outside the parameter's bounds, or the table has no more points than free parameters.
ModelFit fit_model(const models::BrdfModel& model, const MeasurementTable& table, const FitOptions& options);

// The models named in `list` (comma-separated family names such as "cook-torrance", which take
// every variant, or labels such as "cook-torrance(distribution=ggx, fresnel=exact)"; empty: every
// variant of all_model_variants()). Anisotropic variants are dropped (with a note) when the data
// does not constrain anisotropy (constrains_anisotropy), unless named explicitly, which is then an
// error. std::invalid_argument naming an unknown model.
struct ModelSelection {
  std::vector<std::unique_ptr<models::BrdfModel>> models;
  std::vector<std::string> notes;  // models left out and why
};
ModelSelection select_models(const std::string& list, const MeasurementTable& table);

// Every selected model fitted at each wavelength of the table (models in parallel), best first
// (ascending reduced χ²).
struct WavelengthFit {
  double wavelength_nm = 0;
  std::size_t points = 0;
  std::vector<ModelFit> fits;
  double seconds = 0;
};
struct FitReport {
  std::string source, quantity;
  std::size_t skipped_rows = 0, failed_rows = 0;
  std::vector<std::string> notes;
  std::vector<WavelengthFit> wavelengths;
  FitOptions options;
};
FitReport fit_table(const MeasurementTable& table, const std::string& model_list, const FitOptions& options);

// The metric and uncertainty definitions above in one paragraph, for reports.
std::string metric_description(const FitOptions& options);

}  // namespace gonio::fit
