// Tests of the light BVH (lights/lightbvh.h): the emission bounds and their importance, the tree's
// sample / pmf twins on the built-in scenes and on a synthetic many-light scene, the weights override,
// the context-free emitter twins, the build on large and pathological inputs, and that the BVH beats
// uniform selection on a clustered scene.
//
// False-positive rate: every random input comes from a fixed seed, so results are reproducible. Over the
// choice of seed, the chi-square tests in this file share a family-wise false-positive rate of 1%
// (Sidak-corrected over kChi2Tests tests); every other check is exact or deterministic (analytic sums,
// consistency between sample() and pmf(), containment of cones, comparisons of exact expectations).
//
// Normalisation: where the descent reaches a node whose two children both have importance 0, sample()
// returns nothing (as in pbrt-v4), so the pmfs sum to 1 - P(dead end). The tests compute P(dead end) and
// every light's pmf by an independent top-down traversal of nodes(), check pmf() against it, check
// sum + P(dead end) = 1, check sum = 1 where the geometry admits no dead end (inside the furnace; point
// lights only), and test sample() against pmf() with a "no sample" cell of expected count
// N (1 - sum pmf).
#include "lights/lightbvh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "lights/lightsamplers.h"
#include "scene/loaders.h"
#include "support/chi2.h"
#include "support/scene_builder.h"

namespace candela {
namespace {

using test::add_box;
using test::add_material;
using test::add_mesh;
using test::add_quad;
using test::add_random_lights;
using test::add_triangle;
using test::random_direction;
using test::random_in;
using test::uniform_float;

// Chi-square tests in this file: light selection at 6 + 4 + 5 contexts (default, furnace, synthetic),
// the emitter twins on 3 scenes, and sampling below 4 nodes and from 2 cuts (LightBVHCut).
constexpr int kChi2Tests = 24;
const double kChi2Alpha = test::sidak_alpha(0.01, kChi2Tests);
constexpr int kSamples = 200000;

// ---------------------------------------------------------------------------------------------------
// Scenes

// About 2000 random point and spot lights over a floor, and a few area lights: a ceiling panel facing
// down, a floor panel facing up, a tilted quad, a folded two-triangle light and a closed box light.
Scene synthetic_scene() {
  Scene s;
  s.source = "test:synthetic";
  std::mt19937_64 rng(20240611);
  const uint32_t floor = add_material(s, Vec3f(0.0f));
  const uint32_t warm = add_material(s, Vec3f(4.0f, 3.5f, 3.0f));
  const uint32_t cool = add_material(s, Vec3f(1.0f, 2.0f, 3.0f));
  add_quad(add_mesh(s, floor), {-10, 0, -10}, {0, 0, 20}, {20, 0, 0});
  add_quad(add_mesh(s, warm), {-1, 5, -1}, {2, 0, 0}, {0, 0, 2});            // faces -y
  add_quad(add_mesh(s, cool), {3, 0.5f, 3}, {0, 0, 1}, {1, 0, 0});           // faces +y
  add_quad(add_mesh(s, warm), {-6, 2, 4}, {1, 1, 0}, {0, 0, 1.5f});          // faces (1, -1, 0)
  Mesh& folded = add_mesh(s, cool);                                           // two normals, one light
  add_triangle(folded, {5, 3, -5}, {6, 4, -6}, {6, 4, -4});
  add_triangle(folded, {7, 3, -5}, {6, 4, -4}, {6, 4, -6});
  add_box(add_mesh(s, warm), {-3, 1, 6}, {-2.5f, 1.5f, 6.5f});               // six normals, one light
  add_random_lights(s, rng, 1000, 1000, {-10, 0.2f, -10}, {10, 6, 10});
  finalize_scene(s, false);
  return s;
}

const Scene& default_scene() {
  static const Scene s = builtin_scene("default");
  return s;
}
const Scene& furnace_scene() {
  static const Scene s = builtin_scene("furnace");
  return s;
}
const Scene& synthetic() {
  static const Scene s = synthetic_scene();
  return s;
}

// ---------------------------------------------------------------------------------------------------
// Reference pmfs by an independent top-down traversal of the tree

struct Reference {
  std::vector<double> pmf;
  double dead = 0;  // probability that sample() returns nothing
};

Reference reference_pmfs(const BVHLightSampler& sampler, size_t light_count, const LightSampleContext& ctx) {
  Reference r;
  r.pmf.assign(light_count, 0.0);
  auto nodes = sampler.nodes();
  if (nodes.empty() || !(nodes[0].bounds.importance(ctx.p, ctx.n) > 0)) {
    r.dead = 1;
    return r;
  }
  std::vector<std::pair<uint32_t, double>> stack{{0u, 1.0}};
  while (!stack.empty()) {
    auto [index, mass] = stack.back();
    stack.pop_back();
    const LightBVHNode& node = nodes[index];
    if (node.is_leaf()) {
      r.pmf[node.light()] += mass;
      continue;
    }
    const uint32_t c[2] = {index + 1, node.second_child()};
    const double imp[2] = {double(nodes[c[0]].bounds.importance(ctx.p, ctx.n)),
                           double(nodes[c[1]].bounds.importance(ctx.p, ctx.n))};
    if (!(imp[0] > 0) && !(imp[1] > 0)) {
      r.dead += mass;
      continue;
    }
    for (int k = 0; k < 2; ++k)
      if (imp[k] > 0) stack.push_back({c[k], mass * imp[k] / (imp[0] + imp[1])});
  }
  return r;
}

// Leaf importance of every light in the tree (0 for lights not in it).
std::vector<float> leaf_importances(const BVHLightSampler& sampler, size_t light_count, const LightSampleContext& ctx) {
  std::vector<float> imp(light_count, 0.0f);
  for (const LightBVHNode& node : sampler.nodes())
    if (node.is_leaf()) imp[node.light()] = node.bounds.importance(ctx.p, ctx.n);
  return imp;
}

size_t max_leaf_depth(const BVHLightSampler& sampler) {
  auto nodes = sampler.nodes();
  if (nodes.empty()) return 0;
  size_t deepest = 0;
  std::vector<std::pair<uint32_t, size_t>> stack{{0u, size_t(0)}};
  while (!stack.empty()) {
    auto [index, depth] = stack.back();
    stack.pop_back();
    if (nodes[index].is_leaf()) {
      deepest = std::max(deepest, depth);
    } else {
      stack.push_back({index + 1, depth + 1});
      stack.push_back({nodes[index].second_child(), depth + 1});
    }
  }
  return deepest;
}

bool near_relative(double a, double b, double rel) { return std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)); }

