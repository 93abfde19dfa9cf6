#include "measurement/detector.h"

#include <stdexcept>
#include <string>

namespace gonio::measurement {

Detector::Detector(DetectorPosition position, double aperture_half_angle_deg)
    : position_(position), aperture_half_angle_deg_(aperture_half_angle_deg) {
  if (!(position.theta_deg >= 0.0 && position.theta_deg < 90.0))
    throw std::invalid_argument("detector theta " + std::to_string(position.theta_deg) + " deg is outside [0, 90)");
  if (!std::isfinite(position.phi_deg))
    throw std::invalid_argument("detector phi must be finite");
  if (!(aperture_half_angle_deg > 0.0 && aperture_half_angle_deg <= 10.0))
    throw std::invalid_argument("detector aperture half-angle " + std::to_string(aperture_half_angle_deg) +
                                " deg is outside (0, 10]");
  direction_ = direction_from_degrees(position.theta_deg, position.phi_deg);
  const double beta = radians_from_degrees(aperture_half_angle_deg);
  const double s = std::sin(0.5 * beta);
  chord_squared_ = 4.0 * s * s;
  solid_angle_sr_ = detector_solid_angle_sr(beta);
}

}  // namespace gonio::measurement
