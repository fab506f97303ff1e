// The view-importance estimate (Wald, Benthin & Slusallek 2003, sec. 4): its accuracy at one path per
// pixel against a many-path ground truth (the paper's Figure 3 claim), exact merging of per-tile
// estimates, the two PDF modes (unbiased converges to the uniform-sampling image; threshold turns off
// lights in a sealed room and loses no more energy than the threshold allows), and the saved file.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <fstream>
#include <random>

#include "core/error.h"
#include "integrators/estimate/estimate.h"
#include "render/renderer.h"
#include "scene/loaders.h"
#include "support/chi2.h"
#include "integrators/default_scene.h"
#include "support/test_support.h"

namespace candela {
namespace {

using test::doorway_options;
using test::expect_same_mean;
using test::image_mean;
using test::storage_lights;

struct EstimateRig {
  const Scene& scene;
  Accel accel;
  Camera camera;
  LightSampler sampler;
  IntegratorSettings settings;
  EstimateRig(const Scene& s, const std::string& camera_name, int w, int h, uint64_t seed,
              const std::string& for_sampler = "importance")
      : scene(s),
        accel(s),
        camera(s.cameras[s.find_camera(camera_name)], w, h),
        sampler(estimation_light_sampler(s, parse_light_sampler(for_sampler))) {
    settings.seed = seed;
    settings.max_depth = 5;
    settings.packet_width = Accel::native_packet_width() >= 16 ? 16 : 8;
  }
  RenderContext ctx() const { return RenderContext{scene, accel, camera, sampler, settings}; }
  LightImportance estimate(double ppp) const {
    RayCounters c(0);
    EstimateSettings es;
    es.paths_per_pixel = ppp;
    return estimate_light_importance(ctx(), es, c);
  }
};

// Figure 3 of the paper: at one path per pixel (640x480, as in the paper) the shares of the lights that
// matter are right to a few percent. Ground truth: 48 paths per pixel at 320x240 with another seed (a
// share of the whole image does not depend on the resolution). Every light carrying at least 1% must be
// within 10% (relative) of the truth, those carrying 10% or more within 5%; the estimate's own standard
// error must be below those bounds, so the test fails if the estimator is noisier than claimed; and a
// 4.5-sigma z-test (two-sided false-positive rate about 7e-6 per light) catches bias. Both estimation
// distributions are checked against the same (power-and-uniform) truth: importance-bvh's estimate picks
// lights with the light BVH and must credit the same shares.
TEST(Importance, SharesAtOnePathPerPixelMatchGroundTruth) {
  static const Scene scene = builtin_scene("default");
  for (const char* for_sampler : {"importance", "importance-bvh"})
  for (const char* cam : {"doorway", "corridor"}) {
    SCOPED_TRACE(for_sampler);
    EstimateRig rig(scene, cam, 640, 480, 21, for_sampler);
    LightImportance est = rig.estimate(1.0);
    EstimateRig truth_rig(scene, cam, 320, 240, 99);
    LightImportance truth = truth_rig.estimate(48.0);
    EXPECT_EQ(est.paths, 640u * 480u);
    const double t_est = est.total(), t_truth = truth.total();
    ASSERT_GT(t_est, 0);
    size_t checked = 0;
    for (uint32_t l = 0; l < scene.lights.size(); ++l) {
      const double s_true = truth.sum[l] / t_truth;
      if (s_true < 0.01) continue;
      ++checked;
      const double s_est = est.sum[l] / t_est;
      // Standard error of the light's mean credit per path, as a share.
      const double n = double(est.paths);
      const double mean = est.sum[l] / n;
      const double var = std::max(0.0, est.sum_sq[l] / n - mean * mean);
      const double se_share = std::sqrt(var / n) * n / t_est;
      const double bound = s_true >= 0.1 ? 0.05 : 0.10;
      EXPECT_NEAR(s_est, s_true, bound * s_true) << cam << " light " << l << " share " << s_est << " truth " << s_true;
      EXPECT_LT(se_share, 0.5 * bound * s_true) << cam << " light " << l;
      EXPECT_NEAR(s_est, s_true, 4.5 * se_share + 1e-4) << cam << " light " << l;
    }
    EXPECT_GE(checked, 2u) << cam;
    // Nothing in the sealed room can be credited from outside it.
    for (uint32_t l : storage_lights(scene)) EXPECT_EQ(est.sum[l], 0.0) << "storage light " << l;
  }
}

// Per-tile estimates added in tile order are the whole-image estimate, bit for bit, and the whole-image
// estimate does not depend on the thread count.
TEST(Importance, PerTileEstimatesMergeToTheWholeImageEstimate) {
  static const Scene scene = builtin_scene("default");
  EstimateRig rig(scene, "doorway", 72, 44, 3);
  LightImportance whole = rig.estimate(1.0);
  LightImportance merged(scene.lights.size());
  RayCounters c(0);
  for (const TileRect& t : make_tiles(72, 44, 32)) {
    LightImportance part(scene.lights.size());
    estimate_tile(rig.ctx(), t, 1.0, part, c);
    merged.merge(part);
  }
  EXPECT_EQ(merged.paths, whole.paths);
  for (size_t l = 0; l < whole.light_count(); ++l) {
    EXPECT_EQ(merged.sum[l], whole.sum[l]) << l;
    EXPECT_EQ(merged.sum_sq[l], whole.sum_sq[l]) << l;
    EXPECT_EQ(merged.samples[l], whole.samples[l]) << l;
    EXPECT_EQ(merged.nee_unoccluded[l], whole.nee_unoccluded[l]) << l;
  }
  LightImportance one_thread;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one_thread = rig.estimate(1.0);
  }
  for (size_t l = 0; l < whole.light_count(); ++l) EXPECT_EQ(one_thread.sum[l], whole.sum[l]) << l;
  EXPECT_GT(whole.total(), 0.0);
}

TEST(Importance, FractionalRateUsesThatShareOfPixels) {
  static const Scene scene = builtin_scene("default");
  EstimateRig rig(scene, "corridor", 100, 80, 4);
  LightImportance quarter = rig.estimate(0.25);
  // Binomial: 8000 pixels at p = 0.25, sd 38.7; 5 sigma.
  EXPECT_NEAR(double(quarter.paths), 2000.0, 5 * 38.7);
  EXPECT_GT(quarter.total(), 0.0);
  LightImportance four = rig.estimate(4.0);
  EXPECT_EQ(four.paths, 4u * 8000u);
}

// Threshold mode: the sealed room's lights get probability zero; unbiased mode keeps a floor for them.
TEST(Importance, ThresholdModeTurnsOffTheSealedRoom) {
  static const Scene scene = builtin_scene("default");
  EstimateRig rig(scene, "doorway", 160, 120, 5);
  LightImportance est = rig.estimate(1.0);
  LightSamplerInputs in;
  in.estimate = &est;
  in.importance.mode = ImportanceMode::Threshold;
  in.importance.threshold = 1e-3f;
  ImportanceWeights kept;
  LightSampler thr = create_light_sampler(LightSamplerKind::Importance, scene, in, &kept);
  in.importance.mode = ImportanceMode::Unbiased;
  LightSampler unb = create_light_sampler(LightSamplerKind::Importance, scene, in);
  const std::vector<uint32_t> sealed = storage_lights(scene);
  ASSERT_EQ(sealed.size(), 2u);
  LightSampleContext ctx{{1, 1, 1}, {0, 1, 0}};
  for (uint32_t l : sealed) {
    EXPECT_EQ(thr.pmf(ctx, l), 0.0f);
    EXPECT_GT(unb.pmf(ctx, l), 0.0f);
  }
  EXPECT_LT(kept.active, scene.lights.size());
  EXPECT_GE(kept.active, 2u);
  // Sampling never returns a light of probability zero (10^5 draws).
  for (int i = 0; i < 100000; ++i) {
    auto s = thr.sample((float(i) + 0.5f) / 100000.0f, ctx);
    ASSERT_TRUE(s.has_value());
    EXPECT_GT(thr.pmf(ctx, s->light), 0.0f);
    EXPECT_FLOAT_EQ(s->pmf, thr.pmf(ctx, s->light));
  }
  double sum = 0;
  for (uint32_t l = 0; l < scene.lights.size(); ++l) sum += double(unb.pmf(ctx, l));
  EXPECT_NEAR(sum, 1.0, 1e-5);
}

// Unbiased mode converges to the image uniform sampling gives: image means agree (independent seeds,
// paired per-pixel differences, two-sided z-test at 4.5 sigma: false-positive rate about 7e-6), and so
// does a per-region check over 4x4 blocks of the image (Bonferroni over the 16 regions at 4.5 sigma).
TEST(Importance, UnbiasedModeConvergesToTheUniformImage) {
  static const Scene scene = builtin_scene("default");
  const Image a = render(scene, doorway_options("uniform", 256, 1)).film.image();
  expect_same_mean(a, render(scene, doorway_options("importance", 256, 2)).film.image(), 0.01);
}

// Threshold mode turns off the lights whose estimated share of the image is below the threshold, and
// loses the light they carry: no more, no less. Per threshold (0.01: ten lights, nearly all unseen from
// the doorway; 0.1: thirteen, carrying a tenth of the image):
//  - what the render reports against the estimate it used (saved with importance_out, the shares
//    recomputed here from the per-light sums): exactly the lights with share >= threshold stay on, and
//    cut_share is the sum of the others' shares;
//  - the energy, two-sided: the measured loss L (the drop of the image mean against an unbiased render,
//    as a share of it) is not negative (cutting lights cannot add light) and at most cut_share;
//  - with the larger threshold, where the cut lights carry real light, L is at least half of cut_share
//    (measured 0.8 of it: the estimate overstates a little), so a mode that cut nothing, or cut the
//    wrong lights, or reported a share unrelated to what it cut, fails.
// Noise: independent renders (seeds 7 and 8), paired per-pixel differences, z = 4.5 on each of the 5
// one-sided comparisons (false-positive rate about 2e-5 in all, normal approximation).
TEST(Importance, ThresholdModeLosesLessEnergyThanTheThresholdAllows) {
  static const Scene scene = builtin_scene("default");
  RenderOptions o = doorway_options("importance", 128, 7);
  const Image unbiased = render(scene, o).film.image();
  double se_u = 0;
  const double mean_u = image_mean(unbiased, &se_u);
  ASSERT_GT(mean_u, 0.01);
  const auto dir = test::temp_dir("importance-threshold");
  const double z = 4.5;
  for (float threshold : {0.01f, 0.1f}) {
    SCOPED_TRACE(::testing::Message() << "threshold " << threshold);
    o.seed = 8;
    o.importance.mode = ImportanceMode::Threshold;
    o.importance.threshold = threshold;
    o.importance_out = (dir / "estimate.json").string();
    const RenderResult r = render(scene, o);

    // The cut against the estimate's own shares
    const LightImportance est = LightImportance::load(o.importance_out, scene.lights.size());
    double total = 0;
    for (double x : est.sum) total += x;
    ASSERT_GT(total, 0.0);
    size_t kept = 0;
    double cut_share = 0;
    for (double x : est.sum) {
      const double share = x / total;
      if (share >= double(threshold) && share > 0) ++kept;
      else cut_share += share;
    }
    EXPECT_EQ(r.active_lights, kept);
    EXPECT_NEAR(r.cut_share, cut_share, 1e-9);
    EXPECT_GE(scene.lights.size() - r.active_lights, 2u) << "the sealed room at least";

    // The energy lost
    const Image thr = r.film.image();
    Image d = unbiased;
    for (size_t i = 0; i < d.pixels.size(); ++i) d.pixels[i] = unbiased.pixels[i] - thr.pixels[i];
    double se = 0;
    const double loss = image_mean(d, &se) / mean_u, se_loss = se / mean_u;
    EXPECT_GE(loss, -z * se_loss) << "cutting lights added light";
    EXPECT_LE(loss, r.cut_share + z * se_loss) << "lost more than the share cut, " << r.cut_share;
    if (threshold >= 0.1f) {
      EXPECT_GT(r.cut_share, 0.05) << "the larger threshold should cut lights that matter";
      EXPECT_GE(loss, 0.5 * r.cut_share - z * se_loss) << "lost much less than the share cut, " << r.cut_share;
    }
  }
}

TEST(Importance, SaveAndLoadRoundTrip) {
  static const Scene scene = builtin_scene("default");
  EstimateRig rig(scene, "corridor", 48, 32, 6);
  LightImportance est = rig.estimate(1.0);
  auto dir = test::temp_dir("importance-io");
  std::string path = (dir / "est.json").string();
  est.save(path);
  LightImportance back = LightImportance::load(path, scene.lights.size());
  EXPECT_EQ(back.paths, est.paths);
  for (size_t l = 0; l < est.light_count(); ++l) {
    EXPECT_DOUBLE_EQ(back.sum[l], est.sum[l]);
    EXPECT_EQ(back.samples[l], est.samples[l]);
  }
  EXPECT_THROW(LightImportance::load(path, scene.lights.size() + 1), UserError);
  EXPECT_THROW(LightImportance::load((dir / "missing.json").string(), 3), UserError);
  std::ofstream(dir / "bad.json") << "{ nope";
  EXPECT_THROW(LightImportance::load((dir / "bad.json").string(), 3), UserError);
  // A render from the saved estimate equals one that estimates with the same seed.
  RenderOptions o = doorway_options("importance", 2, 1);
  o.importance_out = (dir / "r.json").string();
  Image first = render(scene, o).film.image();
  o.importance_out.clear();
  o.importance_in = (dir / "r.json").string();
  Image second = render(scene, o).film.image();
  for (size_t i = 0; i < first.pixels.size(); ++i) ASSERT_EQ(first.pixels[i], second.pixels[i]);
}

// Both importance samplers built from a real estimate: the pmf returned with a sample equals pmf(),
// lights of probability zero are never drawn, the pmfs sum to one (importance-bvh: to one minus the
// probability of drawing nothing, which pbrt's tree descent allows), and a chi-square test of 200k
// samples against the pmf passes (Sidak-corrected over 2 samplers x 2 modes x 3 points for a 1%
// family-wise false-positive rate).
TEST(Importance, SamplersMatchTheirPmf) {
  static const Scene scene = builtin_scene("default");
  EstimateRig rig(scene, "doorway", 160, 120, 12);
  LightImportance est = rig.estimate(1.0);
  const LightSampleContext points[] = {{{5.9f, 1.0f, 4.0f}, {0, 1, 0}},   // office floor
                                       {{2.0f, 1.5f, 1.0f}, {0, 0, 1}},   // corridor wall
                                       {{6.0f, 0.76f, 4.6f}, {0, 0, 0}}}; // no surface
  const double alpha = test::sidak_alpha(0.01, 12);
  for (const char* name : {"importance", "importance-bvh"})
    for (ImportanceMode mode : {ImportanceMode::Unbiased, ImportanceMode::Threshold}) {
      LightSamplerInputs in;
      in.estimate = &est;
      in.importance.mode = mode;
      LightSampler ls = create_light_sampler(parse_light_sampler(name), scene, in);
      for (const LightSampleContext& ctx : points) {
        const size_t n = scene.lights.size();
        std::vector<double> expected(n), observed(n, 0.0);
        double sum = 0;
        for (uint32_t l = 0; l < n; ++l) sum += expected[l] = double(ls.pmf(ctx, l));
        ASSERT_LE(sum, 1.0 + 1e-5) << name;
        if (std::string(name) == "importance") {
          ASSERT_NEAR(sum, 1.0, 1e-5);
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
          ASSERT_GT(expected[s->light], 0.0) << name << " drew light " << s->light << " of probability zero";
          ASSERT_NEAR(double(s->pmf), expected[s->light], 1e-5 * expected[s->light]) << name;
          observed[s->light] += 1;
        }
        for (double& e : expected) e *= draws;
        test::Chi2Result r = test::chi2_test(observed, expected, 1, int(n), alpha, none, (1.0 - sum) * draws);
        EXPECT_TRUE(r.passed) << name << (mode == ImportanceMode::Threshold ? " threshold" : " unbiased") << "\n"
                              << r.message;
      }
    }
}

// BDPT with the importance strategies (light paths start from the importance PDF, connections use it)
// converges to the path tracer's image: paired z-test of the image means at 4.5 sigma (false-positive
// rate about 7e-6 per sampler).
TEST(Importance, BDPTWithImportanceSamplersMatchesThePathTracer) {
  static const Scene scene = builtin_scene("default");
  Image pt = render(scene, doorway_options("power", 256, 31)).image();
  for (const char* name : {"importance", "importance-bvh"}) {
    RenderOptions o = doorway_options(name, 128, 32);
    o.integrator = IntegratorKind::Bdpt;
    Image bd = render(scene, o).image();
    Image d = pt;
    for (size_t i = 0; i < d.pixels.size(); ++i) d.pixels[i] = pt.pixels[i] - bd.pixels[i];
    double se = 0, se_pt = 0;
    double diff = image_mean(d, &se);
    double mean_pt = image_mean(pt, &se_pt);
    EXPECT_NEAR(diff, 0.0, 4.5 * se) << name << ": path tracer mean " << mean_pt;
  }
}

}  // namespace
}  // namespace candela
