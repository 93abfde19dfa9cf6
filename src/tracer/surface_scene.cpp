#include "tracer/surface_scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <unordered_map>
#include <stdexcept>
#include <string>

namespace gonio::tracer {

namespace {

// A bounce point p is "on" a plane when it is no further behind it than this (relative to the
// tile scale): double rounding of the plane intersection, far below float resolution.
constexpr double kPlaneTolerance = 1e-12;
// A ray "started behind" a facet's plane when its bounce point is further behind it than this.
constexpr double kLeakTolerance = 1e-9;
// A plane hit counts as inside a neighbour triangle up to this barycentric margin (a hit right on
// the shared valley line may round to either side).
constexpr double kInsideTolerance = 1e-9;
// A bounce point within this distance (× tile scale) of its triangle's border is tested against
// the triangle's concave neighbours in double precision (nearest_concave_neighbour_hit): the float
// ray's origin is only good to ~6e-8 × scale, and a filtered query backs it up by 1e-6 × scale.
constexpr double kNearBorderRelative = 2.5e-7;
// How far (× the period) a surface constant along y reaches past its y wrap planes (see the
// constructor): well beyond the back-ups at a wrap (1e-5 × scale), and immaterial otherwise.
constexpr double kSeamOverlapRelative = 1e-3;

glm::dvec3 to_glm(const OpenMesh::Vec3d& p) { return {p[0], p[1], p[2]}; }

}  // namespace

// The intersection filter (one function for every geometry of every SurfaceScene):
//  - back-face candidates are rejected, and the nearest one whose plane the ray started behind is
//    remembered (a ray that crosses a surface from behind before its hit has leaked; the tracer
//    counts that);
//  - candidates behind the bounce point (t < back_window, the ray origin is backed up along −d so
//    that a neighbour facet through the bounce point itself is found at t > 0) are accepted only
//    if the bounce point is not behind that facet: the concave neighbour at a valley line or vertex
//    is hit, a convex neighbour at a ridge is not.
void filter_hits(const RTCFilterFunctionNArguments* args) {
  const auto* context = reinterpret_cast<const FilterContext*>(args->context);
  const auto* scene = static_cast<const SurfaceScene*>(args->geometryUserPtr);
  const unsigned n = args->N;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    const std::uint32_t triangle = RTCHitN_primID(args->hit, n, i);
    const glm::dvec3 direction(RTCRayN_dir_x(args->ray, n, i), RTCRayN_dir_y(args->ray, n, i),
                               RTCRayN_dir_z(args->ray, n, i));
    RayFilterState& state = context->rays[RTCRayN_id(args->ray, n, i)];
    const float t = RTCRayN_tfar(args->ray, n, i);  // Embree passes the candidate's distance here
    if (glm::dot(direction, scene->normal(triangle)) >= 0.0) {
      // Crossing a facet from behind is a leak only if the ray really started behind its plane:
      // the facet just left (or a coplanar neighbour) is crossed at a t that float rounding of
      // the origin shifts by ~1e-7/|d·n|, which is large for grazing rays.
      if (scene->signed_distance(triangle, state.bounce_point) < -kLeakTolerance * scene->scale()) {
        if (t < state.nearest_back_face_t) state.nearest_back_face_t = t, state.nearest_back_face = triangle;
      }
      args->valid[i] = 0;
      continue;
    }
    if (t < state.back_window &&
        (triangle == state.previous_triangle ||
         scene->signed_distance(triangle, state.bounce_point) < -kPlaneTolerance * scene->scale())) {
      args->valid[i] = 0;
    }
  }
}

