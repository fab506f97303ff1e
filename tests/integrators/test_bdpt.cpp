// Tests of the bidirectional path tracer and what it is built from: emission sampling, the camera's
// importance, the splat film; the analytic furnace (with the splats), agreement with the path tracer on
// the many-light office, finite strategy contributions, and bit-identical images for 1 and 2 threads.
//
// Statistics. Splats put one light subpath's contributions on other pixels, so pixels of the final image
// are not independent. The tests of image means therefore credit every contribution to the pixel whose
// sample made it ("origin" images: camera part plus that sample's splats, wherever they land); origin
// pixels are independent (their samples are scrambled independently), and the image mean is the same
// number (checked). Per-region tests, which must look at where splats land, use independent batches
// (different seeds) and a t-test over the batches.
#include <gtest/gtest.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <xmmintrin.h>
#include <pmmintrin.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <string>

#include "accel/accel.h"
#include "camera/importance.h"
#include "core/sampling.h"
#include "film/splat.h"
#include "integrators/bdpt/bdpt.h"
#include "integrators/integrator.h"
#include "lights/emission.h"
#include "lights/lightsamplers.h"
#include "lights/lights.h"
#include "materials/bsdf.h"
#include "scene/interaction.h"
#include "scene/loaders.h"
#include "support/chi2.h"
#include "support/scene_builder.h"
#include "two_rooms.h"

namespace candela {
namespace {

// ---- Set-up as render() does it ----

struct Rig {
  const Scene& scene;
  Accel accel;
  Camera camera;
  LightSampler light_sampler;
  RenderContext ctx;

  Rig(const Scene& s, const std::string& camera_name, int w, int h, const std::string& sampler, int max_depth,
      uint64_t seed)
      : scene(s),
        accel(s),
        camera(s.cameras[camera_name.empty() ? 0 : s.find_camera(camera_name)], w, h),
        light_sampler(create_light_sampler(parse_light_sampler(sampler), s)),
        ctx{s, accel, camera, light_sampler, settings(max_depth, seed)} {}

  static IntegratorSettings settings(int max_depth, uint64_t seed) {
    IntegratorSettings st;
    st.max_depth = max_depth;
    st.seed = seed;
    st.packet_width = Accel::native_packet_width() >= 16 ? 16 : 8;
    return st;
  }
};

void flush_to_zero() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

// Renders samples [0, spp) of every tile with `threads` threads, in passes of 1, 1, 2, 4... samples as
// the driver does. Returns the film; BDPT's splats stay in the integrator.
Film render_tiles(const Rig& rig, const Integrator& integrator, uint32_t spp, int threads, int tile_size,
                  RayCounters* counters_out = nullptr) {
  Film film(rig.camera.width(), rig.camera.height());
  const std::vector<TileRect> tiles = make_tiles(rig.camera.width(), rig.camera.height(), tile_size);
  std::mutex mutex;
  RayCounters total(rig.scene.lights.size());
  tbb::task_arena arena(threads);
  arena.execute([&] {
    uint32_t done = 0, pass = 1;
    for (int passes = 0; done < spp; ++passes) {
      const uint32_t n = std::min(pass, spp - done);
      tbb::parallel_for(size_t(0), tiles.size(), [&](size_t t) {
        flush_to_zero();
        RayCounters c(rig.scene.lights.size());
        integrator.render_tile(tiles[t], done, done + n, film, c);
        std::lock_guard lock(mutex);
        total.merge(c);
      });
      done += n;
      if (passes >= 1 && pass < 16) pass *= 2;
    }
  });
  if (counters_out) *counters_out = total;
  return film;
}

Image add_images(const Image& a, const Image& b) {
  Image r = a;
  for (size_t i = 0; i < r.pixels.size(); ++i) r.pixels[i] += b.pixels[i];
  return r;
}

// What a BDPT run gives the statistical tests.
struct BdptRun {
  Image combined;  // film mean + splats / spp: the final image
  Image splats;    // the splat image alone
  Image origin;    // each pixel's own samples with their splats credited to it (independent pixels)
  RayCounters counters{0};
  std::map<std::pair<int, int>, uint64_t> strategy_hits;  // (s, t) -> samples with a non-zero contribution
  uint64_t bad_strategies = 0;  // non-finite contributions or weights outside [0, 1]
};

// Traces every pixel sample through BDPTIntegrator::sample (tiles in parallel), keeping the origin
// attribution and the per-strategy records; the film and splat film are filled as render_tile would.
BdptRun run_bdpt(const Rig& rig, const BDPTIntegrator& bdpt, uint32_t spp, int threads = 2) {
  const int w = rig.camera.width(), h = rig.camera.height();
  Film film(w, h);
  SplatFilm splat_film(w, h);
  BdptRun run;
  run.origin = Image(w, h);
  run.counters = RayCounters(rig.scene.lights.size());
  std::mutex mutex;
  const std::vector<TileRect> tiles = make_tiles(w, h, 16);
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), tiles.size(), [&](size_t ti) {
      flush_to_zero();
      BDPTIntegrator::Workspace ws;
      BDPTSampleResult res;
      RayCounters c(rig.scene.lights.size());
      std::map<std::pair<int, int>, uint64_t> hits;
      uint64_t bad = 0;
      std::vector<double> origin(size_t(w) * size_t(h) * 3, 0.0);
      for (uint32_t s = 0; s < spp; ++s) {
        for_each_camera_ray(rig.ctx, tiles[ti], s, [&](const CameraSample& cs) {
          bdpt.sample(cs, s, ws, res, c, true);
          for (const BDPTStrategyRecord& r : res.strategies) {
            ++hits[{r.s, r.t}];
            if (!is_finite(r.L) || !(r.weight >= 0 && r.weight <= 1)) ++bad;
          }
          if (!res.finite || !is_finite(res.L)) {
            film.add_dropped_sample(cs.x, cs.y);
            ++c.nonfinite;
            return;
          }
          film.add_sample(cs.x, cs.y, res.L);
          Vec3f own = res.L;
          for (const BDPTSplat& sp : res.splats) {
            splat_film.add(sp.raster.x, sp.raster.y, sp.L);
            own += sp.L;
          }
          size_t i = 3 * (size_t(cs.y) * size_t(w) + size_t(cs.x));
          for (int k = 0; k < 3; ++k) origin[i + size_t(k)] += double(own[k]);
        });
      }
      std::lock_guard lock(mutex);
      run.counters.merge(c);
      for (auto& [k, v] : hits) run.strategy_hits[k] += v;
      run.bad_strategies += bad;
      const TileRect& t = tiles[ti];
      for (int y = t.y0; y < t.y1; ++y)
        for (int x = t.x0; x < t.x1; ++x) {
          size_t i = 3 * (size_t(y) * size_t(w) + size_t(x));
          run.origin.at(x, y) = Vec3f(float(origin[i] / spp), float(origin[i + 1] / spp), float(origin[i + 2] / spp));
        }
    });
  });
  run.splats = splat_film.image(1.0 / double(spp));
  run.combined = add_images(film.image(), run.splats);
  return run;
}

