// Cost of one light choice per shading point (sample + the pmf the MIS weight at the next hit needs)
// for each light sampler, on the soda building's office view (23,846 lights): Google Benchmark.
//
// Shading points: the first hits of the office camera at 160x120 and one diffuse bounce from each (the
// mix of points a path tracer asks about). The cache is learnt from the same view as in a render.
// Run from the repository root: ./build/bench/bench_lightselect [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <random>

#include "generate/building.h"
#include "integrators/estimate/estimate.h"
#include "render/renderer.h"
#include "scene/interaction.h"
#include "scene/loaders.h"

namespace candela {
namespace {

struct World {
  Scene scene;
  std::unique_ptr<Accel> accel;
  std::unique_ptr<Camera> camera;
  std::vector<LightSampleContext> points;
  std::vector<std::unique_ptr<LightSampler>> samplers;  // uniform, bvh, importance-bvh, cache
  CacheLearning learning;

  World() {
    // The suite's soda (bench_suite writes it), else generated here
    const std::filesystem::path json = std::filesystem::exists("bench-out/suite/soda.json")
                                           ? std::filesystem::path("bench-out/suite/soda.json")
                                           : std::filesystem::path("bench-out/lightselect/soda.json");
    if (!std::filesystem::exists(json)) {
      std::filesystem::create_directories(json.parent_path());
      write_building(generate_building(building_preset("soda"), 1), json.string());
    }
    scene = load_scene(json.string());
    accel = std::make_unique<Accel>(scene);
    camera = std::make_unique<Camera>(scene.cameras[scene.find_camera("office")], 160, 120);
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<float> u(0, 1);
    for (int y = 0; y < 120; ++y)
      for (int x = 0; x < 160; ++x) {
        Hit h = accel->intersect(camera->generate_ray(float(x) + 0.5f, float(y) + 0.5f));
        if (!h.valid()) continue;
        SurfacePoint sp = surface_point(scene, h.mesh, h.triangle, h.u, h.v);
        points.push_back({sp.p, sp.ng});
        // One cosine-ish bounce: a random direction on the side the camera sees
        Vec3f d = normalize(Vec3f(u(rng) - 0.5f, u(rng) - 0.5f, u(rng) - 0.5f));
        Vec3f n = face_forward(sp.ng, -camera->generate_ray(float(x) + 0.5f, float(y) + 0.5f).d);
        if (dot(d, n) < 0) d = -d;
        Ray r{offset_ray_origin(sp.p, n), d, 0, kInfinity};
        Hit b = accel->intersect(r);
        if (!b.valid()) continue;
        SurfacePoint bp = surface_point(scene, b.mesh, b.triangle, b.u, b.v);
        points.push_back({bp.p, bp.ng});
      }
    const LightSampler est = estimation_light_sampler(scene, LightSamplerKind::Cache);
    IntegratorSettings is;
    is.seed = 3;
    RenderContext ctx{scene, *accel, *camera, est, is};
    RayCounters c(0);
    learning = learn_light_cache(ctx, EstimateSettings{}, LightCacheSettings{}, c);
    LightSamplerInputs in;
    in.estimate = &learning.global;
    in.cells = &learning.cells;
    in.grid = learning.grid;
    for (const char* name : {"uniform", "bvh", "importance-bvh", "cache"})
      samplers.push_back(std::make_unique<LightSampler>(create_light_sampler(parse_light_sampler(name), scene, in)));
  }
};

World& world() {
  static World w;
  return w;
}

void BM_SelectLight(benchmark::State& state) {
  World& w = world();
  const LightSampler& ls = *w.samplers[size_t(state.range(0))];
  state.SetLabel(ls.name());
  size_t i = 0;
  float u = 0.37f, acc = 0;
  for (auto _ : state) {
    const LightSampleContext& ctx = w.points[i];
    if (++i == w.points.size()) i = 0;
    u += 0.6180339f;
    if (u >= 1) u -= 1;
    if (auto s = ls.sample(u, ctx)) acc += ls.pmf(ctx, s->light);
    benchmark::DoNotOptimize(acc);
  }
  state.SetItemsProcessed(int64_t(state.iterations()));
}

}  // namespace
}  // namespace candela

BENCHMARK(candela::BM_SelectLight)->DenseRange(0, 3)->Unit(benchmark::kNanosecond);
BENCHMARK_MAIN();
