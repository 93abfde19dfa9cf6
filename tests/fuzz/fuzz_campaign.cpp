// Campaign files, as `gonio campaign --dry-run FILE` takes them: load (TOML syntax and schema,
// campaign/campaign.h), plan (campaign/plan.h), estimate the duration and write the skipped rows of
// results.csv to a string. Nothing is measured and nothing is written but the scratch copy of the
// input. The sample SPEC is checked as the loader checks it (a mesh path must name a file) but no
// sample is built: that is geometry's code, and a generated tile costs milliseconds per input.
#include "campaign/outputs.h"
#include "campaign/plan.h"
#include "devices/axis.h"
#include "devices/instrument_config.h"
#include "fuzz_input.h"

#include <cmath>
#include <stdexcept>

using namespace gonio;

namespace {

// What the header promises of every plan (plan.h): stable indices, per-point seeds, the guard's
// verdict, light positions that list their points in ascending order.
void check_plan(const campaign::Campaign& c, const campaign::Plan& plan) {
  for (std::size_t i = 0; i < plan.points.size(); ++i) {
    const campaign::PlannedPoint& point = plan.points[i];
    const campaign::Geometry& g = point.geometry;
    GONIO_FUZZ_CHECK(point.index == i);
    GONIO_FUZZ_CHECK(point.scan < c.scans.size());
    GONIO_FUZZ_CHECK(point.seed == campaign::point_seed(c.seed, i));
    GONIO_FUZZ_CHECK(g.theta_i_deg >= 0.0 && g.theta_r_deg >= 0.0);
    GONIO_FUZZ_CHECK(g.phi_i_deg >= 0.0 && g.phi_i_deg < 360.0);
    GONIO_FUZZ_CHECK(g.phi_r_deg >= 0.0 && g.phi_r_deg < 360.0);
    GONIO_FUZZ_CHECK(g.sample_rotation_deg >= 0.0 && g.sample_rotation_deg < 360.0);
    const bool refused = campaign::guard_violation(g, c.instrument.guard_angle_deg, point.hemispherical).has_value();
    GONIO_FUZZ_CHECK(point.skip_reason.has_value() == refused);
    GONIO_FUZZ_CHECK(point.light_position < plan.light_positions.size());
  }
  for (std::size_t l = 0; l < plan.light_positions.size(); ++l) {
    const campaign::LightPosition& light = plan.light_positions[l];
    GONIO_FUZZ_CHECK(light.seed == campaign::light_position_seed(c.seed, l));
    for (std::size_t k = 0; k < light.points.size(); ++k) {
      GONIO_FUZZ_CHECK(light.points[k] < plan.points.size());
      GONIO_FUZZ_CHECK(plan.points[light.points[k]].light_position == l);
      GONIO_FUZZ_CHECK(k == 0 || light.points[k - 1] < light.points[k]);
    }
  }
  GONIO_FUZZ_CHECK(plan.skipped_count() + plan.measured_count() == plan.points.size());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The dry run's motion model: the default instrument profile's trapezoidal moves.
  static const devices::InstrumentConfig profile =
      devices::load_instrument_config(devices::default_instrument_config_path());
  const auto move_time = [](campaign::MotionAxis axis, double distance_deg) {
    const auto& a = profile.axes[static_cast<int>(axis)];
    return devices::TrapezoidalProfile{distance_deg, a.max_velocity_deg_s, a.acceleration_deg_s2}.total_time_s();
  };

  campaign::Campaign c;
  try {
    c = campaign::load_campaign(fuzz::scratch_file("campaign.toml", fuzz::as_text(data, size)));
  } catch (const std::runtime_error&) {
    return 0;  // the documented way to refuse a file
  }
  const campaign::Plan plan = campaign::plan_campaign(c);
  check_plan(c, plan);
  (void)plan.skip_reasons();
  const auto estimate = campaign::estimate_duration(plan, c.instrument, move_time, 1.5e6);
  GONIO_FUZZ_CHECK(std::isfinite(estimate.total_s()) && estimate.motion_s >= 0.0 && estimate.exposure_s >= 0.0);
  (void)campaign::results_csv(plan, {});  // the skipped rows, as a run's first results.csv has them
  return 0;
}
