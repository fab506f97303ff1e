// The light cache (lights/lightcache.h): cell keys, order-independent merging of the learnt credits,
// the sample / pmf twins (exact, chi-square), a positive pmf for every light that can reach a point,
// unbiased images (path tracer and BDPT against uniform sampling), the sealed room, determinism.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

#include "integrators/estimate/estimate.h"
#include "render/frame_renderer.h"
#include "render/renderer.h"
#include "scene/interaction.h"
#include "scene/loaders.h"
#include "support/chi2.h"
#include "support/scene_builder.h"
#include "integrators/default_scene.h"
#include "support/test_support.h"

namespace candela {
namespace {

using test::doorway_options;
using test::expect_same_mean;
using test::storage_lights;

// The estimation pass with the cache's sink on the built-in building, and the sampler built from it.
struct CacheRig {
  const Scene& scene;
  Accel accel;
  Camera camera;
  LightSampler estimation;
  IntegratorSettings settings;
  CacheLearning learning;
  CacheRig(const Scene& s, const std::string& cam, int w, int h, uint64_t seed)
      : scene(s), accel(s), camera(s.cameras[s.find_camera(cam)], w, h), estimation(estimation_light_sampler(s, LightSamplerKind::Cache)) {
    settings.seed = seed;
    settings.max_depth = 5;
    settings.packet_width = Accel::native_packet_width() >= 16 ? 16 : 8;
    learning = learn();
  }
  CacheLearning learn() const {
    RayCounters c(0);
    return learn_light_cache(RenderContext{scene, accel, camera, estimation, settings}, EstimateSettings{},
                             LightCacheSettings{}, c);
  }
  LightSampler sampler(const LightCacheSettings& cs = {}) const {
    LightSamplerInputs in;
    in.estimate = &learning.global;
    in.cells = &learning.cells;
    in.grid = learning.grid;
    in.cache = cs;
    return create_light_sampler(LightSamplerKind::Cache, scene, in);
  }
};

TEST(LightCache, GridKeysSeparateCellsAndTheSidesOfAWall) {
  CellGrid g{0.5f};
  const Vec3f up(0, 1, 0), down(0, -1, 0), x(1, 0, 0);
  EXPECT_EQ(g.key({0.1f, 0.1f, 0.1f}, up), g.key({0.4f, 0.45f, 0.2f}, up));
  EXPECT_NE(g.key({0.1f, 0.1f, 0.1f}, up), g.key({0.6f, 0.1f, 0.1f}, up));
  EXPECT_NE(g.key({0.1f, 0.1f, 0.1f}, up), g.key({0.1f, 0.1f, 0.1f}, down)) << "the two sides of a floor slab";
  EXPECT_NE(g.key({0.1f, 0.1f, 0.1f}, up), g.key({0.1f, 0.1f, 0.1f}, x));
  EXPECT_NE(g.key({-0.1f, 0.1f, 0.1f}, up), g.key({0.1f, 0.1f, 0.1f}, up)) << "no cell straddles zero";
  EXPECT_EQ(CellGrid::neighbour(g.key({0.1f, 0.1f, 0.1f}, up), 1, 0, -1), g.key({0.6f, 0.1f, -0.4f}, up));
  EXPECT_EQ(g.key({std::nanf(""), 0, 0}, up), kNoCell);
  EXPECT_EQ(g.key({kInfinity, 0, 0}, up), kNoCell);
  EXPECT_EQ(CellGrid{0.0f}.key({0, 0, 0}, up), kNoCell);
  // Far coordinates clamp to the outermost cell instead of wrapping onto another one
  EXPECT_EQ(g.key({1e30f, 0, 0}, up), g.key({1e20f, 0, 0}, up));
  EXPECT_NE(g.key({1e30f, 0, 0}, up), g.key({-1e30f, 0, 0}, up));
  EXPECT_EQ(CellGrid::neighbour(g.key({1e30f, 0, 0}, up), 1, 0, 0), kNoCell);
}

// Merged parts give the same entries in any order (fixed-point sums), and the learning pass gives the
// same credits for one thread as for two.
TEST(LightCache, CreditsMergeToTheSameResultInAnyOrder) {
  std::mt19937_64 rng(5);
  std::vector<CellCredit> parts(6);
  for (CellCredit& p : parts)
    for (int i = 0; i < 500; ++i) p.add(rng() % 40, uint32_t(rng() % 7), double(rng() % 1000) * 0.37e-3, double(rng() % 100 + 1) * 0.01);
  CellCredit forward, backward;
  for (size_t i = 0; i < parts.size(); ++i) {
    forward.merge(parts[i]);
    backward.merge(parts[parts.size() - 1 - i]);
  }
  forward.finish();
  backward.finish();
  ASSERT_EQ(forward.entries().size(), backward.entries().size());
  uint64_t samples = 0;
  for (size_t i = 0; i < forward.entries().size(); ++i) {
    const auto &a = forward.entries()[i], &b = backward.entries()[i];
    EXPECT_EQ(a.key, b.key);
    EXPECT_EQ(a.light, b.light);
    EXPECT_EQ(a.sum, b.sum);
    EXPECT_EQ(a.samples, b.samples);
    EXPECT_TRUE(a.m1 == b.m1 && a.m2 == b.m2) << "second moments merge exactly too";
    samples += a.samples;
    if (i > 0) {
      const auto& prev = forward.entries()[i - 1];
      EXPECT_TRUE(prev.key < a.key || (prev.key == a.key && prev.light < a.light)) << "sorted, no duplicates";
    }
  }
  EXPECT_EQ(samples, 6u * 500u);

  static const Scene scene = builtin_scene("default");
  CacheRig rig(scene, "doorway", 96, 64, 3);
  CacheLearning one;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = rig.learn();
  }
  ASSERT_GT(rig.learning.cells.entries().size(), 100u);
  ASSERT_EQ(one.cells.entries().size(), rig.learning.cells.entries().size());
  for (size_t i = 0; i < one.cells.entries().size(); ++i) {
    EXPECT_EQ(one.cells.entries()[i].key, rig.learning.cells.entries()[i].key);
    EXPECT_EQ(one.cells.entries()[i].sum, rig.learning.cells.entries()[i].sum);
  }
  for (size_t l = 0; l < scene.lights.size(); ++l) EXPECT_EQ(one.global.sum[l], rig.learning.global.sum[l]);
}

// At points inside cells, outside every cell and without a surface: the pmf returned with a sample is
// exactly pmf(); lights of probability zero are never drawn; the pmfs sum to one in a cell (at most one
// on the BVH fallback, see lightbvh.h); chi-square of 200k draws passes (Sidak over the points, 1%
// family-wise false-positive rate).
TEST(LightCache, SamplerMatchesItsPmf) {
  static const Scene scene = builtin_scene("default");
  CacheRig rig(scene, "doorway", 160, 120, 12);
  LightSampler ls = rig.sampler();
  const LightCacheSampler& cache = *ls.cache();
  ASSERT_GT(cache.stats().cells, 50u);
  std::vector<LightSampleContext> points = {{{6.0f, 0.76f, 4.6f}, {0, 0, 0}},         // no surface
                                            {{900.0f, 900.0f, 900.0f}, {0, 1, 0}}};  // in no cell
  EXPECT_LT(cache.cell_of(points[1].p, points[1].n), 0);
  // Three points the camera sees (their cells must exist: the estimation paths start there)
  for (Vec2f px : {Vec2f(30, 60), Vec2f(80, 90), Vec2f(130, 40)}) {
    const Hit h = rig.accel.intersect(rig.camera.generate_ray(px.x, px.y));
    ASSERT_TRUE(h.valid());
    const SurfacePoint sp = surface_point(scene, h.mesh, h.triangle, h.u, h.v);
    points.push_back({sp.p, sp.ng});
    EXPECT_GE(cache.cell_of(sp.p, sp.ng), 0) << "pixel " << px.x << "," << px.y;
  }
  const double alpha = test::sidak_alpha(0.01, int(points.size()));
  for (const LightSampleContext& ctx : points) {
    const bool in_cell = cache.cell_of(ctx.p, ctx.n) >= 0;
    const size_t n = scene.lights.size();
    std::vector<double> expected(n), observed(n, 0.0);
    double sum = 0;
    for (uint32_t l = 0; l < n; ++l) sum += expected[l] = double(ls.pmf(ctx, l));
    ASSERT_LE(sum, 1.0 + 1e-5);
    if (in_cell) {
      // Unbiased: every light that can reach the point keeps a positive probability in a cell (the
      // floor: the cell's cut of the tree); the pmfs sum to one but for the tree's dead ends
      ASSERT_LE(sum, 1.0 + 1e-5);
      ASSERT_GT(sum, 0.9);
      for (uint32_t l = 0; l < n; ++l) {
        bool reaches = false;
        for (int j = 0; j < 16 && !reaches; ++j)
          if (auto li = sample_li(scene, l, ctx, {(float(j) + 0.5f) / 16, 0.37f})) reaches = !is_black(li->L) && (is_black(ctx.n) || absdot(li->wi, ctx.n) > 1e-3f);
        if (reaches) {
          EXPECT_GT(expected[l], 0.0) << "light " << l;
        }
      }
    }
    const int draws = 200000;
    std::mt19937_64 rng(77);
    double none = 0;
    for (int i = 0; i < draws; ++i) {
      auto s = ls.sample(test::uniform_float(rng), ctx);
      if (!s) {
        none += 1;
        continue;
      }
      ASSERT_GT(expected[s->light], 0.0) << "drew light " << s->light << " of probability zero";
      ASSERT_EQ(s->pmf, ls.pmf(ctx, s->light)) << "the twins must agree bit for bit (MIS)";
      observed[s->light] += 1;
    }
    for (double& e : expected) e *= draws;
    test::Chi2Result r = test::chi2_test(observed, expected, 1, int(n), alpha, none, (1.0 - sum) * draws);
    EXPECT_TRUE(r.passed) << (in_cell ? "cell" : "fallback") << "\n" << r.message;
  }
  // Every cell's sampling twins, on a sweep of u: what sample() returns is what pmf() says
  const auto& e = rig.learning.cells.entries();
  for (size_t i = 0; i < e.size(); i += 37) {
    // A point inside the cell of entry i: the cell's centre along its axes, with a normal of its class
    const uint64_t k = e[i].key;
    const float sz = rig.learning.grid.size;
    const auto coord = [&](int shift) { return (float(int64_t((k >> shift) & 0xfffff) - (1 << 19)) + 0.5f) * sz; };
    const uint32_t face = uint32_t(k & 7);
    Vec3f nrm(0.0f);
    if (face < 6) nrm[int(face / 2)] = face % 2 ? -1.0f : 1.0f;
    const LightSampleContext ctx{{coord(43), coord(23), coord(3)}, nrm};
    ASSERT_GE(cache.cell_of(ctx.p, ctx.n), 0) << "entry " << i;
    int drawn = 0;
    for (int j = 0; j < 64; ++j) {
      auto s = ls.sample((float(j) + 0.5f) / 64.0f, ctx);
      if (!s) continue;  // the floor's descent met a dead end (lightbvh.h), or its subtree faces away from ctx
      ++drawn;
      ASSERT_EQ(s->pmf, ls.pmf(ctx, s->light));
    }
    EXPECT_GE(drawn, 48) << "entry " << i;
  }
}

// The path tracer with the cache converges to the image uniform sampling gives (independent seeds,
// paired per-pixel differences, two-sided z-test at 4.5 sigma: false-positive rate about 7e-6), over
// the whole image and per 4x4 region (4.5 sigma each); so does the path tracer with progressive
// refinement (every pass from a cache rebuilt with the render's own shadow rays), and BDPT.
TEST(LightCache, ImagesConvergeToTheUniformImage) {
  static const Scene scene = builtin_scene("default");
  const Image a = render(scene, doorway_options("uniform", 256, 1)).image();
  for (const char* variant : {"path", "path-refined", "bdpt"}) {
    SCOPED_TRACE(variant);
    const std::string v = variant;
    RenderOptions o = doorway_options("cache", v == "bdpt" ? 128 : 256, 2);
    o.integrator = v == "bdpt" ? IntegratorKind::Bdpt : IntegratorKind::Path;
    if (v == "path-refined") o.cache.refine_spp = 64;
    expect_same_mean(a, render(scene, o).image(), 0.01);
  }
}

// From the doorway (outside the sealed storage room) the cache sends almost no shadow rays to the
// storage room's lights: under 1% of all, and under a fifth of what the light BVH sends there; the
// image stays unbiased (the test above).
TEST(LightCache, SealedRoomGetsAlmostNoShadowRays) {
  static const Scene scene = builtin_scene("default");
  const std::vector<uint32_t> storage = storage_lights(scene);
  ASSERT_FALSE(storage.empty());
  auto share = [&](const char* sampler) {
    RenderResult r = render(scene, doorway_options(sampler, 16, 3));
    uint64_t all = 0, sealed = 0;
    for (uint64_t c : r.counters.light_selected) all += c;
    for (uint32_t l : storage) sealed += r.counters.light_selected[l];
    EXPECT_GT(all, 10000u);
    return double(sealed) / double(all);
  };
  const double cache = share("cache"), bvh = share("bvh");
  EXPECT_LT(cache, 0.01) << "bvh sends " << bvh;
  EXPECT_LT(cache, bvh / 5) << "bvh sends " << bvh;
}

// Bit-identical images for 1 and 2 threads and tile sizes 16 and 32, with progressive refinement (the
// cache learns from fixed-point sums, which merge in any order, and a lookup is a pure function of the
// point).
TEST(LightCache, ImagesAreBitIdenticalAcrossThreadsAndTiles) {
  static const Scene scene = builtin_scene("default");
  RenderOptions o = doorway_options("cache", 4, 9);
  o.cache.refine_spp = 2;  // passes of 1, 1, 2 samples: rebuilt after the first two
  const Image ref = render(scene, o).image();
  o.cache.refine_spp = 0;
  const Image unrefined = render(scene, o).image();
  EXPECT_NE(ref.pixels, unrefined.pixels) << "refinement should change the samples";
  o.cache.refine_spp = 2;
  for (int threads : {1, 2})
    for (int tile : {16, 32}) {
      o.threads = threads;
      o.tile_size = tile;
      const Image img = render(scene, o).image();
      for (size_t i = 0; i < ref.pixels.size(); ++i)
        ASSERT_EQ(ref.pixels[i], img.pixels[i]) << "threads " << threads << " tile " << tile << " pixel " << i;
    }
}

// Each learnt cell's floor weight is chosen by the second moment its learning rays say it would give:
// a cell whose one light the tree rarely picks keeps its table (the floor at its rule, 16 / 116); a cell
// where two lights each dominate one half, which the tree's pmf follows (p = 0.9 where the light gives
// 10, 0.1 where it gives 0.1) and a constant table cannot, uses the floor alone (second moments 62
// against 123 for the table), which there is the cell's cut of the tree; with selection off, both keep
// the table.
TEST(LightCache, EachCellChoosesTheDistributionWithTheLeastSecondMoment) {
  static const Scene scene = builtin_scene("default");
  ASSERT_GE(scene.lights.size(), 2u);
  const CellGrid grid{1.0f};
  const Vec3f up(0, 1, 0);
  const uint64_t table_cell = grid.key({0.5f, 0.5f, 0.5f}, up), bvh_cell = grid.key({10.5f, 0.5f, 0.5f}, up);
  CellCredit credits;
  for (int i = 0; i < 100; ++i) credits.add(table_cell, 0, 1.0, 0.01);
  for (uint32_t light : {0u, 1u})
    for (int i = 0; i < 16; ++i) {
      credits.add(bvh_cell, light, 10.0, 0.9);
      credits.add(bvh_cell, light, 0.1, 0.1);
    }
  credits.finish();
  const std::vector<float> ones(scene.lights.size(), 1.0f);
  for (bool select : {true, false}) {
    SCOPED_TRACE(select ? "select" : "fixed rule");
    LightCacheSettings cs;
    cs.select = select;
    cs.dilate = false;
    const LightCacheSampler cache(scene, grid, credits, ones, ones, cs);
    const LightCacheStats st = cache.stats();
    ASSERT_EQ(st.cells, 2u);
    EXPECT_EQ(st.floor_only_cells, select ? 1u : 0u);
    EXPECT_EQ(st.raised_floor_cells, select ? 1u : 0u);
    // The table cell: light 0 gets the table's share whichever rule
    const LightSampleContext at_table{{0.5f, 0.5f, 0.5f}, up};
    EXPECT_FLOAT_EQ(cache.cell_floor(cache.cell_of(at_table.p, at_table.n)), 16.0f / 116.0f);  // the rule: c / (c + N)
    EXPECT_GT(cache.pmf(at_table, 0), 0.85f);
    // The other cell with selection: exactly the floor's pmf, which the cell's table does not give
    const LightSampleContext at_bvh{{10.5f, 0.5f, 0.5f}, up};
    if (select) {
      EXPECT_FLOAT_EQ(cache.cell_floor(cache.cell_of(at_bvh.p, at_bvh.n)), 1.0f);
      for (uint32_t l = 0; l < scene.lights.size(); ++l) EXPECT_FLOAT_EQ(cache.pmf(at_bvh, l), cache.floor_pmf(at_bvh, l));
    } else {
      EXPECT_GT(cache.pmf(at_bvh, 0) + cache.pmf(at_bvh, 1), 0.75f);  // the table, floor 16 / (16 + 64)
    }
  }
}

// Delta lights strong at points whose cell never learnt them (the fireflies of issue 19): a 10 m floor
// lit by a ceiling panel, and point lights above the floor whose share of the view's estimate is tiny.
// The floor's cell (1 m) learnt only the panel (200 learning rays). Bound: at 2000 points of that cell,
// each lamp's one-sample estimate of its own irradiance, E_l(x) / pmf(l | x), is at most 25 times the
// point's whole direct irradiance E(x) (the lamps' and the panel's, integrated on a 64 x 64 grid): the
// ideal pmf, E_l / E, gives 1; a floor weight of 0.1 over a floor that follows the light's share gives
// about 10. And the image a path tracer renders with this cache is the one uniform selection renders
// (per-pixel paired differences, z-test at 4.5 sigma over the image and over 4 x 4 regions:
// false-positive rate about 1e-4 in all).
struct UnlearntLamps {
  Scene scene;
  std::vector<uint32_t> lamps;  // light indices of the lamps
  uint32_t panel = 0;
  std::vector<Vec3f> positions;
  const CellGrid grid{1.0f};
  std::optional<LightSampler> ls;

