// Scene-level tests of the path tracer: the analytic furnace with every light sampler and depth limit,
// a many-light scene whose mean cannot depend on the light sampler (every sampler against a uniform
// reference, whole image and per region), and determinism across threads, tile sizes and packet widths.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "render/renderer.h"
#include "scene/loaders.h"
#include "scene/scene.h"
#include "support/chi2.h"
#include "two_rooms.h"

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
  o.light_sampler = parse_light_sampler(c.sampler);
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
  o.light_sampler = LightSamplerKind::Uniform;
  o.seed = 1;
  Image a = render(scene, o).film.image();
  o.light_sampler = LightSamplerKind::Power;
  o.seed = 2;
  Image b = render(scene, o).film.image();
  Image diff = a;
  for (size_t i = 0; i < diff.pixels.size(); ++i) diff.pixels[i] = a.pixels[i] - b.pixels[i];
  PixelStats d = image_mean(diff), ma = image_mean(a);
  EXPECT_GT(ma.mean, 0.01) << "the view should be lit";
  EXPECT_NEAR(d.mean, 0.0, 4.5 * d.stderr_mean) << "uniform mean " << ma.mean << " power mean " << image_mean(b).mean;
}

// Every light sampler against a uniform reference on two_rooms(). An error in a sampler's sample / pmf
// pair (a pmf twin that disagrees with the pmf a sample carries, which skews the MIS weights of
// emission hit by BSDF rays; a light that can never be drawn; a wrong pmf in the estimator) biases
// the image; uniform selection is trivially correct.
//
// Statistics: the reference is uniform at 1024 spp (seed 1), each sampler renders 256 spp (seeds
// 2..6): independent renders, paired per-pixel differences, so that the standard error of a mean of
// differences comes from the spread of the differences between pixels (pixels are independent).
// Checked: the whole image and the 16 regions of a 4x4 grid, two-sided z-tests with Bonferroni over the
// 17 tests x 5 samplers for a family-wise false-positive rate of 1e-3 (z about 4.4, normal
// approximation). Fixed seeds make the outcome deterministic; the rate is the chance that a correct
// sampler fails for some seed.
// (One test rather than one per sampler: CTest runs every test in its own process, which would render
// the reference five times.)
TEST(SamplerVsUniform, ImageAndRegionMeansMatchTheUniformReference) {
  static const Scene scene = test::two_rooms();
  constexpr int kWidth = 64, kHeight = 48;
  RenderOptions ro = small_options(kWidth, kHeight, 1024);
  ro.light_sampler = LightSamplerKind::Uniform;
  ro.seed = 1;
  const Image ref = render(scene, ro).image();
  const PixelStats mref = image_mean(ref);
  ASSERT_GT(mref.mean, 0.01) << "the view should be lit";
  const double z = test::normal_two_sided_quantile(1e-3 / (17.0 * 5.0));
  const std::pair<const char*, uint64_t> cases[] = {
      {"power", 2}, {"bvh", 3}, {"importance", 4}, {"importance-bvh", 5}, {"cache", 6}};
  for (const auto& [name, seed] : cases) {
    SCOPED_TRACE(name);
    RenderOptions o = small_options(kWidth, kHeight, 256);
    o.light_sampler = parse_light_sampler(name);
    o.seed = seed;
    RenderResult r = render(scene, o);
    EXPECT_EQ(r.counters.nonfinite, 0u);
    const Image img = r.image();
    ASSERT_EQ(img.pixels.size(), ref.pixels.size());
    Image d = ref;
    for (size_t i = 0; i < d.pixels.size(); ++i) d.pixels[i] = img.pixels[i] - ref.pixels[i];
    const PixelStats whole = image_mean(d);
    EXPECT_NEAR(whole.mean, 0.0, z * whole.stderr_mean)
        << name << ": mean " << image_mean(img).mean << " against uniform " << mref.mean << " (z = " << z << ")";
    // The test has power: its tolerance is a small share of the image's brightness.
    EXPECT_LT(z * whole.stderr_mean, 0.05 * mref.mean) << name;
    for (int ry = 0; ry < 4; ++ry)
      for (int rx = 0; rx < 4; ++rx) {
        Image block(16, 12), ref_block(16, 12);
        for (int y = 0; y < 12; ++y)
          for (int x = 0; x < 16; ++x) {
            block.at(x, y) = d.at(rx * 16 + x, ry * 12 + y);
            ref_block.at(x, y) = ref.at(rx * 16 + x, ry * 12 + y);
          }
        const PixelStats b = image_mean(block);
        EXPECT_NEAR(b.mean, 0.0, z * b.stderr_mean + 1e-7)
            << name << ": region " << rx << "," << ry << " uniform mean " << image_mean(ref_block).mean;
      }
  }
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
  auto integrator = create_integrator(IntegratorKind::Path, ctx);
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
