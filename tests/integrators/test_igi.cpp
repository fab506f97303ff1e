// Instant Global Illumination (integrators/igi, render/frame_renderer.h): the counts dealt to lights,
// the frame-to-frame stability of the VPLs, the unbiasedness of their weights, the one frame of
// latency of the view-importance estimate, the discontinuity filter on hand-made G-buffers, and light
// clusters. (tests/render/test_frame_igi.cpp: convergence of refinement frames to the path tracer,
// determinism across threads and tile sizes, scene edits between frames.)
//
// Statistical tests use fixed seeds and state their false-positive rate (for a correct implementation,
// under the normal approximation) next to their threshold.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <tuple>
#include <vector>

#include "accel/accel.h"
#include "integrators/igi/igi.h"
#include "integrators/igi/vpl.h"
#include "render/frame_renderer.h"
#include "render/renderer.h"
#include "scene/loaders.h"

namespace candela {
namespace {

// ---------------------------------------------------------------------------------------------------
// Helpers

bool same_bits(float a, float b) { return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b); }
bool same_bits(const Vec3f& a, const Vec3f& b) { return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z); }

size_t differing_pixels(const Image& a, const Image& b) {
  if (a.pixels.size() != b.pixels.size()) return std::max(a.pixels.size(), b.pixels.size());
  size_t n = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) n += same_bits(a.pixels[i], b.pixels[i]) ? 0 : 1;
  return n;
}

// Everything a VPL's light depends on except its weight (which may follow its path count).
::testing::AssertionResult same_vpl(const Vpl& a, const Vpl& b) {
  if (!same_bits(a.p, b.p)) return ::testing::AssertionFailure() << "p differs";
  if (!same_bits(a.n, b.n)) return ::testing::AssertionFailure() << "n differs";
  if (!same_bits(a.ns, b.ns)) return ::testing::AssertionFailure() << "ns differs";
  if (!same_bits(a.wi, b.wi)) return ::testing::AssertionFailure() << "wi differs";
  if (!same_bits(a.alpha, b.alpha)) return ::testing::AssertionFailure() << "alpha differs";
  if (a.light != b.light) return ::testing::AssertionFailure() << "light " << a.light << " vs " << b.light;
  if (a.generation != b.generation) return ::testing::AssertionFailure() << "generation differs";
  if (a.cluster != b.cluster || a.path != b.path) return ::testing::AssertionFailure() << "cluster/path differ";
  if (a.bsdf.has_value() != b.bsdf.has_value()) return ::testing::AssertionFailure() << "bsdf presence differs";
  return ::testing::AssertionSuccess();
}

// The VPLs of a frame by (cluster, path, generation), with the interleave set each is in.
using VplKey = std::tuple<uint32_t, uint32_t, uint32_t>;
struct Placed {
  size_t set;
  const Vpl* vpl;
};
std::map<VplKey, Placed> index_vpls(const VplFrame& f) {
  std::map<VplKey, Placed> m;
  for (size_t s = 0; s < f.sets.size(); ++s)
    for (const Vpl& v : f.sets[s]) {
      const bool inserted = m.emplace(VplKey{v.cluster, v.path, v.generation}, Placed{s, &v}).second;
      EXPECT_TRUE(inserted) << "duplicate VPL (cluster " << v.cluster << ", path " << v.path << ", generation "
                            << int(v.generation) << ")";
    }
  return m;
}

// The settings FrameRenderer::render_frame hands generate_vpls (frame_renderer.cpp, step 1-2), for a
// frame that is not a refinement frame.
VplSettings frame_vpl_settings(const RenderOptions& o) {
  VplSettings vs;
  vs.paths = o.igi.vpl_paths;
  vs.sets = o.igi.interleave * o.igi.interleave;
  vs.max_depth = o.max_depth;
  vs.seed = o.seed;
  vs.refinement = 0;
  vs.counts = o.igi.vpl_counts;
  return vs;
}

std::vector<double> light_powers(const Scene& scene) {
  std::vector<double> p;
  for (const Light& l : scene.lights) p.push_back(double(light_power(scene, l)));
  return p;
}

RenderOptions small_igi_options(int w, int h) {
  RenderOptions o;
  o.width = w;
  o.height = h;
  o.tile_size = 16;
  o.seed = 5;
  return o;
}

const CameraDesc& camera(const Scene& scene, const std::string& name) { return scene.cameras[scene.find_camera(name)]; }

// ---------------------------------------------------------------------------------------------------
// a. Counts

// Random weight vectors: zeros, tiny and one dominant weight among them.
std::vector<double> random_weights(std::mt19937_64& rng, int trial) {
  std::uniform_int_distribution<int> size(1, 40);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> p(size_t(size(rng)));
  for (double& v : p) {
    const double r = u(rng);
    v = r < 0.3 ? 0.0 : r < 0.4 ? 1e-12 * u(rng) : u(rng);
  }
  if (trial % 3 == 0) p[size_t(rng() % p.size())] = 1e6;  // one dominant weight
  if (trial % 7 == 0) p.back() = 0.0;                       // the last weight zero
  return p;
}