SurfaceScene::SurfaceScene(const EmbreeDevice& device, const geometry::TriMesh& mesh, const TileBounds& bounds)
    : periodic_(bounds.periodic) {
  if (mesh.n_faces() == 0) throw std::invalid_argument("SurfaceScene: the mesh has no triangles");
  if (bounds.periodic && !(bounds.tile_size.x > 0.0 && bounds.tile_size.y > 0.0)) {
    throw std::invalid_argument("SurfaceScene: periodic tile needs a positive size, got " +
                                std::to_string(bounds.tile_size.x) + " x " + std::to_string(bounds.tile_size.y));
  }
  // Vertex bounding box, then the centre that becomes the scene origin.
  glm::dvec3 box_min(INFINITY), box_max(-INFINITY);
  for (const auto vertex : mesh.vertices()) {
    const glm::dvec3 p = to_glm(mesh.point(vertex));
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) {
      throw std::invalid_argument("SurfaceScene: vertex " + std::to_string(vertex.idx()) + " is not finite");
    }
    box_min = glm::min(box_min, p);
    box_max = glm::max(box_max, p);
  }
  if (bounds.periodic) {
    box_min.x = bounds.tile_min.x, box_max.x = bounds.tile_min.x + bounds.tile_size.x;
    box_min.y = bounds.tile_min.y, box_max.y = bounds.tile_min.y + bounds.tile_size.y;
  }
  offset_ = 0.5 * (box_min + box_max);
  const auto rounded = [](double x) { return static_cast<double>(static_cast<float>(x)); };
  lower_ = {rounded(box_min.x - offset_.x), rounded(box_min.y - offset_.y), rounded(box_min.z - offset_.z)};
  upper_ = {rounded(box_max.x - offset_.x), rounded(box_max.y - offset_.y), rounded(box_max.z - offset_.z)};
  scale_ = std::max({upper_.x - lower_.x, upper_.y - lower_.y, upper_.z - lower_.z});
  if (!(scale_ > 0.0)) throw std::invalid_argument("SurfaceScene: the mesh has zero extent");
  start_height_ = upper_.z + 1e-3 * scale_;

  // The float vertices (as doubles) and the triangles of the tile.
  points_.resize(mesh.n_vertices());
  for (const auto vertex : mesh.vertices()) {
    const glm::dvec3 p = to_glm(mesh.point(vertex)) - offset_;
    points_[vertex.idx()] = {rounded(p.x), rounded(p.y), rounded(p.z)};
  }
  triangles_.resize(mesh.n_faces());
  for (const auto face : mesh.faces()) {
    unsigned corner = 0;
    for (const auto vertex : mesh.fv_range(face)) {
      if (corner < 3) triangles_[face.idx()][corner] = static_cast<std::uint32_t>(vertex.idx());
      ++corner;
    }
    if (corner != 3) {
      throw std::invalid_argument("SurfaceScene: face " + std::to_string(face.idx()) + " has " +
                                  std::to_string(corner) + " corners, expected a triangle");
    }
  }
  tile_triangles_ = triangles_.size();
  glm::dvec3 area_weighted_normal(0.0);
  for (const auto& c : triangles_)
    area_weighted_normal += glm::cross(points_[c[1]] - points_[c[0]], points_[c[2]] - points_[c[0]]);
  orientation_ = area_weighted_normal.z < 0.0 ? -1.0 : 1.0;
  normals_.resize(tile_triangles_);
  constant_along_y_ = true;
  for (std::size_t triangle = 0; triangle < tile_triangles_; ++triangle) {
    normals_[triangle] = normal_of(triangles_[triangle]);
    constant_along_y_ = constant_along_y_ && normals_[triangle].y == 0.0;
  }
  // A surface constant along y (a 1D grating) is the same a period away along y, so its rows of
  // vertices on the y wrap planes move out past them: a ray that meets a facet where it crosses a
  // y wrap plane meets it inside a triangle, and not on a boundary edge, which a float ray can
  // pass just outside of on both sides of the wrap. (Rays grazing along the grooves fell
  // through a grating so, about 1 in 10^4 of those aimed near edges.) The facets' planes, and so
  // the normals, stay as they are.
  if (periodic_ && constant_along_y_) {
    y_overlap_ = kSeamOverlapRelative * (upper_.y - lower_.y);
    for (glm::dvec3& p : points_) {
      if (p.y == lower_.y) p.y = rounded(lower_.y - y_overlap_);
      if (p.y == upper_.y) p.y = rounded(upper_.y + y_overlap_);
    }
  }
  // The tile triangles at each tile vertex (border copies, added next, have their own vertices).
  std::vector<std::vector<std::uint32_t>> at_vertex(points_.size());
  for (std::uint32_t triangle = 0; triangle < tile_triangles_; ++triangle) {
    for (const std::uint32_t vertex : triangles_[triangle]) at_vertex[vertex].push_back(triangle);
  }
  std::vector<std::vector<std::uint32_t>> border_neighbours;
  if (periodic_) border_neighbours = add_border_copies(at_vertex);
  prepare_tracing_records(at_vertex, border_neighbours, bounds.heightfield);

  scene_ = rtcNewScene(device.get());
  // Robust: watertight, no ray slips through edges. The filter is passed per query in the
  // intersect context (filter_hits), so a ray from above the tile can go without it.
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geometry = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                               3 * sizeof(float), points_.size()));
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 3 * sizeof(unsigned), triangles_.size()));
  device.check("SurfaceScene: allocating Embree buffers");
  for (std::size_t vertex = 0; vertex < points_.size(); ++vertex) {
    for (int axis = 0; axis < 3; ++axis) vertices[3 * vertex + axis] = static_cast<float>(points_[vertex][axis]);
  }
  for (std::size_t triangle = 0; triangle < triangles_.size(); ++triangle) {
    for (int k = 0; k < 3; ++k) indices[3 * triangle + k] = triangles_[triangle][k];
  }
  rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_HIGH);
  rtcSetGeometryUserData(geometry, this);
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene_, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene_);
  device.check("SurfaceScene: building the Embree scene");
}

