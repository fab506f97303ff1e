// Path guiding (integrators/guide/guide.h): the cells' equal-area square of directions, order-independent
// merging of the learnt sums, the guide's and the guided mixture's sampling against their densities
// (chi-square, twins bit for bit, densities that integrate to one), what the guide learns in a lit
// room, unbiased images against uniform sampling, and determinism across threads and tiles.
//
// False-positive rates: all random inputs come from fixed seeds, so outcomes are reproducible; over the
// choice of seed the chi-square tests share a family-wise rate of 1% (Sidak over kChi2Tests), and each
// image test's z-tests one of about 1e-4 (4.5 sigma, 17 tests per image).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "integrators/guide/guide.h"
#include "integrators/path/path.h"
#include "render/renderer.h"
#include "scene/loaders.h"
#include "support/chi2.h"
#include "two_rooms.h"
#include "integrators/default_scene.h"

namespace candela {
namespace {

using test::expect_same_mean;
using test::image_mean;
using test::uniform_float;

// The equal-area map (1), the guide in three cells of different classes (3), the mixture with a
// diffuse and a glossy BSDF (2)
constexpr int kChi2Tests = 6;
const double kChi2Alpha = test::sidak_alpha(0.01, kChi2Tests);

constexpr uint32_t kFaceNone = 6;

// What a cell's training might see: cos-weighted radiance from a bright patch (a lamp), a dimmer broad
// lobe (a lit wall) and a faint background over the whole sphere, in the frame of the cell's class.
double incident(uint32_t face, const Vec3f& w) {
  const Vec2f s = guide_square(face, w);
  const double x = double(s.x), y = double(s.y);
  double v = 0.01;
  if (x > 0.8 && x < 0.9 && y > 0.2 && y < 0.3) v += 40;  // the lamp: 1% of the sphere
  if (x > 0.5 && y > 0.5) v += 2 * (x - 0.5);                // the lit wall above the horizon
  return v;
}

// Training samples of cell `key` drawn uniformly over the sphere (value: incident x 4 pi, the
// one-sample estimate of the bin's integral), with some samples that bring nothing.
GuideCredit synthetic_credits(uint64_t key, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  GuideCredit c;
  const uint32_t face = uint32_t(key & 7);
  for (int i = 0; i < n; ++i) {
    const Vec3f w = sample_uniform_sphere({uniform_float(rng), uniform_float(rng)});
    const double v = uniform_float(rng) < 0.2f ? 0.0 : incident(face, w) * 4 * test::kPiD / 0.8;
    c.add(key, guide_bin(face, w), v);
  }
  return c;
}

// A grid of the square fine enough that every bin is 2 x 2 of its cells: the guide's density is
// constant inside each, so the Gauss rule integrates it exactly.
constexpr int kSquare = 2 * int(kGuideBins);

size_t square_cell(uint32_t face, const Vec3f& w) {
  const Vec2f s = guide_square(face, w);
  const int i = std::min(int(s.x * kSquare), kSquare - 1), j = std::min(int(s.y * kSquare), kSquare - 1);
  return size_t(i) * kSquare + size_t(j);
}

// Expected counts of `n` draws from a solid-angle density over the cell's square (area 1 is 4 pi sr).
template <typename Pdf>
std::vector<double> square_expected(uint32_t face, const Pdf& pdf, double n) {
  auto density = [&](double x, double y) {
    return double(pdf(guide_direction(face, Vec2f(float(x), float(y))))) * 4 * test::kPiD;
  };
  std::vector<double> e = test::integrate_grid(density, kSquare, kSquare);
  for (double& v : e) v *= n;
  return e;
}

TEST(Guide, TheSquareIsEqualAreaAndMapsBothWays) {
  std::mt19937_64 rng(1);
  for (uint32_t face = 0; face <= kFaceNone; ++face) {
    for (int i = 0; i < 1000; ++i) {
      const Vec3f w = sample_uniform_sphere({uniform_float(rng), uniform_float(rng)});
      const Vec3f back = guide_direction(face, guide_square(face, w));
      ASSERT_LT(length(back - w), 1e-4f) << "face " << face;
    }
    // The class's axis is the pole: x = 1 along it, the horizon of its surface at x = 1/2
    Vec3f axis(0.0f);
    if (face < 6) axis[int(face / 2)] = face % 2 ? -1.0f : 1.0f;
    else axis = Vec3f(0, 0, 1);
    EXPECT_EQ(guide_square(face, axis).x, 1.0f);
    EXPECT_EQ(guide_square(face, -axis).x, 0.0f);
    const Vec3f side = face == 4 || face == 5 || face == 6 ? Vec3f(1, 0, 0) : Vec3f(0, 0, 1);
    EXPECT_EQ(guide_square(face, side).x, 0.5f);
  }
  // Equal area: uniform directions fill the bins evenly (chi-square over the 32 x 32 bins)
  const uint32_t bins = kGuideBins * kGuideBins;
  std::vector<double> observed(bins, 0.0), expected(bins, 0.0);
  const int n = 400000;
  for (int i = 0; i < n; ++i) observed[guide_bin(3, sample_uniform_sphere({uniform_float(rng), uniform_float(rng)}))] += 1;
  for (double& e : expected) e = double(n) / bins;
  const test::Chi2Result r = test::chi2_test(observed, expected, int(kGuideBins), int(kGuideBins), kChi2Alpha);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(Guide, CreditsMergeToTheSameResultInAnyOrder) {
  std::mt19937_64 rng(5);
  std::vector<GuideCredit> parts(6);
  for (GuideCredit& p : parts)
    for (int i = 0; i < 500; ++i) p.add(rng() % 40, uint32_t(rng() % 1024), double(rng() % 1000) * 0.37e-3);
  GuideCredit forward, backward;
  for (size_t i = 0; i < parts.size(); ++i) {
    forward.merge(parts[i]);
    backward.merge(parts[parts.size() - 1 - i]);
  }
  forward.finish();
  backward.finish();
  ASSERT_EQ(forward.entries().size(), backward.entries().size());
  for (size_t i = 0; i < forward.entries().size(); ++i) {
    const auto &a = forward.entries()[i], &b = backward.entries()[i];
    EXPECT_TRUE(a.key == b.key && a.bin == b.bin && a.sum == b.sum && a.samples == b.samples) << i;
  }
  EXPECT_EQ(forward.samples(), 6u * 500u);
}

// Three cells of different classes, each learnt from 20,000 samples of `incident`: the guide's samples
// against its density over the square (chi-square), the twins bit for bit, the density integrating to
// one, more density on the lamp than on the background; a cell with too few samples guides nothing.
TEST(Guide, SamplesMatchTheirDensity) {
  const CellGrid grid{1.0f};
  const std::pair<Vec3f, Vec3f> points[] = {{{0.5f, 0.5f, 0.5f}, {0, 1, 0}},
                                            {{3.5f, 0.5f, 0.5f}, {-1, 0, 0}},
                                            {{6.5f, 0.5f, 0.5f}, {0, 0, 0}}};
  GuideCredit credits;
  for (int k = 0; k < 3; ++k) credits.merge(synthetic_credits(grid.key(points[k].first, points[k].second), 20000, uint64_t(10 + k)));
  const uint64_t sparse = grid.key({9.5f, 0.5f, 0.5f}, {0, 1, 0});
  credits.merge(synthetic_credits(sparse, 30, 99));
  credits.finish();
  GuideSettings gs;
  gs.neighbour_weight = 0;
  const PathGuide guide(grid, credits, gs);
  EXPECT_EQ(guide.stats().cells, 3u);
  EXPECT_EQ(guide.stats().learnt_cells, 4u);
  EXPECT_LT(guide.cell_of({9.5f, 0.5f, 0.5f}, {0, 1, 0}), 0) << "30 samples are below min_samples";
  EXPECT_LT(guide.cell_of({20.5f, 0.5f, 0.5f}, {0, 1, 0}), 0) << "a cell nothing learnt";
  EXPECT_EQ(guide.pdf(-1, Vec3f(0, 1, 0)), 0.0f);
  EXPECT_FALSE(guide.sample(-1, {0.5f, 0.5f}));

  for (const auto& [p, n] : points) {
    const int64_t cell = guide.cell_of(p, n);
    ASSERT_GE(cell, 0);
    const uint32_t face = uint32_t(grid.key(p, n) & 7);
    SCOPED_TRACE("face " + std::to_string(face));
    const int draws = 300000;
    std::mt19937_64 rng(77 + face);
    std::vector<double> observed(size_t(kSquare) * kSquare, 0.0);
    double none = 0;
    for (int i = 0; i < draws; ++i) {
      const auto s = guide.sample(cell, {uniform_float(rng), uniform_float(rng)});
      if (!s) {
        none += 1;
        continue;
      }
      ASSERT_LT(std::abs(length(s->wi) - 1), 1e-5f);
      ASSERT_EQ(s->pdf, guide.pdf(cell, s->wi)) << "the twins must agree bit for bit (MIS)";
      observed[square_cell(face, s->wi)] += 1;
    }
    const std::vector<double> expected = square_expected(face, [&](const Vec3f& w) { return guide.pdf(cell, w); }, draws);
    const double mass = test::table_sum(expected) / draws;
    EXPECT_NEAR(mass, 1.0, 1e-4) << "the density integrates to one";
    const test::Chi2Result r = test::chi2_test(observed, expected, kSquare, kSquare, kChi2Alpha, none, std::max(0.0, draws * (1 - mass)));
    EXPECT_TRUE(r.passed) << r.message;
    // It learnt the lamp: its density there is far above the background's
    const Vec3f lamp = guide_direction(face, {0.85f, 0.25f}), background = guide_direction(face, {0.2f, 0.2f});
    EXPECT_GT(guide.pdf(cell, lamp), 100 * guide.pdf(cell, background));
  }
}

// The one-sample mixture with a diffuse and a glossy BSDF whose normal is the cell's axis: samples
// against the mixture's density (chi-square; the guide's directions below the surface carry nothing and
// come back empty, and the chi-square's extra cell counts those against the density's missing mass), the
// twins bit for bit (pdf and f), the density's parts weighted alpha and 1 - alpha, and a mirror never
// guided.
TEST(Guide, TheMixtureMatchesItsDensity) {
  const CellGrid grid{1.0f};
  const Vec3f p(0.5f, 0.5f, 0.5f), n(0, 1, 0);
  GuideCredit credits = synthetic_credits(grid.key(p, n), 20000, 3);
  credits.finish();
  const PathGuide guide(grid, credits, GuideSettings{});
  const int64_t cell = guide.cell_of(p, n);
  ASSERT_GE(cell, 0);
  const uint32_t face = uint32_t(grid.key(p, n) & 7);
  const Vec3f wo = normalize(Vec3f(0.3f, 0.8f, -0.4f));
  const BSDF mirror(MaterialType::Mirror, Vec3f(0.9f), 0.0f, n);
  EXPECT_FALSE(GuidedBSDF(mirror, &guide, cell, 0.5f).guided());
  EXPECT_FALSE(GuidedBSDF(mirror, &guide, -1, 0.5f).guided());
  for (const auto& [type, roughness] : {std::pair{MaterialType::Diffuse, 1.0f}, std::pair{MaterialType::Glossy, 0.6f}}) {
    SCOPED_TRACE(type == MaterialType::Diffuse ? "diffuse" : "glossy");
    const BSDF bsdf(type, Vec3f(0.8f), roughness, n);
    const GuidedBSDF mix(bsdf, &guide, cell, 0.5f);
    ASSERT_TRUE(mix.guided());
    EXPECT_FALSE(GuidedBSDF(bsdf, &guide, -1, 0.5f).guided());
    const int draws = 300000;
    std::mt19937_64 rng(21);
    std::vector<double> observed(size_t(kSquare) * kSquare, 0.0);
    double none = 0;
    for (int i = 0; i < draws; ++i) {
      const float uc = uniform_float(rng);
      const Vec2f u{uniform_float(rng), uniform_float(rng)};
      const auto s = mix.sample(wo, uc, u);
      if (!s) {
        none += 1;
        continue;
      }
      ASSERT_EQ(s->pdf, mix.pdf(wo, s->wi)) << "the twins must agree bit for bit (MIS)";
      const Vec3f f = bsdf.f(wo, s->wi);
      ASSERT_TRUE(s->f == f) << "f is the BSDF's";
      ASSERT_FALSE(is_black(f));
      ASSERT_FALSE(s->specular);
      observed[square_cell(face, s->wi)] += 1;
    }
    // Directions the mixture can return: those where the BSDF reflects
    const auto returned = [&](const Vec3f& w) { return is_black(bsdf.f(wo, w)) ? 0.0f : mix.pdf(wo, w); };
    const std::vector<double> expected = square_expected(face, returned, draws);
    const double mass = test::table_sum(expected) / draws;
    const test::Chi2Result r = test::chi2_test(observed, expected, kSquare, kSquare, kChi2Alpha, none, std::max(0.0, draws * (1 - mass)));
    EXPECT_TRUE(r.passed) << r.message;
    // The mixture's density is alpha p_guide + (1 - alpha) p_bsdf over the whole sphere: the guide's part
    // integrates to one (partly below the surface, where those draws come back empty), the BSDF's to its
    // own mass (1 for the diffuse lobe; less for the glossy one, whose draws below the horizon come back
    // empty), and the two shares are alpha and 1 - alpha
    const auto integral = [&](const auto& pdf) { return test::table_sum(square_expected(face, pdf, 1.0)); };
    const double guide_mass = integral([&](const Vec3f& w) { return guide.pdf(cell, w); });
    const double bsdf_mass = integral([&](const Vec3f& w) { return bsdf.pdf(wo, w); });
    const double mix_mass = integral([&](const Vec3f& w) { return mix.pdf(wo, w); });
    EXPECT_NEAR(guide_mass, 1.0, 1e-4);
    if (type == MaterialType::Diffuse) {
      EXPECT_NEAR(bsdf_mass, 1.0, 2e-3);
    }
    EXPECT_GT(bsdf_mass, 0.5);
    EXPECT_NEAR(mix_mass, 0.5 * guide_mass + 0.5 * bsdf_mass, 1e-4);
  }
}

// The path tracer's own training on the two rooms: at a point of the floor under the ceiling panel,
// the learnt guide sends more density up to the panel than to the side walls, and far more than to the
// floor's other side.
TEST(Guide, LearnsWhereLightArrivesFrom) {
  static const Scene scene = test::two_rooms();
  const Accel accel(scene);
  const Camera camera(scene.cameras[0], 64, 48);
  const LightSampler ls = create_light_sampler(LightSamplerKind::Power, scene);
  IntegratorSettings is;
  is.seed = 4;
  is.packet_width = Accel::native_packet_width() >= 16 ? 16 : 8;
  const RenderContext ctx{scene, accel, camera, ls, is};
  const PathIntegrator path(ctx);
  const CellGrid grid{0.5f};
  GuideCredit credits;
  Film film(64, 48);
  RayCounters counters(scene.lights.size());
  for (const TileRect& t : make_tiles(64, 48, 16)) {
    GuideCredit part;
    PassLearning learning;
    learning.guide = &part;
    learning.guide_grid = grid;
    path.render_tile_learning(t, 0, 64, film, counters, learning);
    credits.merge(part);
  }
  credits.finish();
  const PathGuide guide(grid, credits, GuideSettings{});
  ASSERT_GT(guide.stats().cells, 20u);
  const Vec3f floor(2.0f, 0.0f, 2.0f), up(0, 1, 0);
  const int64_t cell = guide.cell_of(floor, up);
  ASSERT_GE(cell, 0);
  const float to_panel = guide.pdf(cell, up), to_wall = guide.pdf(cell, normalize(Vec3f(1, 0.15f, 0.2f)));
  std::printf("[ Guide ] floor under the panel: density %.3g up, %.3g to a wall, %.3g down\n", double(to_panel),
              double(to_wall), double(guide.pdf(cell, -up)));
  EXPECT_GT(to_panel, 1.0f / kPi) << "more than cosine sampling's peak";
  EXPECT_GT(to_panel, 4 * to_wall);
  EXPECT_LT(guide.pdf(cell, -up), 0.01f * to_panel) << "nothing arrives through the floor";
}

// The path tracer with the guide (trained by its first 64 samples per pixel, so every pass until then
// samples a guide rebuilt from the ones before) converges to the image uniform light selection with BSDF
// sampling gives, on the two rooms with a glossy rug (occluded bright lights next door, a large panel
// whose BSDF-hit emission is MIS-weighted by the mixture's density): independent seeds, paired
// per-pixel differences, two-sided z-tests at 4.5 sigma over the image and each 4x4 region; with the
// power and the cache light samplers.
TEST(Guide, ImagesConvergeToTheUniformImage) {
  static const Scene scene = test::two_rooms(true);
  auto options = [](const char* sampler, int spp, uint64_t seed, bool guided) {
    RenderOptions o;
    o.width = 64;
    o.height = 48;
    o.spp = spp;
    o.threads = 2;
    o.tile_size = 16;
    o.light_sampler = parse_light_sampler(sampler);
    o.seed = seed;
    o.guide.enabled = guided;
    o.guide.train_spp = 64;
    o.guide.min_samples = 16;
    return o;
  };
  const Image a = render(scene, options("uniform", 384, 1, false)).image();
  double se_a = 0;
  const double mean_a = image_mean(a, &se_a);
  EXPECT_GT(mean_a, 0.05);
  for (const char* sampler : {"power", "cache"}) {
    SCOPED_TRACE(sampler);
    const RenderResult r = render(scene, options(sampler, 384, 2, true));
    EXPECT_GT(r.guide.cells, 50u) << "the guide should guide";
    EXPECT_EQ(r.counters.nonfinite, 0u);
    const double se = expect_same_mean(a, r.image(), 0.05);
    EXPECT_LT(4.5 * se, 0.03 * mean_a) << "the test has power";
  }
}

// Bit-identical images with the guide for 1 and 2 threads and tile sizes 16 and 32 (the guide learns
// from fixed-point sums, which merge in any order, rebuilt between whole passes); the guide changes the
// image.
TEST(Guide, ImagesAreBitIdenticalAcrossThreadsAndTiles) {
  static const Scene scene = builtin_scene("default");
  RenderOptions o = test::doorway_options("cache", 4, 9);
  o.guide.enabled = true;
  o.guide.train_spp = 2;  // passes of 1, 1, 2 samples: rebuilt after the first two
  o.guide.min_samples = 16;
  const RenderResult first = render(scene, o);
  ASSERT_GT(first.guide.cells, 0u);
  const Image ref = first.image();
  o.guide.enabled = false;
  const Image unguided = render(scene, o).image();
  EXPECT_NE(ref.pixels, unguided.pixels) << "guiding should change the samples";
  o.guide.enabled = true;
  for (int threads : {1, 2})
    for (int tile : {16, 32}) {
      o.threads = threads;
      o.tile_size = tile;
      const Image img = render(scene, o).image();
      for (size_t i = 0; i < ref.pixels.size(); ++i)
        ASSERT_EQ(ref.pixels[i], img.pixels[i]) << "threads " << threads << " tile " << tile << " pixel " << i;
    }
}

}  // namespace
}  // namespace candela
