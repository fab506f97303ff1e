// Tests of lights/lights.h and lights/lightsamplers.h on the built-in scenes: light selection against
// its pmf (pbrt's lightsamplers_test.cpp), area-light sampling against pdf_li and against the solid
// angle the light subtends, one-sidedness, and the point and spot lights' radiance.
//
// False-positive rate: all random inputs come from fixed seeds, so results are reproducible. Over the
// choice of seed, the chi-square tests of this file share a family-wise false-positive rate of 1%
// (Sidak over kChi2Tests), and each test with Monte Carlo tolerances has its own 1% at most (Bonferroni
// over its checks, tolerance z * standard deviation). All other checks are exact up to rounding.
#include "lights/lights.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "lights/lightsamplers.h"
#include "scene/interaction.h"
#include "scene/loaders.h"
#include "support/chi2.h"

namespace candela {
namespace {

using test::Dir;
using test::SphereGrid;
using test::uniform_float;

// Chi-square tests in this file: light selection 3 scenes x 2 samplers (6), area-light directions (4).
constexpr int kChi2Tests = 10;
const double kChi2Alpha = test::sidak_alpha(0.01, kChi2Tests);

const Scene& default_scene() {
  static const Scene s = builtin_scene("default");
  return s;
}
const Scene& furnace_scene() {
  static const Scene s = builtin_scene("furnace");
  return s;
}

// A small scene whose power sampler must skip lights of zero power: a floor, two point lights (one
// dark), a dark spot light, a lit spot light and an emissive quad.
const Scene& zero_power_scene() {
  static const Scene s = [] {
    Scene sc;
    sc.source = "test:zero-power";
    Material floor_mat, lamp;
    floor_mat.name = "floor";
    lamp.name = "lamp";
    lamp.emission = Vec3f(2.0f, 1.0f, 0.5f);
    sc.materials = {floor_mat, lamp};
    Mesh floor_mesh;
    floor_mesh.positions = {{-5, 0, -5}, {5, 0, -5}, {5, 0, 5}, {-5, 0, 5}};
    floor_mesh.indices = {0, 2, 1, 0, 3, 2};
    floor_mesh.material = 0;
    Mesh quad;
    quad.positions = {{-0.5f, 3, -0.5f}, {0.5f, 3, -0.5f}, {0.5f, 3, 0.5f}, {-0.5f, 3, 0.5f}};
    quad.indices = {0, 1, 2, 0, 2, 3};  // faces -y
    quad.material = 1;
    sc.meshes = {floor_mesh, quad};
    sc.lights.emplace_back(PointLight{{0, 2, 0}, Vec3f(0.0f)});
    sc.lights.emplace_back(PointLight{{1, 2, 0}, Vec3f(3.0f)});
    sc.lights.emplace_back(SpotLight{{0, 2, 1}, {0, -1, 0}, Vec3f(0.0f), 0.9f, 0.8f});
    sc.lights.emplace_back(SpotLight{{0, 2, -1}, {0, -1, 0}, Vec3f(5.0f), 0.9f, 0.8f});
    finalize_scene(sc, false);
    return sc;
  }();
  return s;
}

// Shading points: the cameras' eyes and a few points inside the scene's bounds.
std::vector<LightSampleContext> contexts(const Scene& scene) {
  std::vector<LightSampleContext> c;
  for (const CameraDesc& cam : scene.cameras) c.push_back({cam.eye, {0, 1, 0}});
  Bounds3f b = scene.bounds();
  for (float t : {0.3f, 0.5f, 0.77f}) c.push_back({lerp(t, b.lo, b.hi), {0, 0, 0}});
  return c;
}

// ---------------------------------------------------------------------------------------------------
// Light selection

struct NamedScene {
  const char* name;
  const Scene& (*get)();
};
const NamedScene kScenes[] = {{"default", default_scene}, {"furnace", furnace_scene}, {"zero-power", zero_power_scene}};

// The strategies that need nothing but the scene (the importance strategies need a view-importance
// estimate and are tested with it elsewhere).
const std::vector<std::string> kSamplers = {"uniform", "power"};

TEST(LightSelection, PmfSumsToOne) {
  for (const NamedScene& ns : kScenes) {
    const Scene& scene = ns.get();
    ASSERT_GT(scene.lights.size(), 0u);
    for (const std::string& name : kSamplers) {
      LightSampler sampler = create_light_sampler(parse_light_sampler(name), scene);
      EXPECT_EQ(sampler.name(), name);
      for (const LightSampleContext& ctx : contexts(scene)) {
        double sum = 0;
        for (uint32_t i = 0; i < scene.lights.size(); ++i) {
          float p = sampler.pmf(ctx, i);
          EXPECT_TRUE(p >= 0 && p <= 1) << ns.name << " / " << name << ": pmf " << p << " of light " << i;
          sum += double(p);
        }
        EXPECT_NEAR(sum, 1.0, 1e-5) << ns.name << " / " << name;
        EXPECT_EQ(sampler.pmf(ctx, uint32_t(scene.lights.size())), 0.0f) << ns.name << " / " << name;
      }
    }
  }
}

// N = 10^6 selections per (scene, sampler): each selected light's returned pmf equals pmf(); lights of
// pmf zero are never chosen; for each light of pmf p > 0 the estimate sum over its selections of
// 1 / (p N) is within z * sqrt((1 - p) / (N p)) of 1 (binomial standard deviation; z from Bonferroni
// at 1% over all lights of all six runs); and the counts pass a chi-square test against N * pmf.
TEST(LightSelection, SamplesMatchPmf) {
  constexpr int kSamples = 1000000;
  size_t total_lights = 0;
  for (const NamedScene& ns : kScenes) total_lights += 2 * ns.get().lights.size();
  const double z = test::normal_two_sided_quantile(0.01 / double(total_lights));
  uint64_t seed = 100;
  for (const NamedScene& ns : kScenes) {
    const Scene& scene = ns.get();
    const size_t n = scene.lights.size();
    for (const std::string& name : kSamplers) {
      LightSampler sampler = create_light_sampler(parse_light_sampler(name), scene);
      const std::string what = std::string(ns.name) + " / " + name;
      const LightSampleContext ctx = contexts(scene).front();
      std::vector<double> count(n, 0.0), inv(n, 0.0), expected(n);
      for (uint32_t i = 0; i < n; ++i) expected[i] = double(sampler.pmf(ctx, i)) * kSamples;
      std::mt19937_64 rng(seed++);
      int bad = 0;
      for (int k = 0; k < kSamples; ++k) {
        float u = uniform_float(rng);
        auto s = sampler.sample(u, ctx);
        if (!s) {
          if (bad++ < 3) ADD_FAILURE() << what << ": no light for u = " << u;
          continue;
        }
        if (s->light >= n) {
          if (bad++ < 3) ADD_FAILURE() << what << ": light index " << s->light << " out of range for u = " << u;
          continue;
        }
        const float p = sampler.pmf(ctx, s->light);
        if ((!(s->pmf > 0) || std::abs(s->pmf - p) > 1e-6f * p) && bad++ < 3)
          ADD_FAILURE() << what << ": light " << s->light << " returned with pmf " << s->pmf << " but pmf() = " << p;
        count[s->light] += 1;
        if (s->pmf > 0) inv[s->light] += 1.0 / (double(s->pmf) * kSamples);
      }
      EXPECT_EQ(bad, 0) << what;
      for (uint32_t i = 0; i < n; ++i) {
        const double p = double(sampler.pmf(ctx, i));
        if (p == 0) {
          EXPECT_EQ(count[i], 0.0) << what << ": light " << i << " has pmf 0 but was chosen";
          continue;
        }
        EXPECT_NEAR(inv[i], 1.0, z * std::sqrt((1 - p) / (kSamples * p)))
            << what << ": light " << i << " (pmf " << p << ", chosen " << count[i] << " times)";
      }
      auto r = test::chi2_test(count, expected, 1, int(n), kChi2Alpha);
      EXPECT_TRUE(r.passed) << what << ":\n" << r.message;
    }
  }
}

// The context-free twins (light-path starts): for these strategies they are sample / pmf without a
// context. With M evenly spaced u, each light is returned M * pmf_emitter times up to n + 1 (one per
// alias-table bin), and always with pmf_emitter.
TEST(LightSelection, EmitterTwinsMatch) {
  constexpr int kM = 1 << 20;
  for (const NamedScene& ns : kScenes) {
    const Scene& scene = ns.get();
    const size_t n = scene.lights.size();
    for (const std::string& name : kSamplers) {
      LightSampler sampler = create_light_sampler(parse_light_sampler(name), scene);
      const std::string what = std::string(ns.name) + " / " + name;
      for (uint32_t i = 0; i < n; ++i)
        for (const LightSampleContext& ctx : contexts(scene))
          EXPECT_EQ(sampler.pmf_emitter(i), sampler.pmf(ctx, i)) << what << ": light " << i;
      std::vector<double> count(n, 0.0);
      for (int k = 0; k < kM; ++k) {
        float u = (float(k) + 0.5f) / float(kM);
        auto s = sampler.sample_emitter(u);
        ASSERT_TRUE(s.has_value()) << what << ": u = " << u;
        ASSERT_LT(s->light, n) << what;
        ASSERT_GT(s->pmf, 0.0f) << what;
        ASSERT_EQ(s->pmf, sampler.pmf_emitter(s->light)) << what << ": light " << s->light;
        count[s->light] += 1;
      }
      for (uint32_t i = 0; i < n; ++i)
        EXPECT_NEAR(count[i], double(sampler.pmf_emitter(i)) * kM, double(n + 1)) << what << ": light " << i;
    }
  }
}

TEST(LightSelection, ZeroPowerLightsAreNeverChosenByThePowerSampler) {
  const Scene& scene = zero_power_scene();
  ASSERT_EQ(scene.lights.size(), 5u);  // 4 punctual lights + the quad
  LightSampler power = create_light_sampler(LightSamplerKind::Power, scene);
  const LightSampleContext ctx{{0, 1, 0}, {0, 1, 0}};
  EXPECT_EQ(power.pmf(ctx, 0), 0.0f);
  EXPECT_EQ(power.pmf(ctx, 2), 0.0f);
  for (uint32_t i : {1u, 3u, 4u}) EXPECT_GT(power.pmf(ctx, i), 0.0f) << "light " << i;
  // Evenly spaced u over [0, 1), including both ends.
  constexpr int kM = 1 << 20;
  for (int k = 0; k < kM; ++k) {
    float u = k == kM - 1 ? kOneMinusEpsilon : float(k) / float(kM);
    auto s = power.sample(u, ctx);
    ASSERT_TRUE(s.has_value()) << "u = " << u;
    ASSERT_TRUE(s->light != 0 && s->light != 2) << "zero-power light " << s->light << " chosen for u = " << u;
  }
}

TEST(LightSelection, PowerPmfIsProportionalToLightPower) {
  for (const NamedScene& ns : kScenes) {
    const Scene& scene = ns.get();
    LightSampler power = create_light_sampler(LightSamplerKind::Power, scene);
    double total = 0;
    for (const Light& l : scene.lights) total += double(light_power(scene, l));
    ASSERT_GT(total, 0);
    const LightSampleContext ctx{{0, 0, 0}, {0, 0, 0}};
    for (uint32_t i = 0; i < scene.lights.size(); ++i) {
      double expected = double(light_power(scene, scene.lights[i])) / total;
      EXPECT_NEAR(double(power.pmf(ctx, i)), expected, 1e-6 * expected + 1e-9) << ns.name << ": light " << i;
    }
  }
  // The furnace's 24 lights are equal.
  LightSampler power = create_light_sampler(LightSamplerKind::Power, furnace_scene());
  for (uint32_t i = 0; i < 24; ++i) EXPECT_NEAR(power.pmf({{0, 0, 0}, {0, 0, 0}}, i), 1.0f / 24, 1e-6f);
}

TEST(LightSelection, UniformPmfIsOneOverN) {
  for (const NamedScene& ns : kScenes) {
    const Scene& scene = ns.get();
    LightSampler uniform = create_light_sampler(LightSamplerKind::Uniform, scene);
    for (uint32_t i = 0; i < scene.lights.size(); ++i)
      EXPECT_FLOAT_EQ(uniform.pmf({{0, 0, 0}, {0, 0, 0}}, i), 1.0f / float(scene.lights.size())) << ns.name;
  }
  UniformLightSampler none(0);
  EXPECT_FALSE(none.sample(0.5f, {{0, 0, 0}, {0, 0, 0}}).has_value());
  EXPECT_EQ(none.pmf({{0, 0, 0}, {0, 0, 0}}, 0), 0.0f);
}

TEST(LightSelection, UnknownNameIsAUserError) {
  EXPECT_THROW(parse_light_sampler("bogus"), UserError);
  EXPECT_THROW(parse_light_sampler(""), UserError);
  EXPECT_THROW(parse_light_sampler("Power"), UserError);
  try {
    parse_light_sampler("bogus");
  } catch (const UserError& e) {
    std::string what = e.what();
    EXPECT_NE(what.find("bogus"), std::string::npos) << what;
    for (const std::string& name : light_sampler_names()) EXPECT_NE(what.find(name), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "not one line: " << what;
  }
  const std::vector<std::string> names = light_sampler_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "uniform"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "power"), names.end());
}

// ---------------------------------------------------------------------------------------------------
// Area lights

struct Tri {
  Dir p0, p1, p2;
};

Dir to_dir(const Vec3f& v) { return {double(v.x), double(v.y), double(v.z)}; }
Vec3f to_vec(const Dir& d) { return {float(d.x), float(d.y), float(d.z)}; }
Dir sub(const Dir& a, const Dir& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Dir dcross(const Dir& a, const Dir& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double dlength(const Dir& a) { return std::sqrt(test::ddot(a, a)); }

std::vector<Tri> light_triangles(const Scene& scene, const AreaLight& a) {
  std::vector<Tri> t;
  const Mesh& m = scene.meshes[a.mesh];
  for (uint32_t k = 0; k < a.count; ++k) {
    uint32_t tri = scene.area_triangles[a.first + k];
    t.push_back({to_dir(triangle_vertex(m, tri, 0)), to_dir(triangle_vertex(m, tri, 1)), to_dir(triangle_vertex(m, tri, 2))});
  }
  return t;
}

Dir centroid(const std::vector<Tri>& tris) {
  Dir c{0, 0, 0};
  for (const Tri& t : tris) {
    c.x += (t.p0.x + t.p1.x + t.p2.x) / (3.0 * double(tris.size()));
    c.y += (t.p0.y + t.p1.y + t.p2.y) / (3.0 * double(tris.size()));
    c.z += (t.p0.z + t.p1.z + t.p2.z) / (3.0 * double(tris.size()));
  }
  return c;
}

Dir front_normal(const Tri& t) { return test::dnormalize(dcross(sub(t.p1, t.p0), sub(t.p2, t.p0))); }

// Solid angle of a triangle seen from p (Van Oosterom and Strackee 1983).
double solid_angle(const Tri& t, const Dir& p) {
  Dir a = sub(t.p0, p), b = sub(t.p1, p), c = sub(t.p2, p);
  double la = dlength(a), lb = dlength(b), lc = dlength(c);
  double num = std::abs(test::ddot(a, dcross(b, c)));
  double den = la * lb * lc + test::ddot(a, b) * lc + test::ddot(a, c) * lb + test::ddot(b, c) * la;
  return 2 * std::atan2(num, den);
}

// Ray-triangle intersection (Moller and Trumbore 1997); distance along unit w, or -1.
double intersect(const Tri& t, const Dir& o, const Dir& w) {
  Dir e1 = sub(t.p1, t.p0), e2 = sub(t.p2, t.p0), pv = dcross(w, e2);
  double det = test::ddot(e1, pv);
  if (std::abs(det) < 1e-14) return -1;
  Dir tv = sub(o, t.p0);
  double u = test::ddot(tv, pv) / det;
  if (u < 0 || u > 1) return -1;
  Dir qv = dcross(tv, e1);
  double v = test::ddot(w, qv) / det;
  if (v < 0 || u + v > 1) return -1;
  double d = test::ddot(e2, qv) / det;
  return d > 0 ? d : -1;
}

struct AreaCase {
  const Scene* scene;
  uint32_t light;
  Vec3f p;  // a shading point in front of the whole light
  std::string label;
};

// Points in front of every area light: for each furnace quad the box centre and an off-centre point
// close to it; for each ceiling panel of the default scene, points below it (straight and oblique).
std::vector<AreaCase> area_cases() {
  std::vector<AreaCase> c;
  for (const Scene* scene : {&furnace_scene(), &default_scene()})
    for (uint32_t i = 0; i < scene->lights.size(); ++i) {
      const auto* a = std::get_if<AreaLight>(&scene->lights[i]);
      if (!a) continue;
      auto tris = light_triangles(*scene, *a);
      Dir ce = centroid(tris), n = front_normal(tris[0]);
      std::string base = (scene == &furnace_scene() ? "furnace light " : "default light ") + std::to_string(i);
      if (scene == &furnace_scene()) {
        c.push_back({scene, i, {0, 0, 0}, base + " from the centre"});
        c.push_back({scene, i, to_vec({ce.x + 0.15 * n.x + 0.1, ce.y + 0.15 * n.y - 0.05, ce.z + 0.15 * n.z + 0.07}),
                     base + " from 0.15 in front"});
      } else {
        c.push_back({scene, i, to_vec({ce.x + 1.5 * n.x, ce.y + 1.5 * n.y, ce.z + 1.5 * n.z}), base + " from 1.5 below"});
        c.push_back({scene, i, to_vec({ce.x + 0.4 * n.x + 1.1, ce.y + 0.4 * n.y, ce.z + 0.4 * n.z - 0.6}),
                     base + " from 0.4 below, oblique"});
      }
    }
  return c;
}

TEST(AreaLights, EveryAreaLightIsCovered) {
  auto cases = area_cases();
  LightCounts f = count_lights(furnace_scene()), d = count_lights(default_scene());
  EXPECT_EQ(f.area, 24u);
  EXPECT_GT(d.area, 0u);
  EXPECT_GT(d.point, 0u);
  EXPECT_GT(d.spot, 0u);
  EXPECT_EQ(cases.size(), 2 * (f.area + d.area));
  for (const AreaCase& ac : cases) {
    const auto& a = std::get<AreaLight>(ac.scene->lights[ac.light]);
    for (const Tri& t : light_triangles(*ac.scene, a))
      ASSERT_GT(test::ddot(front_normal(t), sub(to_dir(ac.p), t.p0)), 1e-3) << ac.label << ": not in front";
  }
}

// Every sample: wi points at p_light, n_light is the front normal of the light's plane, p_light lies
// on the light, L is its radiance, and pdf equals pdf_li at the returned point and dist^2 / (cos A).
TEST(AreaLights, SampleLiAgreesWithPdfLi) {
  std::mt19937_64 rng(200);
  for (const AreaCase& ac : area_cases()) {
    const Scene& scene = *ac.scene;
    const auto& a = std::get<AreaLight>(scene.lights[ac.light]);
    auto tris = light_triangles(scene, a);
    const LightSampleContext ctx{ac.p, {0, 0, 0}};
    int bad = 0;
    for (int k = 0; k < 2000; ++k) {
      Vec2f u{uniform_float(rng), uniform_float(rng)};
      auto s = sample_li(scene, ac.light, ctx, u);
      if (!s) {
        if (bad++ < 3) ADD_FAILURE() << ac.label << ": no sample for u = (" << u.x << ", " << u.y << ")";
        continue;
      }
      Dir pl = to_dir(s->p_light), d = sub(pl, to_dir(ac.p));
      double dist = dlength(d);
      Dir wi = {d.x / dist, d.y / dist, d.z / dist};
      double min_plane = 1e30;
      bool inside = false;
      for (const Tri& t : tris) {
        min_plane = std::min(min_plane, std::abs(test::ddot(front_normal(t), sub(pl, t.p0))));
        inside = inside || intersect(t, to_dir(ac.p), wi) > 0;
      }
      double cos_light = -test::ddot(to_dir(s->n_light), wi);
      double pdf_area = dist * dist / (cos_light * double(a.area));
      float pdf_li_value = pdf_li(scene, ac.light, ctx, s->p_light, s->n_light);
      std::string problem;
      if (s->delta) problem = "area light sample marked delta";
      else if (dlength(sub(to_dir(s->wi), wi)) > 1e-5) problem = "wi does not point at p_light";
      else if (std::abs(dlength(to_dir(s->n_light)) - 1) > 1e-5) problem = "n_light not unit";
      else if (std::abs(test::ddot(to_dir(s->n_light), front_normal(tris[0])) - 1) > 1e-5) problem = "n_light is not the front normal";
      else if (min_plane > 1e-5 || !inside) problem = "p_light is not on the light";
      else if (!(s->L == a.radiance)) problem = "L is not the light's radiance";
      else if (std::abs(double(s->pdf) - pdf_area) > 1e-4 * pdf_area) problem = "pdf != dist^2 / (cos A) = " + std::to_string(pdf_area);
      else if (std::abs(s->pdf - pdf_li_value) > 1e-4f * s->pdf) problem = "pdf != pdf_li = " + std::to_string(pdf_li_value);
      else if (!(area_emission(scene, ac.light, s->n_light, -s->wi) == a.radiance)) problem = "area_emission towards ctx is not L";
      if (!problem.empty() && bad++ < 3)
        ADD_FAILURE() << ac.label << ": " << problem << "; pdf " << s->pdf << ", p_light (" << s->p_light.x << ", "
                      << s->p_light.y << ", " << s->p_light.z << ")";
    }
    EXPECT_EQ(bad, 0) << ac.label;
  }
}

// E[1 / pdf] over sample_li's samples is the solid angle the light subtends (here computed exactly by
// Van Oosterom-Strackee on its triangles). N = 20000 per case; tolerance z * sample standard error with
// z from Bonferroni at 1% over the cases, plus 1e-5 relative for float rounding.
TEST(AreaLights, MeanInversePdfIsTheSolidAngle) {
  constexpr int kSamples = 20000;
  auto cases = area_cases();
  const double z = test::normal_two_sided_quantile(0.01 / double(cases.size()));
  uint64_t seed = 300;
  for (const AreaCase& ac : cases) {
    const auto& a = std::get<AreaLight>(ac.scene->lights[ac.light]);
    double omega = 0;
    for (const Tri& t : light_triangles(*ac.scene, a)) omega += solid_angle(t, to_dir(ac.p));
    std::mt19937_64 rng(seed++);
    double sum = 0, sum2 = 0;
    for (int k = 0; k < kSamples; ++k) {
      auto s = sample_li(*ac.scene, ac.light, {ac.p, {0, 0, 0}}, {uniform_float(rng), uniform_float(rng)});
      double v = s ? 1.0 / double(s->pdf) : 0.0;
      sum += v;
      sum2 += v * v;
    }
    double mean = sum / kSamples, se = std::sqrt(std::max(0.0, sum2 / kSamples - mean * mean) / (kSamples - 1));
    EXPECT_NEAR(mean, omega, z * se + 1e-5 * omega) << ac.label << ": mean 1/pdf " << mean << " +- " << se;
  }
}

// The analytic solid angles used above: the furnace's 24 quads seen from its centre close the sphere.
TEST(AreaLights, FurnaceSolidAnglesSumToTheSphere) {
  double total = 0;
  const Scene& scene = furnace_scene();
  for (const Light& l : scene.lights)
    for (const Tri& t : light_triangles(scene, std::get<AreaLight>(l))) total += solid_angle(t, {0.01, -0.02, 0.03});
  EXPECT_NEAR(total, 4 * test::kPiD, 1e-9);
}

// The direction density of sample_li: pdf_li where the ray towards w hits the light, else zero.
double direction_pdf(const Scene& scene, uint32_t light, const std::vector<Tri>& tris, const Vec3f& p, const Dir& w) {
  for (const Tri& t : tris) {
    double d = intersect(t, to_dir(p), w);
    if (d > 0) {
      Dir hit{double(p.x) + d * w.x, double(p.y) + d * w.y, double(p.z) + d * w.z};
      return double(pdf_li(scene, light, {p, {0, 0, 0}}, to_vec(hit), to_vec(front_normal(t))));
    }
  }
  return 0;
}

// Chi-square of sample_li's directions against that density, on a grid centred on the light.
TEST(AreaLights, SampledDirectionsChi2) {
  constexpr int kRows = 32, kCols = 64, kSamples = 500000;
  std::vector<AreaCase> cases;
  const Scene& f = furnace_scene();
  const Scene& d = default_scene();
  uint32_t first_panel = 0;
  while (!std::holds_alternative<AreaLight>(d.lights[first_panel])) ++first_panel;
  cases.push_back({&f, 0, {0.3f, -0.2f, 0.1f}, "furnace light 0 from (0.3, -0.2, 0.1)"});
  cases.push_back({&f, 13, {0.7f, 0.8f, -0.9f}, "furnace light 13 from near a corner"});
  auto all = area_cases();
  for (const AreaCase& ac : all)
    if (ac.scene == &d && ac.light == first_panel) cases.push_back(ac);
  ASSERT_EQ(cases.size(), 4u);
  uint64_t seed = 400;
  for (const AreaCase& ac : cases) {
    const Scene& scene = *ac.scene;
    auto tris = light_triangles(scene, std::get<AreaLight>(scene.lights[ac.light]));
    ASSERT_GT(test::ddot(front_normal(tris[0]), sub(to_dir(ac.p), tris[0].p0)), 0) << ac.label;
    // Centre the grid on the light; the light's farthest corner lands at x = 2/3.
    Dir axis = test::dnormalize(sub(centroid(tris), to_dir(ac.p)));
    double max_angle = 0;
    for (const Tri& t : tris)
      for (const Dir& v : {t.p0, t.p1, t.p2})
        max_angle = std::max(max_angle, std::acos(std::clamp(test::ddot(axis, test::dnormalize(sub(v, to_dir(ac.p)))), -1.0, 1.0)));
    SphereGrid grid(SphereGrid::kZoom, axis, std::tan(0.5 * max_angle) / 2);

    std::vector<double> observed(kRows * kCols, 0.0);
    std::mt19937_64 rng(seed++);
    int failed = 0;
    for (int k = 0; k < kSamples; ++k) {
      auto s = sample_li(scene, ac.light, {ac.p, {0, 0, 0}}, {uniform_float(rng), uniform_float(rng)});
      if (!s) {
        ++failed;
        continue;
      }
      observed[grid.cell(to_dir(s->wi), kRows, kCols)] += 1;
    }
    EXPECT_EQ(failed, 0) << ac.label;
    std::vector<Dir> corners;
    for (const Tri& t : tris)
      for (const Dir& v : {t.p0, t.p1, t.p2}) corners.push_back(sub(v, to_dir(ac.p)));
    auto expected = grid.expected_counts(
        [&](const Dir& w) { return direction_pdf(scene, ac.light, tris, ac.p, w); }, kRows, kCols, kSamples, corners);
    EXPECT_NEAR(test::table_sum(expected), kSamples, 1e-3 * kSamples) << ac.label << ": density does not integrate to 1";
    auto r = test::chi2_test(observed, expected, kRows, kCols, kChi2Alpha, double(failed),
                             std::max(0.0, kSamples - test::table_sum(expected)));
    EXPECT_TRUE(r.passed) << ac.label << ":\n" << r.message;
  }
}

// One-sided emitters: from behind the light's plane sample_li returns nothing, pdf_li is zero and
// area_emission towards the point is zero.
TEST(AreaLights, NothingFromBehind) {
  std::mt19937_64 rng(500);
  for (const Scene* scene : {&furnace_scene(), &default_scene()})
    for (uint32_t i = 0; i < scene->lights.size(); ++i) {
      const auto* a = std::get_if<AreaLight>(&scene->lights[i]);
      if (!a) continue;
      auto tris = light_triangles(*scene, *a);
      Dir ce = centroid(tris), n = front_normal(tris[0]);
      // Behind: 5 mm behind the centre (between a ceiling panel and the slab), and 1 m behind, off-axis.
      for (double back : {0.005, 1.0}) {
        Vec3f p = to_vec({ce.x - back * n.x + 0.3 * back, ce.y - back * n.y, ce.z - back * n.z - 0.2 * back});
        const LightSampleContext ctx{p, {0, 0, 0}};
        ASSERT_LT(test::ddot(n, sub(to_dir(p), tris[0].p0)), 0);
        for (int k = 0; k < 200; ++k) {
          Vec2f u{uniform_float(rng), uniform_float(rng)};
          auto s = sample_li(*scene, i, ctx, u);
          ASSERT_FALSE(s.has_value()) << "light " << i << " sampled from behind, pdf " << s->pdf;
        }
        for (const Tri& t : tris) {
          Vec3f on = to_vec({(t.p0.x + t.p1.x + t.p2.x) / 3, (t.p0.y + t.p1.y + t.p2.y) / 3, (t.p0.z + t.p1.z + t.p2.z) / 3});
          EXPECT_EQ(pdf_li(*scene, i, ctx, on, to_vec(n)), 0.0f) << "light " << i;
          EXPECT_EQ(max_component(area_emission(*scene, i, to_vec(n), normalize(p - on))), 0.0f) << "light " << i;
        }
      }
    }
}

// ---------------------------------------------------------------------------------------------------
// Point and spot lights

TEST(PointLights, RadianceIsIntensityOverDistanceSquared) {
  const Scene& scene = default_scene();
  int tested = 0;
  for (uint32_t i = 0; i < scene.lights.size(); ++i) {
    const auto* pl = std::get_if<PointLight>(&scene.lights[i]);
    if (!pl) continue;
    ++tested;
    for (Vec3f offset : {Vec3f(0, -1, 0), Vec3f(0.3f, -2.2f, 0.7f), Vec3f(-4, 0.1f, 1), Vec3f(0, 0.25f, 0)}) {
      Vec3f p = pl->position + offset;
      auto s = sample_li(scene, i, {p, {0, 1, 0}}, {0.3f, 0.6f});
      ASSERT_TRUE(s.has_value());
      const float d2 = length_squared(offset);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(s->L[c], pl->intensity[c] / d2, 1e-5f * pl->intensity[c] / d2);
      EXPECT_LT(length(s->wi - normalize(-offset)), 1e-6f);
      EXPECT_TRUE(s->delta);
      EXPECT_EQ(s->pdf, 1.0f);
      EXPECT_EQ(s->p_light, pl->position);
      // The same whatever u is.
      auto s2 = sample_li(scene, i, {p, {0, 1, 0}}, {0.9f, 0.1f});
      ASSERT_TRUE(s2.has_value());
      EXPECT_EQ(s2->L, s->L);
      EXPECT_EQ(pdf_li(scene, i, {p, {0, 1, 0}}, pl->position, Vec3f(0, 1, 0)), 0.0f);
    }
    EXPECT_FALSE(sample_li(scene, i, {pl->position, {0, 1, 0}}, {0.5f, 0.5f}).has_value()) << "zero distance";
    EXPECT_NEAR(light_power(scene, scene.lights[i]), 4 * kPi * luminance(pl->intensity), 1e-5f);
  }
  EXPECT_GT(tested, 0);
}

// Spot: full intensity inside the inner cone, zero outside the outer cone, smooth-step in cos(theta)
// in between (scene.h), at several distances and azimuths; never increasing with the angle.
TEST(SpotLights, FullInsideZeroOutsideSmoothStepBetween) {
  const Scene& scene = default_scene();
  int tested = 0;
  for (uint32_t i = 0; i < scene.lights.size(); ++i) {
    const auto* sl = std::get_if<SpotLight>(&scene.lights[i]);
    if (!sl) continue;
    ++tested;
    SphereGrid frame(SphereGrid::kCosine, to_dir(sl->direction));
    const double inner = std::acos(double(sl->cos_inner)), outer = std::acos(double(sl->cos_outer));
    ASSERT_LT(inner, outer);
    for (double dist : {0.5, 2.0})
      for (double phi : {0.0, 1.3, 4.0}) {
        double last = 1e30;
        for (double theta = 0; theta <= outer + 0.3; theta += 0.002) {
          Dir w = frame.dir((1 - std::cos(theta)) / 2, phi / (2 * test::kPiD));
          Vec3f p = sl->position + to_vec({dist * w.x, dist * w.y, dist * w.z});
          auto s = sample_li(scene, i, {p, {0, 0, 0}}, {0.5f, 0.5f});
          const double c = test::ddot(w, to_dir(sl->direction));
          const double d2 = double(length_squared(p - sl->position));
          const std::string at = "spot " + std::to_string(i) + " at theta " + std::to_string(theta) + " rad, distance " +
                                 std::to_string(dist);
          const double margin = 1e-4;  // float cos(theta) near the cone boundaries
          if (theta > outer + margin) {
            EXPECT_FALSE(s.has_value()) << at << ": light outside the outer cone";
            continue;
          }
          if (theta < outer - margin) {
            ASSERT_TRUE(s.has_value()) << at;
          }
          double falloff;
          if (theta < inner - margin) {
            falloff = 1;
          } else if (theta > inner + margin) {
            double t = (c - double(sl->cos_outer)) / (double(sl->cos_inner) - double(sl->cos_outer));
            t = std::clamp(t, 0.0, 1.0);
            falloff = t * t * (3 - 2 * t);
          } else {
            continue;
          }
          const double got = s ? double(s->L.y) * d2 / double(sl->intensity.y) : 0.0;
          EXPECT_NEAR(got, falloff, 2e-3 * falloff + 1e-5) << at;
          EXPECT_LE(got, last + 1e-4) << at << ": falloff increases with the angle";
          last = got;
          if (s) {
            EXPECT_TRUE(s->delta);
            EXPECT_EQ(s->pdf, 1.0f);
            EXPECT_LT(length(s->wi - normalize(sl->position - p)), 1e-5f);
          }
        }
      }
  }
  EXPECT_GT(tested, 0);
}

// The power sampler's weights are the lights' emitted power: for a spot light, the integral of the
// intensity over directions (quadrature in cos theta about its axis); for an area light, pi A L.
TEST(LightPower, MatchesTheEmission) {
  const Scene& scene = default_scene();
  for (uint32_t i = 0; i < scene.lights.size(); ++i) {
    const float power = light_power(scene, scene.lights[i]);
    if (const auto* sl = std::get_if<SpotLight>(&scene.lights[i])) {
      // Integral over the sphere of luminance(L * d^2) from sample_li at distance 1.
      SphereGrid frame(SphereGrid::kCosine, to_dir(sl->direction));
      auto e = frame.expected_counts(
          [&](const Dir& w) {
            auto s = sample_li(scene, i, {sl->position + to_vec(w), {0, 0, 0}}, {0.5f, 0.5f});
            return s ? double(luminance(s->L)) * double(length_squared(sl->position + to_vec(w) - sl->position)) : 0.0;
          },
          256, 4, 1.0);
      EXPECT_NEAR(test::table_sum(e), double(power), 2e-3 * double(power)) << "spot " << i;
    } else if (const auto* a = std::get_if<AreaLight>(&scene.lights[i])) {
      double area = 0;
      for (const Tri& t : light_triangles(scene, *a)) area += 0.5 * dlength(dcross(sub(t.p1, t.p0), sub(t.p2, t.p0)));
      EXPECT_NEAR(double(a->area), area, 1e-5 * area) << "light " << i;
      EXPECT_NEAR(double(power), test::kPiD * area * double(luminance(a->radiance)), 1e-5 * double(power)) << "light " << i;
    }
  }
}

}  // namespace
}  // namespace candela