  explicit UnlearntLamps(const std::vector<Vec3f>& at) : positions(at) {
    scene.source = "test:unlearnt-point-lights";
    const uint32_t floor_m = test::add_material(scene, Vec3f(0.0f), Vec3f(0.5f));
    const uint32_t panel_m = test::add_material(scene, Vec3f(5.0f), Vec3f(0.5f));
    test::add_quad(test::add_mesh(scene, floor_m), {0, 0, 0}, {0, 0, 10}, {10, 0, 0});  // faces +y
    test::add_quad(test::add_mesh(scene, panel_m), {4, 3, 4}, {2, 0, 0}, {0, 0, 2});    // faces -y
    for (const Vec3f& p : at) scene.lights.emplace_back(PointLight{p, Vec3f(1.0f)});
    scene.cameras.push_back(CameraDesc{"above", {3.5f, 2.5f, 1.0f}, {3.5f, 0.0f, 3.5f}, {0, 1, 0}, 50.0f});
    finalize_scene(scene, false);
    for (uint32_t l = 0; l < scene.lights.size(); ++l)
      if (std::holds_alternative<PointLight>(scene.lights[l])) lamps.push_back(l);
      else panel = l;
    // Lamps in the order of `at` (finalize_scene may have moved the panel's light before them)
    std::sort(lamps.begin(), lamps.end(), [&](uint32_t a, uint32_t b) {
      return std::find(at.begin(), at.end(), std::get<PointLight>(scene.lights[a]).position) <
             std::find(at.begin(), at.end(), std::get<PointLight>(scene.lights[b]).position);
    });
    // The cell of the floor below the lamps learnt the panel only; the global table barely knows them
    CellCredit credits;
    const uint64_t cell = grid.key({3.5f, 0.0f, 3.5f}, {0, 1, 0});
    for (int i = 0; i < 200; ++i) credits.add(cell, panel, 0.7, 0.9);
    credits.finish();
    std::vector<float> global(scene.lights.size(), 1.0f), bvh_weights(scene.lights.size(), 1.0f);
    for (uint32_t l : lamps) global[l] = 1e-4f;
    LightCacheSettings cs;
    cs.dilate = false;
    ls.emplace("cache", LightCacheSampler(scene, grid, credits, global, bvh_weights, cs));
  }

