// bench_tracer: the full tracer (bounces, Fresnel, energy and bounce tallies, leak checks)
// against a bare Embree loop that only intersects and reflects, on the same scene, incident
// direction, rays and thread count (issue 3 §4). Prints paths/s of both, their ratio, and the
// 2-vs-1-thread scaling.
//
// The bare loop is deliberately minimal: a plain robust Embree scene without the tracer's
// intersection filter, self-intersection avoided by tnear = 1e-4·scale (which is *not* leak-proof
// in narrow valleys; it is a speed reference, not a tracer), Embree's Ng, periodic wrap-around,
// the same stratified origins and the same per-ray V-cavity draw.
//
// Usage: bench_tracer [paths_per_run (default 2000000)] [repeats (default 3, best is kept)]
#include "core/conventions.h"
#include "geometry/microsurface.h"
#include "materials/material.h"
#include "tracer/sample_tracer.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#if defined(__SSE__)
#include <pmmintrin.h>
#include <xmmintrin.h>
#endif

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

using namespace gonio;
using namespace gonio::tracer;

namespace {

// A plain Embree scene of the same float vertices (same centring as SurfaceScene), no filter.
class BareScene {
 public:
  BareScene(const EmbreeDevice& device, const geometry::TriMesh& mesh, const SurfaceScene& reference) {
    scene_ = rtcNewScene(device.get());
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    RTCGeometry geometry = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                 3 * sizeof(float), mesh.n_vertices()));
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0,
                                                                   RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.n_faces()));
    for (const auto v : mesh.vertices()) {
      for (int axis = 0; axis < 3; ++axis)
        vertices[3 * v.idx() + axis] = static_cast<float>(mesh.point(v)[axis] - reference.offset()[axis]);
    }
    for (const auto f : mesh.faces()) {
      int corner = 0;
      for (const auto v : mesh.fv_range(f)) indices[3 * f.idx() + corner++] = static_cast<unsigned>(v.idx());
    }
    rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_HIGH);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene_, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene_);
    device.check("BareScene");
  }
  ~BareScene() { rtcReleaseScene(scene_); }
  RTCScene get() const { return scene_; }

 private:
  RTCScene scene_;
};

struct Throughput {
  double paths_per_second = 0.0;  // wall clock
  double cpu_seconds = 0.0;       // process CPU time (robust when other jobs share the cores)
  double rays_per_path = 0.0;
  double escaped = 0.0;
};

// The bare loop: intersect, reflect, wrap; nothing else.
Throughput run_bare(const BareScene& bare, const TraceTarget& target, const glm::dvec3& wi, std::uint64_t paths,
                    int threads) {
  const SurfaceScene& scene = *target.scene;
  const glm::dvec3 lower = scene.lower(), upper = scene.upper();
  const glm::dvec2 period = scene.period();
  const double epsilon = 1e-4 * scene.scale();
  const std::size_t strata_x = std::max<std::size_t>(1, static_cast<std::size_t>(std::sqrt(double(paths))));
  const std::size_t strata_y = paths / strata_x;
  const std::size_t block_size = 4096, blocks = (paths + block_size - 1) / block_size;
  std::vector<std::uint64_t> escaped(blocks), queries(blocks);
  const std::clock_t cpu_start = std::clock();
  const auto start = std::chrono::steady_clock::now();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1), [&](const tbb::blocked_range<std::size_t>& range) {
#if defined(__SSE__)
      _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
      _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
#endif
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      for (std::size_t block = range.begin(); block < range.end(); ++block) {
        std::uint64_t block_escaped = 0, block_queries = 0;
        const std::uint64_t end = std::min<std::uint64_t>(paths, (block + 1) * block_size);
        for (std::uint64_t ray = block * block_size; ray < end; ++ray) {
          RayRandomStream random(1, ray);
          const RayFrame frame = target.frame_per_ray ? target.frame_per_ray({random.uniform(), random.uniform()}) : target.frame;
          glm::dvec3 d = glm::normalize(frame.scene_from_sample * -wi);
          double u0 = random.uniform(), u1 = random.uniform();
          if (ray < strata_x * strata_y) {
            u0 = (double(ray % strata_x) + u0) / double(strata_x);
            u1 = (double(ray / strata_x) + u1) / double(strata_y);
          }
          glm::dvec3 p(lower.x + u0 * (upper.x - lower.x), lower.y + u1 * (upper.y - lower.y), scene.start_height());
          for (int bounce = 0; bounce < 1000;) {
            if (d.z >= 0.0 && p.z >= upper.z) {
              ++block_escaped;
              break;
            }
            double t_exit = std::numeric_limits<double>::infinity();
            int exit_axis = -1;
            for (int axis = 0; axis < 3; ++axis) {
              if (d[axis] == 0.0) continue;
              const double t = ((d[axis] > 0.0 ? upper[axis] : lower[axis]) - p[axis]) / d[axis];
              if (t < t_exit) t_exit = t, exit_axis = axis;
            }
            t_exit = std::max(t_exit, 0.0);
            RTCRayHit query;
            query.ray.org_x = float(p.x), query.ray.org_y = float(p.y), query.ray.org_z = float(p.z);
            query.ray.dir_x = float(d.x), query.ray.dir_y = float(d.y), query.ray.dir_z = float(d.z);
            query.ray.tnear = bounce > 0 ? float(epsilon) : 0.0f;
            query.ray.tfar = float(t_exit + epsilon);
            query.ray.time = 0.0f, query.ray.mask = 0xFFFFFFFFu, query.ray.id = 0, query.ray.flags = 0;
            query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(bare.get(), &context, &query);
            ++block_queries;
            if (query.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
              p += double(query.ray.tfar) * d;
              glm::dvec3 n = glm::normalize(glm::dvec3(query.hit.Ng_x, query.hit.Ng_y, query.hit.Ng_z));
              if (glm::dot(n, d) > 0.0) n = -n;
              if (frame.orthonormal) {
                d = glm::normalize(reflect_about(-d, n));
              } else {
                const glm::dvec3 ds = glm::normalize(frame.sample_from_scene * d);
                const glm::dvec3 ns = glm::normalize(frame.sample_normal_from_scene * n);
                d = glm::normalize(frame.scene_from_sample * reflect_about(-ds, ns));
              }
              ++bounce;
              continue;
            }
            if (exit_axis == 2 && d.z > 0.0) {
              ++block_escaped;
              break;
            }
            if (exit_axis == 2) break;  // fell through (the bare loop is not leak-proof)
            p += t_exit * d;
            p[exit_axis] = d[exit_axis] > 0.0 ? lower[exit_axis] : upper[exit_axis];
            (void)period;
          }
        }
        escaped[block] = block_escaped;
        queries[block] = block_queries;
      }
    });
  });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Throughput result;
  result.cpu_seconds = double(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  std::uint64_t total_escaped = 0, total_queries = 0;
  for (std::size_t b = 0; b < blocks; ++b) total_escaped += escaped[b], total_queries += queries[b];
  result.paths_per_second = double(paths) / seconds;
  result.rays_per_path = double(total_queries) / double(paths);
  result.escaped = double(total_escaped) / double(paths);
  return result;
}

