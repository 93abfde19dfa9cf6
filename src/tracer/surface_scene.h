#pragma once
// One microsurface tile as an Embree scene, built once per sample.
//
// The mesh is moved so the tile centre is at the origin (floats keep their precision where the
// geometry is) and rounded to float once; the per-triangle planes the tracer uses in double
// precision are computed from those same float vertices, so the double geometry and Embree's
// geometry are the same surface.
//
// Facing: a triangle's front side is the side its winding normal points to (the mesh is flipped
// as a whole if its area-weighted mean normal points down). Light travels on the front side only,
// so an intersection filter rejects every back-face candidate: this removes self-intersection with
// the facet just left (and with coplanar neighbours) without any origin offset along the normal,
// which is what leaks in narrow valleys. Only away from a triangle's border, where a small offset
// cannot cross a neighbour's plane, does a bounce query start offset and go without the filter
// (lift(), near_border()).
//
// A periodic tile whose border is a valley also holds copies of the facets across it (see
// border_copy_count()), so that valley is a watertight edge like any other.
#include "geometry/mesh.h"
#include "tracer/embree_device.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace gonio::tracer {

// Where the tile is, in the mesh's own (tile-frame) coordinates.
struct TileBounds {
  bool periodic = false;     // the mesh is one tile of a surface repeated over x and y
  glm::dvec2 tile_min{0.0};  // periodic: the tile is [tile_min, tile_min + tile_size]
  glm::dvec2 tile_size{0.0};
  double z_min = 0.0, z_max = 0.0;
  // Every face faces up and no two overlap seen from above (geometry::Microsurface::heightfield):
  // then bounce queries may start clear of the bounce point (SurfaceScene::clear_start).
  bool heightfield = false;
};

// What the intersection filter needs to know about the ray it filters (indexed by RTCRay::id).
struct RayFilterState {
  glm::dvec3 bounce_point{0.0};  // the point the ray left (scene coordinates), before the back-up
  double back_window = 0.0;      // hits with t < back_window lie behind bounce_point
  std::uint32_t previous_triangle = UINT32_MAX;
  float nearest_back_face_t = 0.0f;  // nearest back face crossed from behind (leak diagnostics) ...
  std::uint32_t nearest_back_face = UINT32_MAX;  // ... and its triangle
};

// Passed to rtcIntersect*; the filter casts the RTCIntersectContext back to this.
struct FilterContext {
  RTCIntersectContext embree;  // must stay the first member
  RayFilterState* rays = nullptr;
};

// The intersection filter of every SurfaceScene, set per query as FilterContext::embree.filter
// (the scenes are built with RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION): rejects back faces (noting
// in RayFilterState::nearest_back_face_t those a ray crossed from behind) and, behind the bounce
// point, every facet but a concave neighbour.
void filter_hits(const RTCFilterFunctionNArguments* args);

class SurfaceScene {
 public:
  // Throws std::invalid_argument for an empty mesh, non-finite coordinates, or a periodic tile
  // without a positive size.
  SurfaceScene(const EmbreeDevice& device, const geometry::TriMesh& mesh, const TileBounds& bounds);
  ~SurfaceScene();
  SurfaceScene(const SurfaceScene&) = delete;
  SurfaceScene& operator=(const SurfaceScene&) = delete;

  RTCScene get() const { return scene_; }
  std::size_t triangle_count() const { return tile_triangles_; }
  // A periodic tile's scene also holds copies of some tile triangles, moved by the period, beside
  // its border (where a valley lies on the border, see add_border_copies): Embree's primID
  // triangle_count() + k is copy k. The tracer folds a hit on a copy back onto the tile.
  std::size_t border_copy_count() const { return copy_originals_.size(); }
  std::uint32_t tile_triangle(std::uint32_t triangle) const {
    return triangle < tile_triangles_ ? triangle : copy_originals_[triangle - tile_triangles_];
  }
  bool periodic() const { return periodic_; }

  // Scene coordinates = tile-frame coordinates − offset().
  const glm::dvec3& offset() const { return offset_; }
  // The box the tracer works in (scene coordinates). Periodic: lower/upper x, y are the wrap
  // planes, exactly the float values of the tile's border vertices.
  const glm::dvec3& lower() const { return lower_; }
  const glm::dvec3& upper() const { return upper_; }
  glm::dvec2 period() const { return {upper_.x - lower_.x, upper_.y - lower_.y}; }
  // Rays start on the plane z = start_height(), a little above every vertex.
  double start_height() const { return start_height_; }
  // Length scale of the tile (largest box edge); epsilons are relative to it.
  double scale() const { return scale_; }
  // Every facet normal has n.y = 0 exactly: the surface is constant along y (a 1D grating, whose
  // grooves run along y in the tile frame, geometry/vgroove.h), so a path does not depend on where
  // along y it enters.
  bool constant_along_y() const { return constant_along_y_; }
  // A periodic surface constant along y reaches this far (in y) past its y wrap planes: its border
  // rows of vertices are moved out, so a facet crossing a y wrap plane has no edge there (see the
  // constructor). 0 for every other surface.
  double y_overlap() const { return y_overlap_; }