// ---------------------------------------------------------------------------------------------------
// LightBVHBounds: cones and the importance of single lights

TEST(LightBVHBounds, ConeUnionContainsBothCones) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    DirectionCone a{random_direction(rng), std::cos(kPi * uniform_float(rng))};
    DirectionCone b{random_direction(rng), std::cos(kPi * uniform_float(rng))};
    if (trial % 10 == 0) b.w = -a.w;  // antiparallel axes
    if (trial % 10 == 1) b.w = a.w;
    DirectionCone u = cone_union(a, b);
    ASSERT_FALSE(u.empty());
    ASSERT_NEAR(length(u.w), 1.0f, 1e-5f);
    for (const DirectionCone& c : {a, b}) {
      // Directions on the cone's boundary circle, and its axis.
      Frame f(c.w);
      float sin_t = safe_sqrt(1 - sqr(c.cos_theta));
      for (int k = 0; k < 16; ++k) {
        float phi = 2 * kPi * float(k) / 16;
        Vec3f d = f.to_world({sin_t * std::cos(phi), sin_t * std::sin(phi), c.cos_theta});
        ASSERT_GE(dot(u.w, d), u.cos_theta - 2e-5f) << "trial " << trial;
      }
      ASSERT_GE(dot(u.w, c.w), u.cos_theta - 2e-5f) << "trial " << trial;
    }
  }
  // Antiparallel 30-degree cones: pbrt-v4 would return the whole sphere; the union is 120 degrees.
  DirectionCone u = cone_union({{0, 0, 1}, std::cos(kPi / 6)}, {{0, 0, -1}, std::cos(kPi / 6)});
  EXPECT_NEAR(u.cos_theta, std::cos(2 * kPi / 3), 1e-5f);
  // Identical cones and the empty cone.
  DirectionCone same = cone_union({{0, 1, 0}, 1.0f}, {{0, 1, 0}, 1.0f});
  EXPECT_EQ(same.w, Vec3f(0, 1, 0));
  EXPECT_EQ(same.cos_theta, 1.0f);
  EXPECT_EQ(cone_union(DirectionCone{}, same).cos_theta, 1.0f);
}

TEST(LightBVHBounds, PointLightImportanceIsPowerTimesCosineOverDistanceSquared) {
  LightBounds lb;
  lb.bounds.extend(Vec3f(1, 2, 3));
  lb.phi = 5;
  lb.cos_theta_o = -1;
  lb.cos_theta_e = 0;
  std::mt19937_64 rng(11);
  for (int i = 0; i < 1000; ++i) {
    Vec3f p = random_in(rng, Vec3f(-5), Vec3f(5));
    Vec3f n = random_direction(rng);
    Vec3f d = Vec3f(1, 2, 3) - p;
    float r2 = length_squared(d);
    EXPECT_TRUE(near_relative(lb.importance(p, Vec3f(0.0f)), 5 / r2, 1e-5));
    // At grazing angles the result is the difference of nearly equal terms; compare absolutely there.
    EXPECT_NEAR(lb.importance(p, n), 5 * absdot(n, d / std::sqrt(r2)) / r2, 1e-4f * 5 / r2);
  }
  EXPECT_EQ(lb.importance(Vec3f(1, 2, 3), Vec3f(0.0f)), 0.0f);  // at the light itself
}

TEST(LightBVHBounds, SpotLightImportanceFollowsTheCone) {
  Scene s;
  s.lights.emplace_back(SpotLight{{0, 0, 0}, {0, 0, 1}, Vec3f(1.0f), std::cos(0.3f), std::cos(0.7f)});
  LightBounds lb = light_bounds(s, 0, 2.0f);
  EXPECT_EQ(lb.w, Vec3f(0, 0, 1));
  EXPECT_FLOAT_EQ(lb.cos_theta_o, std::cos(0.3f));
  EXPECT_NEAR(lb.cos_theta_e, std::cos(0.4f), 1e-6f);
  for (float theta : {0.0f, 0.1f, 0.29f, 0.35f, 0.5f, 0.65f, 0.69f, 0.71f, 1.0f, 2.0f, 3.0f}) {
    Vec3f p = 3.0f * Vec3f(std::sin(theta), 0, std::cos(theta));
    float expected = theta <= 0.3f ? 2.0f / 9 : (theta < 0.7f ? 2.0f * std::cos(theta - 0.3f) / 9 : 0.0f);
    EXPECT_NEAR(lb.importance(p, Vec3f(0.0f)), expected, 1e-5f) << "theta " << theta;
  }
  // A hard-edged spot (cos_inner == cos_outer, smooth_step is a step): theta_e = 0, lit inside only.
  s.lights.emplace_back(SpotLight{{0, 0, 0}, {0, 0, 1}, Vec3f(1.0f), std::cos(0.5f), std::cos(0.5f)});
  LightBounds hard = light_bounds(s, 1, 2.0f);
  EXPECT_EQ(hard.cos_theta_e, 1.0f);
  for (float theta : {0.0f, 0.2f, 0.49f})
    EXPECT_NEAR(hard.importance(3.0f * Vec3f(std::sin(theta), 0, std::cos(theta)), Vec3f(0.0f)), 2.0f / 9, 1e-6f);
  for (float theta : {0.51f, 1.0f, 3.0f})
    EXPECT_EQ(hard.importance(3.0f * Vec3f(std::sin(theta), 0, std::cos(theta)), Vec3f(0.0f)), 0.0f);
}