  // E(x) from the panel by quadrature (cosine at the floor and at the panel, inverse square)
  static double panel_irradiance(const Vec3f& x) {
    double e = 0;
    const int n = 64;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const Vec3f q(4 + 2 * (float(i) + 0.5f) / n, 3, 4 + 2 * (float(j) + 0.5f) / n);
        const Vec3f d = q - x;
        const double d2 = double(length_squared(d)), c = double(d.y) / std::sqrt(d2);
        e += 5.0 * c * c / d2 * (4.0 / (n * n));
      }
    return e;
  }

  // The largest E_l(x) / pmf(l | x) / E(x) over the lamps at 2000 points of the cell [3, 4]^2
  double worst_weight() const {
    const Vec3f up(0, 1, 0);
    std::mt19937_64 rng(3);
    double worst = 0;
    for (int k = 0; k < 2000; ++k) {
      const Vec3f x(3 + test::uniform_float(rng), 0, 3 + test::uniform_float(rng));
      const LightSampleContext ctx{x, up};
      EXPECT_GE(ls->cache()->cell_of(x, up), 0);
      std::vector<double> e(lamps.size());
      double e_all = panel_irradiance(x);
      for (size_t i = 0; i < lamps.size(); ++i) {
        const Vec3f d = positions[i] - x;
        e_all += e[i] = double(d.y) / std::sqrt(double(length_squared(d))) / double(length_squared(d));
      }
      for (size_t i = 0; i < lamps.size(); ++i) {
        const double pmf = double(ls->pmf(ctx, lamps[i]));
        EXPECT_GT(pmf, 0.0) << "lamp " << i;
        if (pmf > 0) worst = std::max(worst, e[i] / pmf / e_all);
      }
    }
    return worst;
  }

