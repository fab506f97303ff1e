// Build and load times that used to be wall-clock assertions in the tests (moved here so that a busy
// machine cannot fail the suite): the light BVH over 24,000 lights (tests/lights/test_lightbvh.cpp,
// LightBVHBuild.TwentyFourThousandLights, asserted < 1 s) and a light choice in that tree, and loading
// each shared level (tests/scene/test_importers.cpp, SharedLevels.LoadsEveryLightAndCamera, asserted
// < 1 s each): Google Benchmark.
// Run from the repository root: ./build/bench/bench_build [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <filesystem>
#include <random>
#include <string>

#include "lights/lightsamplers.h"
#include "scene/loaders.h"
#include "scene/scene.h"
#include "support/scene_builder.h"

namespace candela {
namespace {

// The light BVH test's scene (tests/support/scene_builder.h): 24,000 lights of every kind, seed 31.
const Scene& large_scene() {
  static const Scene s = [] {
    std::mt19937_64 rng(31);
    return test::large_light_scene(rng);
  }();
  return s;
}

void BM_LightBVHBuild_24000Lights(benchmark::State& state) {
  const Scene& s = large_scene();
  for (auto _ : state) {
    BVHLightSampler sampler(s);
    benchmark::DoNotOptimize(sampler.node_count());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(s.lights.size()));
}

void BM_LightBVHSample_24000Lights(benchmark::State& state) {
  const Scene& s = large_scene();
  const BVHLightSampler sampler(s);
  const LightSampleContext ctx{{1, 0, 2}, {0, 1, 0}};
  std::mt19937_64 rng(5);
  double acc = 0;
  for (auto _ : state) {
    if (auto smp = sampler.sample(test::uniform_float(rng), ctx)) acc += double(smp->pmf);
    benchmark::DoNotOptimize(acc);
  }
  state.SetItemsProcessed(int64_t(state.iterations()));
}

void BM_LoadSharedLevel(benchmark::State& state, const std::string& relative) {
  const std::filesystem::path path = std::filesystem::path(CANDELA_SHARED_DIR) / "scenes" / relative;
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(fmt::format("missing {}", path.string()).c_str());
    return;
  }
  size_t triangles = 0;
  for (auto _ : state) {
    Scene scene = load_scene(path.string());
    triangles = scene.triangle_count();
    benchmark::DoNotOptimize(triangles);
  }
  state.counters["triangles"] = double(triangles);
}

}  // namespace

BENCHMARK(BM_LightBVHBuild_24000Lights)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LightBVHSample_24000Lights)->Unit(benchmark::kNanosecond);
BENCHMARK_CAPTURE(BM_LoadSharedLevel, eggandbacon, std::string("nexuiz-eggandbacon/eggandbacon.gltf"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LoadSharedLevel, aggressor, std::string("nexuiz-aggressor/aggressor.gltf"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LoadSharedLevel, oacmpdm2, std::string("oacmp-oacmpdm2/oacmpdm2.gltf"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LoadSharedLevel, bleach, std::string("nexuiz-bleach/bleach.gltf"))
    ->Unit(benchmark::kMillisecond);

}  // namespace candela

BENCHMARK_MAIN();