TEST(LightBVHBounds, AreaLightConesBoundTheirNormals) {
  // Furnace quads: one plane each, so the cone is exactly the inward normal.
  const Scene& f = furnace_scene();
  for (uint32_t l = 0; l < f.lights.size(); ++l) {
    LightBounds lb = light_bounds(f, l, 1.0f);
    const auto& a = std::get<AreaLight>(f.lights[l]);
    const Mesh& m = f.meshes[a.mesh];
    uint32_t tri = f.area_triangles[a.first];
    Vec3f n = normalize(cross(triangle_vertex(m, tri, 1) - triangle_vertex(m, tri, 0),
                              triangle_vertex(m, tri, 2) - triangle_vertex(m, tri, 0)));
    EXPECT_EQ(lb.w, n) << "light " << l;
    EXPECT_EQ(lb.cos_theta_o, 1.0f) << "light " << l;
    EXPECT_EQ(lb.cos_theta_e, 0.0f);
    EXPECT_FALSE(lb.two_sided);
    EXPECT_TRUE(lb.bounds.contains(triangle_vertex(m, tri, 0)));
  }
  // Synthetic scene: every triangle normal of every area light inside its cone, every vertex in the box.
  const Scene& s = synthetic();
  int area_lights = 0;
  for (uint32_t l = 0; l < s.lights.size(); ++l) {
    const auto* a = std::get_if<AreaLight>(&s.lights[l]);
    if (!a) continue;
    ++area_lights;
    LightBounds lb = light_bounds(s, l, 1.0f);
    const Mesh& m = s.meshes[a->mesh];
    for (uint32_t k = 0; k < a->count; ++k) {
      uint32_t tri = s.area_triangles[a->first + k];
      Vec3f p0 = triangle_vertex(m, tri, 0), p1 = triangle_vertex(m, tri, 1), p2 = triangle_vertex(m, tri, 2);
      EXPECT_GE(dot(lb.w, normalize(cross(p1 - p0, p2 - p0))), lb.cos_theta_o - 1e-5f) << "light " << l;
      for (const Vec3f& p : {p0, p1, p2}) EXPECT_TRUE(lb.bounds.contains(p));
    }
  }
  EXPECT_EQ(area_lights, 5);
}