  // The path tracer with this cache against uniform selection, 64x48 of the floor
  void expect_unbiased() const {
    const Accel accel(scene);
    const Camera camera(scene.cameras[0], 64, 48);
    auto render_with = [&](const LightSampler& sampler, uint64_t seed) {
      IntegratorSettings is;
      is.seed = seed;
      is.max_depth = 3;
      is.packet_width = Accel::native_packet_width() >= 16 ? 16 : 8;
      const RenderContext ctx{scene, accel, camera, sampler, is};
      const auto integrator = create_integrator(IntegratorKind::Path, ctx);
      Film film(64, 48);
      RayCounters counters(scene.lights.size());
      for (const TileRect& t : make_tiles(64, 48, 16)) integrator->render_tile(t, 0, 512, film, counters);
      return film.image();
    };
    expect_same_mean(render_with(LightSampler("uniform", UniformLightSampler(uint32_t(scene.lights.size()))), 1),
                     render_with(*ls, 2), 0.05);
  }
};

// One lamp 0.4 m above the floor. The floor was the view's global table before the cell's cut, and gave
// about 10^5 here.
TEST(LightCache, NoLightTheCellNeverLearntMakesAFirefly) {
  const UnlearntLamps rig({{3.2f, 0.4f, 3.2f}});
  ASSERT_EQ(rig.lamps.size(), 1u);
  const double worst = rig.worst_weight();
  std::printf("[ LightCache ] worst one-sample estimate of the unlearnt lamp over the point's direct light: %.3g\n", worst);
  EXPECT_LE(worst, 25.0);
  rig.expect_unbiased();
}