Throughput run_full(const TracedSample& sample, const TraceSettings& settings) {
  const std::clock_t cpu_start = std::clock();
  const TraceResult result = sample.trace(settings);
  Throughput throughput;
  throughput.cpu_seconds = double(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  throughput.paths_per_second = double(result.rays) / result.seconds;
  throughput.rays_per_path = double(result.energy.embree_queries) / double(result.rays);
  throughput.escaped = result.energy.escaped[0];
  if (result.energy.leaked_rays != 0) std::fprintf(stderr, "WARNING: %llu leaked rays\n", (unsigned long long)result.energy.leaked_rays);
  return throughput;
}

template <class F>
Throughput best_of(int repeats, F&& run) {
  Throughput best;
  for (int i = 0; i < repeats; ++i) {
    const Throughput t = run();
    if (t.paths_per_second > best.paths_per_second) best = t;
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const std::uint64_t paths = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 2000000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 3;
  const double theta_i_deg = 30.0;
  const glm::dvec3 wi = direction_from_degrees(theta_i_deg, 0.0);
  const std::complex<double> gold = materials::find_material("Au").index_at(550.0);

  const std::vector<std::pair<std::string, std::string>> cases = {
      {"1D grating tile, 45 deg (4 triangles)", "vgroove:angle=45"},
      {"V-cavity ensemble, Beckmann alpha=0.5", "vcavity:distribution=beckmann,alpha=0.5"},
      {"groove mesh, 32768 Beckmann grooves (131k triangles)", "vgroove:distribution=beckmann,alpha=0.5,grooves=32768"},
      {"Gaussian heightfield 256x256 (131k triangles)", "gaussian:slope=0.5,size=256"},
  };
  EmbreeDevice device;
  std::printf("bench_tracer: theta_i = %.0f deg, %llu paths per run, best of %d; full = Fresnel (Au 550 nm) + energy "
              "and bounce tallies + leak checks\n\n",
              theta_i_deg, (unsigned long long)paths, repeats);
  std::printf("%-54s %3s %9s %9s %9s %6s %6s %9s %6s %6s\n", "scene", "thr", "full", "full F=1", "bare", "ratio",
              "F=1/b", "cpu ratio", "r/path", "bare");
  std::printf("%-54s %3s %9s %9s %9s\n", "", "", "Mpaths/s", "Mpaths/s", "Mpaths/s");
  for (const auto& [name, spec] : cases) {
    const geometry::Microsurface surface = geometry::make_microsurface(spec);
    const TracedSample sample(device, surface);
    const BareScene bare(device, surface.mesh, sample.scene());
    double full_one = 0.0, bare_one = 0.0;
    for (const int threads : {1, 2}) {
      TraceSettings settings;
      settings.incident_direction = wi;
      settings.rays = paths;
      settings.threads = threads;
      settings.eta = {gold};
      const Throughput full = best_of(repeats, [&] { return run_full(sample, settings); });
      TraceSettings mirror = settings;
      mirror.eta.clear();
      const Throughput full_mirror = best_of(repeats, [&] { return run_full(sample, mirror); });
      const Throughput base = best_of(repeats, [&] { return run_bare(bare, sample.target(), wi, paths, threads); });
      std::printf("%-54s %3d %9.2f %9.2f %9.2f %6.2f %6.2f %9.2f %6.2f %6.2f\n", name.c_str(), threads,
                  full.paths_per_second / 1e6, full_mirror.paths_per_second / 1e6, base.paths_per_second / 1e6,
                  full.paths_per_second / base.paths_per_second, full_mirror.paths_per_second / base.paths_per_second,
                  base.cpu_seconds / full.cpu_seconds, full.rays_per_path, base.rays_per_path);
      if (threads == 1) {
        full_one = full.paths_per_second, bare_one = base.paths_per_second;
      } else {
        std::printf("%-54s     2-vs-1 threads (wall clock): full %.2fx, bare %.2fx\n", "", full.paths_per_second / full_one,
                    base.paths_per_second / bare_one);
      }
    }
  }
  std::printf("\nratio = full / bare (wall clock); F=1/b = full tracer without Fresnel / bare; cpu ratio = bare CPU time / "
              "full CPU time.\n");
  return 0;
}
