#include "tracer/path_tracer.h"

#include "core/conventions.h"
#include "tracer/conductor_reflectance.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/info.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#if defined(__SSE__)
#include <pmmintrin.h>
#include <xmmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace gonio::tracer {

RayFrame RayFrame::rotation_about_z(double sample_azimuth_of_scene_x_rad) {
  const double c = std::cos(sample_azimuth_of_scene_x_rad), s = std::sin(sample_azimuth_of_scene_x_rad);
  RayFrame frame;
  // glm matrices are column-major: columns are the images of the scene axes.
  frame.sample_from_scene = glm::dmat3(glm::dvec3(c, s, 0.0), glm::dvec3(-s, c, 0.0), glm::dvec3(0.0, 0.0, 1.0));
  frame.scene_from_sample = glm::transpose(frame.sample_from_scene);
  frame.sample_normal_from_scene = frame.sample_from_scene;
  frame.orthonormal = true;
  return frame;
}

EnergyTally::EnergyTally(std::size_t wavelengths)
    : escaped(wavelengths, 0.0),
      absorbed(wavelengths, 0.0),
      truncated(wavelengths, 0.0),
      missed(wavelengths, 0.0),
      leaked(wavelengths, 0.0) {}

void EnergyTally::add(const EnergyTally& other) {
  for (std::size_t w = 0; w < wavelengths(); ++w) {
    escaped[w] += other.escaped[w];
    absorbed[w] += other.absorbed[w];
    truncated[w] += other.truncated[w];
    missed[w] += other.missed[w];
    leaked[w] += other.leaked[w];
  }
  if (bounce_energy.size() < other.bounce_energy.size()) {
    bounce_energy.resize(other.bounce_energy.size(), std::vector<double>(wavelengths(), 0.0));
  }
  for (std::size_t k = 0; k < other.bounce_energy.size(); ++k) {
    for (std::size_t w = 0; w < wavelengths(); ++w) bounce_energy[k][w] += other.bounce_energy[k][w];
  }
  leaked_rays += other.leaked_rays;
  truncated_rays += other.truncated_rays;
  embree_queries += other.embree_queries;
  filtered_queries += other.filtered_queries;
  slip_retries += other.slip_retries;
  max_bounces_seen = std::max(max_bounces_seen, other.max_bounces_seen);
}

namespace {

// The ray origin after a bounce (or a wrap) is backed up by this much (× tile scale) along −d, so
// a facet through the bounce point itself (the other side of a valley line) is found at t > 0;
// the intersection filter sorts out which facets behind the bounce point may be hit. It is ~17
// float ulps of the largest coordinate, enough to cover the rounding of the float ray origin and
// of Embree's hit distance.
constexpr double kBackUpRelative = 1e-6;
// After a wrap the origin is backed up further, out of the tile where there is no geometry: a ray
// re-entering exactly through a border vertex needs it (1e-6 lets such rays slip, see the tests).
constexpr double kWrapBackUpRelative = 1e-5;
// A ray still wrapping around the tile after this many crossings travels (numerically) parallel
// to the surface, e.g. along a groove, and would wrap forever: its energy is reported as truncated.
// (A grazing 89.9° ray along 85° grooves needs ~3300 crossings to reach the valley.)
constexpr std::uint64_t kMaxWrapsPerPath = std::uint64_t{1} << 16;
// A run of queries that slipped past a vertex is asked again up to this many times, each from
// further beside the ray's line (slip_retry_offset).
constexpr int kSlipRetries = 4;
// A ray that crosses a facet from behind within this many float roundings (SurfaceScene::rounding,
// over |d·n|) of the facet's border has only touched the surface: it skimmed a ridge, and may go on.
// (A near-horizontal ray skimming the rims of a grating at their height touches one every few
// wraps, wherever its retries start.)
constexpr double kTouchRoundings = 16.0;

// Facet reflectance policies: the tracer is compiled once per policy, so F = 1 costs nothing and
// one wavelength has no spectral loop.
struct UnitReflectance {
  static constexpr bool kFresnel = false;
  std::size_t count = 1;
  std::size_t wavelengths() const { return count; }
};

// Per-bounce Fresnel (tracer/conductor_reflectance.h), evaluated for a chunk's bounces together:
// reflectance[w · count + k] for wavelength w and the chunk's k-th bounce.
struct FresnelOneWavelength {
  static constexpr bool kFresnel = true;
  ConductorReflectance fresnel;
  static constexpr std::size_t wavelengths() { return 1; }
  void reflectances(const std::vector<double>& cosines, double* reflectance) const {
    fresnel.batch(cosines.data(), cosines.size(), reflectance);
  }
};

struct FresnelSpectral {
  static constexpr bool kFresnel = true;
  std::vector<ConductorReflectance> fresnel;
  std::size_t wavelengths() const { return fresnel.size(); }
  void reflectances(const std::vector<double>& cosines, double* reflectance) const {
    for (std::size_t w = 0; w < fresnel.size(); ++w)
      fresnel[w].batch(cosines.data(), cosines.size(), reflectance + w * cosines.size());
  }
};

// Orthonormal basis around a unit vector (Duff et al., "Building an Orthonormal Basis,
// Revisited", JCGT 6(1), 2017).
void orthonormal_basis(const glm::dvec3& n, glm::dvec3& b1, glm::dvec3& b2) {
  const double sign = std::copysign(1.0, n.z);
  const double a = -1.0 / (sign + n.z);
  const double b = n.x * n.y * a;
  b1 = {1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x};
  b2 = {b, sign + n.y * n.y * a, -n.y};
}

// Cosine-weighted direction about n (Malley's method: a uniform disk point lifted to the hemisphere).
glm::dvec3 cosine_weighted_direction(const glm::dvec3& n, double u0, double u1) {
  const double radius = std::sqrt(u0), phi = 2.0 * kPi * u1;
  glm::dvec3 b1, b2;
  orthonormal_basis(n, b1, b2);
  return radius * std::cos(phi) * b1 + radius * std::sin(phi) * b2 + std::sqrt(std::max(0.0, 1.0 - u0)) * n;
}

// The offset, in lifts, of the `attempt`-th start of a run of queries asked again after a slip:
// across the ray `d`, never behind the facet of normal `n` the run starts from (0: none), and
// further out each time. (A ray within ~0.1 float rounding of a vertex may miss every triangle
// around it; a lift is 4 roundings.)
glm::dvec3 slip_retry_offset(const glm::dvec3& d, const glm::dvec3& n, int attempt) {
  glm::dvec3 side_1, side_2;
  orthonormal_basis(d, side_1, side_2);
  const glm::dvec3 across = n - glm::dot(n, d) * d;  // the part of n across the ray
  if (glm::length(across) > 1e-3) {
    side_1 = glm::normalize(across);
    side_2 = glm::cross(d, side_1);
  }
  const glm::dvec3 sides[] = {side_1, glm::normalize(side_1 + side_2), glm::normalize(side_1 - side_2), side_1};
  return (1.0 + attempt) * sides[attempt % 4];
}

// Sets flush-to-zero / denormals-are-zero for one block (Embree's recommendation), restoring the
// thread's previous mode afterwards. Every block runs under the same mode, so results stay
// independent of the thread count.
class FlushDenormals {
 public:
#if defined(__SSE__)
  FlushDenormals() : saved_(_mm_getcsr()) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~FlushDenormals() { _mm_setcsr(saved_); }