// Four lamps 5 cm above the floor, inside one cell (oacmpdm2's bottom edge: lamps nearer the floor than
// half the cell's radius). The cut bounds a light in the cell's ball by the ball's clamp, (r / 2)^2, the
// same for all four, so under one lamp it had a quarter of the floor where the tree gives it almost all:
// the weight was about 40 (the pixel's variance 77x the light BVH's in oacmpdm2). A near node's weight is
// now its importance at the point. The twins there: the pmf a sample returns is pmf()'s bit for bit (a
// sweep of u), and 200k draws at three points pass chi-square (Sidak, 1% family-wise).
TEST(LightCache, LampsNearerThanTheirCellKeepTheTreesProbability) {
  const UnlearntLamps rig({{3.2f, 0.05f, 3.2f}, {3.8f, 0.05f, 3.2f}, {3.2f, 0.05f, 3.8f}, {3.8f, 0.05f, 3.8f}});
  ASSERT_EQ(rig.lamps.size(), 4u);
  ASSERT_GE(rig.ls->cache()->stats().near_nodes, 4u) << "the lamps must be the cell's near nodes";
  const std::vector<LightSampleContext> points = {
      {{3.2f, 0.0f, 3.21f}, {0, 1, 0}}, {{3.5f, 0.0f, 3.45f}, {0, 1, 0}}, {{3.95f, 0.0f, 3.05f}, {0, 1, 0}}};
  const double alpha = test::sidak_alpha(0.01, int(points.size()));
  for (const LightSampleContext& ctx : points) {
    const size_t n = rig.scene.lights.size();
    std::vector<double> expected(n), observed(n, 0.0);
    double sum = 0;
    for (uint32_t l = 0; l < n; ++l) sum += expected[l] = double(rig.ls->pmf(ctx, l));
    ASSERT_NEAR(sum, 1.0, 1e-5);
    for (int j = 0; j < 1024; ++j) {
      if (auto s = rig.ls->sample((float(j) + 0.5f) / 1024.0f, ctx)) {
        ASSERT_EQ(s->pmf, rig.ls->pmf(ctx, s->light));
      }
    }
    const int draws = 200000;
    std::mt19937_64 rng(91);
    double none = 0;
    for (int i = 0; i < draws; ++i) {
      auto s = rig.ls->sample(test::uniform_float(rng), ctx);
      if (!s) {
        none += 1;
        continue;
      }
      ASSERT_EQ(s->pmf, rig.ls->pmf(ctx, s->light));
      observed[s->light] += 1;
    }
    for (double& e : expected) e *= draws;
    const test::Chi2Result r = test::chi2_test(observed, expected, 1, int(n), alpha, none, (1.0 - sum) * draws);
    EXPECT_TRUE(r.passed) << r.message;
  }
  const double worst = rig.worst_weight();
  std::printf("[ LightCache ] worst one-sample estimate of a near lamp over the point's direct light: %.3g\n", worst);
  EXPECT_LE(worst, 25.0);
  rig.expect_unbiased();
}

