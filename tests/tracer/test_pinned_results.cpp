// Every bit of the tracer's results, pinned on scenes that between them take every step of its path
// walker: steep grooves with many bounces, a depth cap, V-cavities, pyramids (border copies),
// inverted pyramids, crossed grooves, a Gaussian heightfield, rays aimed at its vertices (slip
// retries), near-horizon rays wrapping along a grating, an imported periodic mesh (no clear
// starts), a finite mesh, Fresnel off, on and at three wavelengths, Lambertian facets, rays from
// below the horizon, an escape sink, odd block sizes and two threads.
//
// A case's fingerprint is an FNV-1a hash of the bit patterns of every tally (energies per
// wavelength, per-bounce energies, ray and query counters) and of every ray the sink received;
// the query counters are also pinned as numbers. A change to the walker that moves any bit of any
// result fails here. The values are those of x86-64 with Debian 12's GCC (the build's
// -ffp-contract=off and the bit-identical Fresnel clones make them independent of the CPU's ISA).
#include "common/scratch_files.h"
#include "common/traced_sample.h"
#include "core/conventions.h"
#include "geometry/mesh_io.h"
#include "geometry/microsurface.h"
#include "tracer/sample_tracer.h"

#include <gtest/gtest.h>

#include <bit>
#include <cinttypes>
#include <cmath>
#include <complex>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace gonio::tracer {
namespace {

// FNV-1a over 64-bit words.
class Fingerprint {
 public:
  void add(std::uint64_t word) {
    for (int byte = 0; byte < 8; ++byte) {
      hash_ ^= (word >> (8 * byte)) & 0xFFu;
      hash_ *= 0x100000001B3ull;
    }
  }
  void add(double value) { add(std::bit_cast<std::uint64_t>(value)); }
  void add(const std::vector<double>& values) {
    add(static_cast<std::uint64_t>(values.size()));
    for (const double value : values) add(value);
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 0xCBF29CE484222325ull;
};

// Folds every escaping ray into a fingerprint, in the order the tracer hands them over.
struct FingerprintSink : EscapeSink {
  Fingerprint fingerprint;
  void record(const EscapedRay& ray) override {
    fingerprint.add(ray.ray_index);
    fingerprint.add(ray.direction.x);
    fingerprint.add(ray.direction.y);
    fingerprint.add(ray.direction.z);
    fingerprint.add(static_cast<std::uint64_t>(ray.bounces));
    for (const double weight : ray.weights) fingerprint.add(weight);
  }
};

std::uint64_t fingerprint_of(const TraceResult& result) {
  const EnergyTally& e = result.energy;
  Fingerprint fingerprint;
  for (const auto* values : {&e.escaped, &e.absorbed, &e.truncated, &e.missed, &e.leaked}) fingerprint.add(*values);
  fingerprint.add(static_cast<std::uint64_t>(e.bounce_energy.size()));
  for (const auto& per_bounce : e.bounce_energy) fingerprint.add(per_bounce);
  for (const std::uint64_t count : {e.leaked_rays, e.truncated_rays, e.max_bounces_seen, e.embree_queries,
                                    e.filtered_queries, e.slip_retries}) {
    fingerprint.add(count);
  }
  for (const auto& sink : result.sinks) fingerprint.add(static_cast<const FingerprintSink&>(*sink).fingerprint.value());
  return fingerprint.value();
}

// Sets up a case's trace settings, given its scene.
using Configure = std::function<void(TraceSettings&, const SurfaceScene&)>;

struct PinnedCase {
  std::string name;
  std::string spec;
  Configure configure;
  // Pinned from the tracer's own output:
  std::uint64_t fingerprint;
  std::uint64_t embree_queries, filtered_queries, slip_retries, max_bounces_seen;
};

TraceSettings settings_at(double theta_deg, double phi_deg, std::uint64_t rays) {
  TraceSettings settings;
  settings.incident_direction = direction_from_degrees(theta_deg, phi_deg);
  settings.rays = rays;
  settings.seed = 29;
  return settings;
}

const std::complex<double> kGold(0.43, 2.455);

// A generated Gaussian tile written out and read back as a periodic mesh: traced without clear starts.
std::string write_gaussian_tile() {
  const auto file = gonio::testing::fresh_directory("pinned-results-tile") / "gaussian.obj";
  geometry::write_mesh_file(geometry::make_microsurface("gaussian:slope=0.6,size=16").mesh, file.string());
  return file.string();
}

// Rays at (θ, φ) on facets of gold.
Configure gold_at(double theta_deg, double phi_deg, std::uint64_t rays) {
  return [=](TraceSettings& s, const SurfaceScene&) {
    s = settings_at(theta_deg, phi_deg, rays);
    s.eta = {kGold};
  };
}

std::vector<PinnedCase> pinned_cases() {
  return {
      {"steep grooves, normal incidence, gold", "vgroove:angle=85",
       gold_at(0.0, 0.0, 20000),
       0x59967dfd5436773cull, 380000, 98, 0, 18},
      {"steep grooves, oblique, perfect mirrors, 2 threads", "vgroove:angle=85,axis=30",
       [](TraceSettings& s, const SurfaceScene&) {
         s = settings_at(60.0, 20.0, 20000);
         s.threads = 2;
         s.block_size = 1000;  // 15 full chunks of 64 and one of 40 per block
       },
       0x996858a760cf3522ull, 670876, 37, 0, 15},
      {"steep grooves, depth cap 5, gold", "vgroove:angle=85",
       [](TraceSettings& s, const SurfaceScene&) {
         s = settings_at(10.0, 0.0, 10000);
         s.eta = {kGold};
         s.max_bounces = 5;
       },
       0x669f0eaf4fc0511full, 60010, 6, 0, 5},
      {"V-cavities, Beckmann 0.5, gold", "vcavity:distribution=beckmann,alpha=0.5",
       gold_at(30.0, 0.0, 20000),
       0xf4994d61925ab837ull, 44813, 1, 0, 3},
      {"V-cavities, GGX 1.2, three wavelengths, sink", "vcavity:distribution=ggx,alpha=1.2",
       [](TraceSettings& s, const SurfaceScene&) {
         s = settings_at(70.0, 45.0, 10000);
         s.eta = {{1.45, 1.95}, kGold, {0.18, 3.43}};
         s.escape_sink = [](std::size_t) { return std::make_unique<FingerprintSink>(); };
       },
       0x73ffa162172cd66cull, 39765, 0, 0, 119},
      {"pyramids 60, three wavelengths", "pyramids:angle=60",
       [](TraceSettings& s, const SurfaceScene&) {
         s = settings_at(40.0, 23.0, 20000);
         s.eta = {{1.45, 1.95}, kGold, {0.18, 3.43}};
       },
       0xc5e038a22d2d47caull, 135922, 1, 0, 3},
      {"inverted pyramids 70, gold, sink", "pyramids:angle=70,inverted=1",
       [](TraceSettings& s, const SurfaceScene&) {
         s = settings_at(20.0, 10.0, 10000);
         s.eta = {kGold};
         s.escape_sink = [](std::size_t) { return std::make_unique<FingerprintSink>(); };
       },
       0x58fefe00600b87c5ull, 53286, 1, 0, 7},
      {"crossed grooves 50, divergent beam through the horizon, sink", "crossed:angle=50",
       [](TraceSettings& s, const SurfaceScene&) {
         s = settings_at(85.0, 0.0, 10000);
         s.eta = {kGold};
         s.block_size = 777;
         // A cone of 10° about 85°: some of its rays come from below the horizon and miss.
         s.incident_direction_per_ray = [](std::uint64_t, RayRandomStream& random) {
           return direction_from_degrees(75.0 + 20.0 * random.uniform(), 360.0 * random.uniform());
         };
         s.escape_sink = [](std::size_t) { return std::make_unique<FingerprintSink>(); };
       },
       0x78992922dd96febfull, 50344, 0, 0, 3},
      {"Gaussian heightfield, gold", "gaussian:slope=0.6,size=32",
       gold_at(50.0, 130.0, 20000),
       0x0377a9d13f87976dull, 63815, 1, 0, 6},
      {"Gaussian heightfield, rays aimed at its vertices", "gaussian:slope=0.5,size=64",
       [](TraceSettings& s, const SurfaceScene& scene) {
         s = settings_at(50.0, 130.0, 20000);
         const glm::dvec3 down = -s.incident_direction;
         s.entry_point = [&scene, down](std::uint64_t, RayRandomStream& random) {
           const auto triangle = static_cast<std::uint32_t>(random.uniform() * scene.triangle_count());
           return gonio::testing::entry_towards(scene, scene.point_on_triangle(triangle, 0.0, 0.0), down);
         };
       },
       0xcae2c376c3b8e178ull, 53778, 20337, 63, 9},
      {"grating, rays a hair above the horizon", "vgroove:distribution=beckmann,alpha=3,grooves=64",
       [](TraceSettings& s, const SurfaceScene&) {
         s = settings_at(0.0, 0.0, 1500);
         const double cos_theta = 1e-6, sin_theta = std::sqrt(1.0 - cos_theta * cos_theta);
         const double phi = radians_from_degrees(17.0);
         s.incident_direction = {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
         s.eta = {kGold};
       },
       0x519eb477adf4f4d0ull, 1876631, 2102, 0, 2},
      {"imported periodic mesh, gold", "mesh:" + write_gaussian_tile() + ",periodic=1",
       gold_at(35.0, 20.0, 20000),
       0x70584aed4c1fc2ccull, 56334, 0, 0, 7},
      // A pyramid three times taller than wide.
      {"finite tall mesh, oblique, gold", "mesh:" + gonio::testing::write_pyramid_obj("pinned-results", 3.0),
       gold_at(70.0, 20.0, 20000),
       0xe8f671a107e5f51aull, 40000, 0, 0, 1},
      {"Lambertian facets, two wavelengths", "lambertian:albedo=0.5",
       [](TraceSettings& s, const SurfaceScene&) {
         s = settings_at(45.0, 0.0, 20000);
         s.eta = {kGold, {0.18, 3.43}};  // no Fresnel on a diffuse facet: the albedo at both
       },
       0x5b6060d51f865baaull, 20020, 0, 0, 1},
  };
}

TEST(PinnedResults, EveryBitOfEveryTallyAndQueryCountIsAsPinned) {
  EmbreeDevice device;
  for (const PinnedCase& pinned : pinned_cases()) {
    SCOPED_TRACE(pinned.name);
    const TracedSample sample(device, geometry::make_microsurface(pinned.spec));
    TraceSettings settings;
    pinned.configure(settings, sample.scene());
    const TraceResult result = sample.trace(settings);
    const EnergyTally& e = result.energy;
    EXPECT_EQ(e.leaked_rays, 0u);
    const std::uint64_t fingerprint = fingerprint_of(result);
    EXPECT_EQ(fingerprint, pinned.fingerprint);
    EXPECT_EQ(e.embree_queries, pinned.embree_queries);
    EXPECT_EQ(e.filtered_queries, pinned.filtered_queries);
    EXPECT_EQ(e.slip_retries, pinned.slip_retries);
    EXPECT_EQ(e.max_bounces_seen, pinned.max_bounces_seen);
    if (::testing::Test::HasFailure()) {  // the values this tracer gives, as the table's numbers
      std::printf("%s: 0x%016" PRIx64 "ull, %" PRIu64 ", %" PRIu64 ", %" PRIu64 ", %" PRIu64 "\n", pinned.name.c_str(),
                  fingerprint, e.embree_queries, e.filtered_queries, e.slip_retries, e.max_bounces_seen);
    }
  }
}

}  // namespace
}  // namespace gonio::tracer