 private:
  unsigned saved_;
#endif
};

struct RunContext {
  const TraceTarget* target;
  const TraceSettings* settings;
  const SurfaceScene* scene;
  glm::dvec3 towards_surface_sample;  // −ωi
  EntryStrata strata;                 // the default entry points
  double back_up;       // after a bounce
  double wrap_back_up;  // after re-entering the tile (outside the tile there is nothing to hit)
  double seam_reach_y;  // how far in y a query goes on past a y wrap plane (SurfaceScene::y_overlap)
};

enum class Exit { None, Top, Bottom, SideX, SideY };

template <class Facets>
void trace_block(const RunContext& run, const Facets& facets, std::uint64_t first_ray, std::uint64_t end_ray,
                 EnergyTally& tally, EscapeSink* sink) {
  FlushDenormals flush_denormals;
  const SurfaceScene& scene = *run.scene;
  const TraceTarget& target = *run.target;
  const TraceSettings& settings = *run.settings;
  const std::size_t wavelengths = facets.wavelengths();
  const glm::dvec3 lower = scene.lower(), upper = scene.upper();
  const glm::dvec2 period = scene.period();
  const bool periodic = scene.periodic();
  const bool diffuse = target.response == SurfaceResponse::Lambertian;
  // A point of a periodic tile's ray, moved by whole periods into the tile (the same ray).
  const auto move_into_tile = [&](glm::dvec3& point) {
    if (point.x < lower.x || point.x >= upper.x) point.x -= period.x * std::floor((point.x - lower.x) / period.x);
    if (point.y < lower.y || point.y >= upper.y) point.y -= period.y * std::floor((point.y - lower.y) / period.y);
  };

  RayFilterState filter_state;
  FilterContext filter_context;
  rtcInitIntersectContext(&filter_context.embree);
  filter_context.rays = &filter_state;

  // Where a ray at `point` going `direction` leaves the tracer's box if it hits nothing.
  const auto box_exit = [&](const glm::dvec3& point, const glm::dvec3& direction, Exit& exit) {
    double t_exit = std::numeric_limits<double>::infinity();
    exit = Exit::None;
    const auto consider = [&](double t, Exit which) {
      if (t < t_exit) t_exit = t, exit = which;
    };
    if (direction.x > 0.0) consider((upper.x - point.x) / direction.x, Exit::SideX);
    if (direction.x < 0.0) consider((lower.x - point.x) / direction.x, Exit::SideX);
    if (direction.y > 0.0) consider((upper.y - point.y) / direction.y, Exit::SideY);
    if (direction.y < 0.0) consider((lower.y - point.y) / direction.y, Exit::SideY);
    if (direction.z > 0.0) consider((upper.z - point.z) / direction.z, Exit::Top);
    if (direction.z < 0.0) consider((lower.z - point.z) / direction.z, Exit::Bottom);
    return std::max(t_exit, 0.0);
  };
  // A query from `point`, backed up along the ray, that ends a little past where the ray leaves the
  // box (`t_exit`, by `exit`). On a surface constant along y, when that exit is a y wrap plane, it
  // goes half the scene's overlap further (SurfaceScene::y_overlap): a facet met just beyond the
  // plane, inside a triangle there, is found whatever the rounding of a ray nearly parallel to it.
  const auto make_query = [&](const glm::dvec3& point, const glm::dvec3& direction, double back_up, double t_exit,
                              Exit exit) {
    if (exit == Exit::SideY && run.seam_reach_y > 0.0) t_exit += run.seam_reach_y / std::abs(direction.y);
    const glm::dvec3 origin = point - back_up * direction;
    RTCRayHit query;
    query.ray.org_x = static_cast<float>(origin.x);
    query.ray.org_y = static_cast<float>(origin.y);
    query.ray.org_z = static_cast<float>(origin.z);
    query.ray.dir_x = static_cast<float>(direction.x);
    query.ray.dir_y = static_cast<float>(direction.y);
    query.ray.dir_z = static_cast<float>(direction.z);
    query.ray.tnear = 0.0f;
    // A little past the exit, so a hit on a facet's border edge at the wrap plane is not lost.
    // Nothing lies below the box floor, so a query leaving by it goes on without end: a ray that
    // meets a valley on the floor nearly parallel to its facets has a float t rounded by up to
    // ~1e-7·scale/|d·n| past the exit (rays grazing along a groove's valley fell through so).
    query.ray.tfar = exit == Exit::Bottom ? std::numeric_limits<float>::infinity()
                                          : static_cast<float>(back_up + t_exit + run.back_up);
    query.ray.time = 0.0f;
    query.ray.mask = 0xFFFFFFFFu;
    query.ray.id = 0;
    query.ray.flags = 0;
    query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    query.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    return query;
  };

  // Rays start in chunks: the chunk's first queries (from above the tile, in ray order, so
  // spatially coherent with the default strata) go to Embree as one coherent stream, and the
  // records of the facets they hit are fetched while the paths before them are followed.
  struct PathStart {
    RayRandomStream random{0, 0};
    RayFrame cavity_frame;
    glm::dvec3 direction{0.0}, point{0.0};
    double t_exit = 0.0;  // where the first query leaves the box if it hits nothing
    Exit exit = Exit::None;
    bool below_horizon = false;
  };
  constexpr std::size_t kChunk = 64;
  std::array<PathStart, kChunk> starts;
  std::array<RTCRayHit, kChunk> first_queries;
  RTCIntersectContext coherent_context;
  rtcInitIntersectContext(&coherent_context);
  coherent_context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;

  // Without a cavity or an incident direction per ray, every ray starts in the same direction and
  // at the same offset from the point it aims at: computed once, not per ray.
  const bool common_start = !target.frame_per_ray && !settings.incident_direction_per_ray;
  const glm::dvec3 common_direction = glm::normalize(target.frame.scene_from_sample * run.towards_surface_sample);
  // The plane the entry points lie on. A finite mesh's beam fills its bounding rectangle on the
  // sample plane, the box's floor: aimed at the box's top instead, an oblique beam lands h·tan θi
  // beside the floor, and misses a mesh taller than its width / tan θi almost entirely. A periodic
  // tile's entry points are uniform over the tile at any height; its top keeps the starts short.
  const double aim_z = periodic ? upper.z : lower.z;
  const glm::dvec3 common_offset = common_direction * ((scene.start_height() - aim_z) / common_direction.z);

  enum class Fate { Escaped, Missed, FellThrough, Truncated };
  std::array<double, kMaxWavelengths> weights;
  // A path's energy, once it has ended: into the tallies, and the escaping rays to the sink.
  const auto finish_path = [&](std::uint64_t ray, Fate fate, int bounces, const RayFrame& frame,
                               const glm::dvec3& direction) {
    switch (fate) {
      case Fate::Escaped: {
        for (std::size_t w = 0; w < wavelengths; ++w) tally.escaped[w] += weights[w];
        if (settings.tally_bounce_energy) {
          if (tally.bounce_energy.size() <= static_cast<std::size_t>(bounces)) {
            tally.bounce_energy.resize(bounces + 1, std::vector<double>(wavelengths, 0.0));
          }
          for (std::size_t w = 0; w < wavelengths; ++w) tally.bounce_energy[bounces][w] += weights[w];
        }
        if (sink) {
          const glm::dvec3 sample_direction = glm::normalize(frame.sample_from_scene * direction);
          sink->record({ray, sample_direction, bounces, std::span<const double>(weights.data(), wavelengths)});
        }
        break;
      }
      case Fate::Missed:
        for (std::size_t w = 0; w < wavelengths; ++w) tally.missed[w] += weights[w];
        break;
      case Fate::FellThrough:
        for (std::size_t w = 0; w < wavelengths; ++w) tally.leaked[w] += weights[w];
        break;
      case Fate::Truncated:
        ++tally.truncated_rays;
        for (std::size_t w = 0; w < wavelengths; ++w) tally.truncated[w] += weights[w];
        break;
    }
  };
  // Fresnel weights are applied once the chunk's paths have been followed, to all their bounces
  // together: a weight never steers a path, and evaluations that do not depend on each other
  // overlap in the core, where one between two queries (two square roots and two divisions in a
  // chain) holds it up. Each path's arithmetic and the order of the sums are unchanged.
  const bool deferred_fresnel = Facets::kFresnel && !diffuse;
  struct PathEnd {
    Fate fate = Fate::Missed;
    int bounces = 0;  // the path's cosines are the next `bounces` in the chunk's list
    glm::dvec3 direction{0.0};
  };
  std::array<PathEnd, kChunk> ends;
  std::vector<double> cosines, reflectances;  // of the chunk's bounces, in path order
  std::vector<double> path_weights;           // of the chunk's paths once they have ended
  for (std::uint64_t chunk = first_ray; chunk < end_ray; chunk += kChunk) {
    cosines.clear();
    const std::size_t chunk_rays = static_cast<std::size_t>(std::min<std::uint64_t>(kChunk, end_ray - chunk));
    for (std::size_t i = 0; i < chunk_rays; ++i) {
      const std::uint64_t ray = chunk + i;
      PathStart& start = starts[i];
      start.random = RayRandomStream(settings.seed, ray);
      start.below_horizon = false;
      RayRandomStream& random = start.random;
      // Draw order per ray: [frame point (V-cavity)], [incident direction], origin u0, u1,
      // [diffuse bounces 2 each]. Each hook draws from the ray's stream only if it wants to.
      if (target.frame_per_ray) {
        const glm::dvec2 u =
            settings.frame_point ? settings.frame_point(ray, random) : glm::dvec2(random.uniform(), random.uniform());
        start.cavity_frame = target.frame_per_ray(u);
      }
      const RayFrame& frame = target.frame_per_ray ? start.cavity_frame : target.frame;
      glm::dvec3 towards_surface = run.towards_surface_sample;
      if (settings.incident_direction_per_ray) {
        const glm::dvec3 wi = settings.incident_direction_per_ray(ray, random);
        if (!(wi.z > 0.0)) {  // from below the horizon: never reaches the sample
          start.below_horizon = true;
          first_queries[i] = make_query(glm::dvec3(0.0), glm::dvec3(0.0, 0.0, -1.0), 0.0, 0.0, Exit::None);
          first_queries[i].ray.tfar = -1.0f;  // inactive: Embree skips a ray with tfar < tnear
          continue;
        }
        towards_surface = -glm::normalize(wi);
      }
      glm::dvec3& direction = start.direction;
      direction = common_start ? common_direction : glm::normalize(frame.scene_from_sample * towards_surface);
      glm::dvec2 entry;
      if (settings.entry_point) {
        entry = settings.entry_point(ray, random);
      } else {
        const double jitter_x = random.uniform();
        entry = run.strata.point(ray, {jitter_x, random.uniform()});
      }
      // The beam is infinite for a periodic tile (entry points uniform over the tile) and fills the
      // mesh's bounding rectangle on its floor otherwise. The ray starts above every vertex, on its
      // way to the entry point (beside the box, for a finite mesh under an oblique beam).
      const glm::dvec3 aim(lower.x + entry.x * (upper.x - lower.x), lower.y + entry.y * (upper.y - lower.y), aim_z);
      glm::dvec3& point = start.point;
      point = aim + (common_start ? common_offset : direction * ((scene.start_height() - aim_z) / direction.z));
      if (periodic) move_into_tile(point);
      start.t_exit = box_exit(point, direction, start.exit);
      first_queries[i] = make_query(point, direction, 0.0, start.t_exit, start.exit);
    }
    rtcIntersect1M(scene.get(), &coherent_context, first_queries.data(), static_cast<unsigned>(chunk_rays),
                   sizeof(RTCRayHit));
    for (std::size_t i = 0; i < chunk_rays; ++i) {
      if (first_queries[i].hit.geomID != RTC_INVALID_GEOMETRY_ID) scene.prefetch(first_queries[i].hit.primID);
    }

    for (std::size_t i = 0; i < chunk_rays; ++i) {
      const std::uint64_t ray = chunk + i;
      PathStart& start = starts[i];
      if (start.below_horizon) {
        if (deferred_fresnel) {
          ends[i] = {Fate::Missed, 0, glm::dvec3(0.0)};
        } else {
          std::fill_n(weights.begin(), wavelengths, 1.0);
          finish_path(ray, Fate::Missed, 0, target.frame, glm::dvec3(0.0));
        }
        continue;
      }
      RayRandomStream& random = start.random;
      const RayFrame& frame = target.frame_per_ray ? start.cavity_frame : target.frame;
      glm::dvec3 direction = start.direction, point = start.point;
      bool first_query_done = true;  // by the chunk's stream
      std::fill_n(weights.begin(), wavelengths, 1.0);
      int bounces = 0;
      std::uint32_t previous_triangle = UINT32_MAX;
      bool near_border = false;  // the bounce point, on previous_triangle (SurfaceScene::near_border)
      double clear_radius = 0.0;  // and SurfaceScene::clear_radius there
      std::uint64_t wraps = 0;
      bool leaked = false;
      // Where the path's current run of queries began (its start, or its last bounce point): a
      // query that slipped past a vertex (`slipped`, below) may be noticed only after the ray has
      // wrapped around the tile, so the whole run is asked again, from beside its start.
      struct RunStart {
        glm::dvec3 point{0.0};
        std::uint32_t triangle = UINT32_MAX;  // the facet it lies on (none at the ray's start)
        std::uint64_t wraps = 0;
      } run_start{point, UINT32_MAX, 0};
      int slip_retries = 0;  // of the current run

      Fate fate;
      while (true) {
        if (direction.z >= 0.0 && point.z >= upper.z) {  // above every facet, going up: gone
          fate = Fate::Escaped;
          break;
        }
        // Where the ray leaves the tracer's box if it hits nothing.
        Exit exit = start.exit;
        const double t_exit = first_query_done ? start.t_exit : box_exit(point, direction, exit);

        const bool after_wrap = wraps > 0 && previous_triangle == UINT32_MAX;
        const double back_up = after_wrap ? run.wrap_back_up : (bounces > 0 ? run.back_up : 0.0);
        // Most queries first go without the filter: the first one (from above every facet), one
        // after a wrap (from outside the tile) and one from a bounce point clear of its triangle's
        // border (from the point lifted off the facet, SurfaceScene::lift). If the nearest hit is
        // then a front face beyond the back-up window and not the facet just left, or there is
        // none, the filter would have rejected nothing before it: the answer is the filtered
        // query's. Otherwise (a back face, an overhang, a grazing re-hit) the query is asked again
        // with the filter and the back-up, which also notes a leak.
        const bool lifted = previous_triangle != UINT32_MAX && !near_border;
        const bool from_above = bounces == 0 && wraps == 0;
        RTCRayHit query;
        bool filtered = false;
        const auto ask_with_filter = [&] {
          filter_state.bounce_point = point;
          filter_state.back_window = static_cast<float>(back_up);
          filter_state.previous_triangle = previous_triangle;
          filter_state.nearest_back_face_t = std::numeric_limits<float>::infinity();
          query = make_query(point, direction, back_up, t_exit, exit);
          filter_context.embree.filter = filter_hits;
          rtcIntersect1(scene.get(), &filter_context.embree, &query);
          ++tally.embree_queries;
          ++tally.filtered_queries;
          filtered = true;
        };
        if (from_above || after_wrap || lifted) {
          if (first_query_done) {
            query = first_queries[i];  // traced by the chunk's stream
          } else {
            if (lifted) {
              // The lifted origin may be up to lift·|n_i|/|d_i| further than the bounce point from
              // the plane the ray leaves the box by (axis i): the query goes that much further, or
              // a hit just inside that plane (across a valley on the box floor, say) would be lost.
              const glm::dvec3& normal = scene.normal(previous_triangle);
              const int axis = exit == Exit::SideX ? 0 : (exit == Exit::SideY ? 1 : 2);
              const double lifted_exit =
                  exit == Exit::None ? t_exit : t_exit + scene.lift() * std::abs(normal[axis] / direction[axis]);
              query = make_query(point + scene.lift() * normal, direction, 0.0, lifted_exit, exit);
              const double clear_start = scene.clear_start(clear_radius, direction);
              query.ray.tnear = std::min(query.ray.tfar, static_cast<float>(clear_start));
            } else {
              query = make_query(point, direction, back_up, t_exit, exit);
            }
            filter_context.embree.filter = nullptr;
            rtcIntersect1(scene.get(), &filter_context.embree, &query);
          }
          ++tally.embree_queries;
          const float window = lifted ? 0.0f : static_cast<float>(back_up);
          if (query.hit.geomID != RTC_INVALID_GEOMETRY_ID &&
              (query.ray.tfar < window || query.hit.primID == previous_triangle ||
               glm::dot(glm::dvec3(query.ray.dir_x, query.ray.dir_y, query.ray.dir_z),
                        scene.normal(query.hit.primID)) >= 0.0)) {
            ask_with_filter();
          }
        } else {
          ask_with_filter();
        }
        first_query_done = false;

        bool hit = query.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        std::uint32_t triangle = query.hit.primID;
        double hit_u = query.hit.u, hit_v = query.hit.v;
        double t_end = hit ? query.ray.tfar : back_up + t_exit;
        // A bounce point near its triangle's border may be closer to a valley line than the float
        // ray can resolve: the facet across the valley is intersected in double.
        if (previous_triangle != UINT32_MAX && near_border) {
          const SurfaceScene::NeighbourHit neighbour =
              scene.nearest_concave_neighbour_hit(previous_triangle, point, direction);
          // (With no Embree hit, t_end is where the ray leaves the box: 0 from a valley on its floor.)
          if (neighbour.triangle != UINT32_MAX && (!hit || back_up + neighbour.t < t_end)) {
            hit = true;
            triangle = neighbour.triangle;
            hit_u = neighbour.u, hit_v = neighbour.v;
            t_end = back_up + neighbour.t;
          }
        }

        // Did the float ray slip into the material? Embree's robust test is watertight across
        // edges, not at vertices: a ray within ~0.1 float rounding of a vertex can miss every
        // triangle around it (so can one crossing a wrap plane right at a rim on the border, whose
        // facet beyond has its edge there). The ray then goes on under the surface: it falls
        // through a periodic tile, or crosses a facet from behind (a back face beyond the facet
        // just left) before its hit, deeper inside that facet than rounding. (A ray that only
        // touched the surface, skimming a ridge within rounding, crosses it at its border.)
        const auto crossed_a_facet_from_behind = [&] {
          const float crossed = filter_state.nearest_back_face_t;
          if (!(filtered && crossed > back_up + run.back_up && crossed < t_end - run.back_up)) return false;
          const glm::dvec3 origin(query.ray.org_x, query.ray.org_y, query.ray.org_z);
          const glm::dvec3 ray_direction(query.ray.dir_x, query.ray.dir_y, query.ray.dir_z);
          const std::uint32_t facet = filter_state.nearest_back_face;
          const double touch = kTouchRoundings * scene.rounding() / std::abs(glm::dot(ray_direction, scene.normal(facet)));
          return scene.crossing_depth(facet, origin, ray_direction) > touch;
        };
        const bool slipped = hit ? crossed_a_facet_from_behind() : periodic && exit == Exit::Bottom;
        if (slipped) [[unlikely]] {
          if (slip_retries < kSlipRetries) {
            // The slip may lie before a wrap: the whole run again, from its start moved off the
            // ray's line by a lift or more, in front of the facet it leaves (if any). From a bounce
            // point its first query goes with the filter and the facets across valleys in double.
            previous_triangle = run_start.triangle;
            const glm::dvec3 off_facet =
                previous_triangle == UINT32_MAX ? glm::dvec3(0.0) : scene.normal(previous_triangle);
            point = run_start.point + slip_retry_offset(direction, off_facet, slip_retries) * scene.lift();
            if (previous_triangle == UINT32_MAX && periodic) move_into_tile(point);  // the ray's start
            wraps = run_start.wraps;
            near_border = previous_triangle != UINT32_MAX;
            clear_radius = 0.0;
            first_query_done = false;
            ++slip_retries;
            ++tally.slip_retries;
            continue;
          }
          if (hit) leaked = true;  // (no hit: it falls through, below)
        }

        if (hit) {
          if (bounces == settings.max_bounces) {
            fate = Fate::Truncated;
            break;
          }
          ++bounces;
          // A hit on a border copy lands on its tile triangle, a period away, at the same
          // barycentric coordinates: like a wrap, but Embree saw the valley as one watertight edge.
          triangle = scene.tile_triangle(triangle);
          point = scene.point_on_triangle(triangle, hit_u, hit_v);
          if (run.seam_reach_y > 0.0) {  // met past a y wrap plane: the same point of the surface a period back
            if (point.y < lower.y) point.y += period.y;
            if (point.y >= upper.y) point.y -= period.y;
          }
          near_border = scene.near_border(triangle, hit_u, hit_v);
          clear_radius = scene.clear_radius(triangle, hit_u, hit_v);
          const glm::dvec3& normal = scene.normal(triangle);  // front side = the side the ray came from
          if (diffuse) {
            const double albedo = target.lambertian_albedo;
            for (std::size_t w = 0; w < wavelengths; ++w) {
              tally.absorbed[w] += weights[w] * (1.0 - albedo);
              weights[w] *= albedo;
            }
            const double v0 = random.uniform(), v1 = random.uniform();
            const glm::dvec3 sample_normal = glm::normalize(frame.sample_normal_from_scene * normal);
            direction = glm::normalize(frame.scene_from_sample * cosine_weighted_direction(sample_normal, v0, v1));
          } else if (frame.orthonormal) {
            if constexpr (Facets::kFresnel) cosines.push_back(-glm::dot(direction, normal));
            direction = reflect_about(-direction, normal);  // unit to rounding: |r| = |d| for a unit normal
          } else {  // reflect in the sample frame: the scene frame is scaled (V-cavity)
            const glm::dvec3 sample_direction = glm::normalize(frame.sample_from_scene * direction);
            const glm::dvec3 sample_normal = glm::normalize(frame.sample_normal_from_scene * normal);
            if constexpr (Facets::kFresnel) cosines.push_back(-glm::dot(sample_direction, sample_normal));
            direction = glm::normalize(frame.scene_from_sample * reflect_about(-sample_direction, sample_normal));
          }
          previous_triangle = triangle;
          run_start = {point, triangle, wraps};
          slip_retries = 0;
          continue;
        }

        if (exit == Exit::Top) {
          fate = Fate::Escaped;
          break;
        }
        if (!periodic) {  // left the finite sample's box
          fate = bounces > 0 ? Fate::Escaped : Fate::Missed;
          break;
        }
        if (exit == Exit::Bottom) {  // fell through a periodic tile: a leak
          fate = Fate::FellThrough;
          break;
        }
        // Wrap around: re-enter the tile from the opposite side.
        point += t_exit * direction;
        if (exit == Exit::SideX) point.x = direction.x > 0.0 ? lower.x : upper.x;
        if (exit == Exit::SideY) point.y = direction.y > 0.0 ? lower.y : upper.y;
        if (exit != Exit::SideX) {  // a corner crossing wraps both axes
          if (point.x >= upper.x && direction.x > 0.0) point.x -= period.x;
          if (point.x <= lower.x && direction.x < 0.0) point.x += period.x;
        }
        if (exit != Exit::SideY) {
          if (point.y >= upper.y && direction.y > 0.0) point.y -= period.y;
          if (point.y <= lower.y && direction.y < 0.0) point.y += period.y;
        }
        previous_triangle = UINT32_MAX;
        if (++wraps > kMaxWrapsPerPath) {
          fate = Fate::Truncated;
          break;
        }
      }

      if (leaked || fate == Fate::FellThrough) ++tally.leaked_rays;
      tally.max_bounces_seen = std::max<std::uint64_t>(tally.max_bounces_seen, bounces);
      if (deferred_fresnel) {
        ends[i] = {fate, bounces, direction};
      } else {
        finish_path(ray, fate, bounces, frame, direction);
      }
    }

    if constexpr (Facets::kFresnel) {
      if (deferred_fresnel) {
        const std::size_t count = cosines.size();
        reflectances.resize(count * wavelengths);
        facets.reflectances(cosines, reflectances.data());
        // Wavelength by wavelength, so that the absorbed sum and the path's weight stay in
        // registers; each wavelength's sum still runs path by path, bounce by bounce.
        path_weights.resize(chunk_rays * wavelengths);
        for (std::size_t w = 0; w < wavelengths; ++w) {
          const double* reflectance = reflectances.data() + w * count;  // no element when no path bounced
          double absorbed = tally.absorbed[w];
          for (std::size_t i = 0; i < chunk_rays; ++i) {
            double weight = 1.0;
            for (int bounce = 0; bounce < ends[i].bounces; ++bounce, ++reflectance) {
              absorbed += weight * (1.0 - *reflectance);
              weight *= *reflectance;
            }
            path_weights[i * wavelengths + w] = weight;
          }
          tally.absorbed[w] = absorbed;
        }
        for (std::size_t i = 0; i < chunk_rays; ++i) {
          const PathEnd& end = ends[i];
          std::copy_n(&path_weights[i * wavelengths], wavelengths, weights.begin());
          const RayFrame& frame = target.frame_per_ray ? starts[i].cavity_frame : target.frame;
          finish_path(chunk + i, end.fate, end.bounces, frame, end.direction);
        }
      }
    }
  }
}

void validate(const TraceTarget& target, const TraceSettings& settings) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("trace: " + what); };
  if (!target.scene) fail("no scene to trace");
  if (settings.rays == 0) fail("the number of rays must be positive");
  const glm::dvec3& wi = settings.incident_direction;
  if (!(std::isfinite(wi.x) && std::isfinite(wi.y) && std::isfinite(wi.z)) || glm::length(wi) == 0.0) {
    fail("incident direction is not a finite non-zero vector");
  }
  if (!(wi.z > 0.0)) fail("incident direction must point above the surface (z > 0), got z = " + std::to_string(wi.z));
  if (settings.max_bounces < 1) fail("max_bounces must be at least 1, got " + std::to_string(settings.max_bounces));
  if (settings.block_size == 0) fail("block_size must be positive");
  if (settings.threads < 0) fail("threads must be >= 0, got " + std::to_string(settings.threads));
  if (settings.eta.size() > kMaxWavelengths) {
    fail("at most " + std::to_string(kMaxWavelengths) + " wavelengths, got " + std::to_string(settings.eta.size()));
  }
  for (const auto& eta : settings.eta) {
    if (!(std::isfinite(eta.real()) && std::isfinite(eta.imag()) && eta.real() > 0.0 && eta.imag() >= 0.0)) {
      fail("complex index must have n > 0 and k >= 0, got " + std::to_string(eta.real()) + " + " +
           std::to_string(eta.imag()) + "i");
    }
  }
  if (target.response == SurfaceResponse::Lambertian &&
      !(target.lambertian_albedo >= 0.0 && target.lambertian_albedo <= 1.0)) {
    fail("Lambertian albedo must be in [0, 1], got " + std::to_string(target.lambertian_albedo));
  }
}