struct Stats {
  double mean = 0, stderr_mean = 0;
};

// Mean over pixels of the RGB average, with the standard error from the spread between pixels.
Stats pixel_stats(const std::vector<double>& v) {
  const double n = double(v.size());
  double s = 0, s2 = 0;
  for (double x : v) {
    s += x;
    s2 += x * x;
  }
  Stats r;
  r.mean = s / n;
  r.stderr_mean = std::sqrt(std::max(0.0, (s2 - n * r.mean * r.mean) / (n - 1)) / n);
  return r;
}
std::vector<double> averages(const Image& img) {
  std::vector<double> v;
  for (const Vec3f& p : img.pixels) v.push_back(double(average(p)));
  return v;
}
double image_mean(const Image& img) { return pixel_stats(averages(img)).mean; }

// ---- Emission sampling ----

// E[1 / pdf_dir] over sampled directions is the solid angle of the directions the light can emit into,
// and E[1 / pdf_pos] the light's area; pdf_le must return the densities sample_le reported.
// |mean - expected| < 4.5 standard errors (false-positive rate about 7e-6 per check).
TEST(BDPTEmission, DensitiesIntegrateToSupportAndMatchPdfLe) {
  const Scene scene = builtin_scene("default");
  ASSERT_FALSE(scene.lights.empty());
  size_t kinds[3] = {0, 0, 0};
  for (uint32_t li = 0; li < scene.lights.size(); ++li) {
    const Light& light = scene.lights[li];
    kinds[light.index()]++;
    double expected_dir = 0, expected_area = 1;
    if (std::holds_alternative<PointLight>(light)) expected_dir = 4 * double(kPi);
    else if (const auto* sl = std::get_if<SpotLight>(&light)) expected_dir = 2 * double(kPi) * (1 - double(sl->cos_outer));
    else {
      expected_dir = 2 * double(kPi);
      expected_area = double(std::get<AreaLight>(light).area);
    }
    const int n = 20000;
    double s_dir = 0, s2_dir = 0, s_pos = 0, s2_pos = 0;
    int failures = 0;
    for (int i = 0; i < n; ++i) {
      Sampler sampler(99, li, 0, uint32_t(i));
      Vec2f u1 = sampler.get2d(), u2 = sampler.get2d();
      auto les = sample_le(scene, li, u1, u2);
      if (!les) {
        ++failures;  // counts as 1 / pdf = 0 (the rim of a spot cone has zero emission)
        continue;
      }
      ASSERT_NEAR(length(les->d), 1.0f, 1e-4f);
      LightLePdf pdf = pdf_le(scene, li, les->o, les->n_light, les->d);
      ASSERT_NEAR(pdf.pdf_dir, les->pdf_dir, 1e-4f * les->pdf_dir) << "light " << li;
      ASSERT_NEAR(pdf.pdf_pos, les->pdf_pos, 1e-5f * les->pdf_pos) << "light " << li;
      ASSERT_GT(luminance(light_le(scene, li, les->n_light, les->d)), 0.0f);
      if (std::holds_alternative<AreaLight>(light)) {
        ASSERT_GT(dot(les->d, les->n_light), 0.0f);
      }
      double a = 1.0 / double(les->pdf_dir), b = 1.0 / double(les->pdf_pos);
      s_dir += a;
      s2_dir += a * a;
      s_pos += b;
      s2_pos += b * b;
    }
    EXPECT_LE(failures, n / 1000) << "light " << li;
    auto check = [&](double s, double s2, double expected, const char* what) {
      double mean = s / n, se = std::sqrt(std::max(0.0, s2 / n - mean * mean) / n);
      // Directions a spot light cannot emit along (outside its cone) have pdf 0, the rim has zero Le.
      EXPECT_NEAR(mean, expected, 4.5 * se + 1e-4 * expected) << what << " of light " << li;
    };
    check(s_dir, s2_dir, expected_dir, "solid angle");
    check(s_pos, s2_pos, expected_area, "area");
  }
  EXPECT_GT(kinds[0], 0u);
  EXPECT_GT(kinds[1], 0u);
  EXPECT_GT(kinds[2], 0u);
}

