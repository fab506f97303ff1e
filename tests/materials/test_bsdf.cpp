// Statistical tests of materials/bsdf.h: BSDF::sample against BSDF::pdf (chi-square over the sphere),
// the f / pdf / sample twins agreeing sample by sample, energy conservation, reciprocity,
// two-sidedness, the mirror, and the GGX distribution's normalisation and visible-normal sampling.
//
// False-positive rate: all random inputs come from fixed seeds, so results are reproducible. Over the
// choice of seed, the chi-square tests of this file share a family-wise false-positive rate of 1%
// (Sidak over kChi2Tests tests), and the Monte Carlo energy checks another 1% (Bonferroni over their
// checks, tolerance z * standard error). All other checks are exact up to float rounding.
#include "materials/bsdf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/sampling.h"
#include "support/chi2.h"

namespace candela {
namespace {

using test::Dir;
using test::SphereGrid;
using test::uniform_float;

// Chi-square tests in this file: diffuse 4 angles x 2 normals (8), glossy 4 roughnesses x 4 angles x 2
// normals (32), wo below the surface (4), visible normals 4 alphas x 3 angles (12).
constexpr int kChi2Tests = 56;
const double kChi2Alpha = test::sidak_alpha(0.01, kChi2Tests);

constexpr float kDeg = kPi / 180.0f;

Vec3f to_vec(const Dir& d) { return {float(d.x), float(d.y), float(d.z)}; }
Dir to_dir(const Vec3f& v) { return {double(v.x), double(v.y), double(v.z)}; }

const Vec3f kUp{0, 0, 1};
const Vec3f kTilted = normalize(Vec3f(0.35f, -0.5f, 0.8f));

// Direction at polar angle theta (degrees) from n and azimuth phi (radians) in a fixed frame around n.
Vec3f around(const Vec3f& n, float theta_deg, float phi) {
  SphereGrid g(SphereGrid::kCosine, to_dir(n));
  double th = double(theta_deg * kDeg), ph = double(phi);
  Dir d{std::sin(th) * std::cos(ph) * g.s.x + std::sin(th) * std::sin(ph) * g.t.x + std::cos(th) * g.axis.x,
        std::sin(th) * std::cos(ph) * g.s.y + std::sin(th) * std::sin(ph) * g.t.y + std::cos(th) * g.axis.y,
        std::sin(th) * std::cos(ph) * g.s.z + std::sin(th) * std::sin(ph) * g.t.z + std::cos(th) * g.axis.z};
  return normalize(to_vec(d));
}

// Mirror image of v through the plane with normal n.
Vec3f through_plane(const Vec3f& v, const Vec3f& n) { return v - 2 * dot(v, n) * n; }

float alpha_of(float roughness) { return std::max(roughness * roughness, 1e-4f); }

std::string describe(MaterialType type, float roughness, float theta_deg, const Vec3f& n, bool below) {
  std::string s = type == MaterialType::Diffuse ? "diffuse" : (type == MaterialType::Glossy ? "glossy" : "mirror");
  if (type == MaterialType::Glossy) s += " roughness " + std::to_string(roughness);
  s += ", wo at " + std::to_string(theta_deg) + " deg" + (below ? " below" : "") + ", normal (" +
       std::to_string(n.x) + ", " + std::to_string(n.y) + ", " + std::to_string(n.z) + ")";
  return s;
}

// The grid that resolves the BSDF's lobe: for Diffuse, (cos theta, phi) cells about the normal (the
// horizon on a cell boundary); for Glossy, cells that crowd around the mirror direction on the scale of
// the lobe (the reflected lobe is about 2 alpha wide), the horizon handled by adaptive integration.
SphereGrid grid_for(const BSDF& bsdf, float roughness, const Vec3f& wo, const Vec3f& n) {
  if (bsdf.type() == MaterialType::Diffuse) return SphereGrid(SphereGrid::kCosine, to_dir(dot(wo, n) >= 0 ? n : -n));
  return SphereGrid(SphereGrid::kZoom, to_dir(reflect(wo, n)), std::min(2.0 * double(alpha_of(roughness)), 1.0));
}

// Draws `samples` BSDF samples for wo; checks each one against f() and pdf(); histograms wi and returns
// the chi-square test against the integrated pdf (with the failed samples as one more cell).
test::Chi2Result bsdf_chi2(MaterialType type, float roughness, float theta_deg, const Vec3f& n, bool below,
                           uint64_t seed, int samples = 500000) {
  constexpr int kRows = 48, kCols = 64;
  const std::string what = describe(type, roughness, theta_deg, n, below);
  BSDF bsdf(type, Vec3f(1.0f), roughness, n);
  Vec3f wo = around(n, theta_deg, 0.4f);
  if (below) wo = through_plane(wo, n);
  const SphereGrid grid = grid_for(bsdf, roughness, wo, n);

  std::vector<double> observed(kRows * kCols, 0.0);
  std::mt19937_64 rng(seed);
  int failed = 0, bad = 0;
  for (int k = 0; k < samples; ++k) {
    Vec2f u{uniform_float(rng), uniform_float(rng)};
    auto s = bsdf.sample(wo, u);
    if (!s) {
      ++failed;
      continue;
    }
    // The sample agrees with its twins: never below the surface, never where pdf() is zero.
    const float pdf = bsdf.pdf(wo, s->wi);
    const Vec3f f = bsdf.f(wo, s->wi);
    std::string problem;
    if (std::abs(length(s->wi) - 1) > 1e-4f) problem = "wi is not unit";
    else if (!(dot(s->wi, n) * dot(wo, n) > 0)) problem = "wi is on the other side of the surface";
    else if (!(pdf > 0)) problem = "sample where pdf() is zero";
    else if (!(s->pdf > 0) || !std::isfinite(s->pdf)) problem = "returned pdf not positive and finite";
    else if (std::abs(s->pdf - pdf) > 1e-4f * pdf) problem = "returned pdf != pdf(wo, wi) = " + std::to_string(pdf);
    else if (!is_finite(s->f) || max_component(vabs(s->f - f)) > 1e-4f * max_component(f))
      problem = "returned f != f(wo, wi) = " + std::to_string(f.x);
    else if (s->specular) problem = "non-delta BSDF returned a specular sample";
    if (!problem.empty() && bad++ < 3)
      ADD_FAILURE() << what << ": " << problem << "; u = (" << u.x << ", " << u.y << "), wi = (" << s->wi.x << ", "
                    << s->wi.y << ", " << s->wi.z << "), returned pdf " << s->pdf;
    observed[grid.cell(to_dir(s->wi), kRows, kCols)] += 1;
  }
  EXPECT_EQ(bad, 0) << what << ": samples inconsistent with f() / pdf()";

  auto expected = grid.expected_counts([&](const Dir& d) { return double(bsdf.pdf(wo, to_vec(d))); }, kRows, kCols,
                                       double(samples));
  const double mass = test::table_sum(expected);
  // A density cannot integrate to more than 1 (the chi-square test misses a small uniform excess).
  EXPECT_LE(mass, samples * (1 + 1e-4)) << what << ": pdf integrates to " << mass / samples;
  auto r = test::chi2_test(observed, expected, kRows, kCols, kChi2Alpha, double(failed),
                           std::max(0.0, double(samples) - mass));
  if (!r.passed)
    r.message = what + ": pdf integrates to " + std::to_string(mass / samples) + ", " +
                std::to_string(double(samples - failed) / samples) + " of the samples succeeded\n" + r.message;
  return r;
}

const float kAngles[] = {0.0f, 30.0f, 60.0f, 80.0f};
const float kRoughness[] = {0.1f, 0.3f, 0.7f, 1.0f};

TEST(BSDFSampling, DiffuseChi2) {
  uint64_t seed = 1000;
  for (const Vec3f& n : {kUp, kTilted})
    for (float theta : kAngles) {
      auto r = bsdf_chi2(MaterialType::Diffuse, 0.5f, theta, n, false, seed++);
      EXPECT_TRUE(r.passed) << r.message;
    }
}

// One test per roughness (0.1, 0.3, 0.7, 1.0): 4 incidence angles x 2 normals each.
class GlossyChi2 : public ::testing::TestWithParam<float> {};

TEST_P(GlossyChi2, SampleMatchesPdf) {
  const float roughness = GetParam();
  uint64_t seed = 2000 + uint64_t(roughness * 100) * 10;
  for (const Vec3f& n : {kUp, kTilted})
    for (float theta : kAngles) {
      auto r = bsdf_chi2(MaterialType::Glossy, roughness, theta, n, false, seed++);
      EXPECT_TRUE(r.passed) << r.message;
    }
}

std::string roughness_name(const ::testing::TestParamInfo<float>& p) {
  return "Roughness" + std::to_string(int(std::lround(p.param * 100)));
}

INSTANTIATE_TEST_SUITE_P(BSDFSampling, GlossyChi2, ::testing::ValuesIn(kRoughness), roughness_name);

// Two-sided: wo on the back of the surface is sampled as well as on the front.
TEST(BSDFSampling, BelowTheNormalChi2) {
  struct C {
    MaterialType type;
    float roughness, theta;
  };
  const C configs[] = {{MaterialType::Diffuse, 0.5f, 60.0f},
                       {MaterialType::Glossy, 0.1f, 30.0f},
                       {MaterialType::Glossy, 0.3f, 60.0f},
                       {MaterialType::Glossy, 1.0f, 80.0f}};
  uint64_t seed = 3000;
  for (const C& c : configs) {
    auto r = bsdf_chi2(c.type, c.roughness, c.theta, kTilted, true, seed++);
    EXPECT_TRUE(r.passed) << r.message;
  }
}

// ---------------------------------------------------------------------------------------------------
// Energy

struct Estimate {
  double mean = 0, standard_error = 0;
};

// Mean of f * |cos| / pdf over BSDF samples (failures count zero): an unbiased estimate of the albedo
// integral over the sampled region.
Estimate albedo_estimate(const BSDF& bsdf, const Vec3f& wo, const Vec3f& n, int channel, uint64_t seed, int samples) {
  std::mt19937_64 rng(seed);
  double sum = 0, sum2 = 0;
  for (int k = 0; k < samples; ++k) {
    auto s = bsdf.sample(wo, {uniform_float(rng), uniform_float(rng)});
    double w = s ? double(s->f[channel]) * double(absdot(s->wi, n)) / double(s->pdf) : 0.0;
    sum += w;
    sum2 += w * w;
  }
  Estimate e;
  e.mean = sum / samples;
  e.standard_error = std::sqrt(std::max(0.0, sum2 / samples - e.mean * e.mean) / (samples - 1));
  return e;
}

// The albedo integral of f * |cos| over the sphere by quadrature on the lobe's grid.
double albedo_quadrature(const BSDF& bsdf, float roughness, const Vec3f& wo, const Vec3f& n, int channel) {
  const SphereGrid grid = grid_for(bsdf, roughness, wo, n);
  auto e = grid.expected_counts(
      [&](const Dir& d) {
        Vec3f wi = to_vec(d);
        return double(bsdf.f(wo, wi)[channel]) * double(absdot(wi, n));
      },
      48, 64, 1.0);
  return test::table_sum(e);
}

// Diffuse: every sample's weight f * cos / pdf is exactly the colour, so the albedo is the colour.
TEST(BSDFEnergy, DiffuseAlbedoIsTheColour) {
  const Vec3f color(0.8f, 0.5f, 0.25f);
  for (const Vec3f& n : {kUp, kTilted}) {
    BSDF bsdf(MaterialType::Diffuse, color, 0.5f, n);
    for (float theta : kAngles) {
      Vec3f wo = around(n, theta, 1.1f);
      std::mt19937_64 rng(77);
      double sum[3] = {0, 0, 0};
      int count = 0;
      for (int k = 0; k < 20000; ++k) {
        auto s = bsdf.sample(wo, {uniform_float(rng), uniform_float(rng)});
        ASSERT_TRUE(s.has_value()) << "diffuse sample failed at " << theta << " deg";
        Vec3f w = s->f * absdot(s->wi, n) / s->pdf;
        ASSERT_LT(max_component(vabs(w - color)), 1e-4f) << "weight (" << w.x << ", " << w.y << ", " << w.z << ")";
        for (int c = 0; c < 3; ++c) sum[c] += double(w[c]);
        ++count;
      }
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(sum[c] / count, double(color[c]), 1e-5) << "channel " << c;
      EXPECT_NEAR(albedo_quadrature(bsdf, 0.5f, wo, n, 0), double(color.x), 1e-5);
    }
  }
}

// Glossy with colour 1 (Fresnel 1): the single-scattering albedo of GGX with height-correlated Smith
// shadowing is below 1, so the estimate must not exceed 1 + z * standard error, nor the quadrature of
// f * cos exceed 1; and the sampling estimate must equal that quadrature (which fails when sampling
// misses part of f's support, or f and pdf disagree). 32 configurations x 2 statistical checks,
// Bonferroni at 1%: z = 3.8; the quadrature is good to 1e-5 (checked against the exact value below).
TEST(BSDFEnergy, GlossyAlbedoAtMostOneAndUnbiased) {
  constexpr int kSamples = 100000;
  const double z = test::normal_two_sided_quantile(0.01 / 64);
  uint64_t seed = 4000;
  for (float roughness : kRoughness)
    for (const Vec3f& n : {kUp, kTilted}) {
      BSDF bsdf(MaterialType::Glossy, Vec3f(1.0f), roughness, n);
      for (float theta : kAngles) {
        Vec3f wo = around(n, theta, 2.3f);
        Estimate e = albedo_estimate(bsdf, wo, n, 1, seed++, kSamples);
        double q = albedo_quadrature(bsdf, roughness, wo, n, 1);
        const std::string what = describe(MaterialType::Glossy, roughness, theta, n, false);
        EXPECT_LE(e.mean, 1.0 + z * e.standard_error) << what << ": albedo " << e.mean << " +- " << e.standard_error;
        EXPECT_LE(q, 1.0 + 1e-5) << what << ": the integral of f * cos exceeds 1";
        EXPECT_NEAR(e.mean, q, z * e.standard_error + 2e-5)
            << what << ": sampled albedo " << e.mean << " +- " << e.standard_error << ", quadrature " << q;
      }
    }
}

// A known value: at alpha = 1, D = 1 / pi and Lambda(w) = (1 / cos - 1) / 2, so at normal incidence the
// albedo is (1/2) * integral of 2 mu / (1 + mu) d mu = 1 - ln 2.
TEST(BSDFEnergy, GlossyAlbedoKnownValueAtRoughnessOne) {
  BSDF bsdf(MaterialType::Glossy, Vec3f(1.0f), 1.0f, kUp);
  EXPECT_NEAR(albedo_quadrature(bsdf, 1.0f, kUp, kUp, 0), 1 - std::log(2.0), 1e-5);
  Estimate e = albedo_estimate(bsdf, kUp, kUp, 0, 4100, 100000);
  EXPECT_NEAR(e.mean, 1 - std::log(2.0), 4 * e.standard_error);  // z = 4: false-positive rate 6e-5
}

// Near-specular GGX (roughness 0 is clamped to alpha = 1e-4): f and pdf must stay finite and accurate,
// the integral of f * cos at most 1, and sample weights f * cos / pdf finite and at most 1.
TEST(BSDFEnergy, NearSpecularGlossyIsFiniteAndConservesEnergy) {
  std::mt19937_64 rng(4200);
  for (float roughness : {0.0f, 0.02f, 0.05f})
    for (float theta : {0.0f, 45.0f}) {
      BSDF bsdf(MaterialType::Glossy, Vec3f(1.0f), roughness, kUp);
      Vec3f wo = around(kUp, theta, 0.3f);
      const std::string what = describe(MaterialType::Glossy, roughness, theta, kUp, false);
      const Vec3f mirror = reflect(wo, kUp);
      EXPECT_TRUE(std::isfinite(bsdf.pdf(wo, mirror)) && std::isfinite(bsdf.f(wo, mirror).x))
          << what << ": pdf " << bsdf.pdf(wo, mirror) << ", f " << bsdf.f(wo, mirror).x << " in the mirror direction";
      double q = albedo_quadrature(bsdf, roughness, wo, kUp, 0);
      EXPECT_LE(q, 1.0 + 1e-4) << what << ": the integral of f * cos is " << q;
      int bad = 0;
      for (int k = 0; k < 10000; ++k) {
        auto s = bsdf.sample(wo, {uniform_float(rng), uniform_float(rng)});
        if (!s) continue;
        float w = s->f.x * absdot(s->wi, kUp) / s->pdf;
        if (!(std::isfinite(s->pdf) && std::isfinite(w) && w <= 1.0f + 1e-3f) && bad++ < 3)
          ADD_FAILURE() << what << ": sample with pdf " << s->pdf << ", f " << s->f.x << ", weight " << w;
      }
      EXPECT_EQ(bad, 0) << what;
    }
}

// Glossy with a coloured F0: Schlick Fresnel lies between F0 and 1, so the albedo per channel is at
// most the colour-1 albedo and at least F0 times it (quadrature, deterministic).
TEST(BSDFEnergy, GlossyFresnelBetweenF0AndOne) {
  const Vec3f f0(0.9f, 0.5f, 0.1f);
  for (float roughness : {0.3f, 1.0f})
    for (float theta : {0.0f, 80.0f}) {
      BSDF white(MaterialType::Glossy, Vec3f(1.0f), roughness, kUp), colored(MaterialType::Glossy, f0, roughness, kUp);
      Vec3f wo = around(kUp, theta, 0.0f);
      double a1 = albedo_quadrature(white, roughness, wo, kUp, 0);
      for (int c = 0; c < 3; ++c) {
        double ac = albedo_quadrature(colored, roughness, wo, kUp, c);
        EXPECT_LE(ac, a1 * (1 + 1e-6)) << "roughness " << roughness << ", " << theta << " deg, channel " << c;
        EXPECT_GE(ac, double(f0[c]) * a1 * (1 - 1e-6)) << "roughness " << roughness << ", " << theta << " deg, channel " << c;
      }
    }
}

// ---------------------------------------------------------------------------------------------------
// The model

// f against the model the header and scene.h name, evaluated in double: Lambertian colour / pi; GGX
// D, height-correlated Smith G2 = 1 / (1 + Lambda(wo) + Lambda(wi)) and Schlick's Fresnel with F0 =
// colour, over 4 cos(wo) cos(wi). Roughness >= 0.3, where float D is accurate to 1e-5 (smaller
// roughness: GGX.DistributionAccurateForSmallAlpha).
TEST(BSDFModel, MatchesReferenceFormulas) {
  std::mt19937_64 rng(9000);
  const Vec3f color(0.9f, 0.5f, 0.2f);
  auto lambda = [](double cos_theta, double a) {
    double tan2 = (1 - cos_theta * cos_theta) / (cos_theta * cos_theta);
    return 0.5 * (std::sqrt(1 + a * a * tan2) - 1);
  };
  for (const Vec3f& n : {kUp, kTilted})
    for (float roughness : {0.3f, 0.6f, 1.0f}) {
      BSDF glossy(MaterialType::Glossy, color, roughness, n), diffuse(MaterialType::Diffuse, color, roughness, n);
      const double a = double(alpha_of(roughness));
      for (int k = 0; k < 3000; ++k) {
        Vec3f wo = sample_uniform_sphere({uniform_float(rng), uniform_float(rng)});
        Vec3f wi = sample_uniform_sphere({uniform_float(rng), uniform_float(rng)});
        double co = double(dot(wo, n)), ci = double(dot(wi, n));
        if (co * ci <= 0 || std::abs(co) < 0.02 || std::abs(ci) < 0.02) continue;
        Dir h = test::dnormalize({double(wo.x + wi.x), double(wo.y + wi.y), double(wo.z + wi.z)});
        double ch = std::abs(test::ddot(h, to_dir(n)));
        double tan2h = (1 - ch * ch) / (ch * ch);
        double d = 1 / (test::kPiD * a * a * ch * ch * ch * ch * (1 + tan2h / (a * a)) * (1 + tan2h / (a * a)));
        double g = 1 / (1 + lambda(std::abs(co), a) + lambda(std::abs(ci), a));
        double hw = test::ddot(h, to_dir(wi));
        Vec3f fg = glossy.f(wo, wi), fd = diffuse.f(wo, wi);
        for (int c = 0; c < 3; ++c) {
          double f0 = double(color[c]);
          double fresnel = f0 + (1 - f0) * std::pow(1 - std::abs(hw), 5);
          double ref = fresnel * d * g / (4 * std::abs(co) * std::abs(ci));
          ASSERT_NEAR(double(fg[c]), ref, 1e-3 * ref) << "roughness " << roughness << ", channel " << c;
          ASSERT_NEAR(double(fd[c]), f0 / test::kPiD, 1e-6);
        }
      }
    }
}

// ---------------------------------------------------------------------------------------------------
// Symmetries

// Random unit direction on the side of n given by `side`.
Vec3f random_on_side(std::mt19937_64& rng, const Vec3f& n, float side) {
  for (;;) {
    Vec3f w = sample_uniform_sphere({uniform_float(rng), uniform_float(rng)});
    float c = dot(w, n) * side;
    if (c > 0.01f) return w;
  }
}

TEST(BSDFSymmetry, Reciprocity) {
  std::mt19937_64 rng(5000);
  for (const Vec3f& n : {kUp, kTilted})
    for (float roughness : {0.05f, 0.1f, 0.3f, 0.7f, 1.0f}) {
      BSDF glossy(MaterialType::Glossy, Vec3f(0.9f, 0.6f, 0.3f), roughness, n);
      BSDF diffuse(MaterialType::Diffuse, Vec3f(0.9f, 0.6f, 0.3f), roughness, n);
      for (int k = 0; k < 2000; ++k) {
        float side = k % 2 ? 1.0f : -1.0f;
        Vec3f a = random_on_side(rng, n, side), b = random_on_side(rng, n, side);
        for (const BSDF* bsdf : {&glossy, &diffuse}) {
          Vec3f fab = bsdf->f(a, b), fba = bsdf->f(b, a);
          ASSERT_GT(max_component(fab), 0.0f);
          ASSERT_LT(max_component(vabs(fab - fba)), 1e-5f * max_component(fab))
              << "f(a, b) = " << fab.x << " but f(b, a) = " << fba.x << " (roughness " << roughness << ")";
        }
      }
    }
}

// The back of the surface behaves as the front: mirroring wo and wi through the surface plane changes
// neither f nor pdf, and sample() mirrors its direction; wo and wi on opposite sides give zero. A logic
// error here (a missing flip) gives O(1) differences; the 1% tolerance leaves room for the rounding of
// the mirrored directions, to which a roughness-0.1 lobe is sensitive (precision is tested in GGX.*).
TEST(BSDFSymmetry, TwoSided) {
  std::mt19937_64 rng(6000);
  for (const Vec3f& n : {kUp, kTilted})
    for (MaterialType type : {MaterialType::Diffuse, MaterialType::Glossy, MaterialType::Mirror})
      for (float roughness : {0.1f, 0.5f, 1.0f}) {
        BSDF bsdf(type, Vec3f(0.7f, 0.8f, 0.9f), roughness, n);
        for (int k = 0; k < 1000; ++k) {
          Vec3f wo = random_on_side(rng, n, 1), wi = random_on_side(rng, n, 1);
          Vec3f wo_b = through_plane(wo, n), wi_b = through_plane(wi, n);
          Vec3f f = bsdf.f(wo, wi), f_b = bsdf.f(wo_b, wi_b);
          float p = bsdf.pdf(wo, wi), p_b = bsdf.pdf(wo_b, wi_b);
          ASSERT_LE(max_component(vabs(f - f_b)), 1e-2f * max_component(f) + 1e-30f);
          ASSERT_LE(std::abs(p - p_b), 1e-2f * p + 1e-30f);
          ASSERT_EQ(max_component(bsdf.f(wo, wi_b)), 0.0f) << "transmission through a reflective surface";
          ASSERT_EQ(bsdf.pdf(wo, wi_b), 0.0f);
          ASSERT_EQ(max_component(bsdf.f(wo_b, wi)), 0.0f);
          ASSERT_EQ(bsdf.pdf(wo_b, wi), 0.0f);
          Vec2f u{uniform_float(rng), uniform_float(rng)};
          auto s = bsdf.sample(wo, u), s_b = bsdf.sample(wo_b, u);
          ASSERT_EQ(s.has_value(), s_b.has_value());
          if (!s) continue;
          Vec3f mirrored = through_plane(s->wi, n);
          ASSERT_LT(length(mirrored - s_b->wi), 1e-4f);
          ASSERT_LT(dot(s_b->wi, n), 0.0f);
          ASSERT_NEAR(s->pdf, s_b->pdf, 1e-2f * s->pdf);
          ASSERT_LE(max_component(vabs(s->f - s_b->f)), 1e-2f * max_component(s->f));
        }
      }
}

TEST(BSDFSymmetry, TangentWoGivesNothing) {
  for (MaterialType type : {MaterialType::Diffuse, MaterialType::Glossy, MaterialType::Mirror}) {
    BSDF bsdf(type, Vec3f(1.0f), 0.5f, kUp);
    Vec3f wo(1, 0, 0);
    for (Vec2f u : {Vec2f(0.1f, 0.2f), Vec2f(0.5f, 0.5f), Vec2f(0.9f, 0.7f)}) EXPECT_FALSE(bsdf.sample(wo, u).has_value());
    EXPECT_EQ(max_component(bsdf.f(wo, kUp)), 0.0f);
    EXPECT_EQ(bsdf.pdf(wo, kUp), 0.0f);
  }
}

// ---------------------------------------------------------------------------------------------------
// Mirror

TEST(Mirror, SampleIsTheMirrorDirectionWithWeightColour) {
  const Vec3f color(0.9f, 0.7f, 0.4f);
  std::mt19937_64 rng(7000);
  for (const Vec3f& n : {kUp, kTilted}) {
    BSDF bsdf(MaterialType::Mirror, color, 0.5f, n);
    EXPECT_TRUE(bsdf.is_specular());
    for (float side : {1.0f, -1.0f})
      for (int k = 0; k < 1000; ++k) {
        Vec3f wo = random_on_side(rng, n, side);
        Vec2f u{uniform_float(rng), uniform_float(rng)};
        auto s = bsdf.sample(wo, u);
        ASSERT_TRUE(s.has_value());
        EXPECT_TRUE(s->specular);
        Vec3f expected = reflect(wo, n);
        ASSERT_LT(length(s->wi - expected), 1e-5f) << "side " << side;
        Vec3f w = s->f * absdot(s->wi, n) / s->pdf;
        ASSERT_LT(max_component(vabs(w - color)), 1e-4f) << "weight (" << w.x << ", " << w.y << ", " << w.z << ")";
        // A delta lobe: never hit by evaluating it.
        EXPECT_EQ(max_component(bsdf.f(wo, s->wi)), 0.0f);
        EXPECT_EQ(bsdf.pdf(wo, s->wi), 0.0f);
      }
  }
}

// ---------------------------------------------------------------------------------------------------
// GGX

// Integral of g(wm) over the upper hemisphere, on a grid that crowds around +z on the lobe's scale.
template <typename G>
double hemisphere_integral(const G& g, float alpha) {
  SphereGrid grid(SphereGrid::kZoom, {0, 0, 1}, std::min(double(alpha), 1.0));
  auto e = grid.expected_counts([&](const Dir& d) { return d.z > 0 ? g(to_vec(d)) : 0.0; }, 64, 32, 1.0);
  return test::table_sum(e);
}

// Projected microfacet area is the macro surface's: the integral of D(wm) cos(theta_m) is 1.
TEST(GGX, DistributionIntegratesToOneOverProjectedArea) {
  for (float alpha : {1e-4f, 0.01f, 0.09f, 0.25f, 0.49f, 1.0f}) {
    double i = hemisphere_integral([&](const Vec3f& wm) { return double(ggx_d(wm, alpha)) * double(wm.z); }, alpha);
    EXPECT_NEAR(i, 1.0, 2e-4) << "alpha " << alpha;
  }
}

// The visible-normal density D_wo(wm) = G1(wo) D(wm) max(0, wo.wm) / wo.z integrates to 1 (which ties
// ggx_lambda to ggx_d: the Smith relation).
TEST(GGX, VisibleNormalDensityIntegratesToOne) {
  for (float alpha : {0.01f, 0.09f, 0.25f, 0.49f, 1.0f})
    for (float theta : {0.0f, 30.0f, 60.0f, 80.0f, 89.0f}) {
      Vec3f wo = around(kUp, theta, 0.7f);
      double i = hemisphere_integral(
          [&](const Vec3f& wm) {
            return double(ggx_g1(wo, alpha)) * double(ggx_d(wm, alpha)) * double(std::max(0.0f, dot(wo, wm))) /
                   double(wo.z);
          },
          alpha);
      EXPECT_NEAR(i, 1.0, 5e-4) << "alpha " << alpha << ", wo at " << theta << " deg";
    }
}

// D near its peak, where cos^2 (alpha^2 - 1) + 1 cancels catastrophically in float for small alpha: the
// BSDF clamps alpha to 1e-4 (roughness 0), so D must be finite and accurate down to there.
TEST(GGX, DistributionAccurateForSmallAlpha) {
  for (float alpha : {1e-4f, 3e-4f, 1e-3f, 3e-3f, 0.01f, 0.03f}) {
    for (float t : {0.0f, 0.5f, 1.0f, 3.0f}) {  // theta_m = t * alpha
      double theta = double(t) * double(alpha), a2 = double(alpha) * double(alpha);
      double tan2 = std::tan(theta) * std::tan(theta), c4 = std::pow(std::cos(theta), 4);
      double exact = 1 / (test::kPiD * a2 * c4 * (1 + tan2 / a2) * (1 + tan2 / a2));
      Vec3f wm(float(std::sin(theta)), 0, float(std::cos(theta)));
      float d = ggx_d(wm, alpha);
      EXPECT_TRUE(std::isfinite(d)) << "alpha " << alpha << ", theta_m " << theta;
      EXPECT_NEAR(double(d), exact, 1e-4 * exact) << "alpha " << alpha << ", theta_m = " << t << " alpha";
    }
  }
}

TEST(GGX, KnownValues) {
  // D at the pole is 1 / (pi alpha^2); Lambda vanishes at normal incidence and grows towards grazing.
  for (float alpha : {0.01f, 0.3f, 1.0f}) {
    EXPECT_NEAR(ggx_d(kUp, alpha), 1.0f / (kPi * alpha * alpha), 1e-5f / (alpha * alpha));
    EXPECT_NEAR(ggx_lambda(kUp, alpha), 0.0f, 1e-7f);
    EXPECT_NEAR(ggx_g1(kUp, alpha), 1.0f, 1e-7f);
    EXPECT_LT(ggx_g1(around(kUp, 85.0f, 0), alpha), ggx_g1(around(kUp, 45.0f, 0), alpha));
  }
  EXPECT_EQ(ggx_d(Vec3f(1, 0, 0), 0.5f), 0.0f);
  // alpha = 1: D = 1 / pi for every upper-hemisphere normal.
  EXPECT_NEAR(ggx_d(around(kUp, 50.0f, 1.0f), 1.0f), kInvPi, 1e-6f);
}

// ggx_sample_visible_normal against D_wo, on a grid around +z on the scale alpha.
TEST(GGX, VisibleNormalSamplingChi2) {
  constexpr int kRows = 48, kCols = 64, kSamples = 500000;
  uint64_t seed = 8000;
  for (float alpha : {0.01f, 0.09f, 0.49f, 1.0f})
    for (float theta : {0.0f, 60.0f, 80.0f}) {
      Vec3f wo = around(kUp, theta, 0.7f);
      auto density = [&](const Vec3f& wm) {
        return wm.z > 0 ? double(ggx_g1(wo, alpha)) * double(ggx_d(wm, alpha)) *
                              double(std::max(0.0f, dot(wo, wm))) / double(wo.z)
                        : 0.0;
      };
      SphereGrid grid(SphereGrid::kZoom, {0, 0, 1}, std::min(double(alpha), 1.0));
      std::vector<double> observed(kRows * kCols, 0.0);
      std::mt19937_64 rng(seed++);
      int bad = 0;
      for (int k = 0; k < kSamples; ++k) {
        Vec2f u{uniform_float(rng), uniform_float(rng)};
        Vec3f wm = ggx_sample_visible_normal(wo, alpha, u);
        if ((std::abs(length(wm) - 1) > 1e-4f || !(density(wm) > 0)) && bad++ < 3)
          ADD_FAILURE() << "alpha " << alpha << ", wo at " << theta << " deg: normal (" << wm.x << ", " << wm.y << ", "
                        << wm.z << ") not unit or of zero density, u = (" << u.x << ", " << u.y << ")";
        observed[grid.cell(to_dir(wm), kRows, kCols)] += 1;
      }
      EXPECT_EQ(bad, 0);
      auto expected = grid.expected_counts([&](const Dir& d) { return density(to_vec(d)); }, kRows, kCols, kSamples);
      auto r = test::chi2_test(observed, expected, kRows, kCols, kChi2Alpha);
      EXPECT_TRUE(r.passed) << "alpha " << alpha << ", wo at " << theta << " deg:\n" << r.message;
    }
}

}  // namespace
}  // namespace candela