TEST(VplCounts, ErrorDiffusionSumsToTheBudgetWithinOneOfTheShare) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> uu(0.0, 1.0);
  for (int trial = 0; trial < 3000; ++trial) {
    const std::vector<double> p = random_weights(rng, trial);
    const double total = std::accumulate(p.begin(), p.end(), 0.0);
    const uint32_t budget = trial % 5 == 0 ? uint32_t(rng() % 4) : uint32_t(rng() % 5000);
    const double u = trial % 11 == 0 ? 0.0 : trial % 13 == 0 ? std::nextafter(1.0, 0.0) : uu(rng);
    const std::vector<uint32_t> n = error_diffused_counts(p, budget, u);
    ASSERT_EQ(n.size(), p.size());
    if (!(total > 0)) continue;
    uint64_t sum = 0;
    for (size_t i = 0; i < p.size(); ++i) {
      sum += n[i];
      const double ideal = double(budget) * p[i] / total;
      EXPECT_LT(std::abs(double(n[i]) - ideal), 1.0) << "trial " << trial << " light " << i << " of " << p.size();
      if (p[i] == 0) {
        EXPECT_EQ(n[i], 0u) << "trial " << trial << " light " << i;
      }
    }
    EXPECT_EQ(sum, budget) << "trial " << trial;
  }
  // All zero: nothing; zero budget: nothing.
  EXPECT_EQ(error_diffused_counts(std::vector<double>{0, 0, 0}, 10, 0.5), (std::vector<uint32_t>{0, 0, 0}));
  EXPECT_EQ(error_diffused_counts(std::vector<double>{1, 2}, 0, 0.5), (std::vector<uint32_t>{0, 0}));
}

// Over offsets u = (j + 1/2) / N, j < N, Hermite's identity sum_j floor(x + j / N) = floor(N x) gives
// mean count_i = (floor(N C_i + 1/2) - floor(N C_{i-1} + 1/2)) / N: within 1/N of the ideal share, and
// equal to it when the cumulative shares are multiples of 1/N. Deterministic.
TEST(VplCounts, ErrorDiffusionIsUnbiasedOverTheOffset) {
  constexpr int N = 4096;
  std::mt19937_64 rng(77);
  for (int trial = 0; trial < 60; ++trial) {
    const std::vector<double> p = random_weights(rng, trial);
    const double total = std::accumulate(p.begin(), p.end(), 0.0);
    const uint32_t budget = 1 + uint32_t(rng() % 300);
    if (!(total > 0)) continue;
    std::vector<double> mean(p.size(), 0.0);
    for (int j = 0; j < N; ++j) {
      const std::vector<uint32_t> n = error_diffused_counts(p, budget, (j + 0.5) / N);
      for (size_t i = 0; i < p.size(); ++i) mean[i] += double(n[i]) / N;
    }
    for (size_t i = 0; i < p.size(); ++i)
      EXPECT_LE(std::abs(mean[i] - double(budget) * p[i] / total), 1.0 / N + 1e-9) << "trial " << trial << " light " << i;
  }
  // Dyadic shares (budget p_i / sum = w_i / 16): the mean is the share exactly.
  const std::vector<double> w{3, 0, 1, 7, 0.5, 100, 0, 2.5, 13};  // sum 127
  std::vector<double> p = w;
  p.push_back(128 - 127);  // sum 128
  const uint32_t budget = 8;  // shares w_i / 16
  std::vector<double> mean(p.size(), 0.0);
  for (int j = 0; j < N; ++j) {
    const std::vector<uint32_t> n = error_diffused_counts(p, budget, double(j) / N);
    for (size_t i = 0; i < p.size(); ++i) mean[i] += double(n[i]) / N;
  }
  for (size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(mean[i], p[i] / 16, 1e-12) << "light " << i;
}

// Dithered counts, also with the hysteresis (the previous counts, of slightly different weights, go
// in): every count within one of its ideal share x, none for zero weights, at least one where x >= 1,
// and the total within a few paths of the budget: the Bernoulli draws of the lights below one path are
// never moved, so the total is the budget in expectation; with the normal approximation, |total -
// budget| stays under 6 standard deviations of those draws plus one per light of x >= 1 (whose
// rounding is dithered too), a false-positive rate under 1e-8 per trial.
TEST(VplCounts, DitheredCountsStayWithinOneOfTheShare) {
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> jitter(0.8, 1.25);
  for (int trial = 0; trial < 6000; ++trial) {
    const std::vector<double> p = random_weights(rng, trial);
    const double total = std::accumulate(p.begin(), p.end(), 0.0);
    const uint32_t budget = trial % 5 == 0 ? uint32_t(rng() % 4) : uint32_t(rng() % 5000);
    const uint64_t seed = rng();
    std::vector<uint32_t> previous;
    if (trial % 2 == 1) {
      std::vector<double> q = p;
      for (double& v : q) v *= jitter(rng);
      previous = dithered_counts(q, budget, seed);
    }
    const std::vector<uint32_t> n = dithered_counts(p, budget, seed, previous);
    ASSERT_EQ(n.size(), p.size());
    if (!(total > 0)) continue;
    double sum = 0, var = 0, big = 0;
    for (size_t i = 0; i < p.size(); ++i) {
      sum += n[i];
      const double ideal = double(budget) * p[i] / total;
      if (ideal < 1) var += ideal * (1 - ideal);
      else big += 1;
      EXPECT_LT(std::abs(double(n[i]) - ideal), 1.0) << "trial " << trial << " light " << i;
      if (p[i] == 0) {
        EXPECT_EQ(n[i], 0u) << "trial " << trial << " light " << i;
      }
      if (ideal >= 1) {
        EXPECT_GE(n[i], 1u) << "trial " << trial << " light " << i;
      }
    }
    EXPECT_LE(std::abs(sum - double(budget)), 6 * std::sqrt(var) + big + 1e-9) << "trial " << trial;
  }
}

// A light's count moves only with its own share: shifting weight between two other lights (its own
// share fixed) leaves every other light's count as it was, those below one path included (systematic
// sampling among them, as the paper's error diffusion, would move the lights after the change in
// the list); and over seeds each count's mean is its share (unbiased), within 5 standard errors
// (two-sided false-positive rate 5.7e-7 per light, 40 lights).
TEST(VplCounts, DitheredCountsMoveOnlyWithTheirOwnShare) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  size_t compared = 0;
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<double> p(40);
    for (double& v : p) v = u(rng) * u(rng);
    const uint32_t budget = trial % 2 ? 16u : 64u;  // most lights below one path, or many above
    const uint64_t seed = rng();
    const std::vector<uint32_t> a = dithered_counts(p, budget, seed);
    const size_t j = rng() % 40, k = (j + 1 + rng() % 39) % 40;
    const double moved = 0.5 * p[j] * u(rng);
    p[j] -= moved;
    p[k] += moved;
    const std::vector<uint32_t> b = dithered_counts(p, budget, seed, a);
    for (size_t i = 0; i < p.size(); ++i) {
      if (i == j || i == k) continue;
      ASSERT_EQ(a[i], b[i]) << "trial " << trial << ": light " << i << " moved when lights " << j << " and " << k << " did";
      ++compared;
    }
  }
  EXPECT_EQ(compared, 500u * 38u);
  // Unbiased over seeds
  std::vector<double> p(40);
  for (double& v : p) v = u(rng) * u(rng);
  const double total = std::accumulate(p.begin(), p.end(), 0.0);
  constexpr int R = 20000;
  std::vector<double> s(40, 0.0), s2(40, 0.0);
  for (int r = 0; r < R; ++r) {
    const std::vector<uint32_t> n = dithered_counts(p, 24, rng());
    for (size_t i = 0; i < 40; ++i) {
      s[i] += n[i];
      s2[i] += double(n[i]) * n[i];
    }
  }
  for (size_t i = 0; i < 40; ++i) {
    const double mean = s[i] / R, var = std::max(0.0, s2[i] / R - mean * mean), se = std::sqrt(var / R);
    EXPECT_NEAR(mean, 24 * p[i] / total, 5 * se + 1e-12) << "light " << i;
  }
}