// ---- Camera importance ----

TEST(BDPTCamera, RasterRoundTripAndConnection) {
  const Scene scene = builtin_scene("default");
  Camera camera(scene.cameras[0], 64, 48);
  CameraImportance imp(camera);
  for (float y : {0.25f, 7.5f, 23.9f, 47.75f})
    for (float x : {0.1f, 13.3f, 32.0f, 63.9f}) {
      Ray r = camera.generate_ray(x, y);
      auto raster = imp.raster(r.d);
      ASSERT_TRUE(raster.has_value());
      EXPECT_NEAR(raster->x, x, 2e-3f);
      EXPECT_NEAR(raster->y, y, 2e-3f);
      auto cs = sample_camera_wi(imp, r.o + r.d * 3.0f);
      ASSERT_TRUE(cs.has_value());
      EXPECT_NEAR(cs->raster.x, x, 2e-3f);
      EXPECT_NEAR(cs->dist, 3.0f, 1e-4f);
      float cos_eye = dot(r.d, imp.forward);
      EXPECT_NEAR(cs->pdf, 9.0f / cos_eye, 1e-3f);
      EXPECT_NEAR(cs->We, imp.We(r.d), 1e-5f * cs->We);
    }
  EXPECT_FALSE(imp.raster(-imp.forward).has_value());
  EXPECT_FALSE(sample_camera_wi(imp, imp.eye - imp.forward).has_value());
}

// Over uniform directions on the sphere, 4 pi E[We cos] = 1 (importance normalised over the image) and
// 4 pi E[pdf_dir] = 1 (a density of the camera ray's direction). 4.5 standard errors.
TEST(BDPTCamera, ImportanceAndDirectionDensityAreNormalised) {
  const Scene scene = builtin_scene("default");
  for (const CameraDesc& desc : scene.cameras) {
    Camera camera(desc, 64, 48);
    CameraImportance imp(camera);
    const int n = 400000;
    double sw = 0, sw2 = 0, sp = 0, sp2 = 0;
    for (int i = 0; i < n; ++i) {
      Sampler sampler(5, 0, 0, uint32_t(i));
      Vec3f w = sample_uniform_sphere(sampler.get2d());
      double a = 4 * double(kPi) * double(imp.We(w)) * std::max(0.0, double(dot(w, imp.forward)));
      double b = 4 * double(kPi) * double(imp.pdf_dir(w));
      sw += a;
      sw2 += a * a;
      sp += b;
      sp2 += b * b;
    }
    double mw = sw / n, mp = sp / n;
    double sew = std::sqrt((sw2 / n - mw * mw) / n), sep = std::sqrt((sp2 / n - mp * mp) / n);
    EXPECT_NEAR(mw, 1.0, 4.5 * sew) << desc.name;
    EXPECT_NEAR(mp, 1.0, 4.5 * sep) << desc.name;
  }
}

// ---- Splat film ----