glm::dvec3 SurfaceScene::normal_of(const std::array<std::uint32_t, 3>& c) const {
  const glm::dvec3 cross = glm::cross(points_[c[1]] - points_[c[0]], points_[c[2]] - points_[c[0]]);
  const double length = glm::length(cross);
  return length > 0.0 ? orientation_ * cross / length : glm::dvec3(0.0);  // degenerate: never front-facing
}

bool SurfaceScene::faces_concave(std::uint32_t triangle, const glm::dvec3& other_normal,
                                 const glm::dvec3& other_corner) const {
  if (other_normal == glm::dvec3(0.0)) return false;
  if (glm::length(other_normal - normals_[triangle]) < 1e-12) return false;  // coplanar: never hit after a bounce
  // Concave: some corner of `triangle` lies in front of the other's plane.
  for (const std::uint32_t vertex : triangles_[triangle]) {
    if (glm::dot(other_normal, points_[vertex] - other_corner) > kPlaneTolerance * scale_) return true;
  }
  return false;
}

// A valley on the tile's border (the pyramid array's bases, say) has its two facets at opposite
// ends of the tile: Embree would see a boundary edge there, which a float ray can pass just
// outside of, and after the wrap it re-enters under the surface. So every tile triangle that
// shares an edge across the border with a concave neighbour gets that neighbour's copy,
// translated by the period, beside it: the valley is an interior edge to Embree, watertight like
// the others, and in the neighbour list it is tested in double near its border. A 1D grating's
// border across its grooves has no such valley (the facet sharing the border edge is coplanar),
// so a grating tile gets no copies.
std::vector<std::vector<std::uint32_t>> SurfaceScene::add_border_copies(
    const std::vector<std::vector<std::uint32_t>>& at_vertex) {
  const glm::dvec2 period = this->period();
  // Vertices on the wrap planes, by position (exact: float coordinates).
  struct PositionHash {  // std::hash<double> gives 0.0 and −0.0 the same hash, as == has them equal
    std::size_t operator()(const std::array<double, 3>& p) const {
      std::size_t hash = 0;
      for (const double coordinate : p) hash = hash * 0x9E3779B97F4A7C15ull + std::hash<double>{}(coordinate);
      return hash;
    }
  };
  std::unordered_map<std::array<double, 3>, std::vector<std::uint32_t>, PositionHash> border_vertices;
  const auto on_border = [&](const glm::dvec3& p) {
    return p.x == lower_.x || p.x == upper_.x || p.y == lower_.y || p.y == upper_.y;
  };
  for (std::uint32_t vertex = 0; vertex < points_.size(); ++vertex) {
    const glm::dvec3& p = points_[vertex];
    if (on_border(p)) border_vertices[{p.x, p.y, p.z}].push_back(vertex);
  }
  std::vector<std::vector<std::uint32_t>> border_neighbours(tile_triangles_);
  std::map<std::pair<std::uint32_t, std::array<int, 2>>, std::uint32_t> copy_of;  // (original, shift) -> copy
  std::vector<std::uint32_t> touching;  // tile triangles at a twin corner, with repeats
  for (std::uint32_t triangle = 0; triangle < tile_triangles_; ++triangle) {
    int corners_on_border = 0;
    for (const std::uint32_t vertex : triangles_[triangle]) corners_on_border += on_border(points_[vertex]) ? 1 : 0;
    if (corners_on_border < 2) continue;  // no edge on the border
    for (int sx = -1; sx <= 1; ++sx) {
      for (int sy = -1; sy <= 1; ++sy) {
        if (sx == 0 && sy == 0) continue;
        const glm::dvec3 shift(sx * period.x, sy * period.y, 0.0);
        // A corner p whose twin p − shift can be a tile vertex lies on the wrap plane the shift
        // crosses (the upper x plane for sx = 1, ...). An edge across the border needs two.
        const auto crosses = [&](const glm::dvec3& p) {
          return (sx == 0 || p.x == (sx > 0 ? upper_.x : lower_.x)) &&
                 (sy == 0 || p.y == (sy > 0 ? upper_.y : lower_.y));
        };
        int crossing_corners = 0;
        for (const std::uint32_t vertex : triangles_[triangle]) crossing_corners += crosses(points_[vertex]) ? 1 : 0;
        if (crossing_corners < 2) continue;
        // Tile triangles with a corner at (a corner of `triangle`) − shift: their copy moved by
        // `shift` touches `triangle` there. Each is listed once per corner it shares.
        touching.clear();
        for (const std::uint32_t vertex : triangles_[triangle]) {
          if (!crosses(points_[vertex])) continue;
          const glm::dvec3 p = points_[vertex] - shift;
          const auto found = border_vertices.find({p.x, p.y, p.z});
          if (found == border_vertices.end()) continue;
          const std::size_t first = touching.size();
          for (const std::uint32_t twin : found->second)
            touching.insert(touching.end(), at_vertex[twin].begin(), at_vertex[twin].end());
          std::sort(touching.begin() + first, touching.end());
          touching.erase(std::unique(touching.begin() + first, touching.end()), touching.end());
        }
        std::sort(touching.begin(), touching.end());
        for (std::size_t i = 0; i < touching.size();) {
          const std::uint32_t other = touching[i];
          std::size_t corners = 0;
          while (i < touching.size() && touching[i] == other) ++i, ++corners;
          if (corners < 2) continue;  // an edge across the border, not just a vertex
          // The copy's plane is the original's, moved by `shift` (exact: the shift is in the plane z = 0).
          if (!faces_concave(triangle, normals_[other], points_[triangles_[other][0]] + shift)) continue;
          const auto key = std::make_pair(other, std::array<int, 2>{sx, sy});
          auto copy = copy_of.find(key);
          if (copy == copy_of.end()) {
            std::array<std::uint32_t, 3> corners_of_copy;
            for (int k = 0; k < 3; ++k) {
              const glm::dvec3 p = points_[triangles_[other][k]] + shift;
              corners_of_copy[k] = static_cast<std::uint32_t>(points_.size());
              points_.push_back({static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)});
            }
            triangles_.push_back(corners_of_copy);
            normals_.push_back(normal_of(corners_of_copy));
            copy_originals_.push_back(other);
            copy = copy_of.emplace(key, static_cast<std::uint32_t>(triangles_.size() - 1)).first;
          }
          border_neighbours[triangle].push_back(copy->second);
        }
      }
    }
  }
  return border_neighbours;
}

