// How the frame's VPLs are dealt (integrators/igi/vpl.h). The direct budget's light VPLs
// (VplSettings::direct, --vpl-direct): dealt apart from the paths, each a point on its light, while the
// paths leave VPLs from their first bounce on. Unbiased weights, the paths unchanged but for their
// light VPLs, and in the frame loop every light that matters lit in every frame (without the budget,
// lights below one path are lit only in some). The copies (VplSettings::copies, --vpl-accept's
// candidates): unbiased, and the counts of one copy.
//
// Statistical tests use fixed seeds and state their false-positive rate (normal approximation).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>
#include <vector>

#include "accel/accel.h"
#include "integrators/igi/vpl.h"
#include "render/frame_renderer.h"
#include "scene/loaders.h"

namespace candela {
namespace {

std::vector<double> powers_of(const Scene& scene) {
  std::vector<double> p(scene.lights.size());
  for (size_t l = 0; l < p.size(); ++l) p[l] = double(light_power(scene, scene.lights[l]));
  return p;
}

VplSettings direct_settings(std::span<const double> p, uint32_t direct) {
  VplSettings vs;
  vs.paths = 6;
  vs.sets = 9;
  vs.max_depth = 3;
  vs.seed = 23;
  vs.direct = direct;
  vs.direct_p = p;
  return vs;
}

// For every light, the expected total weight of its light VPLs is K (the sets): each weighs
// K / (n P(l | c)) when its cluster's ideal count D P_c is at least one, K / (D P_c P(l | c)) below.
// Over 4096 refinement seeds, 10 light VPLs (or paths) over builtin:default's lights (most below
// one), per light |mean - K| < 5 standard errors (false-positive rate 5.7e-7 per light; about 6e-5
// for the 4 x 15 lights). With the direct budget no path leaves a light VPL of its own; with copies,
// each dealt path is traced `copies` times with 1/copies of its weight.
void expect_light_weights_unbiased(uint32_t direct, uint32_t copies) {
  const Scene scene = load_scene("builtin:default");
  const Accel accel(scene);
  const std::vector<double> p = powers_of(scene);
  const size_t L = scene.lights.size();
  ASSERT_GE(L, 10u);
  for (bool clustered : {false, true}) {
    const LightClusters clusters = clustered ? bvh_cut_clusters(scene, 4) : per_light_clusters(L);
    VplSettings vs = direct_settings(p, direct);
    if (direct == 0) vs.paths = 10;
    vs.copies = copies;
    constexpr int R = 4096;
    std::vector<double> s(L, 0.0), s2(L, 0.0);
    size_t light_vpls = 0;
    for (int r = 1; r <= R; ++r) {
      vs.refinement = uint32_t(r);
      const VplFrame f = generate_vpls(scene, accel, clusters, p, vs);
      std::vector<double> w(L, 0.0);
      for (const auto& set : f.sets)
        for (const Vpl& v : set) {
          if (direct > 0) {
            ASSERT_EQ(v.direct, v.on_light()) << "a path left a light VPL, or a direct one is not on its light";
          }
          if (v.on_light()) w[v.light] += double(v.weight), ++light_vpls;
        }
      for (size_t l = 0; l < L; ++l) s[l] += w[l], s2[l] += w[l] * w[l];
    }
    EXPECT_GT(light_vpls, size_t(R) * 8 * (direct > 0 ? 1 : copies));  // about 10 (times the copies) a frame
    const double K = vs.sets;
    for (size_t l = 0; l < L; ++l) {
      const double mean = s[l] / R, var = std::max(0.0, (s2[l] - R * mean * mean) / (R - 1)), se = std::sqrt(var / R);
      EXPECT_NEAR(mean, K, 5 * se + 1e-9 * K)
          << (clustered ? "4 clusters" : "per light") << ", direct " << direct << ", copies " << copies << ": light " << l;
    }
  }
}

TEST(VplDirect, LightVplWeightsAreUnbiased) { expect_light_weights_unbiased(10, 1); }

TEST(VplCopies, PathWeightsAreUnbiased) { expect_light_weights_unbiased(0, 4); }

// Copies (--vpl-accept's candidates) deal the counts of one copy, hysteresis included: over a run of
// frames whose shares wander, each cluster's traced paths are always the copies times its count with
// one copy, and the same lights start them.
TEST(VplCopies, CountsMoveAsWithOneCopy) {
  const Scene scene = load_scene("builtin:default");
  const Accel accel(scene);
  const std::vector<double> p0 = powers_of(scene);
  const LightClusters clusters = per_light_clusters(scene.lights.size());
  std::vector<uint32_t> prev1, prev4;
  size_t moved = 0;
  for (int f = 0; f < 24; ++f) {
    std::vector<double> p = p0;
    for (size_t l = 0; l < p.size(); ++l) p[l] *= 1 + 0.3 * std::sin(0.7 * f + double(l));
    VplSettings one = direct_settings(p, 0), four = one;
    one.paths = four.paths = 12;
    four.copies = 4;
    one.previous_counts = prev1;
    four.previous_counts = prev4;
    const VplFrame a = generate_vpls(scene, accel, clusters, p, one), b = generate_vpls(scene, accel, clusters, p, four);
    ASSERT_EQ(a.cluster_paths.size(), b.cluster_paths.size());
    for (size_t c = 0; c < a.cluster_paths.size(); ++c) {
      EXPECT_EQ(b.cluster_paths[c], 4 * a.cluster_paths[c]) << "frame " << f << " cluster " << c;
      EXPECT_EQ(b.light_paths[c], 4 * a.light_paths[c]) << "frame " << f << " light " << c;
    }
    if (!prev1.empty() && prev1 != a.cluster_paths) ++moved;
    prev1 = a.cluster_paths;
    prev4 = b.cluster_paths;
  }
  EXPECT_GT(moved, 5u) << "the counts never moved: the test cannot tell";
}

// With the budget, each path leaves exactly the VPLs it left without it, bit for bit and in the same
// set, except its light VPL; the light VPLs number what the direct counts say, per cluster and light.
TEST(VplDirect, PathsAreTheSameButForTheirLightVpls) {
  const Scene scene = load_scene("builtin:default");
  const Accel accel(scene);
  const std::vector<double> p = powers_of(scene);
  const LightClusters clusters = per_light_clusters(scene.lights.size());
  using Key = std::tuple<uint32_t, uint32_t, uint8_t>;  // cluster, path, generation
  size_t compared = 0;
  for (uint32_t r = 0; r < 8; ++r) {
    VplSettings off = direct_settings(p, 0), on = direct_settings(p, 24);
    off.refinement = on.refinement = r;
    const VplFrame a = generate_vpls(scene, accel, clusters, p, off), b = generate_vpls(scene, accel, clusters, p, on);
    EXPECT_EQ(a.cluster_paths, b.cluster_paths);
    EXPECT_TRUE(a.cluster_direct.empty());
    ASSERT_EQ(b.cluster_direct.size(), clusters.size());
    std::map<Key, std::pair<size_t, const Vpl*>> in_a;
    for (size_t s = 0; s < a.sets.size(); ++s)
      for (const Vpl& v : a.sets[s])
        if (!v.on_light()) in_a[{v.cluster, v.path, v.generation}] = {s, &v};
    size_t path_vpls = 0;
    std::vector<uint32_t> per_cluster(clusters.size(), 0), per_light(scene.lights.size(), 0);
    for (size_t s = 0; s < b.sets.size(); ++s)
      for (const Vpl& v : b.sets[s]) {
        if (v.direct) {
          ++per_cluster[v.cluster];
          ++per_light[v.light];
          continue;
        }
        ++path_vpls;
        const auto it = in_a.find({v.cluster, v.path, v.generation});
        ASSERT_NE(it, in_a.end()) << "a path VPL appeared with the direct budget";
        const Vpl& w = *it->second.second;
        EXPECT_EQ(it->second.first, s);
        EXPECT_EQ(std::bit_cast<uint32_t>(v.weight), std::bit_cast<uint32_t>(w.weight));
        EXPECT_TRUE(v.p == w.p && v.alpha == w.alpha && v.light == w.light);
        ++compared;
      }
    EXPECT_EQ(path_vpls, in_a.size()) << "a path VPL is missing with the direct budget";
    EXPECT_EQ(per_cluster, b.cluster_direct);
    EXPECT_EQ(per_light, b.light_direct);
    EXPECT_EQ(std::accumulate(per_cluster.begin(), per_cluster.end(), 0u) + path_vpls, b.vpl_count);
  }
  EXPECT_GT(compared, 50u);
}

// The frame loop: a budget of 3 paths for builtin:default's 15 lights, and a direct budget of 24.
// In every frame every light the previous frames' PDF puts above the threshold has a light VPL (it
// gets a whole one: 24 >= the lights). Without the direct budget, lights below one path have one only
// in some frames: the check fails there (the test's own control).
TEST(VplDirect, EveryLightThatMattersIsLitInEveryFrame) {
  Scene scene = load_scene("builtin:default");
  const CameraDesc pose = scene.cameras.front();
  auto run = [&](uint32_t direct) {
    RenderOptions o;
    o.width = 48;
    o.height = 36;
    o.tile_size = 16;
    o.integrator = IntegratorKind::Igi;
    o.igi.vpl_paths = 3;
    o.igi.vpl_direct = direct;
    o.igi.estimate_paths = 1024;
    FrameRenderer fr(scene, o);
    size_t checked = 0, unlit = 0;
    for (int f = 0; f < 12; ++f) {
      const std::vector<double> P(fr.light_pdf().begin(), fr.light_pdf().end());
      fr.render_frame(pose);
      if (f < 2) continue;  // the estimate's first frames
      const VplFrame& v = fr.last_vpls();
      for (size_t l = 0; l < P.size(); ++l) {
        if (!(P[l] >= o.igi.vpl_threshold)) continue;
        ++checked;
        const uint32_t lit = direct > 0 ? v.light_direct[l] : v.light_paths[l];
        unlit += lit == 0 ? 1 : 0;
      }
    }
    return std::pair{checked, unlit};
  };
  const auto [checked, unlit] = run(24);
  EXPECT_GT(checked, 50u);
  EXPECT_EQ(unlit, 0u) << "lights above the threshold without a light VPL, in " << checked << " checks";
  const auto [checked0, unlit0] = run(0);
  EXPECT_GT(unlit0, checked0 / 10) << "without the direct budget every light was lit anyway: the check above proves nothing";
}

}  // namespace
}  // namespace candela
