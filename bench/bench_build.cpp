// Build and load times that used to be wall-clock assertions in the tests (moved here so that a busy
// machine cannot fail the suite): the light BVH over 24,000 lights (tests/lights/test_lightbvh.cpp,
// LightBVHBuild.TwentyFourThousandLights, asserted < 1 s) and a light choice in that tree, and loading
// each shared level (tests/scene/test_importers.cpp, SharedLevels.LoadsEveryLightAndCamera, asserted
// < 1 s each): Google Benchmark.
// Run from the repository root: ./build/bench/bench_build [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "lights/lightsamplers.h"
#include "scene/loaders.h"
#include "scene/scene.h"

namespace candela {
namespace {

float uniform(std::mt19937_64& rng) { return float(rng() >> 40) * 0x1p-24f; }

// The test's scene: a 120 m floor, 12,000 separate ceiling tiles facing down (one area light each) and
// 6,000 point and 6,000 spot lights at random (seed 31) above the floor.
Scene large_light_scene() {
  Scene s;
  s.source = "bench:large";
  auto material = [&](Vec3f emission) {
    Material m;
    m.name = fmt::format("m{}", s.materials.size());
    m.base_color = Vec3f(0.5f);
    m.emission = emission;
    s.materials.push_back(m);
    return uint32_t(s.materials.size() - 1);
  };
  auto mesh = [&](uint32_t mat) -> Mesh& {
    s.meshes.emplace_back();
    s.meshes.back().name = fmt::format("mesh{}", s.meshes.size() - 1);
    s.meshes.back().material = mat;
    return s.meshes.back();
  };
  auto quad = [](Mesh& m, Vec3f p0, Vec3f e1, Vec3f e2) {
    const uint32_t b = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), {p0, p0 + e1, p0 + e1 + e2, p0 + e2});
    m.indices.insert(m.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
  };
  const uint32_t emit = material(Vec3f(3.0f));
  quad(mesh(material(Vec3f(0.0f))), {-60, 0, -60}, {0, 0, 120}, {120, 0, 0});
  Mesh& tiles = mesh(emit);
  for (int i = 0; i < 120; ++i)
    for (int j = 0; j < 100; ++j) quad(tiles, {-60 + float(i), 8, -50 + float(j)}, {0.5f, 0, 0}, {0, 0, 0.5f});
  std::mt19937_64 rng(31);
  for (int i = 0; i < 12000; ++i) {
    const Vec3f p(-60 + 120 * uniform(rng), 0.2f + 7.3f * uniform(rng), -60 + 120 * uniform(rng));
    const float scale = 0.05f + 5.0f * uniform(rng);
    const Vec3f intensity = Vec3f(0.5f + uniform(rng), 0.5f + uniform(rng), 0.5f + uniform(rng)) * scale;
    if (i < 6000) {
      s.lights.emplace_back(PointLight{p, intensity});
    } else {
      const float outer = (10.0f + 70.0f * uniform(rng)) * kPi / 180;
      const float inner = outer * (0.1f + 0.8f * uniform(rng));
      const float z = 2 * uniform(rng) - 1, phi = 2 * kPi * uniform(rng), r = std::sqrt(std::max(0.0f, 1 - z * z));
      s.lights.emplace_back(SpotLight{p, {r * std::cos(phi), r * std::sin(phi), z}, intensity, std::cos(inner), std::cos(outer)});
    }
  }
  finalize_scene(s, false);
  return s;
}

const Scene& large_scene() {
  static const Scene s = large_light_scene();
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
    if (auto smp = sampler.sample(uniform(rng), ctx)) acc += double(smp->pmf);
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
