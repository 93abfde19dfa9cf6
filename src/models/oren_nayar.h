#pragma once
// Oren & Nayar 1994, "Generalization of Lambert's reflectance model" (SIGGRAPH '94, 239-246): a
// surface of long symmetric V-cavities with Lambertian facets of albedo ρ, the facet slope angle
// θa Gaussian with standard deviation σ and the cavities' azimuths uniform; masking, shadowing and
// interreflection between the two facets of a cavity included.
//   α = max(θi, θo), β = min(θi, θo), cos Δφ = cos(φo − φi).
// Full model (the paper's eqs. 26-30, functional approximations fitted to its numerical integral):
//   f = L1 + L2 per unit irradiance,
//   L1 = ρ/π [C1 + cos Δφ C2 tan β + (1 − |cos Δφ|) C3 tan((α + β)/2)],
//   C1 = 1 − 0.5 σ²/(σ² + 0.33),
//   C2 = 0.45 σ²/(σ² + 0.09) sin α                     (cos Δφ ≥ 0),
//        0.45 σ²/(σ² + 0.09) (sin α − (2β/π)³)         (cos Δφ < 0),
//   C3 = 0.125 σ²/(σ² + 0.09) (4αβ/π²)²,
//   L2 = 0.17 ρ²/π σ²/(σ² + 0.13) [1 − cos Δφ (2β/π)²]  (the two-bounce interreflection).
// Qualitative model (the paper's eq. 30, one bounce, C3 dropped):
//   f = ρ/π [A + B max(0, cos Δφ) sin α tan β],  A = 1 − 0.5 σ²/(σ² + 0.33),  B = 0.45 σ²/(σ² + 0.09).
// L1's bracket is clamped at 0: the fitted C2 makes it negative at grazing forward scatter for σ ≳ 38°.
// σ = 0 gives Lambert's ρ/π in both. σ is an angle: its parameter is given in degrees.
#include "models/brdf_model.h"

#include <glm/glm.hpp>

namespace gonio::models {

// The full model's two terms at (ωi, ωo), per unit irradiance (1/sr): L1, the light reflected once
// inside a cavity, and L2, the light reflected twice; σ in radians.
struct OrenNayarTerms {
  double single_bounce = 0.0;     // L1
  double interreflection = 0.0;   // L2
};
OrenNayarTerms oren_nayar_terms(double rho, double sigma_rad, const glm::dvec3& wi, const glm::dvec3& wo);

std::unique_ptr<BrdfModel> make_oren_nayar();
std::unique_ptr<BrdfModel> make_oren_nayar_qualitative();

}  // namespace gonio::models
