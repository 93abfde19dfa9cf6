#include "campaign/plan.h"

#include "core/conventions.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>
#include <type_traits>

namespace gonio::campaign {
namespace {

double wrap_360(double deg) {
  double wrapped = std::fmod(deg, 360.0);
  if (wrapped < 0.0) wrapped += 360.0;
  if (wrapped >= 360.0) wrapped -= 360.0;  // fmod of a tiny negative number can round up to 360
  return wrapped + 0.0;                    // no −0 in output files
}

// Shortest way round between two angles, in [0, 180].
double angular_distance_deg(double a, double b) {
  const double d = wrap_360(a - b);
  return std::min(d, 360.0 - d);
}

// SplitMix64's finalizer (Steele, Lea & Flood 2014): a bijection of 64-bit words that mixes well.
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::uint32_t counter_seed(std::uint64_t campaign_seed, std::uint64_t stream, std::uint64_t index) {
  return std::uint32_t(splitmix64(splitmix64(splitmix64(campaign_seed) ^ stream) ^ index) >> 32);
}

// Every light position of a preset, θi slowest, wavelength fastest.
template <class F> void for_each_light(const LightPositions& light, F&& visit) {
  for (double theta_i : light.theta_i_deg)
    for (double phi_i : light.phi_i_deg)
      for (double rotation : light.sample_rotation_deg)
        for (double wavelength : light.wavelengths_nm) {
          Geometry g;
          g.theta_i_deg = theta_i;
          g.phi_i_deg = phi_i;
          g.sample_rotation_deg = rotation;
          g.wavelength_nm = wavelength;
          visit(g);
        }
}

constexpr double kTolerance = 1e-9;

// The in-plane detectors of one light position: the multiples k·step for |k| ≤ steps, and the
// specular −θi when it is not one of them and lies within ±max. Counted in double, so a tiny step
// is a large count rather than an int overflow.
struct InPlaneDetectors {
  double steps = 0.0;
  bool extra_specular = false;
  double count() const { return 2.0 * steps + 1.0 + (extra_specular ? 1.0 : 0.0); }
};

InPlaneDetectors in_plane_detectors(double theta_i, const InPlaneScan& scan) {
  InPlaneDetectors detectors;
  detectors.steps = std::floor(scan.theta_r_max_deg / scan.theta_r_step_deg + kTolerance);
  const double nearest_k = std::round(theta_i / scan.theta_r_step_deg);  // −θi = −k·step if it is on the grid
  const bool on_grid =
      nearest_k <= detectors.steps && std::abs(nearest_k * scan.theta_r_step_deg - theta_i) < kTolerance;
  detectors.extra_specular = !on_grid && theta_i <= scan.theta_r_max_deg;
  return detectors;
}

// Signed in-plane detector angles: multiples of the step within ±max, and the specular −θi.
std::vector<double> in_plane_signed_angles(double theta_i, const InPlaneScan& scan) {
  const InPlaneDetectors detectors = in_plane_detectors(theta_i, scan);
  const auto k_max = static_cast<long long>(detectors.steps);
  std::vector<double> angles;
  for (long long k = -k_max; k <= k_max; ++k) angles.push_back(double(k) * scan.theta_r_step_deg);
  if (detectors.extra_specular) angles.push_back(-theta_i);
  std::sort(angles.begin(), angles.end());
  return angles;
}

// The hemisphere grid beyond the normal: θr = k·step for k = 1 … theta_count, φr = j·phi_step for
// j = 0 … phi_count − 1.
struct HemisphereGrid {
  double theta_count = 0.0, phi_count = 0.0;
  double count() const { return 1.0 + theta_count * phi_count; }  // + the normal, once
};

HemisphereGrid hemisphere_grid(const HemisphereScan& scan) {
  return {std::floor((scan.theta_r_max_deg + kTolerance) / scan.theta_r_step_deg),
          std::ceil((360.0 - kTolerance) / scan.phi_r_step_deg)};
}

double light_position_count(const LightPositions& light) {
  return double(light.theta_i_deg.size()) * double(light.phi_i_deg.size()) * double(light.sample_rotation_deg.size()) *
         double(light.wavelengths_nm.size());
}

// A point count for messages: exact while a double holds it exactly, else three digits.
std::string count_text(double count) {
  return count < 1e15 ? fmt::format("{:.0f}", count) : fmt::format("{:.3g}", count);
}

std::string light_positions_text(const LightPositions& light) {
  const double count = light_position_count(light);
  return fmt::format("{} light position{}", count_text(count), count == 1.0 ? "" : "s");
}

struct Expander {
  const Campaign& campaign;
  Plan plan;
  std::map<std::tuple<double, double, double, double>, std::size_t> light_index;