// Temporal smoothing of the cells: a cell's first frames average, later ones smooth with alpha; a new
// cell is taken as it comes; a cell the view has left stays for max_age updates, then goes.
TEST(LightCache, LearntCellsBlendLikeThePdf) {
  auto frame = [](std::vector<std::tuple<uint64_t, uint32_t, double>> entries) {
    CellCredit c;
    for (auto [key, light, v] : entries) c.add(key, light, v, 0.5);
    c.finish();
    return LearntCells::from_credits(c);
  };
  LearntCells state;
  state.blend(frame({{10, 1, 4.0}, {10, 2, 0.0}}), 0.25, 3);  // cell 10: 2 rays; light 1 gave 4, light 2 nothing
  ASSERT_EQ(state.cells.size(), 1u);
  EXPECT_DOUBLE_EQ(state.cells[0].rays, 2.0);
  ASSERT_EQ(state.cells[0].count, 1u);
  EXPECT_NEAR(state.means[0].second, 4.0, 1e-6);  // the mean over the rays aimed at light 1
  ASSERT_EQ(state.moments.size(), state.means.size());
  EXPECT_NEAR(state.moments[0].m1, 16.0 / 0.5 / 2, 1e-6);  // C^2 / p over the cell's 2 rays
  EXPECT_NEAR(state.moments[0].m2, 16.0 / 0.25 / 2, 1e-6);
  state.blend(frame({{10, 2, 1.0}, {20, 3, 1.0}}), 0.25, 3);  // second frame: weight 1/2 (max(0.25, 1/2))
  ASSERT_EQ(state.cells.size(), 2u);
  EXPECT_EQ(state.cells[0].key, 10u);
  ASSERT_EQ(state.cells[0].count, 2u);
  EXPECT_NEAR(state.means[state.cells[0].first].second, 2.0, 1e-6);      // light 1: (4 + 0) / 2
  EXPECT_NEAR(state.means[state.cells[0].first + 1].second, 0.5, 1e-6);  // light 2: (0 + 1) / 2
  // Blended like the means: light 1's old 16 / 0.5 / 2 rays, light 2's new 1 / 0.5 / 1 ray, each halved
  EXPECT_NEAR(state.moments[state.cells[0].first].m1, (16.0 / 0.5 / 2) / 2, 1e-6);
  EXPECT_NEAR(state.moments[state.cells[0].first + 1].m1, (1.0 / 0.5 / 1) / 2, 1e-6);
  EXPECT_DOUBLE_EQ(state.cells[0].rays, 1.5);
  EXPECT_EQ(state.cells[1].key, 20u);
  state.blend(frame({{10, 1, 3.0}}), 0.25, 3);  // third: weight 1/3
  const double m3 = 2.0 * 2 / 3 + 3.0 / 3;
  EXPECT_NEAR(state.means[state.cells[0].first].second, m3, 1e-6);
  state.blend(frame({{10, 1, 3.0}}), 0.25, 3);  // fourth: alpha 0.25 (1/4 = alpha)
  state.blend(frame({{10, 1, 3.0}}), 0.25, 3);  // fifth: alpha 0.25, not 1/5
  const double m4 = m3 * 0.75 + 0.75;
  EXPECT_NEAR(state.means[state.cells[0].first].second, m4 * 0.75 + 0.75, 1e-6);
  // Cell 20 was last seen at update 2; at update 5 it is 3 updates old and has gone
  ASSERT_EQ(state.cells.size(), 1u);
  EXPECT_EQ(state.cells[0].key, 10u);
}