// The estimator is unbiased when, for every light with p > 0, the expected total weight of the paths
// started on it is K (the sets): a path of a cluster whose ideal count B P_c is below one weighs
// K / (B P_c P(l | c)), so the cluster's expected count must be B P_c exactly (docs/IGI.md, "Weights"). Over refinement seeds
// (fresh counts and paths each), with a budget of 8 paths over 15 lights (most lights below one path).
// Per light: |mean - K| < 5 standard errors (two-sided false-positive rate 5.7e-7 each; 15 lights x 4
// cases: about 3e-5).
void expect_unbiased_weights(VplCounts mode, bool clustered) {
  const Scene scene = load_scene("builtin:default");
  const Accel accel(scene);
  const LightClusters clusters = clustered ? bvh_cut_clusters(scene, 4) : per_light_clusters(scene.lights.size());
  const std::vector<double> p = light_powers(scene);
  VplSettings vs;
  vs.paths = 8;
  vs.sets = 9;
  vs.max_depth = 1;  // the paths' first VPLs only
  vs.seed = 17;
  vs.counts = mode;
  constexpr int R = 4096;
  const size_t L = scene.lights.size();
  std::vector<double> s(L, 0.0), s2(L, 0.0);
  for (int r = 1; r <= R; ++r) {
    vs.refinement = uint32_t(r);
    const VplFrame f = generate_vpls(scene, accel, clusters, p, vs);
    std::vector<double> w(L, 0.0);
    size_t paths = 0;
    for (const auto& set : f.sets)
      for (const Vpl& v : set)
        if (v.on_light()) {
          w[v.light] += double(v.weight);
          ++paths;
        }
    if (mode == VplCounts::ErrorDiffusion) {
      ASSERT_EQ(paths, vs.paths) << "every path leaves its light's VPL";
    }
    ASSERT_EQ(paths, [&] { size_t n = 0; for (uint32_t c : f.cluster_paths) n += c; return n; }()) << "every path leaves its light's VPL";
    for (size_t l = 0; l < L; ++l) {
      s[l] += w[l];
      s2[l] += w[l] * w[l];
    }
  }
  const double K = vs.sets;
  for (size_t l = 0; l < L; ++l) {
    const double mean = s[l] / R, var = std::max(0.0, (s2[l] - R * mean * mean) / (R - 1));
    const double se = std::sqrt(var / R);
    EXPECT_NEAR(mean, K, 5 * se + 1e-9 * K)
        << (mode == VplCounts::Dithered ? "dithered" : "error diffusion") << (clustered ? ", 4 clusters" : "")
        << ": light " << l << " with ideal share " << vs.paths * p[l] / std::accumulate(p.begin(), p.end(), 0.0)
        << " paths; expected total weight " << K << ", got " << mean << " +- " << se;
  }
}

TEST(VplWeights, UnbiasedWithErrorDiffusion) {
  expect_unbiased_weights(VplCounts::ErrorDiffusion, false);
  expect_unbiased_weights(VplCounts::ErrorDiffusion, true);
}

TEST(VplWeights, UnbiasedWithDitheredCounts) {
  expect_unbiased_weights(VplCounts::Dithered, false);
  expect_unbiased_weights(VplCounts::Dithered, true);
}

// ---------------------------------------------------------------------------------------------------
// b. Stability: changing one light's probability keeps every other light's first min(n, m) paths.