TEST(BDPTSplatFilm, SumsDoNotDependOnOrderOrThreads) {
  const int w = 8, h = 4;
  std::vector<std::pair<Vec2f, Vec3f>> splats;
  for (uint32_t i = 0; i < 20000; ++i) {
    Sampler s(3, 0, 0, i);
    Vec2f p = s.get2d();
    Vec2f v = s.get2d();
    splats.push_back({{p.x * w, p.y * h}, Vec3f(v.x * 1e3f, v.y * 1e-6f, v.x * v.y)});
  }
  SplatFilm forward(w, h), parallel(w, h);
  for (const auto& [p, v] : splats) forward.add(p.x, p.y, v);
  tbb::task_arena arena(2);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), splats.size(), [&](size_t i) {
      const auto& [p, v] = splats[splats.size() - 1 - i];
      parallel.add(p.x, p.y, v);
    });
  });
  Image a = forward.image(0.5), b = parallel.image(0.5);
  for (size_t i = 0; i < a.pixels.size(); ++i) ASSERT_EQ(a.pixels[i], b.pixels[i]) << i;
  // The sums are the float sums to fixed-point resolution.
  double ref = 0;
  for (const auto& [p, v] : splats)
    if (int(p.x) == 3 && int(p.y) == 2) ref += double(v.x);
  EXPECT_NEAR(double(forward.sum(3, 2).x), ref, 1e-6 * ref);
  // Rejected: outside, negative, NaN; saturation instead of wrapping.
  EXPECT_FALSE(forward.add(-0.5f, 1, Vec3f(1)));
  EXPECT_FALSE(forward.add(float(w), 1, Vec3f(1)));
  EXPECT_FALSE(forward.add(1, 1, Vec3f(-1, 0, 0)));
  EXPECT_FALSE(forward.add(1, 1, Vec3f(std::nanf(""), 0, 0)));
  SplatFilm big(1, 1);
  for (int i = 0; i < 4; ++i) big.add(0.5f, 0.5f, Vec3f(3e9f));
  EXPECT_NEAR(double(big.sum(0, 0).x), 8.589934592e9, 1e3);
}

// ---- The furnace, with the splats ----

// Closed box of albedo 0.5 emitting radiance 1: with pbrt-v4's depth counting max_depth d gives
// L = sum_{k=0}^{d} 0.5^k (unlimited depth: 2). Test on the origin image: |mean - L| < 4.5 standard
// errors (two-sided false-positive rate about 7e-6 per case, 8 cases). The final image (film + splat
// image) must have the same mean, and the splats (t = 1) must carry a share of it (about 0.6% with the
// power heuristic, 4% with the balance heuristic, at 16 spp both far above the noise).
struct FurnaceCase {
  const char* sampler;
  int max_depth;
  MISHeuristic heuristic;
};

class BDPTFurnace : public ::testing::TestWithParam<FurnaceCase> {};

TEST_P(BDPTFurnace, MeanMatchesAnalyticRadiance) {
  static const Scene scene = builtin_scene("furnace");
  const FurnaceCase c = GetParam();
  Rig rig(scene, "", 48, 48, c.sampler, c.max_depth, 7);
  BDPTIntegrator bdpt(rig.ctx, BDPTSettings{c.heuristic});
  BdptRun run = run_bdpt(rig, bdpt, 16);
  double expected = 0;
  for (int k = 0; k <= c.max_depth && k < 200; ++k) expected += std::pow(0.5, k);
  Stats st = pixel_stats(averages(run.origin));
  EXPECT_EQ(run.counters.nonfinite, 0u);
  EXPECT_EQ(run.bad_strategies, 0u);
  EXPECT_NEAR(st.mean, expected, 4.5 * st.stderr_mean) << "stderr " << st.stderr_mean;
  EXPECT_LT(st.stderr_mean, 0.02);
  EXPECT_NEAR(image_mean(run.combined), st.mean, 1e-5 * expected);
  EXPECT_GT(image_mean(run.splats), 0.003 * expected) << "t = 1 strategies contribute";
  // Every depth 0..max_depth (up to 5) and every kind of strategy occurs.
  for (int depth = 0; depth <= std::min(c.max_depth, 5); ++depth)
    for (int s = 0; s <= depth + 1; ++s) {
      int t = depth + 2 - s;
      if (s == 1 && t == 1) continue;
      EXPECT_GT((run.strategy_hits[std::pair{s, t}]), 0u) << "s " << s << " t " << t;
    }
}

INSTANTIATE_TEST_SUITE_P(BDPTSamplers, BDPTFurnace,
                         ::testing::Values(FurnaceCase{"uniform", 1, MISHeuristic::Power},
                                           FurnaceCase{"uniform", 2, MISHeuristic::Power},
                                           FurnaceCase{"uniform", 5, MISHeuristic::Power},
                                           FurnaceCase{"power", 1, MISHeuristic::Power},
                                           FurnaceCase{"power", 2, MISHeuristic::Power},
                                           FurnaceCase{"power", 5, MISHeuristic::Power},
                                           FurnaceCase{"power", 5, MISHeuristic::Balance},
                                           FurnaceCase{"power", 1000, MISHeuristic::Power}),
                         [](const auto& param_info) {
                           const FurnaceCase& c = param_info.param;
                           return std::string(c.sampler) + "_depth" + std::to_string(c.max_depth) +
                                  (c.heuristic == MISHeuristic::Power ? "_power" : "_balance");
                         });

// max_depth 0: only emission seen directly, which is 1 exactly in every pixel and needs no MIS.
TEST(BDPTFurnaceDepth0, EmissionOnly) {
  static const Scene scene = builtin_scene("furnace");
  Rig rig(scene, "", 16, 16, "power", 0, 3);
  BDPTIntegrator bdpt(rig.ctx);
  Film film = render_tiles(rig, bdpt, 2, 1, 16);
  Image img = add_images(film.image(), bdpt.splat_image(2));
  for (const Vec3f& p : img.pixels) ASSERT_EQ(p, Vec3f(1.0f));
}

