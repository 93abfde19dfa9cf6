#pragma once
// From a campaign to the list of points the runner measures: a deterministic order with stable
// indices (journals and run records refer to points by index), per-point seeds, the guard's
// verdict per point, light positions shared by points, and the dry-run estimate.
//
// Points are written with θr ≥ 0 and φr in [0, 360): a detector at signed in-plane angle −θ is
// (θr = θ, φr = φi + 180), at +θ it is (θr = θ, φr = φi). All φ are wrapped to [0, 360).
#include "campaign/campaign.h"

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace gonio::campaign {

struct PlannedPoint {
  std::size_t index = 0;  // position in Plan::points; stable for a given campaign file
  std::size_t scan = 0;   // index into Campaign::scans
  Geometry geometry;      // θ ≥ 0, φ in [0, 360)
  // `merl` points: the detector is the whole hemisphere (one hemispherical tally per point);
  // theta_r and phi_r are 0 and meaningless.
  bool hemispherical = false;
  std::uint64_t rays = 0;
  std::uint32_t seed = 0;                  // point_seed(campaign seed, index)
  std::size_t light_position = 0;          // index into Plan::light_positions
  std::optional<std::string> skip_reason;  // set: the guard forbids the point; it is reported, not measured
};

// Points sharing the light direction, sample rotation and wavelength: one trace of the sample per
// light position can serve all its detector positions.
struct LightPosition {
  double theta_i_deg = 0.0, phi_i_deg = 0.0, sample_rotation_deg = 0.0, wavelength_nm = 0.0;
  std::vector<std::size_t> points;  // indices into Plan::points, ascending (skipped ones included)
  std::uint32_t seed = 0;           // light_position_seed(campaign seed, index of this light position)
};

struct Plan {
  std::vector<PlannedPoint> points;
  std::vector<LightPosition> light_positions;  // in order of first appearance

  std::size_t skipped_count() const;
  std::size_t measured_count() const { return points.size() - skipped_count(); }
  // Skip reason → how many points it skipped.
  std::map<std::string, std::size_t> skip_reasons() const;
};

// Why the instrument's collision/occlusion guard would refuse the geometry, or nothing if it is
// allowed: light or detector at or below the horizon (θ ≥ 90), or the angular separation between
// the light and detector directions under `guard_angle_deg`. For a hemispherical point only the
// light is checked. The instrument (devices/) stays the authority at run time; this is for planning.
std::optional<std::string> guard_violation(const Geometry& point, double guard_angle_deg, bool hemispherical = false);

// Angle between the light and detector directions, in degrees (stable near 0 and 180).
double light_detector_separation_deg(const Geometry& point);

// Counter-based seeds: a hash of (campaign seed, index), so any point can be re-measured alone and
// get the same random numbers, whatever ran before it.
std::uint32_t point_seed(std::uint64_t campaign_seed, std::size_t point_index);
std::uint32_t light_position_seed(std::uint64_t campaign_seed, std::size_t light_position_index);

// The most points a plan may hold, over all its scans. A million points is days of a real
// instrument at a second per point, and a plan of them takes about 150 MB; a bigger plan is a
// typo (a step of 1e-6, a range of 89001 values per axis) that would allocate until bad_alloc.
constexpr std::size_t kMaxPlanPoints = 1'000'000;

// How many points a scan plans, counted arithmetically (nothing is allocated), with the factors
// that make the count, for messages: e.g. {"89001 theta_i", "89001 theta_r"}.
struct PointCount {
  double points = 0.0;  // a double: the product of absurd factors must not overflow
  std::vector<std::string> factors;
};
PointCount count_scan_points(const Scan& scan);

// Throws std::runtime_error "FILE:LINE: ..." when the plan would exceed kMaxPlanPoints (a scan
// alone, at its [[scan]] line, or all scans together), naming the counts. plan_campaign calls it
// before allocating anything.
void check_plan_size(const Campaign& campaign);

Plan plan_campaign(const Campaign& campaign);

// Dry-run estimate: the runner visits the measured points in index order starting from home
// (every axis at 0), all axes moving at once (a move lasts as long as its slowest axis); φ axes and
// the sample rotation take the shorter way round. Motion time is divided by the time scale (time
// scale 0: instant). Exposure time is rays / rays_per_second per measured point.
struct DurationEstimate {
  double motion_s = 0.0;    // simulated-motion time (after the time scale)
  double exposure_s = 0.0;  // tracing time
  double total_s() const { return motion_s + exposure_s; }
  std::size_t moves = 0;
};

// Axis order of devices/instrument_config.h: light θ, light φ, detector θ, detector φ, sample rotation.
enum class MotionAxis : int { LightTheta = 0, LightPhi, DetectorTheta, DetectorPhi, SampleRotation };
// Seconds of real (time scale 1) time for a rest-to-rest move of `distance_deg` ≥ 0 on `axis`; the
// runner passes the instrument's trapezoidal profile (devices::TrapezoidalProfile).
using MoveTime = std::function<double(MotionAxis axis, double distance_deg)>;

DurationEstimate estimate_duration(const Plan& plan, const InstrumentProfile& instrument, const MoveTime& move_time_s,
                                   double rays_per_second);

}  // namespace gonio::campaign
