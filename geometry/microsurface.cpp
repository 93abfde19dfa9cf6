// make_microsurface: the SPEC parser and the factory of every sample kind.
#include "geometry/microsurface.h"

#include "core/conventions.h"
#include "geometry/gaussian_heightfield.h"
#include "geometry/mesh_io.h"
#include "geometry/pyramids.h"
#include "geometry/vcavity.h"
#include "geometry/vgroove.h"

#include <charconv>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <vector>

namespace gonio::geometry {
namespace {

// The key=value list of one SPEC, read key by key; every error names the SPEC and the key.
class SpecReader {
 public:
  SpecReader(std::string spec, const std::string& kind, const std::vector<std::string>& entries,
             std::set<std::string> allowed_keys)
      : spec_(std::move(spec)), kind_(kind), allowed_(std::move(allowed_keys)) {
    for (const std::string& entry : entries) {
      const auto equals = entry.find('=');
      if (equals == std::string::npos || equals == 0)
        fail("'" + entry + "' is not of the form key=value");
      const std::string key = entry.substr(0, equals);
      if (!allowed_.count(key)) {
        std::string list;
        for (const auto& allowed : allowed_) list += (list.empty() ? "" : ", ") + allowed;
        fail("unknown key '" + key + "' (" + kind_ + " takes " + (list.empty() ? "no keys" : list) + ")");
      }
      if (!values_.emplace(key, entry.substr(equals + 1)).second) fail_key(key, "given twice");
    }
  }

  bool has(const std::string& key) const { return values_.count(key) != 0; }

  const std::string& text(const std::string& key) const {
    const auto it = values_.find(key);
    if (it == values_.end()) fail_key(key, "missing (required for " + kind_ + ")");
    return it->second;
  }

  double number(const std::string& key) const {
    const std::string& value = text(key);
    double result = 0.0;
    const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), result);
    if (error != std::errc() || end != value.data() + value.size() || !std::isfinite(result))
      fail_key(key, "'" + value + "' is not a number");
    return result;
  }
  double number(const std::string& key, double fallback) const { return has(key) ? number(key) : fallback; }

  // A number in the open interval (lo, hi), or the closed one.
  double number_in(const std::string& key, double lo, double hi, bool closed) const {
    const double value = number(key);
    const bool inside = closed ? (value >= lo && value <= hi) : (value > lo && value < hi);
    if (!inside)
      fail_key(key, text(key) + " is outside " + (closed ? "[" : "(") + format(lo) + ", " + format(hi) +
                        (closed ? "]" : ")"));
    return value;
  }

  unsigned long long integer(const std::string& key, unsigned long long fallback, unsigned long long lo,
                             unsigned long long hi) const {
    if (!has(key)) return fallback;
    const std::string& value = text(key);
    unsigned long long result = 0;
    const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), result);
    if (error != std::errc() || end != value.data() + value.size())
      fail_key(key, "'" + value + "' is not a non-negative integer");
    if (result < lo || result > hi)
      fail_key(key, value + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return result;
  }

  bool flag(const std::string& key) const {
    if (!has(key)) return false;
    const std::string& value = text(key);
    if (value == "1" || value == "true") return true;
    if (value == "0" || value == "false") return false;
    fail_key(key, "'" + value + "' is not 0 or 1");
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw std::invalid_argument("sample '" + spec_ + "': " + what);
  }
  [[noreturn]] void fail_key(const std::string& key, const std::string& what) const {
    fail("key '" + key + "': " + what);
  }

 private:
  static std::string format(double value) {
    std::string text = std::to_string(value);
    text.erase(text.find_last_not_of('0') + 1);
    if (text.back() == '.') text.pop_back();
    return text;
  }

  std::string spec_, kind_;
  std::set<std::string> allowed_;
  std::map<std::string, std::string> values_;
};

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto end = text.find(separator, start);
    parts.push_back(text.substr(start, end - start));
    if (end == std::string::npos) return parts;
    start = end + 1;
  }
}

// A generated tile: periodic, its rectangle and height range from the mesh.
void set_tile(Microsurface& surface, TriMesh mesh, bool periodic) {
  surface.mesh = std::move(mesh);
  surface.mesh.update_face_normals();
  const MeshBounds bounds = mesh_bounds(surface.mesh);
  surface.periodic = periodic;
  surface.tile_min = bounds.tile_min();
  surface.tile_size = bounds.tile_size();
  surface.z_min = bounds.lower.z;
  surface.z_max = bounds.upper.z;
}

std::shared_ptr<const optics::MicrofacetDistribution> distribution_from(const SpecReader& reader) {
  const std::string& name = reader.text("distribution");
  const double alpha = reader.number("alpha");
  if (!(alpha > 0.0)) reader.fail_key("alpha", reader.text("alpha") + " must be > 0");
  try {
    return optics::make_distribution(name, alpha);
  } catch (const std::exception& error) {
    reader.fail_key("distribution", "'" + name + "': " + error.what());
  }
}

double facet_angle_rad(const SpecReader& reader) {
  return radians_from_degrees(reader.number_in("angle", 0.0, 90.0, false));
}

}  // namespace

const std::vector<std::string>& microsurface_kinds() {
  static const std::vector<std::string> kinds = {"flat",     "lambertian", "vgroove",  "vcavity",
                                                 "pyramids", "crossed",    "gaussian", "mesh"};
  return kinds;
}