void SurfaceScene::prepare_tracing_records(const std::vector<std::vector<std::uint32_t>>& at_vertex,
                                           const std::vector<std::vector<std::uint32_t>>& border_neighbours,
                                           bool heightfield) {
  const std::size_t count = triangles_.size();  // the tile's, then the border copies
  records_.resize(count);
  std::vector<double> min_heights(count);
  for (std::uint32_t triangle = 0; triangle < count; ++triangle) {
    const auto& c = triangles_[triangle];
    TriangleRecord& record = records_[triangle];
    record.normal = normals_[triangle];
    for (int k = 0; k < 3; ++k) record.corners[k] = glm::vec3(points_[c[k]]);  // exact: float vertices
    const double twice_area = glm::length(glm::cross(points_[c[1]] - points_[c[0]], points_[c[2]] - points_[c[0]]));
    double min_height = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      const double edge = glm::length(points_[c[(k + 2) % 3]] - points_[c[(k + 1) % 3]]);
      min_height = std::min(min_height, edge > 0.0 ? twice_area / edge : 0.0);
    }
    min_heights[triangle] = min_height;
  }
  if (heightfield) {  // a point at barycentric b from its border is ≥ b · least height from it, in its plane
    clear_radius_per_barycentric_.resize(tile_triangles_);
    for (std::uint32_t triangle = 0; triangle < tile_triangles_; ++triangle) {
      const double radius = min_heights[triangle] * std::max(0.0, normals_[triangle].z);
      clear_radius_per_barycentric_[triangle] = std::nextafter(static_cast<float>(radius), 0.0f);
    }
  }

  // Float rounding of a point of the scene (all three coordinates at the largest magnitude).
  double largest_coordinate = 0.0;
  for (const glm::dvec3& p : points_)
    largest_coordinate = std::max({largest_coordinate, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
  const double rounding = std::sqrt(3.0) * std::ldexp(largest_coordinate, -23);
  lift_ = 4.0 * rounding;
  near_border_distance_ = kNearBorderRelative * scale_;

  neighbour_begin_.assign(1, 0);
  std::vector<std::uint32_t> candidates;
  for (std::uint32_t triangle = 0; triangle < tile_triangles_; ++triangle) {
    candidates.clear();
    for (const std::uint32_t vertex : triangles_[triangle]) {
      candidates.insert(candidates.end(), at_vertex[vertex].begin(), at_vertex[vertex].end());
    }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    std::erase_if(candidates, [&](std::uint32_t other) {
      return other == triangle || !faces_concave(triangle, normals_[other], points_[triangles_[other][0]]);
    });
    if (!border_neighbours.empty()) {
      candidates.insert(candidates.end(), border_neighbours[triangle].begin(), border_neighbours[triangle].end());
    }
    double clearance = near_border_distance_;
    for (const std::uint32_t other : candidates) {
      concave_neighbours_.push_back(other);
      // A point of `triangle` at distance r from the valley line is r·sin from the neighbour's
      // plane; lifted along the normal it moves lift·cos towards it (cos < 0: a valley sharper than
      // 90°) and rounding moves it up to `rounding` more. Twice the r at which that reaches the plane:
      const double cos_normals = glm::dot(normals_[triangle], normals_[other]);
      const double sin_normals = glm::length(glm::cross(normals_[triangle], normals_[other]));
      const double approach = rounding - lift_ * cos_normals;
      if (approach > 0.0) {
        clearance = std::max(clearance, sin_normals > 0.0 ? 2.0 * approach / sin_normals
                                                          : std::numeric_limits<double>::infinity());
      }
    }
    // Rounded up, so near_border() errs on the safe side (a degenerate triangle is near everywhere).
    records_[triangle].near_border_barycentric =
        std::nextafter(static_cast<float>(clearance / min_heights[triangle]), std::numeric_limits<float>::infinity());
    neighbour_begin_.push_back(static_cast<std::uint32_t>(concave_neighbours_.size()));
  }
}

SurfaceScene::NeighbourHit SurfaceScene::nearest_concave_neighbour_hit(std::uint32_t triangle, const glm::dvec3& p,
                                                                       const glm::dvec3& d) const {
  NeighbourHit nearest;
  nearest.t = std::numeric_limits<double>::infinity();
  for (std::uint32_t i = neighbour_begin_[triangle]; i < neighbour_begin_[triangle + 1]; ++i) {
    const std::uint32_t other = concave_neighbours_[i];
    const TriangleRecord& record = records_[other];
    const double approach = -glm::dot(d, record.normal);
    if (!(approach > 0.0)) continue;  // back face or parallel
    const double distance = signed_distance(other, p);
    if (distance < -kPlaneTolerance * scale_) continue;  // p behind it: a convex side
    const double t = std::max(distance, 0.0) / approach;
    if (!(t < nearest.t)) continue;
    // Barycentric coordinates of the plane hit q (Embree's convention), in the plane's normal.
    const glm::dvec3 p0 = record.corner(0), e1 = record.corner(1) - p0, e2 = record.corner(2) - p0;
    const glm::dvec3& n = record.normal;
    const glm::dvec3 w = p + t * d - p0;
    const double twice_area = glm::dot(glm::cross(e1, e2), n);
    const double u = glm::dot(glm::cross(w, e2), n) / twice_area;
    const double v = glm::dot(glm::cross(e1, w), n) / twice_area;
    if (u < -kInsideTolerance || v < -kInsideTolerance || u + v > 1.0 + kInsideTolerance) continue;
    nearest.triangle = other;
    nearest.t = t;
    nearest.u = u, nearest.v = v;
  }
  return nearest;
}

double SurfaceScene::crossing_depth(std::uint32_t triangle, const glm::dvec3& p, const glm::dvec3& d) const {
  const TriangleRecord& record = records_[triangle];
  const double approach = glm::dot(d, record.normal);
  if (approach == 0.0) return -std::numeric_limits<double>::infinity();
  const glm::dvec3 crossing = p - (signed_distance(triangle, p) / approach) * d;
  // Each edge's inward distance: (edge × (crossing − its first corner)) along the winding's
  // normal, over the edge's length.
  const glm::dvec3 winding_normal = orientation_ * record.normal;
  double depth = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3 corner = record.corner(k), edge = record.corner((k + 1) % 3) - corner;
    const double length = glm::length(edge);
    if (length > 0.0) depth = std::min(depth, glm::dot(glm::cross(edge, crossing - corner), winding_normal) / length);
  }
  return depth;
}

SurfaceScene::~SurfaceScene() {
  if (scene_) rtcReleaseScene(scene_);
}

}  // namespace gonio::tracer
