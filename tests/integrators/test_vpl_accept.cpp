// VPLs kept by what they add to the view (integrators/igi/vpl_accept.h, --vpl-accept): unbiased for
// any measure linear in the VPLs, as many kept as the budget places, the view's VPLs preferred, the
// same VPLs for the same inputs; and in the frame loop.
//
// Statistical tests use fixed seeds and state their false-positive rate (for a correct implementation,
// under the normal approximation) next to their threshold.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <map>
#include <tuple>
#include <vector>

#include "accel/accel.h"
#include "integrators/igi/vpl.h"
#include "integrators/igi/vpl_accept.h"
#include "render/frame_renderer.h"
#include "two_rooms.h"

namespace candela {
namespace {

constexpr int kW = 64, kH = 48;
constexpr uint32_t kPaths = 16, kTimes = 8;

struct AcceptScene {
  Scene scene = test::two_rooms();
  Accel accel{scene};
  Camera camera{scene.cameras[0], kW, kH};
  LightClusters clusters = per_light_clusters(scene.lights.size());
  VplFrame candidates;
  std::vector<ViewPoint> points;

  AcceptScene() {
    // Every light alike: a third of the paths start in the sealed room, whose VPLs no point of the
    // camera's room sees
    const std::vector<double> p(scene.lights.size(), 1.0);
    VplSettings vs;
    vs.paths = kPaths * kTimes;
    vs.sets = 9;
    vs.max_depth = 4;
    vs.seed = 3;
    candidates = generate_vpls(scene, accel, clusters, p, vs);
    points = view_points(scene, accel, camera, kW, kH, 256, 11, vs.max_depth);
  }
  AcceptSettings settings(uint64_t seed) const {
    AcceptSettings s;
    s.paths_per_path = kTimes;
    s.max_depth = 4;
    s.seed = seed;
    return s;
  }
};

const AcceptScene& accept_scene() {
  static const AcceptScene s;
  return s;
}

// A frame's light at other points of the view (another jitter, four times as many)
double light_at(const AcceptScene& su, const VplFrame& f, const std::vector<ViewPoint>& at) {
  double sum = 0;
  for (const auto& set : f.sets)
    for (const Vpl& v : set) sum += view_contribution(su.scene, su.accel, at, v, 0.1f, 4, nullptr);
  return sum;
}

TEST(VplAccept, UnbiasedForTheLightAtOtherPoints) {
  const AcceptScene& su = accept_scene();
  ASSERT_GT(su.points.size(), 200u);
  const std::vector<ViewPoint> other = view_points(su.scene, su.accel, su.camera, kW, kH, 1024, 99, 4);
  const double all = light_at(su, su.candidates, other);
  ASSERT_GT(all, 0.0);
  constexpr int R = 300;
  double s = 0, s2 = 0;
  for (int r = 0; r < R; ++r) {
    VplFrame f = su.candidates;
    accept_vpls(su.scene, su.accel, su.points, f, su.settings(uint64_t(r)));
    const double x = light_at(su, f, other);
    s += x;
    s2 += x * x;
  }
  const double mean = s / R, se = std::sqrt(std::max(0.0, s2 / R - mean * mean) / (R - 1));
  // 4.5 standard errors: false-positive rate about 7e-6. Without dividing the kept VPLs' weight by
  // their chance the mean falls to 23% of the candidates' light, dividing by no less than 1/2 to 46%
  // (both checked).
  EXPECT_NEAR(mean, all, 4.5 * se) << "candidates' light " << all;
  EXPECT_LT(se, 0.05 * all) << "the test must be able to see a bias of a few per cent";
}

TEST(VplAccept, KeepsTheBudgetsCountAndPrefersWhatTheViewSees) {
  const AcceptScene& su = accept_scene();
  size_t measured = 0, seen = 0;
  std::vector<uint8_t> is_seen;
  for (const auto& set : su.candidates.sets)
    for (const Vpl& v : set) {
      const bool sn = view_contribution(su.scene, su.accel, su.points, v, 0.1f, 4, nullptr) > 0;
      is_seen.push_back(sn);
      seen += sn;
      ++measured;
    }
  ASSERT_GT(seen, 20u);
  ASSERT_GT(measured - seen, 100u) << "the sealed room's VPLs are not seen";
  constexpr int R = 200;
  double kept = 0, kept_unseen = 0, kept_seen = 0;
  for (int r = 0; r < R; ++r) {
    VplFrame f = su.candidates;
    const AcceptStats st = accept_vpls(su.scene, su.accel, su.points, f, su.settings(uint64_t(r)));
    EXPECT_EQ(st.candidates, su.candidates.vpl_count);
    EXPECT_EQ(st.kept, f.vpl_count);
    kept += double(f.vpl_count);
    // Which were kept: by identity (a kept VPL keeps its cluster, path and generation)
    size_t k = 0;
    for (size_t set = 0; set < f.sets.size(); ++set) {
      size_t i = 0;
      for (const Vpl& c : su.candidates.sets[set]) {
        const bool in = i < f.sets[set].size() && f.sets[set][i].cluster == c.cluster && f.sets[set][i].path == c.path &&
                        f.sets[set][i].generation == c.generation;
        if (in) {
          ++i;
          (is_seen[k] ? kept_seen : kept_unseen) += 1;
        }
        ++k;
      }
      EXPECT_EQ(i, f.sets[set].size()) << "kept VPLs stay in their set, in order";
    }
  }
  // As many as the budget alone places, in expectation (the chances sum to it)
  const double target = double(measured) / kTimes;
  EXPECT_NEAR(kept / R, target, 0.05 * target);
  // Those no view point sees: kept with chance a_min / k (binomial, 5 standard errors: about 6e-7)
  const double a_min = AcceptSettings().min_accept / kTimes;
  const double n_unseen = double(measured - seen) * R, p_unseen = kept_unseen / n_unseen;
  EXPECT_NEAR(p_unseen, a_min, 5 * std::sqrt(a_min * (1 - a_min) / n_unseen));
  EXPECT_GT(kept_seen / (double(seen) * R), 2 * p_unseen) << "the view's VPLs are preferred";
}

TEST(VplAccept, SameInputsKeepTheSameVpls) {
  const AcceptScene& su = accept_scene();
  VplFrame a = su.candidates, b = su.candidates, c = su.candidates;
  accept_vpls(su.scene, su.accel, su.points, a, su.settings(5));
  accept_vpls(su.scene, su.accel, su.points, b, su.settings(5));
  accept_vpls(su.scene, su.accel, su.points, c, su.settings(6));
  ASSERT_EQ(a.sets.size(), b.sets.size());
  bool other_seed_differs = false;
  for (size_t s = 0; s < a.sets.size(); ++s) {
    ASSERT_EQ(a.sets[s].size(), b.sets[s].size());
    for (size_t i = 0; i < a.sets[s].size(); ++i) {
      EXPECT_EQ(std::bit_cast<uint32_t>(a.sets[s][i].weight), std::bit_cast<uint32_t>(b.sets[s][i].weight));
      EXPECT_EQ(a.sets[s][i].path, b.sets[s][i].path);
    }
    if (a.sets[s].size() != c.sets[s].size()) other_seed_differs = true;
  }
  EXPECT_TRUE(other_seed_differs);
}

// A held phi*: when a path's VPLs leave the candidates (a light lost a path), every other VPL keeps
// its decision and its weight; solved afresh, the others' chances move and some flip
TEST(VplAccept, AHeldThresholdLeavesTheOtherVplsAsTheyWere) {
  const AcceptScene& su = accept_scene();
  VplFrame first = su.candidates;
  const AcceptStats st = accept_vpls(su.scene, su.accel, su.points, first, su.settings(4));
  ASSERT_GT(st.threshold, 0.0);
  // The candidates without the paths of the first seen light's first path
  VplFrame fewer = su.candidates;
  uint32_t cluster = 0, path = 0;
  bool found = false;
  for (const auto& set : su.candidates.sets)
    for (const Vpl& v : set)
      if (!found && view_contribution(su.scene, su.accel, su.points, v, 0.1f, 4, nullptr) > 0) {
        cluster = v.cluster;
        path = v.path;
        found = true;
      }
  ASSERT_TRUE(found);
  size_t removed = 0;
  for (auto& set : fewer.sets) {
    const size_t before = set.size();
    std::erase_if(set, [&](const Vpl& v) { return v.cluster == cluster && v.path == path; });
    removed += before - set.size();
  }
  fewer.vpl_count -= removed;
  ASSERT_GT(removed, 0u);
  auto decisions = [&](const VplFrame& f) {
    std::map<std::tuple<uint32_t, uint32_t, uint32_t>, uint32_t> m;  // kept VPLs' weights' bits
    for (const auto& set : f.sets)
      for (const Vpl& v : set)
        if (!(v.cluster == cluster && v.path == path)) m[{v.cluster, v.path, v.generation}] = std::bit_cast<uint32_t>(v.weight);
    return m;
  };
  AcceptSettings held = su.settings(4), fresh = su.settings(4);
  held.held_threshold = st.threshold;
  VplFrame a = fewer, b = fewer;
  EXPECT_EQ(accept_vpls(su.scene, su.accel, su.points, a, held).threshold, st.threshold);
  EXPECT_EQ(decisions(a), decisions(first));
  accept_vpls(su.scene, su.accel, su.points, b, fresh);
  EXPECT_NE(decisions(b), decisions(first)) << "(the test needs a case where solving afresh moves the others)";
}

// In the frame loop: k times the paths traced, about the budget's VPLs kept, and the frame is a pure
// function of the settings (two renderers, the same frames bit for bit).
TEST(VplAccept, FrameLoopTracesMoreAndKeepsTheBudget) {
  Scene scene = test::two_rooms();
  RenderOptions o;
  o.width = kW;
  o.height = kH;
  o.tile_size = 16;
  o.seed = 7;
  o.max_depth = 4;
  o.igi.vpl_paths = kPaths;
  FrameRenderer plain(scene, o);
  for (int i = 0; i < 3; ++i) plain.render_frame(scene.cameras[0]);
  const size_t plain_vpls = plain.stats().vpls - plain.stats().vpls_direct;  // the paths' (the light VPLs are not measured)
  EXPECT_GT(plain.stats().vpls_direct, 0u);
  o.igi.vpl_accept = kTimes;
  FrameRenderer a(scene, o), b(scene, o);
  for (int i = 0; i < 3; ++i) {
    const Image& ia = a.render_frame(scene.cameras[0]);
    const Image& ib = b.render_frame(scene.cameras[0]);
    ASSERT_EQ(ia.pixels.size(), ib.pixels.size());
    size_t differ = 0;
    for (size_t p = 0; p < ia.pixels.size(); ++p) differ += ia.pixels[p] == ib.pixels[p] ? 0 : 1;
    EXPECT_EQ(differ, 0u) << "frame " << i;
  }
  const FrameStats& st = a.stats();
  const size_t kept = st.vpls - st.vpls_direct;
  EXPECT_EQ(st.vpls_direct, plain.stats().vpls_direct) << "the direct budget's light VPLs are kept as they are";
  EXPECT_GT(st.vpl_candidates, 4 * kept);
  EXPECT_GT(double(kept), 0.5 * double(plain_vpls));
  EXPECT_LT(double(kept), 2.0 * double(plain_vpls));
}

}  // namespace
}  // namespace candela
