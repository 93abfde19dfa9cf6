#pragma once
// The detector of a gonioreflectometer: a circular aperture of half-angle β seen from the sample,
// centred on (θr, φr), in the far field. It accepts every escaping ray whose direction lies in the
// cone, and subtends Ω = 2π(1 − cos β) (ASTM E2387 / ISO 19986 practice: the quantity an
// instrument measures is Φ_det / (Φ_inc Ω), the cosine-corrected BRDF; the BRDF divides by cos θr).
#include "core/conventions.h"

#include <glm/glm.hpp>

namespace gonio::measurement {

// Ω = 2π(1 − cos β), written as 4π sin²(β/2) so that small apertures keep their digits.
inline double detector_solid_angle_sr(double half_angle_rad) {
  const double s = std::sin(0.5 * half_angle_rad);
  return 4.0 * kPi * s * s;
}

struct DetectorPosition {
  double theta_deg = 0.0;  // θr from the sample normal, [0, 90)
  double phi_deg = 0.0;    // φr from +x
};

class Detector {
 public:
  Detector(DetectorPosition position, double aperture_half_angle_deg);

  const DetectorPosition& position() const { return position_; }
  double aperture_half_angle_deg() const { return aperture_half_angle_deg_; }
  const glm::dvec3& direction() const { return direction_; }
  double solid_angle_sr() const { return solid_angle_sr_; }
  double cos_theta_r() const { return direction_.z; }

  // True if an escaping ray of unit direction w enters the aperture: |w − d|² ≤ 4 sin²(β/2), the
  // chord form of w·d ≥ cos β. The dot-product form compares against 1 − cos β ≈ β²/2, so a unit
  // vector stored in float (|w| = 1 ± 6e-8) shifted the accepted solid angle by ~1e-4 of itself
  // at β = 1.5° and left a systematic error of 3e-5 under every Sobol error bar. w must be unit
  // in double (normalize a float direction first).
  bool accepts(const glm::dvec3& w) const {
    const glm::dvec3 chord = w - direction_;
    return glm::dot(chord, chord) <= chord_squared_;
  }

 private:
  DetectorPosition position_;
  double aperture_half_angle_deg_;
  glm::dvec3 direction_;
  double chord_squared_;
  double solid_angle_sr_;
};

}  // namespace gonio::measurement