struct StabilityTally {
  size_t clusters_compared = 0, count_changed = 0, vpls_compared = 0;
};

void check_stability(const Scene& scene, const Accel& accel, const LightClusters& clusters, VplCounts mode,
                     StabilityTally& tally) {
  const size_t L = scene.lights.size();
  const std::vector<uint32_t> cluster_of = clusters.cluster_of(L);
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  VplSettings vs;
  vs.paths = 150;
  vs.sets = 9;
  vs.max_depth = 5;
  vs.seed = 3;
  vs.counts = mode;
  for (int base = 0; base < 2; ++base) {
    std::vector<double> p = base == 0 ? light_powers(scene) : std::vector<double>(L);
    if (base == 1)
      for (double& v : p) v = u(rng);
    const VplFrame a = generate_vpls(scene, accel, clusters, p, vs);
    const auto ia = index_vpls(a);
    const double total_a = std::accumulate(p.begin(), p.end(), 0.0);
    for (uint32_t j : {0u, 7u, 13u})
      for (double factor : {0.25, 2.0, 6.0, 0.0})
        for (bool renormalise : {false, true}) {
          std::vector<double> q = p;
          q[j] *= factor;
          if (renormalise) {
            const double t = std::accumulate(q.begin(), q.end(), 0.0);
            for (double& v : q) v /= t;
          }
          const double total_b = std::accumulate(q.begin(), q.end(), 0.0);
          const VplFrame b = generate_vpls(scene, accel, clusters, q, vs);
          const auto ib = index_vpls(b);
          const std::string what = "light " + std::to_string(j) + " x " + std::to_string(factor) +
                                   (renormalise ? " renormalised" : "") + ", base " + std::to_string(base);
          for (uint32_t c = 0; c < clusters.size(); ++c) {
            if (c == cluster_of[j]) continue;
            const uint32_t n = a.cluster_paths[c], m = b.cluster_paths[c];
            ++tally.clusters_compared;
            if (n != m) ++tally.count_changed;
            // The first min(n, m) paths: the same VPLs (same generations, same fields, same set)
            for (const auto& [key, pa] : ia) {
              const auto [kc, kp, kg] = key;
              if (kc != c) continue;
              const auto it = ib.find(key);
              if (kp >= std::min(n, m)) {
                if (n == m) {
                  EXPECT_TRUE(it == ib.end()) << what << ": VPL past the count";
                }
                continue;
              }
              ASSERT_TRUE(it != ib.end()) << what << ": cluster " << c << " path " << kp << " generation " << kg << " lost";
              EXPECT_TRUE(same_vpl(*pa.vpl, *it->second.vpl))
                  << what << ": cluster " << c << " path " << kp << " generation " << kg;
              EXPECT_EQ(pa.set, it->second.set) << what << ": cluster " << c << " path " << kp << " moved set";
              ++tally.vpls_compared;
              // Unchanged count: the weight too (it follows the count and, below one path, the share)
              if (n == m) {
                double ideal_a = 0, ideal_b = 0;
                for (uint32_t l : clusters.cluster(c)) {
                  ideal_a += vs.paths * p[l] / total_a;
                  ideal_b += vs.paths * q[l] / total_b;
                }
                if (ideal_a >= 1.001 && ideal_b >= 1.001) {
                  EXPECT_NEAR(pa.vpl->weight, it->second.vpl->weight, 1e-5f * pa.vpl->weight)
                      << what << ": cluster " << c << " path " << kp;
                }
              }
            }
            for (const auto& [key, pb] : ib) {
              const auto [kc, kp, kg] = key;
              if (kc == c && kp < std::min(n, m)) {
                EXPECT_TRUE(ia.count(key)) << what << ": cluster " << c << " path " << kp << " gained generation " << kg;
              }
            }
          }
        }
  }
}

TEST(VplStability, OtherLightsKeepTheirPaths) {
  const Scene scene = load_scene("builtin:default");
  const Accel accel(scene);
  StabilityTally t;
  check_stability(scene, accel, per_light_clusters(scene.lights.size()), VplCounts::Dithered, t);
  check_stability(scene, accel, per_light_clusters(scene.lights.size()), VplCounts::ErrorDiffusion, t);
  // The test must have seen counts change (error diffusion shifts them after the changed light) and
  // many VPLs compared.
  EXPECT_GT(t.count_changed, 20u);
  EXPECT_GT(t.vpls_compared, 10000u);
}

TEST(VplStability, OtherClustersKeepTheirPaths) {
  const Scene scene = load_scene("builtin:default");
  const Accel accel(scene);
  const LightClusters clusters = bvh_cut_clusters(scene, 4);
  ASSERT_GE(clusters.size(), 3u);
  StabilityTally t;
  check_stability(scene, accel, clusters, VplCounts::Dithered, t);
  check_stability(scene, accel, clusters, VplCounts::ErrorDiffusion, t);
  EXPECT_GT(t.count_changed, 5u);
  EXPECT_GT(t.vpls_compared, 5000u);
}

