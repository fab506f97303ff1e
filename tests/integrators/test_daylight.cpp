// The path tracer under lights at infinity, against analytic radiance: a floor under a constant
// environment (a furnace open to the sky: a x L at any depth, nothing above it), under a sun of known
// irradiance (albedo / pi x E cos theta at max depth 1, delta or with its disc), under an environment
// map (albedo / pi x its cosine-weighted integral over the upper hemisphere, exact per texel row), and
// a partly roofed floor lit by a sky, a sun and a lamp whose mean may not depend on the light sampler
// (the light cache included), and a room lit through its window, with and without the window's portal.
// IGI frames under a sky and a sun give the analytic floor too, and so does BDPT (vertices at infinity,
// light subpaths from the disc beyond the scene) under each light at infinity.
//
// False-positive rate: fixed seeds; each comparison is a two-sided z-test at 4.5 standard errors
// (about 7e-6 each under the normal approximation; 20 comparisons in this file); BDPT's 6 are t-tests
// over 8 seeds' image means at 7.9 standard errors (two-sided 1e-4 each with 7 degrees of freedom).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "core/error.h"
#include "render/frame_renderer.h"
#include "render/renderer.h"
#include "scene/scene.h"
#include "support/chi2.h"
#include "support/scene_builder.h"
#include "support/test_support.h"

