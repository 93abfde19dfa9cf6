#pragma once
// A campaign's results.csv read back as the table a fit works on: one row per measured point with
// the directions in the sample frame, the fitted quantity and its standard uncertainty.
//
// Which quantity: `brdf` (default), `single_bounce_brdf`, `multiple_bounce_brdf` or
// `cosine_corrected_brdf`. results.csv carries standard errors for `brdf`, `single_bounce_brdf` and
// `multiple_bounce_brdf`; files without the last two columns, and the cosine-corrected BRDF, get
//   σ(single or multiple) = σ(brdf) · sqrt(component / brdf)   (counting statistics: the variance
//                                                               of a tally scales with its mean),
//   σ(cosine_corrected)   = σ(brdf) · cos θr.
// These are stated approximations, used only when the file has no `<quantity>_stderr` column (the
// tracer's replicate spread of that component); the fit's uncertainty floor (fit.h) keeps them
// from being the only weight.
//
// Detection limit. A detector that saw nothing reads 0 with a replicate spread of 0, which is not
// an uncertainty of 0: a reading of 0 hits is as consistent with one expected hit as with none.
// With the file's `rays` and `solid_angle_sr` columns each point carries the BRDF that one
// detected ray of unit weight makes, 1/(rays Ω cos θr) (1/(rays Ω) for the cosine-corrected
// BRDF), and the fit never weights a point as more certain than that (fit.h). Without it a fit
// is pulled toward lobes that vanish where the detector happened to see nothing: Cook-Torrance on
// the vcavity-validation campaign (α = 0.3) gave α = 0.2915 ± 0.0011, ks = 0.963 ± 0.006.
#include <glm/glm.hpp>

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace gonio::fit {

struct MeasuredPoint {
  double theta_i_deg = 0, phi_i_deg = 0, theta_r_deg = 0, phi_r_deg = 0;
  double sample_rotation_deg = 0;
  double wavelength_nm = 0;
  glm::dvec3 wi{0, 0, 1}, wo{0, 0, 1};  // sample frame (light and detector at φ − ψ)
  double value = 0;                     // the fitted quantity, 1/sr
  double standard_error = 0;            // its standard uncertainty, 1/sr (0: unknown)
  double detection_limit = 0;           // the quantity one detected unit-weight ray makes, 1/sr (0: unknown)
  std::size_t line = 0;                 // line in the file (1 = header), 0 when not from a file
};

struct MeasurementTable {
  std::string source;    // file name, for messages and reports
  std::string quantity;  // the column fitted
  std::vector<MeasuredPoint> points;
  std::size_t skipped_rows = 0;  // status "skipped:..." (the guard refused the point)
  std::size_t failed_rows = 0;   // status "failed:..." (or any status other than ok/skipped)
  std::map<std::string, std::size_t> status_counts;  // every status text that is not ok → rows
};

// The quantities a table can be read for.
const std::vector<std::string>& fittable_quantities();

// Reads results.csv (columns as campaign::results_csv_columns(); extra columns are ignored).
// Rows whose status is not "ok" are skipped and counted. std::runtime_error naming file:line and
// the column for: a missing column, an empty file or one without ok rows, a value that is empty,
// not a number or NaN/inf on an ok row, an angle out of range (θi in [0, 90), θr in [0, 90],
// φ in [0, 360]), a negative BRDF or uncertainty. std::invalid_argument for an unknown quantity.
MeasurementTable read_results_csv(const std::filesystem::path& file, const std::string& quantity = "brdf");

// The direction pair of one row (sample frame, ψ = sample rotation), shared with the synthetic
// data of the tests.
MeasuredPoint measured_point(double theta_i_deg, double phi_i_deg, double theta_r_deg, double phi_r_deg,
                             double sample_rotation_deg, double wavelength_nm, double value, double standard_error);

// 1/(rays Ω cos θr): the BRDF of one detected unit-weight ray (cos_theta_r = 1 for the
// cosine-corrected BRDF).
double detection_limit(double rays, double solid_angle_sr, double cos_theta_r);

// Distinct wavelengths of the table, ascending.
std::vector<double> wavelengths(const MeasurementTable& table);
// The rows at one wavelength.
MeasurementTable at_wavelength(const MeasurementTable& table, double wavelength_nm);

// True when the data says something about a BRDF's dependence on azimuth in the sample frame:
// some point lies out of the plane of incidence (φr − φi not 0° or 180°, θi and θr > 0), or the
// planes of incidence lie at more than one azimuth φi − ψ (mod 180°). Only then are anisotropic
// models fitted by default: with one in-plane azimuth their second roughness is not constrained.
bool constrains_anisotropy(const MeasurementTable& table);

}  // namespace gonio::fit