// Per-light seeds: the same distribution gives the same VPLs; a different seed or refinement index
// gives different ones (the comparisons above can fail).
TEST(VplStability, SeedAndRefinementChangeThePaths) {
  const Scene scene = load_scene("builtin:default");
  const Accel accel(scene);
  const LightClusters clusters = per_light_clusters(scene.lights.size());
  const std::vector<double> p = light_powers(scene);
  VplSettings vs;
  vs.paths = 64;
  const VplFrame a = generate_vpls(scene, accel, clusters, p, vs);
  const VplFrame a2 = generate_vpls(scene, accel, clusters, p, vs);
  const auto ia = index_vpls(a), ia2 = index_vpls(a2);
  ASSERT_EQ(ia.size(), ia2.size());
  for (const auto& [key, v] : ia) {
    ASSERT_TRUE(ia2.count(key));
    EXPECT_TRUE(same_vpl(*v.vpl, *ia2.at(key).vpl));
  }
  for (int change = 0; change < 2; ++change) {
    VplSettings vb = vs;
    if (change == 0) vb.seed = 1;
    else vb.refinement = 1;
    const VplFrame b = generate_vpls(scene, accel, clusters, p, vb);  // ib points into b
    const auto ib = index_vpls(b);
    size_t same = 0, compared = 0;
    for (const auto& [key, v] : ia)
      if (ib.count(key) && std::get<2>(key) == 0) {
        ++compared;
        same += same_bits(v.vpl->p, ib.at(key).vpl->p) ? 1 : 0;
      }
    EXPECT_GT(compared, 20u);
    // Point and spot lights put every first VPL on the light itself: compare the bounced ones instead
    size_t moved = 0;
    for (const auto& [key, v] : ia)
      if (ib.count(key) && std::get<2>(key) >= 1) moved += same_bits(v.vpl->p, ib.at(key).vpl->p) ? 0 : 1;
    EXPECT_GT(moved, 20u) << (change == 0 ? "seed" : "refinement") << " did not change the paths";
  }
}

// ---------------------------------------------------------------------------------------------------
// The smoothed light PDF: the running average of the first frames, then alpha; the fast attack.

FrameEstimate estimate_of(std::initializer_list<std::pair<double, uint64_t>> share_hits) {
  FrameEstimate e(share_hits.size());
  size_t i = 0;
  for (auto [share, hits] : share_hits) {
    e.sum[i] = int64_t(share * 1e6 * kCreditScale);
    e.hits[i] = hits;
    e.samples[i] = hits;
    ++i;
  }
  e.paths = 1000;
  return e;
}

// Exact values: the first update takes the estimate, later ones mix with alpha = 0.1; with the attack a
// light whose fresh share (0.30, 400 hits: relative noise 5%) is far above its smoothed one (0.03) is
// lifted to it, and the rest renormalised; one within its noise (0.12 against 0.10, 100 hits: 1.7 of
// its standard errors, under z = 2) is not; too few hits (4) never lift; release follows alpha.
TEST(LightPdf, SmoothingAndFastAttack) {
  const std::vector<float> start{1, 1, 1};
  LightPdf a(start), b(start);
  for (int k = 0; k < 20; ++k) {
    a.update(estimate_of({{0.9, 900}, {0.1, 100}, {0.0, 0}}), 0.1);
    b.update(estimate_of({{0.9, 900}, {0.1, 100}, {0.0, 0}}), 0.1);
  }
  EXPECT_NEAR(a.p()[0], 0.9, 1e-9);
  EXPECT_NEAR(a.p()[2], 0.0, 1e-9);
  const PdfAttack attack;
  // Light 2 appears with 30% of the fresh estimate
  a.update(estimate_of({{0.6, 600}, {0.1, 100}, {0.3, 400}}), 0.1, &attack);
  b.update(estimate_of({{0.6, 600}, {0.1, 100}, {0.3, 400}}), 0.1);
  EXPECT_EQ(a.lifted(), 1u);
  EXPECT_EQ(b.lifted(), 0u);
  const double sum = 0.1 * 0.6 + 0.9 * 0.9 + 0.1 * 0.1 + 0.9 * 0.1 + 0.3;
  EXPECT_NEAR(a.p()[2], 0.3 / sum, 1e-9);
  EXPECT_NEAR(b.p()[2], 0.03, 1e-9);
  EXPECT_NEAR(a.p()[0] + a.p()[1] + a.p()[2], 1.0, 1e-12);
  // Within the noise: not lifted
  LightPdf c(start);
  for (int k = 0; k < 20; ++k) c.update(estimate_of({{0.9, 900}, {0.1, 100}, {0.0, 0}}), 0.1);
  c.update(estimate_of({{0.88, 880}, {0.12, 100}, {0.0, 0}}), 0.1, &attack);
  EXPECT_EQ(c.lifted(), 0u);
  // Too few hits: not lifted however large the jump
  LightPdf d(start);
  for (int k = 0; k < 20; ++k) d.update(estimate_of({{0.9, 900}, {0.1, 100}, {0.0, 0}}), 0.1);
  d.update(estimate_of({{0.5, 500}, {0.1, 100}, {0.4, 4}}), 0.1, &attack);
  EXPECT_EQ(d.lifted(), 0u);
  EXPECT_NEAR(d.p()[2], 0.04, 1e-9);
  // Release: light 2 gone from the estimate falls by (1 - alpha) a frame
  const double before = a.p()[2];
  a.update(estimate_of({{0.9, 900}, {0.1, 100}, {0.0, 0}}), 0.1);
  EXPECT_NEAR(a.p()[2], 0.9 * before, 1e-9);
}

// ---------------------------------------------------------------------------------------------------
// c. One frame of latency: frame k's VPLs come from the PDF left by frame k - 1.

