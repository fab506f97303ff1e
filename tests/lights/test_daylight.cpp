// Tests of the lights at infinity (scene.h's DistantLight and InfiniteLight, lights.h's sample_li /
// pdf_li_infinite / infinite_le): chi-square tests of the sun's disc, a constant environment and an
// environment map against their densities, the sample / pdf twins, the integral of the radiance over
// the sphere recovered by sampling, and light selection with lights at infinity (the light BVH keeps
// them apart with pbrt-v4's share; every strategy's pmf sums to one and matches its samples).
//
// False-positive rate: every random input comes from a fixed seed. The chi-square tests of this file
// share a family-wise rate of 1% (Sidak over kChi2Tests); each Monte Carlo tolerance is 5 standard
// deviations (two-sided 6e-7 each). The other checks are exact up to rounding.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "core/sampling.h"
#include "lights/emission.h"
#include "lights/lights.h"
#include "lights/lightsamplers.h"
#include "scene/scene.h"
#include "support/chi2.h"
#include "support/scene_builder.h"

namespace candela {
namespace {

using test::Dir;
using test::SphereGrid;
using test::uniform_float;
using test::kPiD;

constexpr int kChi2Tests = 4;
const double kChi2Alpha = test::sidak_alpha(0.01, kChi2Tests);

Dir to_dir(const Vec3f& v) { return {double(v.x), double(v.y), double(v.z)}; }
Vec3f to_vec(const Dir& d) { return Vec3f(float(d.x), float(d.y), float(d.z)); }

// A floor, one point light, and the lights at infinity the caller adds (then finalize_scene).
Scene floor_scene() {
  Scene s;
  s.source = "test:daylight";
  const uint32_t grey = test::add_material(s, Vec3f(0.0f), Vec3f(0.5f));
  test::add_quad(test::add_mesh(s, grey), {-5, 0, -5}, {0, 0, 10}, {10, 0, 0});
  s.lights.emplace_back(PointLight{{0, 2, 0}, Vec3f(1.0f)});
  return s;
}

// An environment map of w x h texels with radiances from the seed (a quarter of them black, so the
// sampler must skip them), rotated by `rotation` radians.
Environment random_map(int w, int h, uint64_t seed, float rotation) {
  Environment env;
  env.name = "random map";
  env.width = w, env.height = h;
  env.rotation = rotation;
  env.scale = 1.5f;
  std::mt19937_64 rng(seed);
  for (int i = 0; i < w * h; ++i) {
    const bool black = uniform_float(rng) < 0.25f;
    env.texels.push_back(black ? Vec3f(0.0f)
                               : Vec3f(0.1f + 4 * uniform_float(rng), 0.1f + uniform_float(rng), 0.1f + 2 * uniform_float(rng)));
  }
  return env;
}

Scene scene_with(const std::vector<Light>& at_infinity, std::vector<Environment> envs = {}) {
  Scene s = floor_scene();
  s.environments = std::move(envs);
  for (const Light& l : at_infinity) s.lights.push_back(l);
  finalize_scene(s, false);
  return s;
}

// Draws kSamples directions of light `light` from p into a rows x cols grid; checks each sample's
// twins (pdf = pdf_li_infinite, L = infinite_le, the shadow ray's end beyond the scene's sphere) and
// returns the chi-square result against the grid's expected counts of pdf_li_infinite.
test::Chi2Result sample_chi2(const Scene& scene, uint32_t light, const SphereGrid& grid, int rows, int cols,
                             uint64_t seed, std::span<const Dir> corners = {}) {
  constexpr int kSamples = 400000;
  const LightSampleContext ctx{{0.3f, 1.0f, -0.2f}, {0, 0, 0}};
  const SceneSphere sphere = scene_sphere(scene);
  std::vector<double> observed(size_t(rows) * size_t(cols), 0.0);
  std::mt19937_64 rng(seed);
  int failed = 0, bad = 0;
  for (int k = 0; k < kSamples; ++k) {
    auto s = sample_li(scene, light, ctx, {uniform_float(rng), uniform_float(rng)});
    if (!s) {
      ++failed;
      continue;
    }
    const float pdf = pdf_li_infinite(scene, light, ctx, s->wi);
    const Vec3f L = infinite_le(scene, light, s->wi);
    const bool twins = std::abs(pdf - s->pdf) <= 1e-4f * pdf && length(L - s->L) <= 1e-5f * length(L);
    const bool beyond = length(s->p_light - sphere.center) > sphere.radius;
    if ((!twins || !beyond || s->delta) && bad++ < 3)
      ADD_FAILURE() << "sample " << k << ": pdf " << s->pdf << " vs " << pdf << ", L " << s->L.x << " vs " << L.x
                    << ", beyond the sphere " << beyond;
    observed[grid.cell(to_dir(s->wi), rows, cols)] += 1;
  }
  EXPECT_EQ(bad, 0);
  auto expected = grid.expected_counts([&](const Dir& w) { return double(pdf_li_infinite(scene, light, ctx, to_vec(w))); },
                                       rows, cols, kSamples, corners);
  EXPECT_NEAR(test::table_sum(expected), kSamples - failed, 2e-3 * kSamples) << "the density does not integrate to 1";
  return test::chi2_test(observed, expected, rows, cols, kChi2Alpha, double(failed),
                         std::max(0.0, kSamples - test::table_sum(expected)));
}

TEST(Daylight, SunDiscSamplesFollowItsDensity) {
  DistantLight sun;
  sun.direction = normalize(Vec3f(0.3f, 0.8f, -0.5f));
  sun.irradiance = Vec3f(100.0f);
  sun.cos_max = std::cos(2.5f * kPi / 180);  // a 5-degree disc, wide enough for the grid
  const Scene scene = scene_with({sun});
  const uint32_t light = scene.infinite_lights.at(0);
  // The disc's rim on the boundary between the grid's rows 7 and 8 (x = 1/2), where it integrates exactly
  SphereGrid grid(SphereGrid::kZoom, to_dir(sun.direction), std::tan(0.5 * std::acos(double(sun.cos_max))));
  auto r = sample_chi2(scene, light, grid, 16, 32, 11);
  EXPECT_TRUE(r.passed) << r.message;
  // The radiance inside the disc gives the stated irradiance at normal incidence: L pi sin^2 theta_max
  EXPECT_NEAR(luminance(sun.radiance()) * kPi * (1 - sun.cos_max * sun.cos_max), 100.0f, 1e-2f);
  EXPECT_EQ(pdf_li_infinite(scene, light, {}, normalize(Vec3f(0, 1, 0))), 0.0f);  // outside the disc
}

TEST(Daylight, DeltaSunIsOneDirection) {
  DistantLight sun;
  sun.direction = normalize(Vec3f(-0.2f, 1.0f, 0.4f));
  sun.irradiance = Vec3f(3.0f, 2.0f, 1.0f);
  const Scene scene = scene_with({sun});
  const uint32_t light = scene.infinite_lights.at(0);
  auto s = sample_li(scene, light, {{0, 0.5f, 0}, {0, 1, 0}}, {0.3f, 0.7f});
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->delta);
  EXPECT_EQ(s->pdf, 1.0f);
  EXPECT_NEAR(length(s->wi - sun.direction), 0.0f, 1e-6f);
  EXPECT_NEAR(length(s->L - sun.irradiance), 0.0f, 1e-6f);
  // BSDF rays cannot reach a delta direction
  EXPECT_EQ(pdf_li_infinite(scene, light, {}, sun.direction), 0.0f);
  EXPECT_TRUE(is_black(infinite_le(scene, light, sun.direction)));
}

TEST(Daylight, ConstantEnvironmentIsUniformOnTheSphere) {
  Environment env;
  env.name = "constant";
  env.constant = Vec3f(0.5f, 1.0f, 2.0f);
  const Scene scene = scene_with({InfiniteLight{0}}, {env});
  SphereGrid grid(SphereGrid::kCosine, {0, 1, 0});
  auto r = sample_chi2(scene, scene.infinite_lights.at(0), grid, 16, 32, 12);
  EXPECT_TRUE(r.passed) << r.message;
  EXPECT_NEAR(length(infinite_le(scene, scene.infinite_lights[0], normalize(Vec3f(1, -2, 3))) - env.constant), 0.0f, 1e-6f);
}

// The map's density is piecewise constant over texels and uniform in the map's coordinates inside each:
// a chi-square test over each texel's four quarters (in map coordinates) against pmf(texel) / 4, so
// that both the texel choice and the placement inside it are tested exactly; the Jacobian to solid
// angle is RadianceOverPdfIntegratesTheMap's.
TEST(Daylight, EnvironmentMapSamplesFollowItsDensity) {
  const Environment map = random_map(16, 8, 5, 0.7f);
  const Scene scene = scene_with({InfiniteLight{0}}, {map});
  const uint32_t light = scene.infinite_lights.at(0);
  const Environment& env = scene.environments[0];
  const int rows = 2 * env.height, cols = 2 * env.width;
  constexpr int kSamples = 400000;
  std::vector<double> observed(size_t(rows * cols), 0.0), expected(size_t(rows * cols), 0.0);
  for (int k = 0; k < rows * cols; ++k) {
    const int texel = (k / cols / 2) * env.width + (k % cols) / 2;
    expected[size_t(k)] = double(env.distribution.pmf(uint32_t(texel))) / 4 * kSamples;
  }
  std::mt19937_64 rng(13);
  int failed = 0, bad = 0;
  const LightSampleContext ctx{{0, 1, 0}, {0, 0, 0}};
  for (int k = 0; k < kSamples; ++k) {
    auto s = sample_li(scene, light, ctx, {uniform_float(rng), uniform_float(rng)});
    if (!s) {
      ++failed;
      continue;
    }
    const double v = std::acos(std::clamp(double(s->wi.y), -1.0, 1.0)) / kPiD;
    double u = (std::atan2(double(s->wi.x), -double(s->wi.z)) - double(env.rotation)) / (2 * kPiD) + 0.5;
    u -= std::floor(u);
    const int row = std::clamp(int(v * rows), 0, rows - 1), col = std::clamp(int(u * cols), 0, cols - 1);
    observed[size_t(row * cols + col)] += 1;
    // The twins agree up to float rounding, except where the direction rounds across a texel's edge
    if (std::abs(s->pdf - pdf_li_infinite(scene, light, ctx, s->wi)) > 2e-3f * s->pdf) ++bad;
  }
  EXPECT_EQ(failed, 0);
  EXPECT_LT(bad, kSamples / 10000);
  auto r = test::chi2_test(observed, expected, rows, cols, kChi2Alpha);
  EXPECT_TRUE(r.passed) << r.message;
  // Black texels are never sampled, and their density is 0
  for (size_t t = 0; t < env.texels.size(); ++t) {
    if (is_black(env.texels[t])) {
      EXPECT_EQ(env.distribution.pmf(uint32_t(t)), 0.0f);
    }
  }
}

// Portals: a skylight (2 x 1.2 m, 1 m above the point, facing down into the room) and a window that
// faces away from the point (its weight is 0 there). Half the samples go through the skylight, half
// uniformly (a constant environment). The chi-square test bins the directions that cross the skylight
// by where they cross it (12 x 12 cells of the rectangle, where the mixture's density in area measure
// is smooth and integrates exactly by a fine midpoint rule: q / A plus (1 - q) / (4 pi) cos / t^2),
// and every other direction in one cell.
TEST(Daylight, PortalSamplesFollowTheMixturesDensity) {
  Scene s = floor_scene();
  Environment env;
  env.constant = Vec3f(1.0f, 2.0f, 3.0f);
  s.environments = {env};
  s.lights.emplace_back(InfiniteLight{0});
  const Vec3f c0(-0.7f, 2, -0.4f), e1(2, 0, 0), e2(0, 0, 1.2f);  // normal cross(e1, e2) = -y
  s.portals.push_back(Portal{{c0, c0 + e1, c0 + e1 + e2, c0 + e2}});
  s.portals.push_back(Portal{{{5, 0.5f, 1}, {5, 1.5f, 1}, {5, 1.5f, 2}, {5, 0.5f, 2}}});  // normal +x: faces away
  ASSERT_EQ(portal_problem(s.portals[0]), "");
  finalize_scene(s, false);
  const uint32_t light = s.infinite_lights.at(0);
  const LightSampleContext ctx{{0.3f, 1.0f, -0.2f}, {0, 0, 0}};
  constexpr int kCells = 12, kSamples = 400000;
  const double area = 2.0 * 1.2;
  std::vector<double> observed(kCells * kCells + 1, 0.0), expected(kCells * kCells + 1, 0.0);
  double inside = 0, solid_angle = 0;  // the skylight's solid angle from ctx.p
  for (int i = 0; i < kCells; ++i)
    for (int j = 0; j < kCells; ++j) {
      double sum = 0;
      constexpr int kSub = 16;
      for (int si = 0; si < kSub; ++si)
        for (int sj = 0; sj < kSub; ++sj) {
          const double a = (i + (si + 0.5) / kSub) / kCells, b = (j + (sj + 0.5) / kSub) / kCells;
          const double hx = -0.7 + 2 * a - 0.3, hy = 1.0, hz = -0.4 + 1.2 * b + 0.2;  // hit point - ctx.p
          const double t2 = hx * hx + hy * hy + hz * hz, cos = hy / std::sqrt(t2);
          sum += 0.5 / area + 0.5 / (4 * kPiD) * cos / t2;
          solid_angle += cos / t2 * area / (kCells * kCells * kSub * kSub);
        }
      const double cell = sum / (kSub * kSub) * area / (kCells * kCells);
      expected[size_t(i * kCells + j)] = cell * kSamples;
      inside += cell;
    }
  expected.back() = (1 - inside) * kSamples;
  std::mt19937_64 rng(15);
  int failed = 0, bad = 0;
  double inv_sum = 0, inv_sum2 = 0;  // L / pdf through the skylight: its mean is L x its solid angle
  for (int k = 0; k < kSamples; ++k) {
    auto ls = sample_li(s, light, ctx, {uniform_float(rng), uniform_float(rng)});
    if (!ls) {
      ++failed;
      continue;
    }
    if (std::abs(ls->pdf - pdf_li_infinite(s, light, ctx, ls->wi)) > 1e-4f * ls->pdf && bad++ < 3)
      ADD_FAILURE() << "pdf " << ls->pdf << " against " << pdf_li_infinite(s, light, ctx, ls->wi);
    const Vec3f w = ls->wi;
    size_t cell = expected.size() - 1;
    if (w.y > 0) {
      const float t = 1.0f / w.y;
      const float a = (ctx.p.x + t * w.x - c0.x) / 2, b = (ctx.p.z + t * w.z - c0.z) / 1.2f;
      if (a >= 0 && a < 1 && b >= 0 && b < 1) cell = size_t(int(a * kCells) * kCells + int(b * kCells));
    }
    observed[cell] += 1;
    const double v = cell + 1 < expected.size() ? double(luminance(ls->L)) / double(ls->pdf) : 0.0;
    inv_sum += v, inv_sum2 += v * v;
  }
  EXPECT_EQ(failed, 0);
  EXPECT_EQ(bad, 0);
  auto r = test::chi2_test(observed, expected, 1, int(observed.size()), kChi2Alpha);
  EXPECT_TRUE(r.passed) << r.message;
  const double mean = inv_sum / kSamples, sd = std::sqrt(std::max(0.0, inv_sum2 / kSamples - mean * mean) / kSamples);
  EXPECT_NEAR(mean, solid_angle * double(luminance(env.constant)), 5 * sd);
  // Outside the skylight only the uniform half remains; from outside every portal, the uniform density
  Scene no_portals = s;
  no_portals.portals.clear();
  const Vec3f side = normalize(Vec3f(0, 1, 3));
  EXPECT_FLOAT_EQ(pdf_li_infinite(s, light, ctx, side), 0.5f * pdf_li_infinite(no_portals, light, ctx, side));
  const LightSampleContext outside{{4, 3, 0}, {0, 0, 0}};
  EXPECT_FLOAT_EQ(pdf_li_infinite(s, light, outside, Vec3f(0, 1, 0)), kInv4Pi);
}

// E[L / pdf] = the integral of the radiance over the sphere, which for a map is exact per texel:
// L_texel x (2 pi / w) x (cos theta_0 - cos theta_1). 5 standard deviations.
TEST(Daylight, RadianceOverPdfIntegratesTheMap) {
  const Environment map = random_map(12, 6, 9, -1.1f);
  const Scene scene = scene_with({InfiniteLight{0}}, {map});
  const uint32_t light = scene.infinite_lights.at(0);
  double exact = 0;
  for (int y = 0; y < map.height; ++y)
    for (int x = 0; x < map.width; ++x) {
      const double band = std::cos(kPiD * y / map.height) - std::cos(kPiD * (y + 1) / map.height);
      exact += double(luminance(map.texels[size_t(y * map.width + x)])) * double(map.scale) * 2 * kPiD / map.width * band;
    }
  constexpr int kSamples = 200000;
  std::mt19937_64 rng(21);
  double s1 = 0, s2 = 0;
  for (int k = 0; k < kSamples; ++k) {
    auto s = sample_li(scene, light, {{0, 1, 0}, {0, 0, 0}}, {uniform_float(rng), uniform_float(rng)});
    const double v = s ? double(luminance(s->L)) / double(s->pdf) : 0.0;
    s1 += v, s2 += v * v;
  }
  const double mean = s1 / kSamples, sd = std::sqrt(std::max(0.0, s2 / kSamples - mean * mean) / kSamples);
  EXPECT_NEAR(mean, exact, 5 * sd + 1e-6 * exact);
  // Importance sampling by luminance x solid angle: L / pdf is nearly constant (only the texels'
  // own sin(theta) varies inside them)
  EXPECT_LT(sd * std::sqrt(double(kSamples)), 0.6 * exact);
  // The power the samplers see: 4 pi^2 r^2 times the mean radiance over the sphere
  const double r = double(scene_sphere(scene).radius), power = 4 * kPiD * kPiD * r * r * exact / (4 * kPiD);
  EXPECT_NEAR(double(light_power(scene, scene.lights[light])), power, 0.02 * power);
}

// Light selection with a point light, a sun and an environment: every strategy's pmf sums to one at
// every point, sample's pmf is pmf's, and the light BVH gives the two lights at infinity 1/3 each
// (pbrt-v4's share n / (n + 1), uniform between them).
TEST(Daylight, LightSamplersKeepLightsAtInfinityApart) {
  DistantLight sun;
  sun.direction = normalize(Vec3f(0.2f, 1, 0.1f));
  sun.irradiance = Vec3f(50.0f);
  sun.cos_max = std::cos(0.265f * kPi / 180);
  Environment env;
  env.constant = Vec3f(0.2f);
  const Scene scene = scene_with({sun, InfiniteLight{0}}, {env});
  ASSERT_EQ(scene.infinite_lights.size(), 2u);
  const std::vector<LightSampleContext> points = {{{0, 0.01f, 0}, {0, 1, 0}}, {{3, 1, -2}, {0, 0, 0}}, {{0, 5, 0}, {0, -1, 0}}};
  for (const char* name : {"uniform", "power", "bvh"}) {
    const LightSampler sampler = create_light_sampler(parse_light_sampler(name), scene);
    for (const LightSampleContext& ctx : points) {
      double sum = 0;
      for (uint32_t l = 0; l < scene.lights.size(); ++l) sum += double(sampler.pmf(ctx, l));
      EXPECT_NEAR(sum, 1.0, 1e-5) << name;
      std::vector<int> seen(scene.lights.size(), 0);
      for (int k = 0; k < 64; ++k) {
        auto s = sampler.sample((float(k) + 0.5f) / 64, ctx);
        ASSERT_TRUE(s) << name;
        EXPECT_FLOAT_EQ(s->pmf, sampler.pmf(ctx, s->light)) << name;
        ++seen[s->light];
      }
      for (uint32_t l : scene.infinite_lights) EXPECT_GT(seen[l], 0) << name << ": light " << l << " never chosen";
    }
  }
  const BVHLightSampler bvh(scene);
  EXPECT_FLOAT_EQ(bvh.infinite_share(), 2.0f / 3.0f);
  for (uint32_t l : scene.infinite_lights) EXPECT_FLOAT_EQ(bvh.pmf(points[0], l), 1.0f / 3.0f);
  EXPECT_NEAR(bvh.pmf(points[0], 0), 1.0f / 3.0f, 1e-6f);  // the point light: the tree's one leaf
}

// ---- Emission from lights at infinity (emission.h: sample_infinite_le, infinite_ray_pdf) ----

struct Flux {
  double mean = 0, stderr_mean = 0;
};

// The flux that lines of light `light` carry through the target (a parallelogram o + a e1 + b e2,
// a, b in [0, 1]) after crossing the gate (another one, or none), by emission sampling: E[Le / ray pdf]
// over the lines that cross both, with the first hit at the target (nothing else is in the way).
Flux emitted_flux(const Scene& scene, uint32_t light, const Portal& target, const Portal* gate, uint64_t seed,
                  int kSamples = 400000, PortalPmf portal_pmf = {}) {
  std::mt19937_64 rng(seed);
  auto crossing = [](const Portal& f, const Vec3f& o, const Vec3f& d) {
    const float c = dot(d, f.n);
    if (c == 0) return -kInfinity;
    const float t = dot(f.corners[0] - o, f.n) / c;
    const Vec3f h = o + d * t - f.corners[0];
    const float a = dot(h, f.e1) / length_squared(f.e1), b = dot(h, f.e2) / length_squared(f.e2);
    return a >= 0 && a <= 1 && b >= 0 && b <= 1 ? t : -kInfinity;
  };
  double sum = 0, sum2 = 0;
  int zero = 0;
  for (int i = 0; i < kSamples; ++i) {
    const Vec2f u1{uniform_float(rng), uniform_float(rng)}, u2{uniform_float(rng), uniform_float(rng)};
    auto e = sample_infinite_le(scene, light, u1, u2, portal_pmf);
    if (!e) continue;
    EXPECT_NEAR(length(e->d), 1.0f, 1e-4f);
    EXPECT_EQ(e->wi, -e->d);
    if (is_black(e->Le)) continue;  // a ray that carries nothing (the sun behind the chosen portal)
    const float t = crossing(target, e->o, e->d);
    if (!(t > 0)) continue;  // for a portal ray the gate is at t = 0: it must not be required ahead
    if (gate && !(crossing(*gate, e->o, e->d) > -1e30f && crossing(*gate, e->o, e->d) < t)) continue;
    const float pdf = infinite_ray_pdf(scene, light, e->o, e->d, t, portal_pmf);
    if (!(pdf > 0)) {  // a portal's edge or the sun's rim missed by rounding: the VPL paths drop these
      ++zero;
      continue;
    }
    const double v = double(luminance(e->Le)) / double(pdf);
    sum += v, sum2 += v * v;
  }
  EXPECT_LE(zero, kSamples / 100000) << "rays whose own density is 0";
  Flux f;
  f.mean = sum / kSamples;
  f.stderr_mean = std::sqrt(std::max(0.0, sum2 / kSamples - f.mean * f.mean) / kSamples);
  return f;
}

Portal parallelogram(const Vec3f& o, const Vec3f& e1, const Vec3f& e2) {
  Portal p{{o, o + e1, o + e1 + e2, o + e2}};
  portal_frame(p);
  return p;
}

// The sun's lines through the floor: E cos theta A (a delta sun exactly in expectation; a 2-degree disc
// within its mean cosine's 0.03%).
TEST(DaylightEmission, SunFluxThroughASquareIsIrradianceTimesProjectedArea) {
  const Vec3f dir = normalize(Vec3f(0.4f, 1.0f, 0.3f));
  for (const float cos_max : {1.0f, float(std::cos(2.0 * kPiD / 180))}) {
    DistantLight sun;
    sun.direction = dir;
    sun.irradiance = Vec3f(3.0f);
    sun.cos_max = cos_max;
    const Scene scene = scene_with({sun});
    const Portal floor = parallelogram({-5, 0, -5}, {0, 0, 10}, {10, 0, 0});  // the floor; normal +y
    const Flux f = emitted_flux(scene, 1, floor, nullptr, 11);
    const double expected = 3.0 * double(dir.y) * 100.0;
    EXPECT_NEAR(f.mean, expected, 5 * f.stderr_mean + 3e-4 * expected) << "cos_max " << cos_max << " se " << f.stderr_mean;
  }
}

// The sky's lines through a window onto the floor carry the same flux whether they come from the disc
// beyond the scene or (with the window's portal) from the window itself: the ray density counts both
// strategies, so the portal changes the noise, not the answer; and it lowers the noise.
TEST(DaylightEmission, PortalRaysCarryTheSameFluxAsRaysFromTheDisc) {
  const Scene with = test::window_room(true, false, 0.5f), without = test::window_room(false, false, 0.5f);
  ASSERT_EQ(with.lights.size(), 1u);
  ASSERT_GT(infinite_portal_share(with, 0), 0.0f);
  ASSERT_EQ(infinite_portal_share(without, 0), 0.0f);
  const Portal window = with.portals[0];
  const Portal floor = parallelogram({0, 0, 0}, {0, 0, 4}, {4, 0, 0});
  constexpr int kWith = 400000, kWithout = 3200000;
  const Flux a = emitted_flux(with, 0, floor, &window, 21, kWith), b = emitted_flux(without, 0, floor, &window, 22, kWithout);
  // A second portal (on the wall opposite the window, with no opening: its rays never pass the gate)
  // and the portals chosen 30 / 70 instead of by area, as IGI weights those near the camera
  Scene two = test::window_room(true, false, 0.5f);
  two.portals.push_back(parallelogram({0, 0.5f, 0.5f}, {0, 2, 0}, {0, 0, 3}));
  ASSERT_GT(dot(two.portals[1].n, Vec3f(1, 0, 0)), 0.99f) << "the second portal should face into the room";
  const std::vector<float> pmf{0.3f, 0.7f};
  const Flux a2 = emitted_flux(two, 0, floor, &window, 25, kWith, pmf);
  EXPECT_NEAR(a2.mean, b.mean, 5 * std::hypot(a2.stderr_mean, b.stderr_mean)) << "two portals, 30 / 70: " << a2.mean;
  const std::vector<float> near = portal_pmf_near(two, {1, 1.5f, 2});
  ASSERT_EQ(near.size(), 2u);
  EXPECT_NEAR(near[0] + near[1], 1.0f, 1e-5f);
  EXPECT_GT(near[1], near[0]) << "the portal nearer the eye (and larger) should be favoured";
  std::printf("two portals chosen 30 / 70: %.5g +- %.2g\n", a2.mean, a2.stderr_mean);

  // The sun's lines too (its disc of 0.53 degrees in front of the window; the portal rays take its
  // direction from its cone)
  const Scene sun_with = test::window_room(true, true, 0.5f), sun_without = test::window_room(false, true, 0.5f);
  ASSERT_TRUE(std::holds_alternative<DistantLight>(sun_with.lights[0]));
  const Flux c = emitted_flux(sun_with, 0, floor, &window, 23, kWith), e = emitted_flux(sun_without, 0, floor, &window, 24, kWithout);
  // Portal and disc agree within 5 standard errors, and the portal's per-sample noise is under a quarter
  auto same_flux_less_noise = [&](const Flux& portal, const Flux& disc, const char* what) {
    EXPECT_GT(disc.mean, 0.0) << what;
    EXPECT_NEAR(portal.mean, disc.mean, 5 * std::hypot(portal.stderr_mean, disc.stderr_mean))
        << what << ": portal " << portal.mean << " +- " << portal.stderr_mean << ", disc " << disc.mean << " +- "
        << disc.stderr_mean;
    EXPECT_LT(portal.stderr_mean * std::sqrt(double(kWith)), 0.25 * disc.stderr_mean * std::sqrt(double(kWithout)))
        << what << ": the portal should pay (per sample)";
    std::printf("%s's flux through the window onto the floor: portal %.5g +- %.2g, disc %.5g +- %.2g\n", what,
                portal.mean, portal.stderr_mean, disc.mean, disc.stderr_mean);
  };
  same_flux_less_noise(c, e, "the sun");
  same_flux_less_noise(a, b, "the sky");
}

// IGI's tiles cull the portals once per VPL (portal_candidates over the box of a set's points): the
// density over the candidates must be the density over every portal, bit for bit, for map directions
// and for portal points, among 60 portals facing every way around a 12 m building; and the culling must
// cull (fewer than half the portals on average) while enough of the lines cross a portal for the
// comparison to mean something. Deterministic (fixed seed), exact.
TEST(DaylightEmission, PortalCandidatesGiveTheSameDensityBitForBit) {
  Scene s = floor_scene();
  Environment env;
  env.constant = Vec3f(1.0f);
  s.environments.push_back(env);
  s.lights.emplace_back(InfiniteLight{0});
  std::mt19937_64 rng(2026);
  auto u = [&] { return uniform_float(rng); };
  for (int k = 0; k < 60; ++k) {
    // A window on one of the building's four walls (x or z = 0 or 12), 0.5-2 m wide, either orientation
    const int wall = k % 4;
    const float along = 1 + 9 * u(), y = 0.5f + 2 * u(), w = 0.5f + 1.5f * u(), h = 0.5f + u();
    auto at = [&](float a, float b) {
      return wall == 0 ? Vec3f(0, b, a) : wall == 1 ? Vec3f(12, b, a) : wall == 2 ? Vec3f(a, b, 0) : Vec3f(a, b, 12);
    };
    Portal f{{at(along, y), at(along + w, y), at(along + w, y + h), at(along, y + h)}};
    if (k % 3 == 0) std::swap(f.corners[1], f.corners[3]);  // the other normal
    s.portals.push_back(f);
  }
  finalize_scene(s, false);
  const uint32_t sky = uint32_t(s.lights.size() - 1);
  const std::vector<float> pmf = portal_pmf_near(s, {6, 1.5f, 6});
  std::vector<uint32_t> candidates;
  size_t kept = 0, groups = 0, crossing = 0, compared = 0;
  for (int g = 0; g < 400; ++g) {
    // A box of shading points (a tile's set), 0.05 to 3 m, inside the building
    const Vec3f size(0.05f + 3 * u(), 0.05f + 3 * u(), 0.05f + 3 * u());
    const Vec3f lo(u() * (12 - size.x), u() * (3 - std::min(size.y, 2.9f)), u() * (12 - size.z));
    const Vec3f hi = lo + size;
    const bool through = g % 2 == 1;
    Vec3f p(0.0f), wi(0.0f);
    if (through) {  // a portal point
      const Portal& f = s.portals[size_t(u() * float(s.portals.size())) % s.portals.size()];
      p = f.corners[0] + f.e1 * u() + f.e2 * u();
    } else {
      wi = sample_uniform_sphere({u(), u()});
    }
    portal_candidates(s, lo, hi, through, p, wi, candidates);
    kept += candidates.size();
    ++groups;
    EXPECT_TRUE(std::is_sorted(candidates.begin(), candidates.end()));
    for (int i = 0; i < 20; ++i) {
      const Vec3f x(lo.x + size.x * u(), lo.y + size.y * u(), lo.z + size.z * u());
      const Vec3f w = through ? normalize(p - x) : wi;
      const float all = infinite_le_pdf_at(s, sky, x, w, pmf);
      const float culled = infinite_le_pdf_at(s, sky, x, w, pmf, candidates);
      const float none = infinite_le_pdf_at(s, sky, x, w, pmf, std::span<const uint32_t>{});
      crossing += all != none;
      ++compared;
      EXPECT_EQ(std::bit_cast<uint32_t>(all), std::bit_cast<uint32_t>(culled))
          << "group " << g << (through ? " (portal point)" : " (map direction)") << ": " << all << " over every portal, "
          << culled << " over " << candidates.size() << " candidates";
      if (HasFailure()) return;
    }
  }
  const double mean_kept = double(kept) / double(groups);
  std::printf("portal candidates: %.1f of %zu on average; %zu of %zu lines cross a portal\n", mean_kept,
              s.portals.size(), crossing, compared);
  EXPECT_LT(mean_kept, 0.5 * double(s.portals.size())) << "the culling should cull";
  EXPECT_GT(crossing, compared / 10) << "too few lines cross a portal for the comparison to mean much";
}

}  // namespace
}  // namespace candela
