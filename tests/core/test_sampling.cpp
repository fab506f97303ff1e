// Statistical tests of core/sampling.h: the Sampler's determinism and stratification, and every warp
// and discrete distribution against its own density (chi-square, support/chi2.h).
//
// False-positive rate: all random inputs come from fixed seeds, so results are reproducible. Over the
// choice of seed, the chi-square tests in this file share a family-wise false-positive rate of 1%
// (Sidak-corrected over kChi2Tests tests) and the tolerance checks on means another 1% at most
// (Bonferroni over each test's checks); the stratification and consistency checks are exact.
#include "core/sampling.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <vector>

#include "support/chi2.h"

namespace candela {
namespace {

using test::chi2_test;
using test::uniform_float;

// Chi-square tests run in this file: AliasTable (2), Distribution1D (4), triangle (1), cosine
// hemisphere (1), uniform sphere (1).
constexpr int kChi2Tests = 9;
const double kChi2Alpha = test::sidak_alpha(0.01, kChi2Tests);

// ---------------------------------------------------------------------------------------------------
// Sampler

std::vector<float> draw(Sampler s, int count) {
  std::vector<float> v;
  for (int i = 0; i < count; ++i) {
    Vec2f u = s.get2d();
    v.push_back(u.x);
    v.push_back(u.y);
  }
  return v;
}

TEST(Sampler, SameArgumentsGiveSameValues) {
  for (uint64_t seed : {0ull, 7ull, 0xdeadbeefcafeull})
    for (uint32_t index : {0u, 1u, 17u, 4095u, 0xffffffffu}) {
      std::vector<float> a = draw(Sampler(seed, 3, 9, index), 16), b = draw(Sampler(seed, 3, 9, index), 16);
      for (size_t k = 0; k < a.size(); ++k) ASSERT_EQ(a[k], b[k]) << "seed " << seed << " index " << index << " value " << k;
    }
}

TEST(Sampler, IsAPureFunctionOfTheDimension) {
  // Starting at dimension d gives what the d-th call of a stream started at 0 gives; get1d consumes one
  // dimension and returns the first coordinate of that dimension's pair.
  Sampler stream(42, 5, 6, 77);
  for (uint32_t d = 0; d < 32; ++d) {
    Vec2f u = stream.get2d();
    Vec2f v = Sampler(42, 5, 6, 77, d).get2d();
    EXPECT_EQ(u.x, v.x) << "dimension " << d;
    EXPECT_EQ(u.y, v.y) << "dimension " << d;
    EXPECT_EQ(Sampler(42, 5, 6, 77, d).get1d(), v.x) << "dimension " << d;
  }
  EXPECT_EQ(stream.dimension(), 32u);
  Sampler s(42, 5, 6, 77);
  s.get1d();
  EXPECT_EQ(s.dimension(), 1u);
  s.set_dimension(9);
  Vec2f a = s.get2d(), b = Sampler(42, 5, 6, 77, 9).get2d();
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
}

// Number of equal floats between two draws of 16 pairs: independent streams collide in a float with
// probability about 2^-24 per value, so any collision means the argument was ignored.
int collisions(const std::vector<float>& a, const std::vector<float>& b) {
  int n = 0;
  for (size_t k = 0; k < a.size(); ++k) n += a[k] == b[k];
  return n;
}

TEST(Sampler, DifferentArgumentsGiveDifferentValues) {
  const std::vector<float> base = draw(Sampler(1, 10, 20, 5, 3), 16);
  EXPECT_EQ(collisions(base, draw(Sampler(2, 10, 20, 5, 3), 16)), 0) << "seed ignored";
  EXPECT_EQ(collisions(base, draw(Sampler(1, 11, 20, 5, 3), 16)), 0) << "pixel x ignored";
  EXPECT_EQ(collisions(base, draw(Sampler(1, 10, 21, 5, 3), 16)), 0) << "pixel y ignored";
  EXPECT_EQ(collisions(base, draw(Sampler(1, 20, 10, 5, 3), 16)), 0) << "pixel x and y interchangeable";
  EXPECT_EQ(collisions(base, draw(Sampler(1, 10, 20, 6, 3), 16)), 0) << "sample index ignored";
  EXPECT_EQ(collisions(base, draw(Sampler(1, 10, 20, 5, 4), 16)), 0) << "dimension ignored";
  // The two coordinates of one pair differ too.
  int same = 0;
  for (size_t k = 0; k < base.size(); k += 2) same += base[k] == base[k + 1];
  EXPECT_EQ(same, 0);
}

TEST(Sampler, ValuesLieInTheHalfOpenUnitInterval) {
  for (uint64_t seed : {0ull, 99ull})
    for (uint32_t px : {0u, 1u, 640u, 0xffffffffu})
      for (uint32_t index : {0u, 1u, 2u, 3u, 255u, 1000u, 65535u, 0x7fffffffu, 0xfffffffeu, 0xffffffffu})
        for (uint32_t dim : {0u, 1u, 63u, 0xffffffffu}) {
          Vec2f u = Sampler(seed, px, 7, index, dim).get2d();
          ASSERT_TRUE(u.x >= 0.0f && u.x < 1.0f) << u.x << " at seed " << seed << " index " << index << " dim " << dim;
          ASSERT_TRUE(u.y >= 0.0f && u.y < 1.0f) << u.y << " at seed " << seed << " index " << index << " dim " << dim;
        }
  // A dense sweep of one pixel.
  for (uint32_t index = 0; index < 1u << 16; ++index) {
    Sampler s(3, 1, 2, index);
    for (int d = 0; d < 4; ++d) {
      Vec2f u = s.get2d();
      ASSERT_TRUE(u.x >= 0.0f && u.x < 1.0f && u.y >= 0.0f && u.y < 1.0f) << "index " << index << " dim " << d;
    }
  }
}

// The first 2^m samples of one pixel and dimension pair form a (0, m, 2)-net: every elementary interval
// [i / 2^a, (i + 1) / 2^a) x [j / 2^b, (j + 1) / 2^b) with a + b = m holds exactly one point.
TEST(Sampler, First2mSamplesOfEachDimensionPairFormA0m2Net) {
  struct Pixel {
    uint64_t seed;
    uint32_t x, y;
  };
  const Pixel pixels[] = {{0, 0, 0}, {0, 17, 5}, {12345, 1023, 767}, {0xfeedull, 4, 400}};
  for (int m : {4, 6, 8})
    for (const Pixel& p : pixels)
      for (uint32_t dim : {0u, 1u, 5u, 31u}) {
        const uint32_t n = 1u << m;
        std::vector<Vec2f> pts;
        for (uint32_t i = 0; i < n; ++i) pts.push_back(Sampler(p.seed, p.x, p.y, i, dim).get2d());
        for (int a = 0; a <= m; ++a) {
          const int b = m - a;
          std::vector<int> count(n, 0);
          for (const Vec2f& u : pts) {
            uint32_t i = uint32_t(u.x * float(1u << a)), j = uint32_t(u.y * float(1u << b));
            ++count[(i << b) | j];
          }
          for (uint32_t c = 0; c < n; ++c)
            ASSERT_EQ(count[c], 1) << "m = " << m << ", intervals 2^" << a << " x 2^" << b << ", interval ("
                                   << (c >> b) << ", " << (c & ((1u << b) - 1)) << "), seed " << p.seed << ", pixel ("
                                   << p.x << ", " << p.y << "), dimension " << dim;
        }
      }
}

// Different dimensions are uncorrelated: over 4096 samples of a pixel, the mean of u_i * u_j for
// coordinates of different dimension pairs is 1/4. For independent uniforms its standard deviation
// is sqrt(7/144 / 4096) = 0.00345 (stratification only lowers it); with 72 checks, Bonferroni at 1%
// gives z = 4.0, a tolerance of 0.0138. A dimension pair reused (u_i = u_j) gives 1/3.
TEST(Sampler, DifferentDimensionsAreUncorrelated) {
  constexpr int kSamples = 4096, kDims = 4;
  const double z = test::normal_two_sided_quantile(0.01 / 72);
  const double tol = z * std::sqrt(7.0 / 144.0 / kSamples);
  int checks = 0;
  for (uint32_t px : {0u, 31u, 500u}) {
    std::vector<std::array<float, 2 * kDims>> u(kSamples);
    for (int i = 0; i < kSamples; ++i) {
      Sampler s(2024, px, 3 * px + 1, uint32_t(i));
      for (int d = 0; d < kDims; ++d) {
        Vec2f v = s.get2d();
        u[size_t(i)][size_t(2 * d)] = v.x;
        u[size_t(i)][size_t(2 * d + 1)] = v.y;
      }
    }
    for (int d0 = 0; d0 < kDims; ++d0)
      for (int d1 = d0 + 1; d1 < kDims; ++d1)
        for (int c0 = 0; c0 < 2; ++c0)
          for (int c1 = 0; c1 < 2; ++c1) {
            double sum = 0;
            for (const auto& row : u) sum += double(row[size_t(2 * d0 + c0)]) * double(row[size_t(2 * d1 + c1)]);
            ++checks;
            EXPECT_NEAR(sum / kSamples, 0.25, tol)
                << "pixel " << px << ": dimension " << d0 << "." << c0 << " x dimension " << d1 << "." << c1;
          }
  }
  EXPECT_EQ(checks, 72);
}

// ---------------------------------------------------------------------------------------------------
// Warps

TEST(PowerHeuristic, KnownValues) {
  EXPECT_FLOAT_EQ(power_heuristic(1, 1), 0.5f);
  EXPECT_FLOAT_EQ(power_heuristic(2, 1), 0.8f);
  EXPECT_FLOAT_EQ(power_heuristic(1, 2), 0.2f);
  EXPECT_FLOAT_EQ(power_heuristic(1, 0), 1.0f);
  EXPECT_FLOAT_EQ(power_heuristic(0, 1), 0.0f);
  EXPECT_FLOAT_EQ(power_heuristic(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(power_heuristic(kInfinity, 1), 1.0f);
  EXPECT_FLOAT_EQ(power_heuristic(1e30f, 1e30f), 1.0f);  // squares overflow to inf
  for (float a : {0.1f, 0.5f, 3.0f, 1000.0f})
    for (float b : {0.2f, 7.0f, 1e-3f}) EXPECT_NEAR(power_heuristic(a, b) + power_heuristic(b, a), 1.0f, 1e-6f);
}

// Uniform triangle: barycentrics (b0, b1) on a 32 x 32 grid over [0,1]^2. The triangle b0 + b1 <= 1
// covers the cells with i + j < 31 fully and those with i + j = 31 half (the diagonal runs through their
// corners), so expected counts are exact; cells beyond the diagonal must stay empty.
TEST(Warps, UniformTriangleChi2) {
  constexpr int kRes = 32, kSamples = 1000000;
  std::mt19937_64 rng(101);
  std::vector<double> observed(kRes * kRes, 0.0), expected(kRes * kRes, 0.0);
  for (int i = 0; i < kRes; ++i)
    for (int j = 0; j < kRes; ++j) {
      double area = i + j < kRes - 1 ? 1.0 : (i + j == kRes - 1 ? 0.5 : 0.0);
      expected[size_t(i * kRes + j)] = 2.0 * area / (kRes * kRes) * kSamples;
    }
  for (int k = 0; k < kSamples; ++k) {
    float u0 = uniform_float(rng), u1 = uniform_float(rng);
    Vec2f b = sample_uniform_triangle({u0, u1});
    ASSERT_TRUE(b.x >= 0 && b.y >= 0 && b.x + b.y <= 1.0f) << "outside the triangle: (" << b.x << ", " << b.y
                                                          << ") from u = (" << u0 << ", " << u1 << ")";
    int i = std::min(int(b.x * kRes), kRes - 1), j = std::min(int(b.y * kRes), kRes - 1);
    observed[size_t(i * kRes + j)] += 1;
  }
  auto r = chi2_test(observed, expected, kRes, kRes, kChi2Alpha);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(Warps, UniformTriangleCorners) {
  for (Vec2f u : {Vec2f(0, 0), Vec2f(kOneMinusEpsilon, 0), Vec2f(0, kOneMinusEpsilon),
                  Vec2f(kOneMinusEpsilon, kOneMinusEpsilon), Vec2f(0.5f, 0.5f)}) {
    Vec2f b = sample_uniform_triangle(u);
    EXPECT_TRUE(b.x >= 0 && b.y >= 0 && b.x + b.y <= 1.0f) << b.x << ", " << b.y;
  }
}

// Directions on the sphere, histogrammed in (cos theta, phi) cells about +z; expected counts integrate
// the density over each cell numerically.
// u is drawn from the open square (0,1)^2: the concentric-disk warps send the edges u.x == 0 and
// u.y == 0 to the rim of the disk, the horizon, where the cosine density is zero (see
// CosineHemisphereSquareEdgeMapsToHorizon); every other u must give a direction of positive density.
template <typename Warp, typename Pdf>
test::Chi2Result sphere_chi2(Warp warp, Pdf pdf, uint64_t seed, bool upper_hemisphere_only) {
  constexpr int kRows = 32, kCols = 64, kSamples = 1000000;
  test::SphereGrid grid(test::SphereGrid::kCosine, {0, 0, 1});
  std::vector<double> observed(kRows * kCols, 0.0);
  std::mt19937_64 rng(seed);
  int bad = 0;
  for (int k = 0; k < kSamples; ++k) {
    Vec2f u{uniform_float(rng), uniform_float(rng)};
    while (u.x == 0 || u.y == 0) u = {uniform_float(rng), uniform_float(rng)};
    Vec3f w = warp(u);
    bool ok = std::abs(length(w) - 1.0f) < 1e-5f && (!upper_hemisphere_only || w.z >= 0.0f) && pdf(w) > 0.0f;
    if (!ok && bad++ == 0)
      ADD_FAILURE() << "bad sample (not unit, below the horizon or of zero density): (" << w.x << ", " << w.y << ", "
                    << w.z << ") from u = (" << u.x << ", " << u.y << ")";
    observed[grid.cell({double(w.x), double(w.y), double(w.z)}, kRows, kCols)] += 1;
  }
  EXPECT_EQ(bad, 0) << "bad samples";
  auto expected = grid.expected_counts(
      [&](test::Dir d) { return double(pdf(Vec3f(float(d.x), float(d.y), float(d.z)))); }, kRows, kCols, kSamples);
  EXPECT_NEAR(test::table_sum(expected), kSamples, 1e-4 * kSamples) << "the density does not integrate to 1";
  return chi2_test(observed, expected, kRows, kCols, kChi2Alpha);
}

TEST(Warps, CosineHemisphereChi2) {
  auto r = sphere_chi2(sample_cosine_hemisphere, [](const Vec3f& w) { return cosine_hemisphere_pdf(w.z); }, 202, true);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(Warps, CosineHemispherePdf) {
  EXPECT_FLOAT_EQ(cosine_hemisphere_pdf(1.0f), kInvPi);
  EXPECT_FLOAT_EQ(cosine_hemisphere_pdf(0.5f), 0.5f * kInvPi);
  EXPECT_EQ(cosine_hemisphere_pdf(0.0f), 0.0f);
  EXPECT_EQ(cosine_hemisphere_pdf(-0.5f), 0.0f);
  // The centre of the square maps to the pole.
  Vec3f w = sample_cosine_hemisphere({0.5f, 0.5f});
  EXPECT_NEAR(w.z, 1.0f, 1e-6f);
}

// The edge of the sample square is the rim of the disk: a horizon direction (z zero up to rounding), of
// density zero or nearly. Callers
// must reject it (BSDF::sample does: li.z <= 0 gives no sample); for the sampler's 32-bit values it has
// probability about 2^-31 per draw. Just inside the edge the direction is above the horizon.
TEST(Warps, CosineHemisphereSquareEdgeMapsToHorizon) {
  for (Vec2f u : {Vec2f(0, 0.3f), Vec2f(0.7f, 0), Vec2f(0, 0)}) {
    Vec3f w = sample_cosine_hemisphere(u);
    EXPECT_NEAR(length(w), 1.0f, 1e-6f);
    EXPECT_LT(std::abs(w.z), 1e-3f) << "not on the horizon (up to rounding): u = " << u.x << ", " << u.y;
  }
  for (Vec2f u : {Vec2f(0x1p-24f, 0.3f), Vec2f(0.7f, 0x1p-24f), Vec2f(kOneMinusEpsilon, 0.5f), Vec2f(0.5f, kOneMinusEpsilon)}) {
    Vec3f w = sample_cosine_hemisphere(u);
    EXPECT_GT(w.z, 0.0f) << u.x << ", " << u.y;
    EXPECT_GT(cosine_hemisphere_pdf(w.z), 0.0f);
  }
}

TEST(Warps, UniformSphereChi2) {
  auto r = sphere_chi2(sample_uniform_sphere, [](const Vec3f&) { return kInv4Pi; }, 303, false);
  EXPECT_TRUE(r.passed) << r.message;
}

// ---------------------------------------------------------------------------------------------------
// AliasTable

// 64 weights: zeros every 7th, one huge (2000, ~85% of the mass), the rest 1..11.
std::vector<float> alias_weights() {
  std::vector<float> w(64);
  for (size_t i = 0; i < w.size(); ++i) w[i] = i % 7 == 3 ? 0.0f : float(1 + (i * 37) % 11);
  w[10] = 2000.0f;
  return w;
}

// 97 weights of similar size (0 to 4, zeros among them): many bins start over-full and end under-full
// during Vose's construction, which the set above (one bin takes every alias) never exercises.
std::vector<float> varied_weights() {
  std::vector<float> w(97);
  for (size_t i = 0; i < w.size(); ++i) w[i] = i % 11 == 4 ? 0.0f : float((i * 7919) % 17) * 0.25f;
  return w;
}

double sum_of(const std::vector<float>& w) {
  double s = 0;
  for (float x : w) s += double(x);
  return s;
}

TEST(AliasTable, PmfIsWeightOverSum) {
  const std::vector<float> w = alias_weights();
  AliasTable t(w);
  ASSERT_EQ(t.size(), w.size());
  const double sum = sum_of(w);
  double total = 0;
  for (uint32_t i = 0; i < w.size(); ++i) {
    EXPECT_NEAR(double(t.pmf(i)), double(w[i]) / sum, 1e-7 * double(w[i]) / sum) << "index " << i;
    total += double(t.pmf(i));
  }
  EXPECT_NEAR(total, 1.0, 1e-6);
  EXPECT_EQ(t.pmf(uint32_t(w.size())), 0.0f);
  EXPECT_EQ(t.pmf(0xffffffffu), 0.0f);
}

test::Chi2Result alias_chi2(const std::vector<float>& w, uint64_t seed) {
  AliasTable t(w);
  constexpr int kSamples = 1000000;
  const double sum = sum_of(w);
  std::vector<double> observed(w.size(), 0.0), expected(w.size());
  for (size_t i = 0; i < w.size(); ++i) expected[i] = double(w[i]) / sum * kSamples;
  std::mt19937_64 rng(seed);
  int bad = 0;
  for (int k = 0; k < kSamples; ++k) {
    float u = uniform_float(rng);
    auto s = t.sample(u);
    bool ok = s.has_value() && s->index < w.size() && w[s->index] > 0 && s->pmf == t.pmf(s->index);
    if (!ok) {
      if (bad++ < 3)
        ADD_FAILURE() << "u = " << u << ": " << (s ? "index " + std::to_string(s->index) : std::string("no sample"))
                      << " (zero weight, out of range, or returned pmf != pmf())";
      continue;
    }
    observed[s->index] += 1;
  }
  EXPECT_EQ(bad, 0);
  return chi2_test(observed, expected, 1, int(w.size()), kChi2Alpha);
}

TEST(AliasTable, Chi2AgainstWeights) {
  auto r = alias_chi2(alias_weights(), 404);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(AliasTable, Chi2AgainstVariedWeights) {
  auto r = alias_chi2(varied_weights(), 405);
  EXPECT_TRUE(r.passed) << r.message;
}

// With u evenly spaced, each bin of the table is hit exactly in proportion to its q, so every index's
// count equals pmf * M up to one per bin that can return it (at most n + 1 in all): a deterministic
// check of the pmf that the random chi-square test can only see to about 2%.
TEST(AliasTable, EvenlySpacedUHitsEachIndexInProportion) {
  for (const std::vector<float>& w : {alias_weights(), varied_weights()}) {
    AliasTable t(w);
    const double sum = sum_of(w);
    constexpr uint32_t kM = 1u << 22;
    std::vector<double> count(w.size(), 0.0);
    for (uint32_t k = 0; k < kM; ++k) {
      auto s = t.sample((float(k) + 0.5f) / float(kM));
      ASSERT_TRUE(s.has_value());
      count[s->index] += 1;
    }
    for (size_t i = 0; i < w.size(); ++i)
      EXPECT_NEAR(count[i], double(w[i]) / sum * kM, double(w.size() + 1)) << "index " << i << " of " << w.size();
  }
}

TEST(AliasTable, HugeWeightAndZeros) {
  const std::vector<float> w = {1e30f, 1.0f, 0.0f, 1.0f, 0.0f};
  AliasTable t(w);
  ASSERT_EQ(t.size(), w.size());
  EXPECT_FLOAT_EQ(t.pmf(0), 1.0f);
  EXPECT_FLOAT_EQ(t.pmf(1), 1e-30f);
  EXPECT_EQ(t.pmf(2), 0.0f);
  EXPECT_EQ(t.pmf(4), 0.0f);
  std::mt19937_64 rng(505);
  for (int k = 0; k < 100000; ++k) {
    float u = uniform_float(rng);
    auto s = t.sample(u);
    ASSERT_TRUE(s.has_value()) << "u = " << u;
    ASSERT_TRUE(s->index == 0 || s->index == 1 || s->index == 3) << "index " << s->index << " for u = " << u;
    ASSERT_EQ(s->pmf, t.pmf(s->index));
  }
  for (float u : {0.0f, 1e-8f, 0.2f, 0.4f, 0.5f, 0.6f, 0.8f, 0.99999f, kOneMinusEpsilon}) {
    auto s = t.sample(u);
    ASSERT_TRUE(s.has_value()) << "u = " << u;
    EXPECT_GT(w[s->index], 0.0f) << "u = " << u;
    EXPECT_EQ(s->pmf, t.pmf(s->index));
  }
}

TEST(AliasTable, ExtremeU) {
  const std::vector<float> w = alias_weights();
  AliasTable t(w);
  for (float u : {0.0f, std::numeric_limits<float>::denorm_min(), 1e-7f, 0.5f, 0.9999999f, kOneMinusEpsilon}) {
    auto s = t.sample(u);
    ASSERT_TRUE(s.has_value()) << "u = " << u;
    EXPECT_LT(s->index, w.size());
    EXPECT_GT(w[s->index], 0.0f) << "u = " << u;
  }
}

TEST(AliasTable, InvalidWeightsGiveAnEmptyTable) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<std::vector<float>> bad = {
      {}, {0.0f}, {0.0f, 0.0f, 0.0f}, {1.0f, -1.0f, 2.0f}, {-0.5f}, {1.0f, nan}, {nan}, {kInfinity, 1.0f}, {-kInfinity}};
  for (const auto& w : bad) {
    AliasTable t(w);
    EXPECT_EQ(t.size(), 0u) << "weights of size " << w.size();
    for (float u : {0.0f, 0.5f, kOneMinusEpsilon}) EXPECT_FALSE(t.sample(u).has_value());
    EXPECT_EQ(t.pmf(0), 0.0f);
  }
  AliasTable empty;
  EXPECT_EQ(empty.size(), 0u);
  EXPECT_FALSE(empty.sample(0.3f).has_value());
}

TEST(AliasTable, SingleWeight) {
  const std::vector<float> w = {0.25f};
  AliasTable t(w);
  ASSERT_EQ(t.size(), 1u);
  for (float u : {0.0f, 0.5f, kOneMinusEpsilon}) {
    auto s = t.sample(u);
    ASSERT_TRUE(s.has_value());
    EXPECT_EQ(s->index, 0u);
    EXPECT_EQ(s->pmf, 1.0f);
  }
}

// ---------------------------------------------------------------------------------------------------
// Distribution1D

// Counts of (index, u_remapped in one of kSub sub-cells): both the index and the remapped u must follow
// pmf(i) * 1/kSub.
test::Chi2Result distribution_chi2(const std::vector<float>& w, uint64_t seed) {
  constexpr int kSub = 8, kSamples = 1000000;
  Distribution1D d(w);
  EXPECT_EQ(d.size(), w.size());
  const int n = int(w.size());
  std::vector<double> observed(size_t(n * kSub), 0.0), expected(size_t(n * kSub));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < kSub; ++j) expected[size_t(i * kSub + j)] = double(d.pmf(uint32_t(i))) / kSub * kSamples;
  std::mt19937_64 rng(seed);
  for (int k = 0; k < kSamples; ++k) {
    float u = uniform_float(rng), ur = -1;
    uint32_t i = d.sample(u, &ur);
    EXPECT_LT(i, uint32_t(n));
    EXPECT_GT(d.pmf(i), 0.0f) << "cell " << i << " of probability zero drawn for u = " << u;
    EXPECT_TRUE(ur >= 0.0f && ur < 1.0f) << "remapped u " << ur << " for u = " << u;
    EXPECT_EQ(d.sample(u), i);
    observed[size_t(int(i) * kSub + std::clamp(int(ur * kSub), 0, kSub - 1))] += 1;
    if (::testing::Test::HasFailure()) break;
  }
  return chi2_test(observed, expected, n, kSub, kChi2Alpha);
}

TEST(Distribution1D, PmfIsWeightOverTotal) {
  const std::vector<float> w = {0.0f, 2.0f, 0.0f, 0.0f, 5.0f, 1.0f, 0.5f, 0.0f, 8.0f, 0.0f};
  Distribution1D d(w);
  ASSERT_EQ(d.size(), w.size());
  EXPECT_FLOAT_EQ(d.total, 16.5f);
  EXPECT_EQ(d.cdf.front(), 0.0f);
  EXPECT_EQ(d.cdf.back(), 1.0f);
  double total = 0;
  for (uint32_t i = 0; i < w.size(); ++i) {
    EXPECT_NEAR(d.pmf(i), w[i] / 16.5f, 1e-6f) << "index " << i;
    total += double(d.pmf(i));
  }
  EXPECT_NEAR(total, 1.0, 1e-6);
}

TEST(Distribution1D, SampleRemapsUWithinTheChosenCell) {
  const std::vector<float> w = {0.0f, 2.0f, 0.0f, 5.0f, 1.0f, 0.0f};
  Distribution1D d(w);
  for (uint32_t i = 0; i < w.size(); ++i) {
    if (d.pmf(i) == 0) continue;
    for (float t : {0.0f, 0.25f, 0.5f, 0.9f}) {
      float u = d.cdf[i] + t * d.pmf(i), ur = -1;
      EXPECT_EQ(d.sample(u, &ur), i) << "t = " << t;
      EXPECT_NEAR(ur, t, 1e-5f) << "cell " << i;
    }
  }
  float ur = -1;
  EXPECT_EQ(d.sample(kOneMinusEpsilon, &ur), 4u);  // the last cell with weight
  EXPECT_LT(ur, 1.0f);
  EXPECT_EQ(d.sample(0.0f), 1u);  // the first cell with weight
}

TEST(Distribution1D, Chi2WithZeroCells) {
  auto r = distribution_chi2({0.0f, 2.0f, 0.0f, 0.0f, 5.0f, 1.0f, 0.5f, 0.0f, 8.0f, 0.0f}, 606);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(Distribution1D, Chi2ManyCells) {
  std::vector<float> w(300);
  for (size_t i = 0; i < w.size(); ++i) w[i] = float((i * 7919) % 13) + 0.01f * float(i % 5);
  auto r = distribution_chi2(w, 707);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(Distribution1D, Chi2SingleCell) {
  auto r = distribution_chi2({3.0f}, 808);
  EXPECT_TRUE(r.passed) << r.message;
}

// All weights zero: whatever the distribution does, sample and pmf must agree.
TEST(Distribution1D, Chi2AllZeroWeightsSampleMatchesPmf) {
  auto r = distribution_chi2({0.0f, 0.0f, 0.0f, 0.0f}, 909);
  EXPECT_TRUE(r.passed) << r.message;
}

}  // namespace
}  // namespace candela