TEST(IgiLatency, FrameVplsComeFromThePreviousFramesEstimate) {
  Scene scene = load_scene("builtin:default");
  RenderOptions o = small_igi_options(64, 48);
  o.igi.vpl_paths = 256;          // enough paths for the counts to follow the PDF
  o.igi.estimate_fraction = 0.25;
  o.igi.alpha = 0.3;              // the running average for frames 0-2, then alpha
  o.igi.vpl_hold = 0;             // the counts from exactly the distribution (no shares held from frame to frame)
  FrameRenderer fr(scene, o);
  const CameraDesc& pose = camera(scene, "doorway");
  const LightClusters clusters = per_light_clusters(scene.lights.size());
  const VplSettings vs = frame_vpl_settings(o);
  const size_t L = scene.lights.size();

  // The initial PDF: half power, half uniform
  {
    const std::vector<double> pw = light_powers(scene);
    const double tp = std::accumulate(pw.begin(), pw.end(), 0.0);
    const auto P = fr.light_pdf();
    ASSERT_EQ(P.size(), L);
    for (size_t i = 0; i < L; ++i) EXPECT_NEAR(P[i], 0.5 * pw[i] / tp + 0.5 / double(L), 1e-6) << "light " << i;
  }

  std::vector<double> prev_before;
  size_t stale_would_differ = 0;
  for (int k = 0; k < 6; ++k) {
    const std::vector<double> before(fr.light_pdf().begin(), fr.light_pdf().end());
    const std::vector<double> dist = fr.vpl_distribution(), direct = fr.direct_distribution();
    EXPECT_EQ(fr.vpl_distribution(), dist) << "asking for the distribution must not change it";
    ASSERT_EQ(direct.size(), L) << "the direct budget is on by default";
    EXPECT_TRUE(std::equal(before.begin(), before.end(), fr.light_pdf().begin()));
    if (k >= 1) {
      EXPECT_NE(before, prev_before) << "frame " << k - 1 << " did not update the PDF";
    }
    EXPECT_NEAR(std::accumulate(dist.begin(), dist.end(), 0.0), 1.0, 1e-9);

    // The counts' hysteresis: the previous frame's counts (the same seeds) go in
    const std::vector<uint32_t> previous = fr.last_vpls().cluster_paths, previous_direct = fr.last_vpls().cluster_direct;
    VplSettings vk = vs;
    if (k >= 1) vk.previous_counts = previous;
    if (k >= 1) vk.direct_previous_counts = previous_direct;
    vk.direct = o.igi.vpl_direct;
    vk.direct_p = direct;

    fr.render_frame(pose);

    const VplFrame expected = generate_vpls(scene, fr.accel(), clusters, dist, vk);
    const VplFrame& got = fr.last_vpls();
    EXPECT_EQ(got.cluster_paths, expected.cluster_paths) << "frame " << k;
    EXPECT_EQ(got.light_paths, expected.light_paths) << "frame " << k;
    EXPECT_EQ(got.light_direct, expected.light_direct) << "frame " << k;
    ASSERT_EQ(got.sets.size(), expected.sets.size());
    for (size_t s = 0; s < got.sets.size(); ++s) {
      ASSERT_EQ(got.sets[s].size(), expected.sets[s].size()) << "frame " << k << " set " << s;
      for (size_t i = 0; i < got.sets[s].size(); ++i) {
        EXPECT_TRUE(same_bits(got.sets[s][i].p, expected.sets[s][i].p)) << "frame " << k << " set " << s << " VPL " << i;
        EXPECT_TRUE(same_bits(got.sets[s][i].weight, expected.sets[s][i].weight)) << "frame " << k << " set " << s;
      }
    }

    // The update after the frame: P = a P_est + (1 - a) P_before with a = max(alpha, 1 / (k + 1)) for
    // the k-th estimate folded in (every frame here credits something: k is the frame index)
    const FrameEstimate& est = fr.last_estimate();
    ASSERT_EQ(est.sum.size(), L);
    EXPECT_GT(est.paths, 0u);
    const int64_t total = est.total();
    ASSERT_GT(total, 0) << "frame " << k << " credited nothing";
    const auto after = fr.light_pdf();
    // At a still pose the frames average (still_average: alpha falls as 1 / (1 / alpha + k)); the
    // first frames average anyway (1 / (k + 1)), and no fast attack lifts a light that is not moving
    const double a = std::max(k == 0 ? o.igi.alpha : 1.0 / (1.0 / o.igi.alpha + double(k)), 1.0 / double(k + 1));
    for (size_t i = 0; i < L; ++i)
      EXPECT_NEAR(after[i], a * (double(est.sum[i]) / double(total)) + (1 - a) * before[i], 1e-15)
          << "frame " << k << " light " << i;
    // pdf_change is the total-variation distance between the PDF before and after, 1/2 sum |after - before|
    double tv = 0;
    for (size_t i = 0; i < L; ++i) tv += std::abs(after[i] - before[i]);
    EXPECT_NEAR(fr.stats().pdf_change, 0.5 * tv, 1e-12) << "frame " << k;
    EXPECT_GT(fr.stats().pdf_change, 0.0) << "frame " << k;

    // Discrimination: VPLs placed from the PDF after this frame would differ (in some frame)
    VplSettings vn = vs;
    vn.previous_counts = got.cluster_paths;
    const VplFrame next = generate_vpls(scene, fr.accel(), clusters, fr.vpl_distribution(), vn);
    if (next.cluster_paths != got.cluster_paths) ++stale_would_differ;
    prev_before = before;
  }
  EXPECT_GE(stale_would_differ, 2u) << "the PDF barely moved: the test cannot tell the latency apart";
}

// ---------------------------------------------------------------------------------------------------
// d. The discontinuity filter on hand-made G-buffers