// ---- Agreement with the path tracer on the many-light office ----

// The builtin office (area, point and spot lights behind walls; diffuse, glossy and mirror surfaces)
// from its three cameras. Both integrators are unbiased for the same max_depth. K = 16 independent
// batches (different seeds) of each:
// (1) image mean: per pixel the batch differences d_pk = origin(BDPT)_pk - PT_pk, their mean over the
//     image D and its variance sum_p var_k(d_pk) / K / N^2 (pixels are independent); two-sided z-test
//     |D| < 4.5 sigma (false-positive rate about 7e-6 per case);
// (2) per-region means of the final images (film + splats, where the splats land) over a 4 x 3 grid:
//     t-test of the K paired batch differences, |t| < 6.5 with 15 degrees of freedom (two-sided rate
//     1.0e-5 per region, 1.2e-4 for the 12 regions of a case).
// Every strategy's contribution must be finite with a weight in [0, 1], and every kind of strategy
// (s = 0, s = 1, t = 1, s, t >= 2) must occur. 4 cases: overall false-positive rate about 5e-4. The
// light BVH case checks the MIS of a light sampler whose s = 1 pmf depends on the shading point while
// light subpaths start by pmf_emitter (unbiasedness only: any consistent weights sum to one, so an error
// in how the two pmfs enter the weights would cost variance, not bias).
struct OfficeCase {
  const char* scene;  // "default" (the built-in office), or a window room under a sky ("sky"), a sky and a
                      // sun ("sun"), the same without its window's portal ("sun-no-portal")
  const char* camera;
  const char* sampler;
  MISHeuristic heuristic;
  uint32_t spp;  // per batch
};

class BDPTOffice : public ::testing::TestWithParam<OfficeCase> {};

const Scene& case_scene(const std::string& name) {
  static const Scene office = builtin_scene("default");
  static const Scene sky = test::window_room(true, false, 0.6f), sun = test::window_room(true, true, 0.6f),
                     sun_no_portal = test::window_room(false, true, 0.6f);
  if (name == "sky") return sky;
  if (name == "sun") return sun;
  if (name == "sun-no-portal") return sun_no_portal;
  return office;
}

TEST_P(BDPTOffice, AgreesWithPathTracer) {
  const OfficeCase c = GetParam();
  const Scene& scene = case_scene(c.scene);
  const int w = 64, h = 48, K = 16, rx = 4, ry = 3, max_depth = 5;
  const size_t N = size_t(w) * size_t(h);
  std::vector<double> d_sum(N, 0.0), d_sum2(N, 0.0);
  double bdpt_total = 0, pt_total = 0, splat_total = 0;
  std::vector<std::vector<double>> region_diff(size_t(rx * ry));
  std::map<std::pair<int, int>, uint64_t> hits;
  uint64_t bad = 0, nonfinite = 0;
  for (int k = 0; k < K; ++k) {
    Rig rig_b(scene, c.camera, w, h, c.sampler, max_depth, 1000 + uint64_t(k));
    BDPTIntegrator bdpt(rig_b.ctx, BDPTSettings{c.heuristic});
    BdptRun run = run_bdpt(rig_b, bdpt, c.spp);
    Rig rig_p(scene, c.camera, w, h, c.sampler, max_depth, 2000 + uint64_t(k));
    auto path = create_integrator(IntegratorKind::Path, rig_p.ctx);
    RayCounters pt_counters;
    Image pt = render_tiles(rig_p, *path, c.spp, 2, 16, &pt_counters).image();
    for (auto& [key, v] : run.strategy_hits) hits[key] += v;
    bad += run.bad_strategies;
    nonfinite += run.counters.nonfinite + pt_counters.nonfinite;
    splat_total += image_mean(run.splats) / K;
    for (size_t i = 0; i < N; ++i) {
      double b = double(average(run.origin.pixels[i])), p = double(average(pt.pixels[i]));
      d_sum[i] += b - p;
      d_sum2[i] += (b - p) * (b - p);
      bdpt_total += b;
      pt_total += p;
    }
    for (int r = 0; r < rx * ry; ++r) {
      int x0 = (r % rx) * w / rx, x1 = (r % rx + 1) * w / rx, y0 = (r / rx) * h / ry, y1 = (r / rx + 1) * h / ry;
      double sb = 0, sp = 0;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          sb += double(average(run.combined.at(x, y)));
          sp += double(average(pt.at(x, y)));
        }
      region_diff[size_t(r)].push_back((sb - sp) / double((x1 - x0) * (y1 - y0)));
    }
  }
  // (1) the image mean
  double D = 0, var_D = 0;
  for (size_t i = 0; i < N; ++i) {
    double mean = d_sum[i] / K;
    D += mean / double(N);
    var_D += std::max(0.0, (d_sum2[i] - K * mean * mean) / (K - 1)) / K / (double(N) * double(N));
  }
  const double bdpt_mean = bdpt_total / (K * double(N)), pt_mean = pt_total / (K * double(N));
  EXPECT_GT(pt_mean, 0.01) << "the view should be lit";
  EXPECT_NEAR(D, 0.0, 4.5 * std::sqrt(var_D)) << "BDPT mean " << bdpt_mean << ", path tracer mean " << pt_mean;
  // The test can fail: without its splats (t = 1) BDPT would be too dark by far more than 4.5 sigma.
  EXPECT_GT(std::abs(D - splat_total), 4.5 * std::sqrt(var_D)) << "splat image mean " << splat_total;
  // (2) per region
  for (int r = 0; r < rx * ry; ++r) {
    Stats rs = pixel_stats(region_diff[size_t(r)]);
    double t = rs.stderr_mean > 0 ? rs.mean / rs.stderr_mean : 0.0;
    EXPECT_LT(std::abs(t), 6.5) << "region " << r << ": mean difference " << rs.mean << " +- " << rs.stderr_mean;
  }
  EXPECT_EQ(bad, 0u) << "non-finite strategy contributions or weights outside [0, 1]";
  EXPECT_EQ(nonfinite, 0u);
  uint64_t s0 = 0, s1 = 0, t1 = 0, inner = 0;
  for (auto& [key, v] : hits) {
    auto [s, t] = key;
    if (s == 0) s0 += v;
    else if (s == 1) s1 += v;
    else if (t == 1) t1 += v;
    else inner += v;
  }
  EXPECT_GT(s0, 0u);
  EXPECT_GT(s1, 0u);
  EXPECT_GT(t1, 0u);
  EXPECT_GT(inner, 0u);
}