namespace candela {
namespace {

using test::kPiD;

constexpr float kAlbedo = 0.5f;

struct Stats {
  double mean = 0, stderr_mean = 0;
};

// Mean luminance over pixels and its standard error (pixels are independent).
Stats luminance_mean(const Image& img) {
  double s = 0, s2 = 0;
  const double n = double(img.pixels.size());
  for (const Vec3f& p : img.pixels) {
    const double v = double(luminance(p));
    s += v, s2 += v * v;
  }
  Stats r;
  r.mean = s / n;
  r.stderr_mean = std::sqrt(std::max(0.0, (s2 - n * r.mean * r.mean) / (n - 1)) / n);
  return r;
}

// A 100 m floor of albedo 0.5 seen from 1 m above, straight down (every pixel sees the floor), with
// the lights the caller adds.
Scene open_floor(const std::vector<Light>& lights, std::vector<Environment> envs = {}) {
  Scene s;
  s.source = "test:open-floor";
  const uint32_t grey = test::add_material(s, Vec3f(0.0f), Vec3f(kAlbedo));
  test::add_quad(test::add_mesh(s, grey), {-50, 0, -50}, {0, 0, 100}, {100, 0, 0});
  s.lights = lights;
  s.environments = std::move(envs);
  s.cameras.push_back(CameraDesc{"down", {0, 1, 0}, {0, 0, 0}, {0, 0, -1}, 30.0f});
  finalize_scene(s, false);
  return s;
}

RenderOptions options(const char* sampler, int max_depth, uint64_t seed, int spp = 16) {
  RenderOptions o;
  o.width = 32, o.height = 32, o.spp = spp, o.threads = 2, o.tile_size = 16;
  o.light_sampler = parse_light_sampler(sampler);
  o.max_depth = max_depth;
  o.seed = seed;
  return o;
}

// The image (with BDPT's splats) against the analytic mean. BDPT's pixels are not independent (a light
// subpath splats onto many), so its standard error comes from the image means of 8 seeds.
void expect_mean(const Scene& scene, const RenderOptions& o, double expected, const std::string& what) {
  if (o.integrator == IntegratorKind::Bdpt) {
    double s = 0, s2 = 0;
    const int K = 8;
    for (int k = 0; k < K; ++k) {
      RenderOptions ok = o;
      ok.seed = o.seed + 100 * uint64_t(k);
      const RenderResult r = render(scene, ok);
      EXPECT_EQ(r.counters.nonfinite, 0u) << what;
      const double m = luminance_mean(r.image()).mean;
      s += m, s2 += m * m;
    }
    const double mean = s / K, se = std::sqrt(std::max(0.0, (s2 - K * mean * mean) / (K - 1)) / K);
    EXPECT_NEAR(mean, expected, 7.9 * se + 1e-6 * expected) << what << ", bdpt (stderr " << se << ")";
    return;
  }
  const RenderResult r = render(scene, o);
  const Stats st = luminance_mean(r.film.image());
  EXPECT_EQ(r.counters.nonfinite, 0u) << what;
  EXPECT_NEAR(st.mean, expected, 4.5 * st.stderr_mean + 1e-6 * expected) << what << " (stderr " << st.stderr_mean << ")";
}

const char* const kSamplers[] = {"uniform", "bvh", "cache"};

RenderOptions bdpt_options(int max_depth, uint64_t seed) {
  RenderOptions o = options("bvh", max_depth, seed);
  o.integrator = IntegratorKind::Bdpt;
  return o;
}

TEST(DaylightRender, FloorUnderAConstantSkyIsAlbedoTimesItsRadiance) {
  Environment env;
  env.name = "constant";
  env.constant = Vec3f(1.0f, 0.5f, 0.25f);
  const Scene scene = open_floor({PointLight{{0, 3, 0}, Vec3f(0.0f)}, InfiniteLight{0}}, {env});
  const double expected = double(kAlbedo * luminance(env.constant));
  for (const char* sampler : kSamplers)
    for (int depth : {1, 4}) expect_mean(scene, options(sampler, depth, 3), expected, fmt::format("{} depth {}", sampler, depth));
  for (int depth : {1, 4}) expect_mean(scene, bdpt_options(depth, 3), expected, fmt::format("depth {}", depth));
}

TEST(DaylightRender, FloorUnderTheSunIsAlbedoOverPiTimesItsIrradiance) {
  const Vec3f to_sun = normalize(Vec3f(0.3f, std::sqrt(3.0f), -0.2f));  // about 60 degrees up
  for (const float disc_degrees : {0.0f, 0.53f, 6.0f}) {
    DistantLight sun;
    sun.direction = to_sun;
    sun.irradiance = Vec3f(10.0f, 8.0f, 6.0f);
    sun.cos_max = std::cos(0.5f * disc_degrees * kPi / 180);
    const Scene scene = open_floor({sun});
    const double expected = double(kAlbedo) / kPiD * double(luminance(sun.irradiance)) * double(to_sun.y);
    for (const char* sampler : kSamplers)
      expect_mean(scene, options(sampler, 1, 4), expected, fmt::format("{}, disc {} degrees", sampler, disc_degrees));
    expect_mean(scene, bdpt_options(1, 4), expected, fmt::format("disc {} degrees", disc_degrees));
  }
}

// The map's cosine-weighted integral over the upper hemisphere, exact per texel:
// sum L x (2 pi / w) x (sin^2 theta_1 - sin^2 theta_0) / 2 over the upper rows.
TEST(DaylightRender, FloorUnderAMapIsAlbedoOverPiTimesItsIrradiance) {
  Environment env;
  env.name = "random";
  env.width = 24, env.height = 12;
  env.rotation = 0.4f;
  std::mt19937_64 rng(17);
  for (int i = 0; i < env.width * env.height; ++i)
    env.texels.push_back(Vec3f(test::uniform_float(rng), test::uniform_float(rng), test::uniform_float(rng)) *
                         (i % 7 == 0 ? 20.0f : 1.0f));  // a few bright texels, as a sun in a map
  double irradiance = 0;
  for (int y = 0; y < env.height / 2; ++y) {
    const double s0 = std::sin(kPiD * y / env.height), s1 = std::sin(kPiD * (y + 1) / env.height);
    for (int x = 0; x < env.width; ++x)
      irradiance += double(luminance(env.texels[size_t(y * env.width + x)])) * 2 * kPiD / env.width * 0.5 * (s1 * s1 - s0 * s0);
  }
  const Scene scene = open_floor({InfiniteLight{0}}, {env});
  for (const char* sampler : kSamplers)
    expect_mean(scene, options(sampler, 1, 5), double(kAlbedo) / kPiD * irradiance, sampler);
  expect_mean(scene, bdpt_options(1, 5), double(kAlbedo) / kPiD * irradiance, "map");
}

// A floor half under a roof (a 4 x 4 m slab 1.5 m up), lit by a sky map, a sun and a lamp under the
// roof: the image mean is the same whichever sampler chooses the lights (uniform the reference).
TEST(DaylightRender, MeanDoesNotDependOnTheLightSampler) {
  Scene s;
  s.source = "test:roofed-floor";
  const uint32_t grey = test::add_material(s, Vec3f(0.0f), Vec3f(kAlbedo));
  test::add_quad(test::add_mesh(s, grey), {-50, 0, -50}, {0, 0, 100}, {100, 0, 0});
  test::add_box(test::add_mesh(s, grey), {-2, 1.5f, -2}, {2, 1.6f, 2});
  s.lights.emplace_back(PointLight{{0.5f, 1.0f, 0.5f}, Vec3f(2.0f)});
  DistantLight sun;
  sun.direction = normalize(Vec3f(1, 1.2f, 0.5f));
  sun.irradiance = Vec3f(20.0f);
  sun.cos_max = std::cos(0.265f * kPi / 180);
  s.lights.emplace_back(sun);
  Environment env;
  env.name = "gradient";
  env.width = 16, env.height = 8;
  for (int y = 0; y < env.height; ++y)
    for (int x = 0; x < env.width; ++x) env.texels.push_back(y < 4 ? Vec3f(0.5f + 0.2f * float(x % 4), 1.0f, 1.5f) : Vec3f(0.1f));
  s.environments.push_back(env);
  s.lights.emplace_back(InfiniteLight{0});
  s.cameras.push_back(CameraDesc{"view", {0, 3, 5}, {0, 0, 0}, {0, 1, 0}, 60.0f});
  finalize_scene(s, false);

  RenderOptions o = options("uniform", 3, 10, 64);
  const Image ref = render(s, o).film.image();
  const Stats r = luminance_mean(ref);
  for (const char* sampler : {"power", "bvh", "cache", "importance-bvh"}) {
    RenderOptions oc = options(sampler, 3, 11, 64);
    const Image img = render(s, oc).film.image();
    // Paired per-pixel differences against the independent reference
    double d = 0, d2 = 0;
    const double n = double(img.pixels.size());
    for (size_t i = 0; i < img.pixels.size(); ++i) {
      const double v = double(luminance(img.pixels[i])) - double(luminance(ref.pixels[i]));
      d += v, d2 += v * v;
    }
    const double mean = d / n, se = std::sqrt(std::max(0.0, (d2 - n * mean * mean) / (n - 1)) / n);
    EXPECT_NEAR(mean, 0.0, 4.5 * se) << sampler << ": mean " << r.mean + mean << " against uniform's " << r.mean;
  }
}

Scene window_room(bool portal, bool with_sun) { return test::window_room(portal, with_sun, kAlbedo); }

// Rendering with the portal estimates the same image: paired per-pixel differences against the
// render without it (independent seeds), 4.5 standard errors; and two seeds with the portal differ
// less than two seeds without it (the portal's point: fewer shadow rays into the walls).
TEST(DaylightRender, PortalsKeepTheImageAndLowerItsNoise) {
  for (const bool sun : {false, true}) {
    const Scene with = window_room(true, sun), without = window_room(false, sun);
    for (const char* sampler : {"uniform", "cache"}) {
      const Image a = render(with, options(sampler, 3, 21, 32)).film.image();
      const Image b = render(without, options(sampler, 3, 22, 32)).film.image();
      const Image a2 = render(with, options(sampler, 3, 23, 32)).film.image();
      const Image b2 = render(without, options(sampler, 3, 24, 32)).film.image();
      double d = 0, d2 = 0, noise_with = 0, noise_without = 0;
      const double n = double(a.pixels.size());
      for (size_t i = 0; i < a.pixels.size(); ++i) {
        const double v = double(luminance(a.pixels[i])) - double(luminance(b.pixels[i]));
        d += v, d2 += v * v;
        noise_with += std::pow(double(luminance(a.pixels[i])) - double(luminance(a2.pixels[i])), 2);
        noise_without += std::pow(double(luminance(b.pixels[i])) - double(luminance(b2.pixels[i])), 2);
      }
      const double mean = d / n, se = std::sqrt(std::max(0.0, (d2 - n * mean * mean) / (n - 1)) / n);
      EXPECT_NEAR(mean, 0.0, 4.5 * se) << sampler << (sun ? " with the sun" : "");
      // Lit by the sky alone, the portal must pay clearly; with the sun (whose patch dominates) it must not hurt
      if (!sun) EXPECT_LT(noise_with, 0.5 * noise_without) << sampler << ": the portal did not lower the noise";
      else EXPECT_LT(noise_with, 1.05 * noise_without) << sampler << ": the portal raised the noise";
      std::printf("%s%s: mean difference %.4g (se %.3g), seed-to-seed MSE with the portal %.4g, without %.4g\n", sampler,
                  sun ? " + sun" : "", mean, se, noise_with / n, noise_without / n);
    }
  }
}

// The mean of R stable-frame refinements of IGI (clamp off, no filter: unbiased) over the open floor.
Stats igi_floor_mean(Scene scene, int max_depth, int R = 16) {
  RenderOptions o = options("power", max_depth, 3);
  o.integrator = IntegratorKind::Igi;
  o.igi.clamp_distance = 0;
  o.igi.interleave = 1;
  o.igi.filter = false;
  o.igi.vpl_pdf = VplPdf::Power;
  o.igi.vpl_paths = 64;
  o.igi.refine = true;
  FrameRenderer fr(scene, o);
  double s = 0, s2 = 0;
  for (int r = 0; r < R; ++r) {
    fr.render_frame(scene.cameras[0]);
    const double m = luminance_mean(fr.frame_image()).mean;
    s += m, s2 += m * m;
  }
  Stats st;
  st.mean = s / R;
  st.stderr_mean = std::sqrt(std::max(0.0, (s2 - R * st.mean * st.mean) / (R - 1)) / R);
  return st;
}

// IGI's generation-0 VPLs of lights at infinity are directions towards them: under a constant sky the
// floor is a x L, under a delta sun a / pi x E cos theta exactly (one direction: no noise at depth 1),
// under a disc sun the same within noise.
TEST(DaylightRender, IgiFramesUnderTheSkyAndTheSunGiveTheAnalyticFloor) {
  Environment env;
  env.constant = Vec3f(1.0f);
  for (const int depth : {1, 3}) {
    const Stats sky = igi_floor_mean(open_floor({InfiniteLight{0}}, {env}), depth);
    EXPECT_NEAR(sky.mean, double(kAlbedo), 4.5 * sky.stderr_mean + 1e-5) << "constant sky, depth " << depth;
  }
  const Vec3f dir = normalize(Vec3f(0.3f, 1.0f, -0.5f));
  const double expected = double(kAlbedo) / kPiD * 2.0 * double(dir.y);
  for (const float cos_max : {1.0f, float(std::cos(3.0 * kPiD / 180))}) {
    DistantLight sun;
    sun.direction = dir;
    sun.irradiance = Vec3f(2.0f);
    sun.cos_max = cos_max;
    const Stats st = igi_floor_mean(open_floor({sun}), 1);
    // A disc sun's irradiance on the tilted floor differs from the centre's cosine by (1 - cos_max) / 2
    // at most (the cone's mean cosine), under 0.07% here
    EXPECT_NEAR(st.mean, expected, 4.5 * st.stderr_mean + 1e-3 * expected) << "sun, cos_max " << cos_max;
  }
}

}  // namespace
}  // namespace candela