GBuffer uniform_gbuffer(int w, int h) {
  GBuffer g;
  g.resize(w, h);
  for (size_t i = 0; i < g.depth.size(); ++i) {
    g.depth[i] = 2.0f;
    g.normal[i] = Vec3f(0, 0, 1);
    g.material[i] = 0;
    g.albedo[i] = Vec3f(1.0f);
    g.irradiance[i] = Vec3f(1.0f);
    g.emission[i] = Vec3f(0.0f);
  }
  return g;
}

// Points on planes z = depth facing +z (so a depth step is a step between parallel planes).
Image filtered(GBuffer g, int n) {
  for (size_t i = 0; i < g.depth.size(); ++i) g.position[i] = Vec3f(0, 0, g.depth[i]);
  Image out(g.width, g.height, Vec3f(-1.0f));
  FilterSettings fs;
  fs.n = n;
  discontinuity_filter(g, fs, 0, g.height, out);
  return out;
}

constexpr int kW = 10, kH = 7;

// Left half (x < 5) one way, right half the other; expects every pixel to keep its own side's value.
void expect_halves(const Image& out, const Vec3f& left, const Vec3f& right, const char* what) {
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const Vec3f want = x < kW / 2 ? left : right;
      EXPECT_TRUE(same_bits(out.at(x, y), want))
          << what << ": pixel (" << x << ", " << y << ") = " << out.at(x, y).x << ", want " << want.x;
    }
}

TEST(IgiFilter, DepthEdgeIsKept) {
  GBuffer g = uniform_gbuffer(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      g.depth[g.index(x, y)] = x < kW / 2 ? 1.0f : 5.0f;
      g.irradiance[g.index(x, y)] = Vec3f(x < kW / 2 ? 1.0f : 9.0f);
    }
  expect_halves(filtered(g, 3), Vec3f(1.0f), Vec3f(9.0f), "depth edge, 3x3");
  expect_halves(filtered(g, 5), Vec3f(1.0f), Vec3f(9.0f), "depth edge, 5x5");
  // Within the depth tolerance the same layout blurs across the edge (the filter does average)
  for (int y = 0; y < kH; ++y)
    for (int x = kW / 2; x < kW; ++x) g.depth[g.index(x, y)] = 1.01f;
  const Image blurred = filtered(g, 3);
  EXPECT_FLOAT_EQ(blurred.at(kW / 2 - 1, 3).x, (6 * 1.0f + 3 * 9.0f) / 9);
  EXPECT_FLOAT_EQ(blurred.at(kW / 2, 3).x, (3 * 1.0f + 6 * 9.0f) / 9);
}

TEST(IgiFilter, GrazingWallIsAveragedAlongItsPlane) {
  // A wall seen at a grazing angle: its depth grows 40% from pixel to pixel, but every point lies on
  // the plane z = 0 it faces, so the 3x3 mean is taken; the same depths on parallel planes (a step
  // along the normal at every pixel) are kept apart.
  GBuffer g = uniform_gbuffer(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const size_t i = g.index(x, y);
      g.depth[i] = std::pow(1.4f, float(x));
      g.position[i] = Vec3f(float(x), float(y), 0.0f);
      g.irradiance[i] = Vec3f((x + y) % 2 ? 3.0f : 1.0f);
    }
  Image out(kW, kH, Vec3f(-1.0f));
  FilterSettings fs;
  discontinuity_filter(g, fs, 0, kH, out);
  EXPECT_NEAR(out.at(4, 3).x, (5 * 3.0f + 4 * 1.0f) / 9, 1e-6f);  // (4 + 3) odd: the centre is a 3
  EXPECT_NEAR(out.at(5, 3).x, (5 * 1.0f + 4 * 3.0f) / 9, 1e-6f);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) g.position[g.index(x, y)] = Vec3f(float(x), float(y), g.depth[g.index(x, y)]);
  discontinuity_filter(g, fs, 0, kH, out);
  // Only the column above and below (same depth, same plane) is averaged in
  EXPECT_NEAR(out.at(4, 3).x, (3.0f + 2 * 1.0f) / 3, 1e-6f);
  EXPECT_NEAR(out.at(5, 3).x, (1.0f + 2 * 3.0f) / 3, 1e-6f);
}

TEST(IgiFilter, TextureEdgeIsKept) {
  // Same surface, uniform demodulated irradiance, albedo 0.2 | 0.8: the filter averages the irradiance
  // only, so the texture stays sharp.
  GBuffer g = uniform_gbuffer(kW, kH);
  const float E = 1.5f;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      g.albedo[g.index(x, y)] = Vec3f(x < kW / 2 ? 0.2f : 0.8f);
      g.irradiance[g.index(x, y)] = Vec3f(E);
    }
  expect_halves(filtered(g, 3), Vec3f(0.2f) * Vec3f(E), Vec3f(0.8f) * Vec3f(E), "texture edge");
}

TEST(IgiFilter, MaterialAndNormalEdgesAreKept) {
  GBuffer g = uniform_gbuffer(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      g.material[g.index(x, y)] = x < kW / 2 ? 3u : 4u;
      g.irradiance[g.index(x, y)] = Vec3f(x < kW / 2 ? 1.0f : 9.0f);
    }
  expect_halves(filtered(g, 3), Vec3f(1.0f), Vec3f(9.0f), "material edge");
  g = uniform_gbuffer(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      g.normal[g.index(x, y)] = x < kW / 2 ? Vec3f(0, 0, 1) : normalize(Vec3f(1, 0, 1));  // 45 degrees apart
      g.irradiance[g.index(x, y)] = Vec3f(x < kW / 2 ? 1.0f : 9.0f);
    }
  expect_halves(filtered(g, 3), Vec3f(1.0f), Vec3f(9.0f), "normal edge");
}