  void add(std::size_t scan, Geometry g, bool hemispherical) {
    g.phi_i_deg = wrap_360(g.phi_i_deg);
    g.phi_r_deg = wrap_360(g.phi_r_deg);
    g.sample_rotation_deg = wrap_360(g.sample_rotation_deg);
    g.theta_r_deg += 0.0;
    PlannedPoint point;
    point.index = plan.points.size();
    point.scan = scan;
    point.geometry = g;
    point.hemispherical = hemispherical;
    point.rays = campaign.scans[scan].rays_per_point;
    point.seed = point_seed(campaign.seed, point.index);
    point.skip_reason = guard_violation(g, campaign.instrument.guard_angle_deg, hemispherical);
    const auto key = std::make_tuple(g.theta_i_deg, g.phi_i_deg, g.sample_rotation_deg, g.wavelength_nm);
    auto [it, inserted] = light_index.try_emplace(key, plan.light_positions.size());
    if (inserted) {
      LightPosition light;
      light.theta_i_deg = g.theta_i_deg;
      light.phi_i_deg = g.phi_i_deg;
      light.sample_rotation_deg = g.sample_rotation_deg;
      light.wavelength_nm = g.wavelength_nm;
      light.seed = light_position_seed(campaign.seed, plan.light_positions.size());
      plan.light_positions.push_back(light);
    }
    point.light_position = it->second;
    plan.light_positions[it->second].points.push_back(point.index);
    plan.points.push_back(std::move(point));
  }