TEST(LightBVHBounds, AreaLightImportanceIsConservative) {
  // Wherever some point of an area light faces p and is above p's horizon, its importance is > 0.
  const Scene& s = synthetic();
  std::mt19937_64 rng(13);
  for (uint32_t l = 0; l < s.lights.size(); ++l) {
    const auto* a = std::get_if<AreaLight>(&s.lights[l]);
    if (!a) continue;
    LightBounds lb = light_bounds(s, l, 1.0f);
    const Mesh& m = s.meshes[a->mesh];
    for (int trial = 0; trial < 3000; ++trial) {
      Vec3f p = lb.centroid() + random_in(rng, Vec3f(-3), Vec3f(3));
      Vec3f n = trial % 3 == 0 ? Vec3f(0.0f) : random_direction(rng);
      bool reaches = false;
      for (uint32_t k = 0; k < a->count && !reaches; ++k) {
        uint32_t tri = s.area_triangles[a->first + k];
        Vec3f p0 = triangle_vertex(m, tri, 0), p1 = triangle_vertex(m, tri, 1), p2 = triangle_vertex(m, tri, 2);
        Vec3f nl = normalize(cross(p1 - p0, p2 - p0));
        for (int j = 0; j < 16 && !reaches; ++j) {
          Vec2f b = sample_uniform_triangle({uniform_float(rng), uniform_float(rng)});
          Vec3f q = p0 * (1 - b.x - b.y) + p1 * b.x + p2 * b.y;
          Vec3f wl = q - p;
          reaches = dot(nl, -wl) > 1e-4f * length(wl) && (is_black(n) || absdot(n, wl) > 1e-4f * length(wl));
        }
      }
      if (reaches) {
        ASSERT_GT(lb.importance(p, n), 0.0f) << "light " << l << " trial " << trial;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------
// LightBVHSampling: sum of pmfs, sample/pmf consistency, chi-square

struct Context {
  const char* name;
  LightSampleContext ctx;
  bool no_dead_end;  // the geometry guarantees that the pmfs sum to 1
};

void check_sampler(const char* scene_name, const Scene& scene, const BVHLightSampler& sampler,
                   const std::vector<Context>& contexts, uint64_t seed) {
  const size_t L = scene.lights.size();
  ASSERT_EQ(sampler.node_count(), 2 * L - 1);
  for (const Context& c : contexts) {
    SCOPED_TRACE(std::string(scene_name) + " / " + c.name);
    const LightSampleContext& ctx = c.ctx;
    const float root = sampler.nodes()[0].bounds.importance(ctx.p, ctx.n);
    ASSERT_GT(root, 0.0f);

    // (a) pmfs against the reference traversal, and their sum
    Reference ref = reference_pmfs(sampler, L, ctx);
    std::vector<float> leaf = leaf_importances(sampler, L, ctx);
    std::vector<double> pmf(L);
    double sum = 0;
    for (uint32_t l = 0; l < L; ++l) {
      pmf[l] = double(sampler.pmf(ctx, l));
      sum += pmf[l];
      ASSERT_NEAR(pmf[l], ref.pmf[l], 1e-5 * ref.pmf[l] + 1e-30) << "light " << l;
      if (!(leaf[l] > 0)) {
        ASSERT_EQ(pmf[l], 0.0) << "light " << l << " has importance 0";
      }
    }
    EXPECT_NEAR(sum + ref.dead, 1.0, 1e-4);
    if (c.no_dead_end) {
      EXPECT_NEAR(sum, 1.0, 1e-4);
    }
    EXPECT_EQ(sampler.pmf(ctx, uint32_t(L)), 0.0f);

    // (b), (c): 200k samples; each sample's pmf equals pmf(); counts against N pmf
    std::mt19937_64 rng(seed++);
    std::vector<double> observed(L, 0.0), expected(L);
    double nothing = 0;
    for (int i = 0; i < kSamples; ++i) {
      auto s = sampler.sample(uniform_float(rng), ctx);
      if (!s) {
        nothing += 1;
        continue;
      }
      ASSERT_LT(s->light, L);
      ASSERT_TRUE(near_relative(double(s->pmf), pmf[s->light], 1e-5))
          << "light " << s->light << ": sample pmf " << s->pmf << ", pmf() " << pmf[s->light];
      observed[s->light] += 1;
    }
    for (size_t l = 0; l < L; ++l) expected[l] = pmf[l] * kSamples;
    const double expected_nothing = std::max(0.0, 1.0 - sum) * kSamples;
    auto r = test::chi2_test(observed, expected, 1, int(L), kChi2Alpha, nothing, expected_nothing);
    EXPECT_TRUE(r.passed) << r.message;
    std::printf("[ LightBVH ] %-9s %-22s lights %5zu  sum pmf %.7f  P(dead end) %.2e  no sample %6.0f  chi2 p %.3f\n",
                scene_name, c.name, L, sum, ref.dead, nothing, r.p_value);
  }
}

TEST(LightBVHSampling, DefaultScene) {
  const Scene& s = default_scene();
  BVHLightSampler sampler(s);
  const Vec3f up(0, 1, 0), none(0.0f);
  std::vector<Context> contexts = {
      {"corridor eye, n = 0", {{0.6f, 1.6f, 1.0f}, none}, false},
      {"office floor", {{6.1f, 0.0f, 4.2f}, up}, false},
      {"desk under a lamp", {{1.377f, 0.76f, 4.6f}, up}, false},
      {"corridor wall", {{7.0f, 1.5f, 1.999f}, {0, 0, -1}}, false},
      {"above the ceiling", {{8.0f, 3.5f, 1.0f}, up}, false},
      {"south room, n = 0", {{10.2f, 2.5f, -2.0f}, none}, false},
  };
  check_sampler("default", s, sampler, contexts, 100);
}

TEST(LightBVHSampling, FurnaceInside) {
  const Scene& s = furnace_scene();
  BVHLightSampler sampler(s);
  // Every light faces every interior point, so no node can be a dead end.
  std::vector<Context> contexts = {
      {"centre, n = 0", {{0, 0, 0}, Vec3f(0.0f)}, true},
      {"on the floor", {{0.3f, -1.0f, 0.2f}, {0, 1, 0}}, true},
      {"near a wall", {{0.9f, 0.5f, -0.7f}, {-1, 0, 0}}, true},
      {"corner, n = 0", {{0.99f, 0.99f, 0.99f}, Vec3f(0.0f)}, true},
  };
  check_sampler("furnace", s, sampler, contexts, 200);
}

TEST(LightBVHSampling, SyntheticManyLights) {
  const Scene& s = synthetic();
  ASSERT_GT(s.lights.size(), 2000u);
  BVHLightSampler sampler(s);
  std::mt19937_64 rng(5);
  const Vec3f at_light = std::get<PointLight>(s.lights[0]).position;
  std::vector<Context> contexts = {
      {"floor", {{0, 0, 0}, {0, 1, 0}}, false},
      {"mid-air, n = 0", {{3, 2, -4}, Vec3f(0.0f)}, false},
      {"behind ceiling panel", {{-0.5f, 5.3f, 0.2f}, {0, 1, 0}}, false},
      {"random p and n", {random_in(rng, {-9, 0.5f, -9}, {9, 5, 9}), random_direction(rng)}, false},
      {"at a point light", {at_light, Vec3f(0.0f)}, false},
  };
  check_sampler("synthetic", s, sampler, contexts, 300);
  // The light at the shading point itself has no direction: pmf 0.
  EXPECT_EQ(sampler.pmf(contexts.back().ctx, 0), 0.0f);
}

TEST(LightBVHSampling, SingleLightAndEmptyTree) {
  Scene s;
  s.source = "test:single";
  add_quad(add_mesh(s, add_material(s, Vec3f(0.0f))), {-1, 0, -1}, {0, 0, 2}, {2, 0, 0});
  s.lights.emplace_back(SpotLight{{0, 2, 0}, {0, -1, 0}, Vec3f(1.0f), std::cos(0.2f), std::cos(0.5f)});
  finalize_scene(s, false);
  BVHLightSampler sampler(s);
  EXPECT_EQ(sampler.node_count(), 1u);
  LightSampleContext lit{{0, 0, 0}, {0, 1, 0}}, dark{{2, 0, 0}, {0, 1, 0}};
  auto a = sampler.sample(0.3f, lit);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->light, 0u);
  EXPECT_EQ(a->pmf, 1.0f);
  EXPECT_EQ(sampler.pmf(lit, 0), 1.0f);
  EXPECT_FALSE(sampler.sample(0.3f, dark));  // outside the cone: root importance 0
  EXPECT_EQ(sampler.pmf(dark, 0), 0.0f);

  const float zero = 0.0f;
  BVHLightSampler none(s, std::span<const float>(&zero, 1));
  EXPECT_EQ(none.node_count(), 0u);
  EXPECT_FALSE(none.sample(0.5f, lit));
  EXPECT_EQ(none.pmf(lit, 0), 0.0f);
  EXPECT_FALSE(none.sample_emitter(0.5f));
  EXPECT_EQ(none.pmf_emitter(0), 0.0f);
}

// ---------------------------------------------------------------------------------------------------
// LightBVHCut: the bound over a ball, sampling below a node, and the per-region cuts the light cache
// takes its floor from

// importance_bound(c, r) is at least importance(p, n) at every point p of the ball farther than r / 2
// from the bounds' centre (closer, the bound's (r / 2)^2 clamp takes over) and for every normal, and it
// is positive wherever some point of the ball has a positive importance: nodes of all sizes of the
// synthetic scene's tree, 400 balls of radius 0.05 to 3, 64 points each.
TEST(LightBVHCut, BoundHoldsOverTheBall) {
  const Scene& s = synthetic();
  BVHLightSampler sampler(s);
  auto nodes = sampler.nodes();
  std::mt19937_64 rng(31);
  int checked = 0, positive = 0;
  for (int ball = 0; ball < 400; ++ball) {
    const Vec3f c = random_in(rng, {-10, 0, -10}, {10, 6, 10});
    const float r = 0.05f + 3.0f * uniform_float(rng);
    for (int k = 0; k < 25; ++k) {
      const uint32_t index = uint32_t(std::min<size_t>(size_t(uniform_float(rng) * float(nodes.size())), nodes.size() - 1));
      const LightBounds& b = nodes[index].bounds;
      const float bound = b.importance_bound(c, r);
      bool some = false;
      for (int j = 0; j < 64; ++j) {
        const Vec3f p = c + random_direction(rng) * (r * std::cbrt(uniform_float(rng)));
        const Vec3f n = j % 4 == 0 ? Vec3f(0.0f) : random_direction(rng);
        const float imp = b.importance(p, n);
        some = some || imp > 0;
        if (length(p - b.centroid()) >= r / 2) {
          ++checked;
          ASSERT_LE(imp, bound * (1 + 1e-4f)) << "node " << index << " ball " << ball << " point " << j;
        }
      }
      if (some) {
        ++positive;
        ASSERT_GT(bound, 0.0f) << "node " << index << " ball " << ball;
      }
    }
  }
  EXPECT_GT(checked, 100000);
  EXPECT_GT(positive, 1000);
}

// sample_below / pmf_below: below the root they are sample and pmf bit for bit; below interior nodes the
// pmfs sum to one minus the dead ends, a sample's pmf is pmf_below's, lights outside the subtree get 0,
// and 200k draws pass a chi-square test.
TEST(LightBVHCut, SamplingBelowANodeMatchesItsPmf) {
  const Scene& s = synthetic();
  const size_t L = s.lights.size();
  BVHLightSampler sampler(s);
  auto nodes = sampler.nodes();
  const LightSampleContext ctx{{0.5f, 0.0f, -0.5f}, {0, 1, 0}};
  std::mt19937_64 rng(41);
  for (int i = 0; i < 2000; ++i) {
    const float u = uniform_float(rng);
    const auto a = sampler.sample(u, ctx), b = sampler.sample_below(0, u, ctx);
    ASSERT_EQ(a.has_value(), b.has_value());
    if (a) {
      ASSERT_EQ(a->light, b->light);
      ASSERT_EQ(a->pmf, b->pmf);
    }
  }
  for (uint32_t l = 0; l < L; ++l) ASSERT_EQ(sampler.pmf(ctx, l), sampler.pmf_below(0, ctx, l));
  // Interior nodes a few levels down (depth-first: the first child follows its parent)
  std::vector<uint32_t> picks;
  for (uint32_t index = 0, depth = 0; depth < 4 && !nodes[index].is_leaf(); ++depth) {
    index = depth % 2 ? index + 1 : nodes[index].second_child();
    if (!nodes[index].is_leaf()) picks.push_back(index);
  }
  ASSERT_EQ(picks.size(), 4u);
  uint64_t seed = 500;
  for (uint32_t node : picks) {
    SCOPED_TRACE(testing::Message() << "node " << node);
    std::vector<double> expected(L), observed(L, 0.0);
    double sum = 0;
    size_t below = 0;
    for (uint32_t l = 0; l < L; ++l) {
      sum += expected[l] = double(sampler.pmf_below(node, ctx, l));
      below += expected[l] > 0;
    }
    ASSERT_GT(below, 10u);
    ASSERT_LE(sum, 1.0 + 1e-4);
    std::mt19937_64 r2(seed++);
    double nothing = 0;
    for (int i = 0; i < kSamples; ++i) {
      auto smp = sampler.sample_below(node, uniform_float(r2), ctx);
      if (!smp) {
        nothing += 1;
        continue;
      }
      ASSERT_GT(expected[smp->light], 0.0);
      ASSERT_EQ(smp->pmf, sampler.pmf_below(node, ctx, smp->light));
      observed[smp->light] += 1;
    }
    for (double& e : expected) e *= kSamples;
    auto r = test::chi2_test(observed, expected, 1, int(L), kChi2Alpha, nothing, std::max(0.0, 1 - sum) * kSamples);
    EXPECT_TRUE(r.passed) << r.message;
  }
}

// A cut for a region: at most max_nodes nodes, ascending, with disjoint subtrees; every light whose
// own bound over the ball is positive lies below exactly one of them, which cut_position finds; the
// cut's distribution (node by its weight, then the tree below it) sums to one minus the dead ends and
// passes a chi-square test; lights the whole tree gives at least 1% at a point of the ball get at least
// a tenth of that from the cut (measured: 0.21 to 0.86 for cuts of 8 to 200 nodes).
TEST(LightBVHCut, CutsCoverEveryLightThatCanReachTheRegion) {
  const Scene& s = synthetic();
  const size_t L = s.lights.size();
  BVHLightSampler sampler(s);
  auto nodes = sampler.nodes();
  std::vector<uint32_t> leaf(L, ~0u), end(nodes.size());
  for (size_t i = nodes.size(); i-- > 0;) {
    end[i] = nodes[i].is_leaf() ? uint32_t(i + 1) : end[nodes[i].second_child()];
    if (nodes[i].is_leaf()) leaf[nodes[i].light()] = uint32_t(i);
  }
  uint64_t seed = 700;
  const Vec3f near_light = std::get<PointLight>(s.lights[0]).position;
  const Vec3f centres[] = {near_light + Vec3f(0.3f, 0.0f, 0.0f), Vec3f(-4, 1, 3)};
  for (const Vec3f& c : centres)
    for (uint32_t max_nodes : {1u, 8u, 32u, 200u}) {
      SCOPED_TRACE(testing::Message() << "centre " << c.x << "," << c.y << "," << c.z << " max " << max_nodes);
      const float r = 0.5f;
      const auto cut = sampler.cut(c, r, max_nodes);
      ASSERT_FALSE(cut.empty());
      ASSERT_LE(cut.size(), max_nodes);
      std::vector<uint32_t> ids;
      for (size_t k = 0; k < cut.size(); ++k) {
        ids.push_back(cut[k].node);
        ASSERT_GT(cut[k].weight, 0.0f);
        if (k > 0) {
          ASSERT_GE(cut[k].node, end[cut[k - 1].node]) << "subtrees overlap";
        }
      }
      if (max_nodes >= 8) {
        // Lights that matter at a point of the ball keep a share near the whole tree's there
        const LightSampleContext at{c + Vec3f(0.2f, 0.1f, -0.1f), {0, 1, 0}};
        std::vector<float> w;
        for (const auto& n : cut) w.push_back(n.weight);
        const AliasTable table(w);
        double worst = kInfinity;
        for (uint32_t l = 0; l < L; ++l) {
          const float tree = sampler.pmf(at, l);
          if (tree < 0.01f) continue;
          const int64_t k = sampler.cut_position(ids, l);
          const double q = k < 0 ? 0.0 : double(table.pmf(uint32_t(k))) * double(sampler.pmf_below(ids[size_t(k)], at, l));
          worst = std::min(worst, q / double(tree));
        }
        std::printf("[ LightBVH ] cut of %u nodes: worst cut / tree pmf of lights above 1%%: %.3g\n", max_nodes, worst);
        EXPECT_GE(worst, 0.1) << "a light the tree gives 1% or more gets under a tenth of that from the cut";
      }
      for (uint32_t l = 0; l < L; ++l) {
        const int64_t k = sampler.cut_position(ids, l);
        const bool reaches = nodes[leaf[l]].bounds.importance_bound(c, r) > 0;
        if (k >= 0) {
          ASSERT_GE(leaf[l], ids[size_t(k)]);
          ASSERT_LT(leaf[l], end[ids[size_t(k)]]);
        } else {
          ASSERT_FALSE(reaches) << "light " << l << " can reach the region but is in no cut node";
        }
      }
      if (max_nodes != 32) continue;
      // The distribution at a point of the ball: node by weight, then the tree below it
      std::vector<float> w;
      for (const auto& n : cut) w.push_back(n.weight);
      const AliasTable table(w);
      const LightSampleContext ctx{c + Vec3f(0.1f, -0.2f, 0.15f), {0, 1, 0}};
      std::vector<double> expected(L, 0.0), observed(L, 0.0);
      double sum = 0;
      for (uint32_t l = 0; l < L; ++l) {
        const int64_t k = sampler.cut_position(ids, l);
        if (k >= 0) sum += expected[l] = double(table.pmf(uint32_t(k))) * double(sampler.pmf_below(ids[size_t(k)], ctx, l));
      }
      ASSERT_LE(sum, 1.0 + 1e-4);
      ASSERT_GT(sum, 0.5);
      std::mt19937_64 r2(seed++);
      double nothing = 0;
      for (int i = 0; i < kSamples; ++i) {
        float v = 0;
        const auto k = table.sample(uniform_float(r2), &v);
        ASSERT_TRUE(k.has_value());
        ASSERT_GE(v, 0.0f);
        ASSERT_LT(v, 1.0f);
        const auto smp = sampler.sample_below(ids[k->index], v, ctx);
        if (!smp) {
          nothing += 1;
          continue;
        }
        observed[smp->light] += 1;
      }
      for (double& e : expected) e *= kSamples;
      auto res = test::chi2_test(observed, expected, 1, int(L), kChi2Alpha, nothing, std::max(0.0, 1 - sum) * kSamples);
      EXPECT_TRUE(res.passed) << res.message;
    }
}

// ---------------------------------------------------------------------------------------------------
// LightBVHImportance: (d) lights facing away get less than identical lights facing the point

TEST(LightBVHImportance, FacingAwayGetsLessThanFacing) {
  Scene s;
  s.source = "test:facing";
  const uint32_t emit = add_material(s, Vec3f(2.0f));
  // Two identical quads facing -y, at y = +2 (facing the origin) and y = -2 (origin behind its back).
  add_quad(add_mesh(s, emit), {-0.5f, 2, -0.5f}, {1, 0, 0}, {0, 0, 1});
  add_quad(add_mesh(s, emit), {-0.5f, -2, -0.5f}, {1, 0, 0}, {0, 0, 1});
  // Two identical spots pointing along -x, at x = +2 (towards the origin) and x = -2 (away).
  s.lights.emplace_back(SpotLight{{2, 0, 0}, {-1, 0, 0}, Vec3f(1.0f), std::cos(0.3f), std::cos(0.6f)});
  s.lights.emplace_back(SpotLight{{-2, 0, 0}, {-1, 0, 0}, Vec3f(1.0f), std::cos(0.3f), std::cos(0.6f)});
  std::mt19937_64 rng(17);
  add_random_lights(s, rng, 30, 30, Vec3f(-30), Vec3f(30));
  finalize_scene(s, false);
  // Light indices: spots 0 and 1, random lights 2..61, then the quads 62 (facing) and 63 (away).
  const uint32_t spot_facing = 0, spot_away = 1;
  const uint32_t quad_facing = uint32_t(s.lights.size() - 2), quad_away = uint32_t(s.lights.size() - 1);
  ASSERT_TRUE(std::holds_alternative<AreaLight>(s.lights[quad_away]));
  BVHLightSampler sampler(s);
  for (const Vec3f& n : {Vec3f(0.0f), normalize(Vec3f(1, 1, 0)), normalize(Vec3f(1, 1, 1))}) {
    for (const Vec3f& p : {Vec3f(0, 0, 0), Vec3f(0.2f, 0.3f, -0.1f)}) {
      LightSampleContext ctx{p, n};
      SCOPED_TRACE(testing::Message() << "p " << p.x << "," << p.y << "," << p.z << " n " << n.x << "," << n.y);
      EXPECT_GT(sampler.pmf(ctx, quad_facing), 0.0f);
      EXPECT_GT(sampler.pmf(ctx, spot_facing), 0.0f);
      EXPECT_EQ(sampler.pmf(ctx, quad_away), 0.0f);
      EXPECT_EQ(sampler.pmf(ctx, spot_away), 0.0f);
      for (int i = 0; i < 20000; ++i) {
        auto smp = sampler.sample(uniform_float(rng), ctx);
        if (!smp) continue;
        ASSERT_NE(smp->light, quad_away);
        ASSERT_NE(smp->light, spot_away);
      }
    }
  }
  // Synthetic scene: every spot whose cone misses p by a margin has pmf 0.
  const Scene& syn = synthetic();
  BVHLightSampler big(syn);
  for (const LightSampleContext& ctx : {LightSampleContext{{0, 0, 0}, {0, 1, 0}}, LightSampleContext{{3, 2, -4}, {}}}) {
    int outside = 0;
    for (uint32_t l = 0; l < syn.lights.size(); ++l) {
      const auto* sl = std::get_if<SpotLight>(&syn.lights[l]);
      if (!sl) continue;
      float angle = angle_between(normalize(ctx.p - sl->position), sl->direction);
      if (angle > std::acos(sl->cos_outer) + 1e-3f) {
        ++outside;
        ASSERT_EQ(big.pmf(ctx, l), 0.0f) << "spot " << l;
      }
    }
    EXPECT_GT(outside, 100);
  }
}

// ---------------------------------------------------------------------------------------------------
// LightBVHWeights: (e) the weights override

TEST(LightBVHWeights, OverridePowerExcludeZerosAndIgnoreScale) {
  const Scene& s = synthetic();
  const size_t L = s.lights.size();
  std::vector<float> power(L);
  for (size_t l = 0; l < L; ++l) power[l] = light_power(s, s.lights[l]);
  BVHLightSampler by_power(s);
  BVHLightSampler weighted(s, power);
  std::vector<LightSampleContext> contexts = {{{0, 0, 0}, {0, 1, 0}}, {{3, 2, -4}, {}}, {{-7, 4, 6}, {0, 0, 1}}};

  // Weights equal to the power: the same tree, the same pmfs.
  ASSERT_EQ(weighted.node_count(), by_power.node_count());
  for (const auto& ctx : contexts)
    for (uint32_t l = 0; l < L; ++l) ASSERT_EQ(weighted.pmf(ctx, l), by_power.pmf(ctx, l));

  // Scaling every weight by a power of two changes nothing at all; by 0.37, nothing beyond rounding.
  for (float scale : {8.0f, 0.37f}) {
    std::vector<float> scaled(power);
    for (float& w : scaled) w *= scale;
    BVHLightSampler b(s, scaled);
    ASSERT_EQ(b.node_count(), by_power.node_count());
    for (const auto& ctx : contexts)
      for (uint32_t l = 0; l < L; ++l) {
        double p = by_power.pmf(ctx, l), q = b.pmf(ctx, l);
        if (scale == 8.0f) {
          ASSERT_EQ(p, q) << "light " << l;
        } else {
          ASSERT_NEAR(q, p, 1e-4 * p) << "light " << l;
        }
      }
  }

  // Weight 0 on every 7th light: pmf 0, never sampled, the others still normalised.
  std::vector<float> holes(power);
  for (size_t l = 0; l < L; l += 7) holes[l] = 0;
  BVHLightSampler h(s, holes);
  size_t in_tree = 0;
  for (float w : holes) in_tree += w > 0;
  EXPECT_EQ(h.node_count(), 2 * in_tree - 1);
  std::mt19937_64 rng(23);
  for (const auto& ctx : contexts) {
    Reference ref = reference_pmfs(h, L, ctx);
    double sum = 0;
    for (uint32_t l = 0; l < L; ++l) {
      float p = h.pmf(ctx, l);
      sum += double(p);
      if (l % 7 == 0) {
        ASSERT_EQ(p, 0.0f) << "light " << l;
      }
    }
    EXPECT_NEAR(sum + ref.dead, 1.0, 1e-4);
    for (int i = 0; i < 20000; ++i) {
      auto smp = h.sample(uniform_float(rng), ctx);
      if (smp) {
        ASSERT_NE(smp->light % 7, 0u);
      }
    }
  }
  for (uint32_t l = 0; l < L; l += 7) EXPECT_EQ(h.pmf_emitter(l), 0.0f);

  // Other weights give other pmfs: the weights are used.
  std::vector<float> other(power);
  for (size_t l = 0; l < L; ++l) other[l] *= 1.0f + 9.0f * float(l % 2);
  BVHLightSampler o(s, other);
  int differ = 0;
  for (uint32_t l = 0; l < L; ++l) differ += !near_relative(o.pmf(contexts[1], l), by_power.pmf(contexts[1], l), 0.01);
  EXPECT_GT(differ, int(L / 2));
}

// ---------------------------------------------------------------------------------------------------
// LightBVHEmitter: (f) the context-free twins

void check_emitters(const char* name, const Scene& s, const BVHLightSampler& sampler, uint64_t seed) {
  SCOPED_TRACE(name);
  const size_t L = s.lights.size();
  double total = 0;
  for (const Light& l : s.lights) total += double(light_power(s, l));
  double sum = 0;
  std::vector<double> expected(L), observed(L, 0.0);
  for (uint32_t l = 0; l < L; ++l) {
    double phi = double(light_power(s, s.lights[l])) / total;
    double p = sampler.pmf_emitter(l);
    ASSERT_NEAR(p, phi, 1e-5 * phi) << "light " << l;
    sum += p;
    expected[l] = p * kSamples;
  }
  EXPECT_NEAR(sum, 1.0, 1e-5);
  std::mt19937_64 rng(seed);
  for (int i = 0; i < kSamples; ++i) {
    auto smp = sampler.sample_emitter(uniform_float(rng));
    ASSERT_TRUE(smp);
    ASSERT_EQ(smp->pmf, sampler.pmf_emitter(smp->light));
    observed[smp->light] += 1;
  }
  auto r = test::chi2_test(observed, expected, 1, int(L), kChi2Alpha);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(LightBVHEmitter, ProportionalToPower) {
  check_emitters("default", default_scene(), BVHLightSampler(default_scene()), 400);
  check_emitters("furnace", furnace_scene(), BVHLightSampler(furnace_scene()), 401);
  check_emitters("synthetic", synthetic(), BVHLightSampler(synthetic()), 402);
}

// ---------------------------------------------------------------------------------------------------
// LightBVHQuality: (g) the BVH beats uniform selection on clustered point lights

TEST(LightBVHQuality, BeatsUniformOnClusteredLights) {
  Scene s;
  s.source = "test:clusters";
  add_quad(add_mesh(s, add_material(s, Vec3f(0.0f))), {-50, -1, -50}, {0, 0, 100}, {100, 0, 0});
  std::mt19937_64 rng(29);
  for (int c = 0; c < 10; ++c) {
    Vec3f centre = random_in(rng, {-40, 2, -40}, {40, 4, 40});
    for (int i = 0; i < 100; ++i)
      s.lights.emplace_back(
          PointLight{centre + random_in(rng, Vec3f(-1.5f), Vec3f(1.5f)), Vec3f(0.5f + 1.5f * uniform_float(rng))});
  }
  finalize_scene(s, false);
  const size_t L = s.lights.size();
  BVHLightSampler bvh(s);
  PowerLightSampler power(s);

  // E[contrib of the chosen light] = sum_l pmf(l) contrib(l), and the second moment of the one-sample
  // estimator contrib / pmf, with contrib the unoccluded irradiance I |cos| / r^2 (|cos|: two-sided).
  double mean_bvh = 0, mean_uniform = 0, mean_power = 0, m2_bvh = 0, m2_uniform = 0;
  const int points = 300;
  for (int k = 0; k < points; ++k) {
    LightSampleContext ctx{random_in(rng, {-45, 0, -45}, {45, 0, 45}), {0, 1, 0}};
    double sum_pmf = 0, e_bvh = 0, e_uni = 0, e_pow = 0, s2_bvh = 0, s2_uni = 0;
    for (uint32_t l = 0; l < L; ++l) {
      const auto& pl = std::get<PointLight>(s.lights[l]);
      Vec3f d = pl.position - ctx.p;
      double r2 = double(length_squared(d));
      double contrib = double(luminance(pl.intensity)) * double(absdot(ctx.n, d)) / std::sqrt(r2) / r2;
      double p = bvh.pmf(ctx, l);
      sum_pmf += p;
      if (contrib > 0) {
        ASSERT_GT(p, 0.0) << "a contributing light has pmf 0 (biased)";
      }
      e_bvh += p * contrib;
      e_uni += contrib / double(L);
      e_pow += double(power.pmf(ctx, l)) * contrib;
      if (p > 0) s2_bvh += contrib * contrib / p;
      s2_uni += contrib * contrib * double(L);
    }
    ASSERT_NEAR(sum_pmf, 1.0, 1e-4);  // point lights only: no dead ends
    mean_bvh += e_bvh / points;
    mean_uniform += e_uni / points;
    mean_power += e_pow / points;
    m2_bvh += s2_bvh / points;
    m2_uniform += s2_uni / points;
  }
  std::printf("[ LightBVH ] clustered: E[contrib] bvh %.4g, uniform %.4g, power %.4g (bvh / uniform %.1f); "
              "second moment bvh %.4g, uniform %.4g (ratio %.1f)\n",
              mean_bvh, mean_uniform, mean_power, mean_bvh / mean_uniform, m2_bvh, m2_uniform, m2_uniform / m2_bvh);
  EXPECT_GT(mean_bvh, mean_uniform);
  EXPECT_LT(m2_bvh, m2_uniform);
}

// ---------------------------------------------------------------------------------------------------
// LightBVHBuild: large and pathological inputs

// 24,000 lights build into a full binary tree whose pmfs sum to one (less the dead-end probability);
// how long the build and a light choice take is bench/bench_build.cpp's business, not a test's.
TEST(LightBVHBuild, TwentyFourThousandLights) {
  static_assert(sizeof(LightBVHNode) <= 64, "a few tens of bytes per node");
  std::mt19937_64 rng(31);
  const Scene s = test::large_light_scene(rng);
  ASSERT_EQ(s.lights.size(), 24000u);

  BVHLightSampler sampler(s);
  EXPECT_EQ(sampler.node_count(), 2 * s.lights.size() - 1);

  // Consistency at a point: the pmfs sum to one, samples carry positive pmfs.
  LightSampleContext ctx{{1, 0, 2}, {0, 1, 0}};
  Reference ref = reference_pmfs(sampler, s.lights.size(), ctx);
  double sum = 0;
  for (uint32_t l = 0; l < s.lights.size(); ++l) sum += double(sampler.pmf(ctx, l));
  EXPECT_NEAR(sum + ref.dead, 1.0, 1e-4);
  const int n = 100000;
  double check = 0;
  for (int i = 0; i < n; ++i)
    if (auto smp = sampler.sample(uniform_float(rng), ctx)) check += double(smp->pmf);
  EXPECT_GT(check, 0.0);
  std::printf("[ LightBVH ] 24000 lights: %zu nodes x %zu bytes, depth %zu, sum pmf %.6f, P(dead end) %.2e\n",
              sampler.node_count(), sizeof(LightBVHNode), max_leaf_depth(sampler), sum, ref.dead);
}

TEST(LightBVHBuild, DeepTreesStayWithinSixtyFourLevels) {
  // Exponentially spaced lights whose power grows exponentially too: the cost model peels the few
  // brightest, farthest lights off at every level. Unguarded, this tree is 69 levels deep (pbrt-v4's
  // 32-bit trails break past 32); the bit trails need every leaf at depth <= 63.
  Scene s;
  s.source = "test:deep";
  add_quad(add_mesh(s, add_material(s, Vec3f(0.0f))), {-1, -1, -1}, {0, 0, 2}, {2, 0, 0});
  const int n = 600;
  for (int i = 0; i < n; ++i)
    s.lights.emplace_back(PointLight{{std::pow(1.05f, float(i)), float(i % 2), float((i / 2) % 2)},
                                     Vec3f(std::pow(1.1f, float(i)))});
  finalize_scene(s, false);
  BVHLightSampler sampler(s);
  EXPECT_EQ(sampler.node_count(), size_t(2 * n - 1));
  size_t depth = max_leaf_depth(sampler);
  EXPECT_LE(depth, 63u);
  EXPECT_GT(depth, 40u);  // deeper than 32-bit trails allow
  std::printf("[ LightBVH ] deep: %d lights, depth %zu\n", n, depth);
  LightSampleContext ctx{{0.5f, 3, 0.5f}, Vec3f(0.0f)};
  Reference ref = reference_pmfs(sampler, s.lights.size(), ctx);
  double sum = 0;
  for (uint32_t l = 0; l < s.lights.size(); ++l) {
    double p = sampler.pmf(ctx, l);
    ASSERT_NEAR(p, ref.pmf[l], 1e-5 * ref.pmf[l] + 1e-30) << "light " << l;
    sum += p;
  }
  EXPECT_NEAR(sum, 1.0, 1e-4);
  std::mt19937_64 rng(37);
  for (int i = 0; i < 20000; ++i) {
    auto smp = sampler.sample(uniform_float(rng), ctx);
    ASSERT_TRUE(smp);
    ASSERT_EQ(smp->pmf, sampler.pmf(ctx, smp->light));
  }
}

}  // namespace
}  // namespace candela