// In the frame loop the estimate's light cache sends more of the estimation shadow rays to lights that
// reach the point than the PDF + BVH mixture does, and none to the sealed room from the doorway; the
// smoothed PDF it gives keeps the storage room at the floor.
TEST(LightCache, FrameLoopEstimateReachesMoreLights) {
  Scene scene = load_scene("builtin:default");
  const std::vector<uint32_t> storage = storage_lights(scene);
  double reach[2] = {0, 0};
  for (int cache = 0; cache < 2; ++cache) {
    RenderOptions o;
    o.width = 96;
    o.height = 64;
    o.seed = 3;
    o.igi.estimate_cache = cache == 1;
    FrameRenderer fr(scene, o);
    uint64_t rays = 0, reached = 0;
    for (int f = 0; f < 8; ++f) {
      fr.render_frame(scene.cameras[scene.find_camera("doorway")]);
      if (f < 2) continue;
      rays += fr.stats().estimate_rays.nee_rays;
      reached += fr.stats().estimate_rays.nee_rays_unoccluded;
    }
    ASSERT_GT(rays, 2000u);
    reach[cache] = double(reached) / double(rays);
    for (uint32_t l : storage) EXPECT_LT(fr.light_pdf()[l], 0.02) << "storage light " << l;
  }
  EXPECT_GT(reach[1], reach[0] + 0.05) << "mixture " << reach[0] << ", cache " << reach[1];
  std::printf("estimation rays reaching their light: mixture %.3f, cache %.3f\n", reach[0], reach[1]);
}

}  // namespace
}  // namespace candela