INSTANTIATE_TEST_SUITE_P(BDPTCameras, BDPTOffice,
                         ::testing::Values(OfficeCase{"default", "doorway", "power", MISHeuristic::Power, 16},
                                           OfficeCase{"default", "office", "uniform", MISHeuristic::Balance, 16},
                                           OfficeCase{"default", "corridor", "power", MISHeuristic::Power, 16},
                                           // context-dependent s = 1 pmf, emitters by power
                                           OfficeCase{"default", "doorway", "bvh", MISHeuristic::Power, 16},
                                           // lights at infinity: vertices at infinity, emission through
                                           // the portal or from the disc, the sun's cone
                                           OfficeCase{"sky", "in", "power", MISHeuristic::Power, 16},
                                           OfficeCase{"sun", "in", "bvh", MISHeuristic::Power, 16},
                                           OfficeCase{"sun-no-portal", "in", "uniform", MISHeuristic::Balance, 16}),
                         [](const auto& param_info) {
                           const OfficeCase& c = param_info.param;
                           std::string scene = c.scene;
                           std::replace(scene.begin(), scene.end(), '-', '_');
                           return (scene == "default" ? "" : scene + "_") + std::string(c.camera) + "_" + c.sampler +
                                  (c.heuristic == MISHeuristic::Power ? "_power" : "_balance");
                         });

// ---- Determinism ----

// Same seed: bit-identical film and splat images for 1 and 2 threads and different tile sizes; a
// different seed changes them.
TEST(BDPTDeterminism, ThreadsAndTilesGiveIdenticalImagesWithSplats) {
  static const Scene scene = builtin_scene("default");
  auto render_once = [&](int threads, int tile, uint64_t seed) {
    Rig rig(scene, "doorway", 46, 34, "power", 5, seed);  // not multiples of the tiles
    BDPTIntegrator bdpt(rig.ctx);
    Film film = render_tiles(rig, bdpt, 3, threads, tile);
    return std::pair{film.image(), bdpt.splat_image(3)};
  };
  auto [film1, splat1] = render_once(1, 16, 21);
  double splat_sum = 0;
  for (const Vec3f& v : splat1.pixels) splat_sum += double(average(v));
  EXPECT_GT(splat_sum, 0.0);
  for (auto [threads, tile] : {std::pair{2, 16}, std::pair{2, 8}, std::pair{1, 32}}) {
    auto [film2, splat2] = render_once(threads, tile, 21);
    size_t differing = 0;
    for (size_t i = 0; i < film1.pixels.size(); ++i)
      if (!(film1.pixels[i] == film2.pixels[i]) || !(splat1.pixels[i] == splat2.pixels[i])) ++differing;
    EXPECT_EQ(differing, 0u) << threads << " threads, tile " << tile;
  }
  auto [film3, splat3] = render_once(2, 16, 22);
  size_t differing = 0;
  for (size_t i = 0; i < film1.pixels.size(); ++i)
    if (!(film1.pixels[i] == film3.pixels[i])) ++differing;
  EXPECT_GT(differing, film1.pixels.size() / 2);
}

// ---- MIS weights of one fixed path ----