  void expand(std::size_t s, const GridScan& grid) {
    std::vector<std::size_t> counter(grid.axes.size(), 0);  // an odometer: the last axis turns fastest
    while (true) {
      Geometry g;
      for (std::size_t a = 0; a < grid.axes.size(); ++a) {
        const double v = grid.axes[a].values[counter[a]];
        switch (grid.axes[a].kind) {
          case AxisKind::ThetaI: g.theta_i_deg = v; break;
          case AxisKind::PhiI: g.phi_i_deg = v; break;
          case AxisKind::ThetaR: g.theta_r_deg = v; break;
          case AxisKind::PhiR: g.phi_r_deg = v; break;
          case AxisKind::SampleRotation: g.sample_rotation_deg = v; break;
          case AxisKind::Wavelength: g.wavelength_nm = v; break;
        }
      }
      add(s, g, false);
      std::size_t a = grid.axes.size();
      while (a > 0 && ++counter[a - 1] == grid.axes[a - 1].values.size()) counter[--a] = 0;
      if (a == 0) break;
    }
  }
  void expand(std::size_t s, const ListScan& list) {
    for (const Geometry& g : list.points) add(s, g, false);
  }
  void expand(std::size_t s, const InPlaneScan& scan) {
    for_each_light(scan.light, [&](Geometry g) {
      for (double signed_theta_r : in_plane_signed_angles(g.theta_i_deg, scan)) {
        g.theta_r_deg = std::abs(signed_theta_r);
        g.phi_r_deg = signed_theta_r <= 0.0 ? g.phi_i_deg + 180.0 : g.phi_i_deg;
        add(s, g, false);
      }
    });
  }
  void expand(std::size_t s, const HemisphereScan& scan) {
    for_each_light(scan.light, [&](Geometry g) {
      g.theta_r_deg = g.phi_r_deg = 0.0;
      add(s, g, false);  // the normal, once
      const HemisphereGrid grid = hemisphere_grid(scan);
      for (long long k = 1; k <= static_cast<long long>(grid.theta_count); ++k)
        for (long long j = 0; j < static_cast<long long>(grid.phi_count); ++j) {
          g.theta_r_deg = double(k) * scan.theta_r_step_deg;
          g.phi_r_deg = double(j) * scan.phi_r_step_deg;
          add(s, g, false);
        }
    });
  }
  void expand(std::size_t s, const RetroScan& scan) {
    const double separation = campaign.instrument.guard_angle_deg + scan.margin_deg;
    for_each_light(scan.light, [&](Geometry g) {
      // In the plane of incidence towards the normal, or past it when θi < separation.
      const bool past_normal = g.theta_i_deg < separation;
      g.theta_r_deg = past_normal ? separation - g.theta_i_deg : g.theta_i_deg - separation;
      g.phi_r_deg = past_normal ? g.phi_i_deg + 180.0 : g.phi_i_deg;
      add(s, g, false);
    });
  }
  void expand(std::size_t s, const MerlScan& scan) {
    for_each_light(scan.light, [&](Geometry g) { add(s, g, true); });
  }
};

}  // namespace

std::size_t Plan::skipped_count() const {
  return std::size_t(std::count_if(points.begin(), points.end(), [](const PlannedPoint& p) { return p.skip_reason; }));
}

std::map<std::string, std::size_t> Plan::skip_reasons() const {
  std::map<std::string, std::size_t> reasons;
  for (const PlannedPoint& p : points)
    if (p.skip_reason) ++reasons[*p.skip_reason];
  return reasons;
}

double light_detector_separation_deg(const Geometry& point) {
  const glm::dvec3 light = direction_from_degrees(point.theta_i_deg, point.phi_i_deg);
  const glm::dvec3 detector = direction_from_degrees(point.theta_r_deg, point.phi_r_deg);
  return degrees_from_radians(std::atan2(glm::length(glm::cross(light, detector)), glm::dot(light, detector)));
}

std::optional<std::string> guard_violation(const Geometry& point, double guard_angle_deg, bool hemispherical) {
  if (!(point.theta_i_deg >= 0.0 && point.theta_i_deg < 90.0))
    return fmt::format("light at or below the horizon (theta_i {:g} deg)", point.theta_i_deg);
  if (hemispherical) return std::nullopt;
  if (!(point.theta_r_deg >= 0.0 && point.theta_r_deg < 90.0))
    return fmt::format("detector at or below the horizon (theta_r {:g} deg)", point.theta_r_deg);
  const double separation = light_detector_separation_deg(point);
  if (separation < guard_angle_deg - 1e-9)  // a geometry exactly at the guard angle is allowed
    return fmt::format("detector blocks the beam (separation {:.3g} deg < guard {:g} deg)", separation,
                       guard_angle_deg);
  return std::nullopt;
}

std::uint32_t point_seed(std::uint64_t campaign_seed, std::size_t point_index) {
  return counter_seed(campaign_seed, 0x706f696e74ull /* "point" */, point_index);
}

std::uint32_t light_position_seed(std::uint64_t campaign_seed, std::size_t light_position_index) {
  return counter_seed(campaign_seed, 0x6c69676874ull /* "light" */, light_position_index);
}

PointCount count_scan_points(const Scan& scan) {
  PointCount count;
  std::visit(
      [&](const auto& definition) {
        using Definition = std::decay_t<decltype(definition)>;
        if constexpr (std::is_same_v<Definition, GridScan>) {
          count.points = 1.0;
          for (const GridAxis& axis : definition.axes) {
            count.points *= double(axis.values.size());
            if (axis.values.size() > 1)
              count.factors.push_back(fmt::format("{} {}", axis.values.size(), axis_key(axis.kind)));
          }
        } else if constexpr (std::is_same_v<Definition, ListScan>) {
          count.points = double(definition.points.size());
        } else if constexpr (std::is_same_v<Definition, InPlaneScan>) {
          // The specular point may add one detector at some θi: count it per θi.
          const double others = light_position_count(definition.light) / double(definition.light.theta_i_deg.size());
          double most = 0.0;
          for (double theta_i : definition.light.theta_i_deg) {
            const double detectors = in_plane_detectors(theta_i, definition).count();
            count.points += others * detectors;
            most = std::max(most, detectors);
          }
          count.factors = {light_positions_text(definition.light),
                           fmt::format("up to {} detector positions (theta_r_step {})", count_text(most),
                                       definition.theta_r_step_deg)};
        } else if constexpr (std::is_same_v<Definition, HemisphereScan>) {
          const HemisphereGrid grid = hemisphere_grid(definition);
          count.points = light_position_count(definition.light) * grid.count();
          count.factors = {light_positions_text(definition.light),
                           fmt::format("{} detector positions (1 + {} theta_r × {} phi_r)", count_text(grid.count()),
                                       count_text(grid.theta_count), count_text(grid.phi_count))};
        } else {  // retro, merl: one point per light position
          count.points = light_position_count(definition.light);
        }
      },
      scan.definition);
  if (count.factors.size() < 2) count.factors.clear();  // a single factor is the count itself
  return count;
}

void check_plan_size(const Campaign& campaign) {
  const auto where = [&](int line) { return fmt::format("{}:{}", campaign.file.string(), line); };
  double total = 0.0;
  std::vector<std::string> terms;
  for (const Scan& scan : campaign.scans) {
    const PointCount count = count_scan_points(scan);
    if (count.points > double(kMaxPlanPoints))
      throw std::runtime_error(
          fmt::format("{}: scan '{}' has {}{} points, over the limit of {} points per "
                      "campaign (src/campaign/README.md)",
                      where(scan.line), scan.name,
                      count.factors.empty() ? "" : fmt::format("{} = ", fmt::join(count.factors, " × ")),
                      count_text(count.points), kMaxPlanPoints));
    total += count.points;
    terms.push_back(count_text(count.points));
  }
  if (total > double(kMaxPlanPoints))
    throw std::runtime_error(fmt::format("{}: the scans have {} = {} points together, over the limit of {} "
                                         "points per campaign (src/campaign/README.md)",
                                         where(campaign.scans.front().line), fmt::join(terms, " + "), count_text(total),
                                         kMaxPlanPoints));
}

Plan plan_campaign(const Campaign& campaign) {
  check_plan_size(campaign);
  Expander expander{campaign, {}, {}};
  for (std::size_t s = 0; s < campaign.scans.size(); ++s)
    std::visit([&](const auto& definition) { expander.expand(s, definition); }, campaign.scans[s].definition);
  return std::move(expander.plan);
}

DurationEstimate estimate_duration(const Plan& plan, const InstrumentProfile& instrument, const MoveTime& move_time_s,
                                   double rays_per_second) {
  DurationEstimate estimate;
  std::array<double, 5> position{0.0, 0.0, 0.0, 0.0, 0.0};  // home
  // In the runner's order, light position by light position: the instrument traces a light
  // position once and reads all its detector positions from that trace.
  for (const LightPosition& light : plan.light_positions) {
    bool traced = false;
    for (std::size_t index : light.points) {
      const PlannedPoint& point = plan.points[index];
      if (point.skip_reason) continue;
      const Geometry& g = point.geometry;
      std::array<double, 5> target{g.theta_i_deg, g.phi_i_deg, g.theta_r_deg, g.phi_r_deg, g.sample_rotation_deg};
      if (point.hemispherical) target[2] = position[2], target[3] = position[3];  // the detector arm stays put
      double move_s = 0.0;
      bool moved = false;
      for (int axis = 0; axis < 5; ++axis) {
        const bool wraps = axis == 1 || axis == 3 || axis == 4;
        const double distance = wraps ? angular_distance_deg(target[axis], position[axis])
                                      : std::abs(target[axis] - position[axis]);
        if (distance > 0.0) {
          moved = true;
          move_s = std::max(move_s, move_time_s(MotionAxis(axis), distance));
        }
      }
      position = target;
      estimate.moves += moved ? 1 : 0;
      if (instrument.time_scale > 0.0) estimate.motion_s += move_s / instrument.time_scale;
      if (!traced || point.hemispherical) estimate.exposure_s += double(point.rays) / rays_per_second;
      traced = true;
    }
  }
  return estimate;
}

}  // namespace gonio::campaign
