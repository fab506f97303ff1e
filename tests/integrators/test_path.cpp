// Scene-level tests of the path tracer: the analytic furnace with every light sampler and depth limit,
// a many-light scene whose mean cannot depend on the light sampler, and determinism across threads,
// tile sizes and packet widths.
#include <gtest/gtest.h>

#include <cmath>

#include "render/renderer.h"
#include "scene/loaders.h"

namespace candela {
namespace {

struct PixelStats {
  double mean = 0, stderr_mean = 0;
};

// Mean over pixels of the per-pixel luminance-free average (mean of RGB), with the standard error of
// that mean from the spread between pixels (pixels are independent: their samples are scrambled
// independently).
PixelStats image_mean(const Image& img) {
  const size_t n = img.pixels.size();
  double s = 0, s2 = 0;
  for (const Vec3f& p : img.pixels) {
    double v = double(average(p));
    s += v;
    s2 += v * v;
  }
  PixelStats r;
  r.mean = s / double(n);
  double var = std::max(0.0, (s2 - double(n) * r.mean * r.mean) / double(n - 1));
  r.stderr_mean = std::sqrt(var / double(n));
  return r;
}

RenderOptions small_options(int w, int h, int spp) {
  RenderOptions o;
  o.width = w;
  o.height = h;
  o.spp = spp;
  o.threads = 2;
  o.tile_size = 16;
  return o;
}

// Furnace: a closed box of albedo a = 0.5 emitting radiance 1 everywhere. With pbrt-v4's depth
// counting, maxdepth d sees emission from vertices 0..d: L = sum_{k=0}^{d} a^k; unlimited depth gives
// 1 / (1 - a) = 2. Test: |mean - L| < 4.5 standard errors (two-sided false-positive rate about 7e-6 per
// case under the normal approximation; 10 cases).
struct FurnaceCase {
  const char* sampler;
  int max_depth;
};

class FurnaceTest : public ::testing::TestWithParam<FurnaceCase> {};

TEST_P(FurnaceTest, MeanMatchesAnalyticRadiance) {
  static const Scene scene = builtin_scene("furnace");
  const FurnaceCase c = GetParam();
  RenderOptions o = small_options(48, 48, 16);
  o.light_sampler = c.sampler;
  o.max_depth = c.max_depth;
  o.seed = 7;
  RenderResult r = render(scene, o);
  PixelStats st = image_mean(r.film.image());
  double expected = 0;
  for (int k = 0; k <= c.max_depth && k < 200; ++k) expected += std::pow(0.5, k);
  EXPECT_EQ(r.counters.nonfinite, 0u);
  EXPECT_NEAR(st.mean, expected, 4.5 * st.stderr_mean + 1e-6)
      << "sampler " << c.sampler << " max_depth " << c.max_depth << " stderr " << st.stderr_mean;
  // The estimate must actually be noisy-but-tight, not trivially exact or wildly spread.
  EXPECT_LT(st.stderr_mean, 0.02);
}

INSTANTIATE_TEST_SUITE_P(Samplers, FurnaceTest,
                         ::testing::Values(FurnaceCase{"uniform", 0}, FurnaceCase{"uniform", 1}, FurnaceCase{"uniform", 2},
                                           FurnaceCase{"uniform", 5}, FurnaceCase{"uniform", 1000},
                                           FurnaceCase{"power", 0}, FurnaceCase{"power", 1}, FurnaceCase{"power", 2},
                                           FurnaceCase{"power", 5}, FurnaceCase{"power", 1000}),
                         [](const auto& param_info) {
                           return std::string(param_info.param.sampler) + "_depth" + std::to_string(param_info.param.max_depth);
                         });

// The built-in building has area, point and spot lights behind walls: the image mean may not depend
// on the light sampler. Independent renders (different seeds); paired per-pixel differences; two-sided
// z-test at 4.5 sigma (false-positive rate about 7e-6).
TEST(ManyLights, MeanDoesNotDependOnLightSampler) {
  static const Scene scene = builtin_scene("default");
  RenderOptions o = small_options(64, 48, 64);
  o.camera = "doorway";
  o.light_sampler = "uniform";
  o.seed = 1;
  Image a = render(scene, o).film.image();
  o.light_sampler = "power";
  o.seed = 2;
  Image b = render(scene, o).film.image();
  Image diff = a;
  for (size_t i = 0; i < diff.pixels.size(); ++i) diff.pixels[i] = a.pixels[i] - b.pixels[i];
  PixelStats d = image_mean(diff), ma = image_mean(a);
  EXPECT_GT(ma.mean, 0.01) << "the view should be lit";
  EXPECT_NEAR(d.mean, 0.0, 4.5 * d.stderr_mean) << "uniform mean " << ma.mean << " power mean " << image_mean(b).mean;
}

// Same seed: bit-identical images whatever the thread count and tile size.
TEST(Determinism, ThreadsAndTileSizesGiveIdenticalImages) {
  static const Scene scene = builtin_scene("default");
  RenderOptions o = small_options(70, 46, 3);  // sizes that are not multiples of the tiles
  o.seed = 11;
  o.threads = 1;
  o.tile_size = 4;
  Image ref = render(scene, o).film.image();
  for (auto [threads, tile] : {std::pair{2, 16}, std::pair{2, 32}, std::pair{1, 64}, std::pair{2, 12}}) {
    o.threads = threads;
    o.tile_size = tile;
    Image img = render(scene, o).film.image();
    ASSERT_EQ(img.pixels.size(), ref.pixels.size());
    size_t differing = 0;
    for (size_t i = 0; i < img.pixels.size(); ++i)
      if (!(img.pixels[i] == ref.pixels[i])) ++differing;
    EXPECT_EQ(differing, 0u) << threads << " threads, tile " << tile;
  }
  // A different seed must change the image (the test can fail).
  o.seed = 12;
  Image other = render(scene, o).film.image();
  size_t differing = 0;
  for (size_t i = 0; i < other.pixels.size(); ++i)
    if (!(other.pixels[i] == ref.pixels[i])) ++differing;
  EXPECT_GT(differing, other.pixels.size() / 2);
}

TEST(Determinism, PacketWidthDoesNotChangeTheImage) {
  static const Scene scene = builtin_scene("default");
  RenderOptions o = small_options(64, 48, 2);
  o.packet_width = 8;
  Image a = render(scene, o).film.image();
  o.packet_width = 16;
  Image b = render(scene, o).film.image();
  size_t differing = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i)
    if (!(a.pixels[i] == b.pixels[i])) ++differing;
  EXPECT_EQ(differing, 0u);
}

// Each tile rendered alone into its own film, in reverse order, then merged, equals one render.
TEST(Determinism, TilesRenderedApartMergeToOneRender) {
  static const Scene scene = builtin_scene("default");
  RenderOptions o = small_options(48, 32, 2);
  o.tile_size = 16;
  Image whole = render(scene, o).film.image();

  Accel accel(scene);
  Camera camera(scene.cameras[0], 48, 32);
  LightSampler sampler = create_light_sampler(o.light_sampler, scene);
  IntegratorSettings settings;
  settings.max_depth = o.max_depth;
  settings.seed = o.seed;
  settings.packet_width = Accel::native_packet_width() >= 16 ? 16 : 8;
  RenderContext ctx{scene, accel, camera, sampler, settings};
  auto integrator = create_integrator("path", ctx);
  Film merged(48, 32);
  std::vector<TileRect> tiles = make_tiles(48, 32, 16);
  for (auto it = tiles.rbegin(); it != tiles.rend(); ++it) {
    Film part(48, 32);
    RayCounters counters(scene.lights.size());
    integrator->render_tile(*it, 0, 1, part, counters);  // samples in two separate calls
    integrator->render_tile(*it, 1, 2, part, counters);
    merged.copy_tile(part, *it);
  }
  Image m = merged.image();
  for (size_t i = 0; i < m.pixels.size(); ++i) ASSERT_EQ(m.pixels[i], whole.pixels[i]) << "pixel " << i;
}

}  // namespace
}  // namespace candela