// A random full path x_0 .. x_{n-1} of two_rooms(glossy rug) with n vertices, made geometrically (not
// by BDPT): a camera ray through a random pixel, cosine-distributed bounces off the surfaces hit, and a
// point on a light (sample_li from x_1) that x_1 sees. Empty when the walk leaves the camera's room,
// hits an emitter before the end, or the light is blocked. points[0] is x_0, then x_1 .. x_{n-2}.
struct FixedPath {
  uint32_t light = 0;
  std::vector<SurfacePoint> points;
};

std::optional<FixedPath> random_fixed_path(const Rig& rig, int n, std::mt19937_64& rng) {
  const Scene& scene = rig.scene;
  auto u = [&] { return test::uniform_float(rng); };
  Ray ray = rig.camera.generate_ray(u() * float(rig.camera.width()), u() * float(rig.camera.height()));
  std::vector<SurfacePoint> eye_side;  // x_{n-2}, x_{n-3}, ..., x_1
  for (int k = 0; k < n - 2; ++k) {
    const Hit hit = rig.accel.intersect(ray);
    if (!hit.valid()) return std::nullopt;
    const SurfacePoint sp = surface_point(scene, hit.mesh, hit.triangle, hit.u, hit.v);
    if (sp.is_emitter() || !(dot(sp.ng, ray.d) < 0)) return std::nullopt;  // front faces of plain surfaces only
    eye_side.push_back(sp);
    const Vec3f w = Frame(sp.ng).to_world(sample_cosine_hemisphere({u(), u()}));
    ray = Ray{offset_ray_origin(sp.p, sp.ng), w};
  }
  const SurfacePoint& x1 = eye_side.back();
  FixedPath path;
  path.light = std::min(uint32_t(u() * float(scene.lights.size())), uint32_t(scene.lights.size() - 1));
  auto ls = sample_li(scene, path.light, LightSampleContext{x1.p, x1.ng}, {u(), u()});
  if (!ls || !(dot(ls->wi, x1.ng) > 0.05f)) return std::nullopt;
  if (rig.accel.occluded(segment_ray(x1.p, x1.ng, ls->p_light, ls->n_light))) return std::nullopt;
  SurfacePoint x0;
  if (is_infinite_light(scene.lights[path.light])) {
    x0.p = ls->wi;  // path_mis_weights reads the direction towards a light at infinity
  } else if (ls->delta) {
    x0.p = ls->p_light;
  } else {
    // The light's own surface point there (its normals, material and light index)
    const Hit hit = rig.accel.intersect(Ray{offset_ray_origin(x1.p, x1.ng), ls->p_light - x1.p, 0.0f, 1.01f});
    if (!hit.valid()) return std::nullopt;
    x0 = surface_point(scene, hit.mesh, hit.triangle, hit.u, hit.v);
    if (x0.light != path.light || !(dot(x0.ng, x1.p - x0.p) > 0)) return std::nullopt;
  }
  path.points.push_back(x0);
  path.points.insert(path.points.end(), eye_side.rbegin(), eye_side.rend());
  return path;
}

// For fixed full paths of 3 to 7 vertices (depth 1 to 5) ending on area and point lights, the MIS
// weights that the renderer's weight function (PathBuilder::mis_weight, through
// BDPTIntegrator::path_mis_weights) gives every strategy (s, t) that could have made the path sum to
// one, each in [0, 1]; s = 0 gets weight 0 on a point light. With both heuristics, and with a light
// sampler whose s = 1 pmf depends on the shading point (bvh: pmf(ctx) differs from pmf_emitter, so
// the light end's densities differ between s = 1 and s >= 2) and one whose pmf does not (power).
// The same in a window room lit by a sky and a disc sun through its window's portal (vertices at
// infinity). Deterministic (fixed seed), float tolerance 1e-4 on a sum of at most 7 terms.
TEST(BDPTMISWeights, StrategiesOfOneFixedPathSumToOne) {
  static const Scene two_rooms = test::two_rooms(true), window_room = test::window_room(true, true, 0.6f);
  for (const Scene* scene_ptr : {&two_rooms, &window_room})
  for (const char* sampler : {"bvh", "power"})
    for (MISHeuristic heuristic : {MISHeuristic::Power, MISHeuristic::Balance}) {
      const Scene& scene = *scene_ptr;
      const bool daylight = scene_ptr == &window_room;
      SCOPED_TRACE(::testing::Message() << scene.source << ", " << sampler
                                        << (heuristic == MISHeuristic::Power ? " power" : " balance") << " heuristic");
      Rig rig(scene, daylight ? "in" : "inside", 64, 48, sampler, 8, 1);
      BDPTSettings settings;
      settings.heuristic = heuristic;
      BDPTIntegrator bdpt(rig.ctx, settings);
      std::mt19937_64 rng(2024);
      int checked = 0, point_light_paths = 0, glossy_vertices = 0, spread = 0;
      for (int attempt = 0; attempt < 20000 && checked < 400; ++attempt) {
        const int n = 3 + attempt % 5;
        auto path = random_fixed_path(rig, n, rng);
        if (!path) continue;
        const std::vector<float> w = bdpt.path_mis_weights(path->light, path->points);
        ASSERT_EQ(w.size(), size_t(n));
        const bool infinite = is_infinite_light(scene.lights[path->light]);
        const bool delta = !infinite && !std::holds_alternative<AreaLight>(scene.lights[path->light]);
        double sum = 0;
        float largest = 0;
        for (int s = 0; s < n; ++s) {
          EXPECT_GE(w[size_t(s)], 0.0f) << "s " << s;
          EXPECT_LE(w[size_t(s)], 1.0f + 1e-6f) << "s " << s;
          sum += double(w[size_t(s)]);
          largest = std::max(largest, w[size_t(s)]);
        }
        if (delta) {
          EXPECT_EQ(w[0], 0.0f) << "s = 0 cannot hit a point light";
        }
        ::testing::Message weights;
        for (float x : w) weights << " " << x;
        EXPECT_NEAR(sum, 1.0, 1e-4) << "path of " << n << " vertices, light " << path->light << ", weights" << weights;
        if (HasFailure()) return;
        ++checked;
        point_light_paths += delta || infinite;
        for (size_t j = 1; j < path->points.size(); ++j)
          glossy_vertices += scene.materials[path->points[j].material].type == MaterialType::Glossy;
        spread += largest < 0.9f;  // no single strategy dominates: the sum is not trivially one term
      }
      EXPECT_EQ(checked, 400);
      EXPECT_GT(point_light_paths, 20);
      if (!daylight) {
        EXPECT_GT(glossy_vertices, 20);
      }
      EXPECT_GT(spread, 100);
    }
}