TEST(IgiFilter, UniformSurfaceIsTheWindowMean) {
  GBuffer g = uniform_gbuffer(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) g.irradiance[g.index(x, y)] = Vec3f((x + y) % 2 == 0 ? 1.0f : 3.0f, 2.0f, 0.0f);
  for (int n : {3, 5}) {
    const Image out = filtered(g, n);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        double s = 0;
        int count = 0;
        for (int yy = std::max(0, y - n / 2); yy <= std::min(kH - 1, y + n / 2); ++yy)
          for (int xx = std::max(0, x - n / 2); xx <= std::min(kW - 1, x + n / 2); ++xx) {
            s += (xx + yy) % 2 == 0 ? 1.0 : 3.0;
            ++count;
          }
        EXPECT_FLOAT_EQ(out.at(x, y).x, float(s / count)) << n << "x" << n << " pixel (" << x << ", " << y << ")";
        EXPECT_FLOAT_EQ(out.at(x, y).y, 2.0f);
        EXPECT_EQ(out.at(x, y).z, 0.0f);
      }
    if (n == 3) {
      EXPECT_FLOAT_EQ(out.at(4, 3).x, (5 * 3.0f + 4 * 1.0f) / 9);  // interior: the full 3x3 window
    }
  }
  // n = 1: no averaging
  const Image one = filtered(g, 1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) EXPECT_TRUE(same_bits(one.at(x, y), g.irradiance[g.index(x, y)]));
}

TEST(IgiFilter, EmissionIsUnfilteredAndEmptyPixelsAreSkipped) {
  GBuffer g = uniform_gbuffer(kW, kH);
  // A pixel with no shading point (the sky) holding a huge irradiance that must not leak, and one
  // seeing an emitter.
  const size_t sky = g.index(3, 3);
  g.material[sky] = kInvalidId;
  g.depth[sky] = kInfinity;
  g.irradiance[sky] = Vec3f(1000.0f);
  g.emission[sky] = Vec3f(0.5f);
  g.emission[g.index(6, 3)] = Vec3f(4.0f);
  const Image out = filtered(g, 3);
  EXPECT_TRUE(same_bits(out.at(3, 3), Vec3f(0.5f)));
  EXPECT_TRUE(same_bits(out.at(6, 3), Vec3f(5.0f)));
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      if (!(x == 3 && y == 3) && !(x == 6 && y == 3)) {
        EXPECT_TRUE(same_bits(out.at(x, y), Vec3f(1.0f))) << x << ", " << y;
      }
  // Rows filtered in separate calls give the same image.
  Image parts(kW, kH, Vec3f(-1.0f));
  FilterSettings fs;
  for (int y0 = 0; y0 < kH; y0 += 2) discontinuity_filter(g, fs, y0, std::min(kH, y0 + 2), parts);
  EXPECT_EQ(differing_pixels(parts, out), 0u);
}

// ---------------------------------------------------------------------------------------------------
// h. Clusters

TEST(IgiClusters, PathsStayInsideTheirClusters) {
  Scene scene = load_scene("builtin:default");
  for (uint32_t count : {1u, 4u, 6u, 100u}) {
    const LightClusters clusters = bvh_cut_clusters(scene, count);
    // A partition of the lights
    std::vector<int> seen(scene.lights.size(), 0);
    for (uint32_t l : clusters.lights) ++seen[l];
    for (size_t l = 0; l < seen.size(); ++l) EXPECT_EQ(seen[l], 1) << "light " << l << " with " << count << " clusters";
    EXPECT_EQ(clusters.size(), std::min<size_t>(count, scene.lights.size())) << count;

    RenderOptions o = small_igi_options(32, 24);
    o.igi.clusters = count;
    o.igi.vpl_paths = 40;
    FrameRenderer fr(scene, o);
    const std::vector<uint32_t> cluster_of = clusters.cluster_of(scene.lights.size());
    for (int f = 0; f < 3; ++f) {
      fr.render_frame(camera(scene, "doorway"));
      const VplFrame& v = fr.last_vpls();
      ASSERT_EQ(v.cluster_paths.size(), clusters.size());
      ASSERT_EQ(v.path_lights.size(), clusters.size());
      // Dithered counts: the budget in expectation, within a few paths here (at most one per cluster)
      const uint32_t total = std::accumulate(v.cluster_paths.begin(), v.cluster_paths.end(), 0u);
      EXPECT_LE(std::abs(int(total) - int(o.igi.vpl_paths)), int(clusters.size())) << count << " clusters";
      EXPECT_EQ(std::accumulate(v.light_paths.begin(), v.light_paths.end(), 0u), total);
      std::vector<uint32_t> per_light(scene.lights.size(), 0);
      for (uint32_t c = 0; c < clusters.size(); ++c) {
        EXPECT_EQ(v.path_lights[c].size(), v.cluster_paths[c]) << "cluster " << c;
        for (uint32_t l : v.path_lights[c]) {
          EXPECT_EQ(cluster_of[l], c) << "a path of cluster " << c << " started on light " << l;
          ++per_light[l];
        }
      }
      EXPECT_EQ(per_light, v.light_paths);
      for (const auto& set : v.sets)
        for (const Vpl& vpl : set) {
          EXPECT_EQ(cluster_of[vpl.light], vpl.cluster);
          EXPECT_LT(vpl.path, (vpl.direct ? v.cluster_direct : v.cluster_paths)[vpl.cluster]);
        }
    }
  }
}

}  // namespace
}  // namespace candela