  const glm::dvec3& normal(std::uint32_t triangle) const { return records_[triangle].normal; }
  // Starts loading what the tracer reads about `triangle` (a hint; no effect on results).
  void prefetch(std::uint32_t triangle) const { __builtin_prefetch(&records_[triangle]); }
  // Signed distance of p from the plane of `triangle` (positive on the front side).
  double signed_distance(std::uint32_t triangle, const glm::dvec3& p) const {
    const TriangleRecord& record = records_[triangle];
    return glm::dot(record.normal, p) - glm::dot(record.normal, record.corner(0));
  }
  // The point of `triangle` at barycentric coordinates (u, v) (Embree's: p0 + u (p1 − p0) +
  // v (p2 − p0)), clamped into the triangle and evaluated in double: exactly on the facet,
  // whatever the float hit's rounding.
  glm::dvec3 point_on_triangle(std::uint32_t triangle, double u, double v) const {
    u = std::max(0.0, u), v = std::max(0.0, v);
    if (u + v > 1.0) {
      const double sum = u + v;
      u /= sum;
      v /= sum;
    }
    const TriangleRecord& record = records_[triangle];
    const glm::dvec3 p0 = record.corner(0);
    return p0 + u * (record.corner(1) - p0) + v * (record.corner(2) - p0);
  }
  // Is the point of `triangle` at barycentric (u, v) near its border: possibly closer to it than
  // the triangle's clearance (below) or than near_border_distance(), whichever is larger? A bounce
  // point there leaves by a filtered query and is tested against the concave neighbours in double.
  bool near_border(std::uint32_t triangle, double u, double v) const {
    return least_barycentric(u, v) < static_cast<double>(records_[triangle].near_border_barycentric);
  }
  // Closer than this to a valley line, a float ray cannot tell on which side of it it passes
  // (its origin is good to ~6e-8 × scale, and a filtered query backs it up by 1e-6 × scale).
  double near_border_distance() const { return near_border_distance_; }

  // The nearest hit, in double precision, of the ray p + t·d (t ≥ 0) on a concave neighbour of
  // `triangle` (a triangle sharing a vertex with it, not coplanar, that p on `triangle` faces, as
  // across a valley line). The tracer asks this when a bounce point lies so close to the border
  // of its triangle that the float ray Embree traces cannot tell on which side of the valley line
  // it passes: on a tile 32768 wide a float origin is good to ~1e-3, while the bounce point may be
  // 1e-5 from the valley, and the float ray would slip under the valley line.
  struct NeighbourHit {
    std::uint32_t triangle = UINT32_MAX;  // UINT32_MAX: none; may be a border copy
    double t = 0.0;
    double u = 0.0, v = 0.0;  // barycentric coordinates of the hit (not clamped)
  };
  NeighbourHit nearest_concave_neighbour_hit(std::uint32_t triangle, const glm::dvec3& p, const glm::dvec3& d) const;

  // How far inside `triangle` the ray p + t·d crosses its plane: the distance, in the plane, from
  // the crossing to the triangle's border (negative outside it; −infinity for a ray parallel to
  // the plane).
  double crossing_depth(std::uint32_t triangle, const glm::dvec3& p, const glm::dvec3& d) const;
  // The float rounding of a point of the scene (all three coordinates at the largest magnitude).
  double rounding() const { return 0.25 * lift_; }  // (the lift is 4 roundings, exactly)

  // A bounce query without the intersection filter (the tracer's fast path). Its origin is the
  // bounce point lifted by lift() along the facet normal instead of backed up along the ray:
  // 4× the worst float rounding of a scene coordinate, so the float origin is strictly in front
  // of the facet and the ray cannot meet it again. It is asked only from bounce points not
  // near_border(): at least the triangle's clearance from its border, where the lifted float
  // origin is also in front of every concave neighbour's plane. The clearance is set per triangle
  // by its sharpest valley, the one whose plane a lift can approach; a valley of 90° or wider
  // needs none. So the float ray meets what the exact ray meets, nearest first, and the filter
  // has nothing to reject. (Anything else it meets, a back face say, is asked again with the filter.)
  double lift() const { return lift_; }