// For paths x_0 (at infinity: the sky or the disc sun) - x_1 - eye in the window room, the weights are
// the power heuristic over densities computed here from the public pieces, not PathBuilder's:
//   p_0 = the camera's area density of x_1 times the BSDF's density of the direction to the light;
//   p_1 = the same camera density times the light sampler's pmf at x_1 times sample_li's density;
//   p_2 = pmf_emitter times the line's density (disc and portal, lights/emission.h) times cos at x_1.
// (A sum-to-one check cannot see a wrong density that every strategy shares; this one can: p_1 without
// sample_li's density fails it.) Deterministic; tolerance 1e-4 + 1e-3 relative per weight.
TEST(BDPTMISWeights, PathsFromLightsAtInfinityGetThePowerHeuristicOfTheirDensities) {
  static const Scene scene = test::window_room(true, true, 0.6f);
  for (const char* sampler : {"bvh", "power"}) {
    SCOPED_TRACE(sampler);
    Rig rig(scene, "in", 64, 48, sampler, 8, 1);
    BDPTIntegrator bdpt(rig.ctx, BDPTSettings{MISHeuristic::Power});
    const CameraImportance camera(rig.camera);
    const std::vector<float> portal_pmf = portal_pmf_near(scene, camera.eye);
    std::mt19937_64 rng(7);
    std::map<uint32_t, int> checked;
    for (int attempt = 0; attempt < 40000 && checked[0] + checked[1] < 300; ++attempt) {
      auto path = random_fixed_path(rig, 3, rng);
      if (!path) continue;
      const SurfacePoint& x1 = path->points[1];
      const Vec3f wi = normalize(path->points[0].p);
      Vec3f we = camera.eye - x1.p;
      const float d2 = length_squared(we);
      we = normalize(we);
      const double pc1 = double(camera.pdf_dir(-we)) * double(absdot(x1.ng, we)) / double(d2);
      const BSDF bsdf(scene, x1);
      const LightSampleContext ctx{x1.p, x1.ng};
      const uint32_t light = path->light;
      const double p[3] = {
          pc1 * double(bsdf.pdf(we, wi)),
          pc1 * double(rig.light_sampler.pmf(ctx, light)) * double(pdf_li_infinite(scene, light, ctx, wi)),
          double(rig.light_sampler.pmf_emitter(light)) *
              double(infinite_ray_pdf(scene, light, x1.p, -wi, 0.0f, portal_pmf)) * double(absdot(x1.ng, wi))};
      const double sum2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
      const std::vector<float> w = bdpt.path_mis_weights(light, path->points);
      ASSERT_EQ(w.size(), 3u);
      for (int s = 0; s < 3; ++s) {
        const double expected = p[s] * p[s] / sum2;
        EXPECT_NEAR(double(w[size_t(s)]), expected, 1e-4 + 1e-3 * expected)
            << "strategy s = " << s << " of a path from light " << light << " (densities " << p[0] << ", " << p[1]
            << ", " << p[2] << ")";
      }
      if (HasFailure()) return;
      ++checked[light];
    }
    EXPECT_GT(checked[0], 30) << "paths from the sun";
    EXPECT_GT(checked[1], 100) << "paths from the sky";
  }
}

}  // namespace
}  // namespace candela