template <class Facets>
TraceResult run_blocks(const TraceTarget& target, const TraceSettings& settings, const Facets& facets) {
  RunContext run;
  run.target = &target;
  run.settings = &settings;
  run.scene = target.scene;
  run.towards_surface_sample = -glm::normalize(settings.incident_direction);
  run.strata = default_entry_strata(*target.scene, settings.rays);
  run.back_up = kBackUpRelative * target.scene->scale();
  run.wrap_back_up = kWrapBackUpRelative * target.scene->scale();
  run.seam_reach_y = 0.5 * target.scene->y_overlap();

  const std::size_t wavelengths = facets.wavelengths();
  const std::size_t blocks = (settings.rays + settings.block_size - 1) / settings.block_size;
  std::vector<EnergyTally> block_tallies(blocks, EnergyTally(wavelengths));
  TraceResult result;
  if (settings.escape_sink) {
    result.sinks.resize(blocks);
    for (std::size_t block = 0; block < blocks; ++block) result.sinks[block] = settings.escape_sink(block);
  }
  const int threads = settings.threads > 0 ? settings.threads : tbb::info::default_concurrency();
  const auto start = std::chrono::steady_clock::now();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t block = range.begin(); block < range.end(); ++block) {
        if (settings.cancel && settings.cancel->load(std::memory_order_relaxed)) return;
        const std::uint64_t first = block * settings.block_size;
        const std::uint64_t end = std::min<std::uint64_t>(settings.rays, first + settings.block_size);
        trace_block(run, facets, first, end, block_tallies[block],
                    result.sinks.empty() ? nullptr : result.sinks[block].get());
      }
    });
  });
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (settings.cancel && settings.cancel->load()) throw TraceCancelled();

  // Sum in block order (not a parallel reduction): the same floating-point sum for any thread count.
  EnergyTally total(wavelengths);
  for (const auto& block : block_tallies) total.add(block);
  const double per_ray = 1.0 / static_cast<double>(settings.rays);
  for (auto* values : {&total.escaped, &total.absorbed, &total.truncated, &total.missed, &total.leaked}) {
    for (double& value : *values) value *= per_ray;
  }
  for (auto& per_bounce : total.bounce_energy) {
    for (double& value : per_bounce) value *= per_ray;
  }
  result.energy = std::move(total);
  result.rays = settings.rays;
  TraceUsage& used = result.used;
  used.fresnel = Facets::kFresnel && target.response == SurfaceResponse::Specular;
  used.wavelengths = wavelengths;
  used.periodic_tile = target.scene->periodic();
  used.cavity_per_ray = static_cast<bool>(target.frame_per_ray);
  used.incident_direction_per_ray = static_cast<bool>(settings.incident_direction_per_ray);
  used.response = target.response == SurfaceResponse::Lambertian ? "lambertian" : "specular";
  used.tallies = {"energy"};
  if (settings.tally_bounce_energy) used.tallies.push_back("bounce_energy");
  if (settings.escape_sink) used.tallies.push_back("escape_sink");
  used.threads = threads;
  used.blocks = blocks;
  used.block_size = settings.block_size;
  used.triangles = target.scene->triangle_count();
  used.border_copies = target.scene->border_copy_count();
  used.clear_starts = target.scene->heightfield();
  return result;
}

}  // namespace