  // Where a lifted bounce query may start along its ray (its tnear) without passing any facet.
  // On a heightfield no other facet lies over the xy disk of radius r·n.z around a bounce point
  // r from its triangle's border, so the ray meets nothing before it has gone that far sideways
  // (less the lift and float rounding). Starting there, Embree skips the BVH nodes around the
  // bounce point, much of a short bounce query's work (~11 % more paths/s on the bench's 131k
  // groove mesh). clear_radius() is r·n.z at barycentric (u, v); 0 if the scene is no heightfield.
  // A ray going straight up meets nothing at all (infinity).
  double clear_radius(std::uint32_t triangle, double u, double v) const {
    if (clear_radius_per_barycentric_.empty()) return 0.0;
    return least_barycentric(u, v) * static_cast<double>(clear_radius_per_barycentric_[triangle]);
  }
  double clear_start(double clear_radius, const glm::dvec3& direction) const {
    const double clear = clear_radius - kClearStartMarginLifts * lift_;
    if (!(clear > 0.0)) return 0.0;
    const double sideways = std::sqrt(direction.x * direction.x + direction.y * direction.y);
    return sideways > 0.0 ? clear / sideways : std::numeric_limits<double>::infinity();
  }
  bool heightfield() const { return !clear_radius_per_barycentric_.empty(); }  // TileBounds::heightfield

 private:
  // How near the point at barycentric (u, v) is to its triangle's border, in units of the height
  // from the nearest edge's opposite corner (near_border, clear_radius).
  static double least_barycentric(double u, double v) { return std::min({1.0 - u - v, u, v}); }
  // Subtracted from the clear radius, in lifts (4 float roundings of a coordinate each): the lift
  // itself, the float origin's rounding and Embree's rounding of t, with room to spare (the
  // skimming-ray test in tests/tracer/test_path_tracer.cpp leaks with none, not with 1).
  static constexpr double kClearStartMarginLifts = 3.0;

  glm::dvec3 normal_of(const std::array<std::uint32_t, 3>& corners) const;  // unit, facing up (0 if degenerate)
  // Is a plane (through other_corner) a concave neighbour of `triangle`: not coplanar, and some
  // corner of `triangle` in front of it (across a valley, not a ridge)?
  bool faces_concave(std::uint32_t triangle, const glm::dvec3& other_normal, const glm::dvec3& other_corner) const;
  // at_vertex[v]: the tile triangles with corner v. Returns each tile triangle's copies it faces.
  std::vector<std::vector<std::uint32_t>> add_border_copies(const std::vector<std::vector<std::uint32_t>>& at_vertex);
  void prepare_tracing_records(const std::vector<std::vector<std::uint32_t>>& at_vertex,
                               const std::vector<std::vector<std::uint32_t>>& border_neighbours, bool heightfield);

  RTCScene scene_ = nullptr;
  bool periodic_ = false;
  bool constant_along_y_ = false;
  glm::dvec3 offset_{0.0}, lower_{0.0}, upper_{0.0};
  double start_height_ = 0.0, scale_ = 1.0;
  double lift_ = 0.0, near_border_distance_ = 0.0;
  double y_overlap_ = 0.0;
  double orientation_ = 1.0;          // −1: the mesh's winding faces down, its normals are flipped
  std::vector<glm::dvec3> points_;    // the float vertices, as doubles (the tile's, then the copies')
  std::vector<std::array<std::uint32_t, 3>> triangles_;  // the tile's, then the border copies
  std::vector<glm::dvec3> normals_;
  std::size_t tile_triangles_ = 0;
  std::vector<std::uint32_t> copy_originals_;  // the tile triangle border copy k was moved from
  // What the tracer reads about a triangle at every hit, in one 64-byte record (one cache line):
  // a 131k-triangle mesh does not fit in cache, and separate arrays cost a miss each. The corners
  // are Embree's float vertices; in double, p1 − p0 and p2 − p0 are exact.
  struct alignas(64) TriangleRecord {
    glm::dvec3 normal{0.0};
    std::array<glm::vec3, 3> corners{};
    // The least barycentric coordinate of a point not near_border(): the larger of the triangle's
    // clearance and near_border_distance(), over its least height (a corner's distance from the
    // opposite edge), rounded up. (Set for tile triangles: a hit on a border copy lands on its own.)
    float near_border_barycentric = 0.0f;
    glm::dvec3 corner(int k) const { return glm::dvec3(corners[k]); }
  };
  static_assert(sizeof(TriangleRecord) == 64);
  std::vector<TriangleRecord> records_;
  // Concave neighbours of triangle i: concave_neighbours_[neighbour_begin_[i] .. neighbour_begin_[i+1]).
  std::vector<std::uint32_t> neighbour_begin_, concave_neighbours_;
  // Per tile triangle, its least height × n.z, rounded down (clear_radius); empty if no heightfield.
  std::vector<float> clear_radius_per_barycentric_;
};

}  // namespace gonio::tracer