bool is_anisotropic_kind(const std::string& kind) { return kind == "vgroove" || kind == "pyramids" || kind == "crossed"; }

Microsurface make_microsurface(const std::string& spec) {
  Microsurface surface;
  surface.spec = spec;
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string rest = colon == std::string::npos ? std::string() : spec.substr(colon + 1);
  std::vector<std::string> entries = rest.empty() ? std::vector<std::string>{} : split(rest, ',');

  if (kind == "flat") {
    SpecReader reader(spec, kind, entries, {});
    surface.kind = Microsurface::Kind::Flat;
    set_tile(surface, make_height_grid({0.0, 1.0}, {0.0, 1.0}, [](std::size_t, std::size_t) { return 0.0; }), true);
  } else if (kind == "lambertian") {
    SpecReader reader(spec, kind, entries, {"albedo"});
    surface.kind = Microsurface::Kind::Lambertian;
    surface.lambertian_albedo = reader.number_in("albedo", 0.0, 1.0, true);
    set_tile(surface, make_height_grid({0.0, 1.0}, {0.0, 1.0}, [](std::size_t, std::size_t) { return 0.0; }), true);
  } else if (kind == "vgroove") {
    SpecReader reader(spec, kind, entries, {"angle", "axis", "distribution", "alpha", "grooves", "seed"});
    surface.kind = Microsurface::Kind::Mesh;
    surface.azimuth_rotation_rad = radians_from_degrees(reader.number("axis", 90.0) - 90.0);
    if (reader.has("angle") && reader.has("distribution"))
      reader.fail_key("angle", "cannot be combined with 'distribution' (one facet angle, or facet angles drawn from D)");
    if (reader.has("distribution")) {
      surface.distribution = distribution_from(reader);
      const auto grooves = reader.integer("grooves", 1024, 1, 1u << 20);
      const auto seed = static_cast<std::uint32_t>(reader.integer("seed", 1, 0, 0xffffffffu));
      const std::vector<double> angles = sample_groove_facet_angles(*surface.distribution, grooves, seed);
      set_tile(surface, make_vgroove_grating_tile(angles, static_cast<double>(grooves)), true);
    } else {
      if (reader.has("grooves") || reader.has("seed"))
        reader.fail_key(reader.has("grooves") ? "grooves" : "seed", "only applies with 'distribution'");
      if (!reader.has("angle")) reader.fail_key("angle", "missing (vgroove needs 'angle' or 'distribution')");
      set_tile(surface, make_symmetric_vgroove_tile(facet_angle_rad(reader)), true);
    }
  } else if (kind == "vcavity") {
    SpecReader reader(spec, kind, entries, {"distribution", "alpha"});
    surface.kind = Microsurface::Kind::VCavity;
    surface.distribution = distribution_from(reader);
    set_tile(surface, canonical_vcavity_tile(), true);
  } else if (kind == "pyramids") {
    SpecReader reader(spec, kind, entries, {"angle", "inverted"});
    set_tile(surface, make_pyramid_tile(facet_angle_rad(reader), reader.flag("inverted")), true);
  } else if (kind == "crossed") {
    SpecReader reader(spec, kind, entries, {"angle"});
    set_tile(surface, make_crossed_vgroove_tile(facet_angle_rad(reader)), true);
  } else if (kind == "gaussian") {
    SpecReader reader(spec, kind, entries, {"slope", "size", "seed", "correlation"});
    GaussianHeightfieldParameters parameters;
    parameters.rms_slope = reader.number("slope");
    if (!(parameters.rms_slope > 0.0)) reader.fail_key("slope", reader.text("slope") + " must be > 0");
    parameters.cells = reader.integer("size", parameters.cells, 8, 4096);
    parameters.seed = static_cast<std::uint32_t>(reader.integer("seed", parameters.seed, 0, 0xffffffffu));
    parameters.correlation_length =
        reader.has("correlation")
            ? reader.number_in("correlation", 2.0, static_cast<double>(parameters.cells) / 2, true)
            : std::min(parameters.correlation_length, static_cast<double>(parameters.cells) / 2);
    set_tile(surface, make_gaussian_heightfield(parameters), true);
  } else if (kind == "mesh") {
    if (entries.empty() || entries.front().empty())
      throw std::invalid_argument("sample '" + spec + "': mesh needs a path (mesh:PATH)");
    const std::string path = entries.front();
    entries.erase(entries.begin());
    SpecReader reader(spec, kind, entries, {"periodic", "heightfield"});
    MeshRequirements requirements;
    requirements.periodic = reader.flag("periodic");
    requirements.heightfield = reader.has("heightfield") ? reader.flag("heightfield") : true;
    TriMesh mesh = read_mesh_file(path);
    validate_mesh(mesh, path, requirements);
    set_tile(surface, std::move(mesh), requirements.periodic);
  } else {
    std::string expected;
    for (const std::string& name : microsurface_kinds()) expected += (expected.empty() ? "" : ", ") + name;
    throw std::invalid_argument("sample '" + spec + "': unknown kind '" + kind + "' (expected one of " + expected + ")");
  }
  surface.heightfield = kind != "mesh";
  return surface;
}

}  // namespace gonio::geometry