EntryStrata default_entry_strata(const SurfaceScene& scene, std::uint64_t rays) {
  EntryStrata strata;
  if (scene.constant_along_y()) {
    strata.x = std::max<std::uint64_t>(rays, 1);
    return strata;
  }
  strata.x = std::max<std::uint64_t>(static_cast<std::uint64_t>(std::floor(std::sqrt(static_cast<double>(rays)))), 1);
  strata.y = rays / strata.x;
  return strata;
}

TraceResult trace(const TraceTarget& target, const TraceSettings& settings) {
  validate(target, settings);
  // F = 1 (no index given) skips Fresnel entirely; a diffuse bounce has no Fresnel term either
  // (the albedo is its whole reflectance, the same at every wavelength asked for).
  if (settings.eta.empty() || target.response == SurfaceResponse::Lambertian) {
    return run_blocks(target, settings, UnitReflectance{std::max<std::size_t>(settings.eta.size(), 1)});
  }
  if (settings.eta.size() == 1) return run_blocks(target, settings, FresnelOneWavelength{ConductorReflectance(settings.eta[0])});
  FresnelSpectral spectral;
  for (const auto& eta : settings.eta) spectral.fresnel.emplace_back(eta);
  return run_blocks(target, settings, spectral);
}

}  // namespace gonio::tracer
