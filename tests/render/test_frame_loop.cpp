// The interactive frame loop's own contract (render/frame_renderer.h), through FrameRenderer only:
// the frame is the discontinuity filter of the frame's G-buffer with the interleave window (or no
// filter), refinement restarts on a pose change, an edit or a new resolution and on nothing else,
// reset() gives the frames of a new renderer, set_options() takes effect in the next frame (and a bad
// value changes nothing), and the VPL distribution is the tempered PDF with its threshold
// hysteresis, its one path per active light and its floor. (test_igi.cpp has the counts, the VPLs,
// the latency of the estimate, the filter on hand-made G-buffers and the convergence tests.)
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>
#include <vector>

#include "core/error.h"
#include "integrators/igi/igi.h"
#include "render/frame_renderer.h"
#include "render/wire.h"
#include "scene/loaders.h"
#include "support/test_support.h"

namespace candela {
namespace {

bool same_bits(float a, float b) { return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b); }
bool same_bits(const Vec3f& a, const Vec3f& b) { return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z); }

size_t differing_pixels(const Image& a, const Image& b) {
  if (a.pixels.size() != b.pixels.size()) return std::max(a.pixels.size(), b.pixels.size());
  size_t n = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) n += same_bits(a.pixels[i], b.pixels[i]) ? 0 : 1;
  return n;
}

RenderOptions small_options(int w, int h) {
  RenderOptions o;
  o.width = w;
  o.height = h;
  o.tile_size = 16;
  o.seed = 7;
  return o;
}

CameraDesc camera(const Scene& scene, const std::string& name) { return scene.cameras[scene.find_camera(name)]; }

double total_variation_of(const std::vector<double>& a, const std::vector<double>& b) {
  double tv = 0;
  for (size_t i = 0; i < a.size(); ++i) tv += std::abs(a[i] - b[i]);
  return 0.5 * tv;
}

// The discontinuity filter of `fr`'s last G-buffer with an n x n window, over the whole frame, rounded
// to the frame's pixels (render/wire.h).
Image filtered(const FrameRenderer& fr, int n) {
  const GBuffer& g = fr.gbuffer();
  Image out(g.width, g.height, Vec3f(-1.0f));
  FilterSettings fs;
  fs.n = n;
  discontinuity_filter(g, fs, 0, g.height, out);
  for (Vec3f& p : out.pixels) p = round_pixel(p);
  return out;
}

// ---------------------------------------------------------------------------------------------------
// The filter and its window

// For every interleave and with the filter on and off: the frame is the filter of its own G-buffer with
// the N x N window of the interleave (1 x 1, no filtering, when off), and not the other windows (so a
// frame loop that ignored igi.filter or took another window would fail).
TEST(FrameLoop, FrameIsItsGBufferFilteredWithTheInterleaveWindow) {
  Scene scene = load_scene("builtin:default");
  for (const int K : {1, 3, 5})
    for (const bool filter : {true, false}) {
      SCOPED_TRACE(::testing::Message() << "interleave " << K << (filter ? ", filter on" : ", filter off"));
      RenderOptions o = small_options(60, 45);
      o.igi.interleave = K;
      o.igi.filter = filter;
      FrameRenderer fr(scene, o);
      fr.render_frame(camera(scene, "doorway"));
      const Image frame = fr.render_frame(camera(scene, "doorway"));
      const int window = filter ? K : 1;
      EXPECT_EQ(differing_pixels(frame, filtered(fr, window)), 0u);
      for (const int other : {1, 3, 5})
        if (other != window) {
          EXPECT_GT(differing_pixels(frame, filtered(fr, other)), frame.pixels.size() / 4) << other;
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// Refinement

// With refinement on, frames at the same pose, scene and settings average fresh VPL sets (the image is
// the mean of the frames so far); a pose change, an edit or a new resolution restarts from one frame,
// and an edit that changes nothing (a light switched off twice) does not.
TEST(FrameLoop, RefinementRestartsOnAPoseChangeAnEditOrANewResolution) {
  Scene scene = load_scene("builtin:default");
  RenderOptions o = small_options(48, 36);
  o.igi.refine = true;
  FrameRenderer fr(scene, o);
  CameraDesc pose = camera(scene, "doorway");
  std::vector<Image> frames;
  // The refinement average as render_frame keeps it: a float sum in frame order, times 1 / count
  auto expect_average = [&](const Image& shown) {
    Image sum = frames[0];
    for (size_t k = 1; k < frames.size(); ++k)
      for (size_t i = 0; i < sum.pixels.size(); ++i) sum.pixels[i] += frames[k].pixels[i];
    const float inv = 1.0f / float(frames.size());
    for (Vec3f& p : sum.pixels) p = p * inv;
    EXPECT_EQ(differing_pixels(shown, sum), 0u) << "not the mean of the " << frames.size() << " frames";
  };
  auto frame = [&](uint32_t expected_count) {
    const Image shown = fr.render_frame(pose);
    if (expected_count == 1) frames.clear();
    frames.push_back(fr.frame_image());
    EXPECT_EQ(fr.stats().accumulated, expected_count);
    expect_average(shown);
    return shown;
  };
  frame(1);
  frame(2);
  const Image third = frame(3);
  EXPECT_GT(differing_pixels(frames[0], frames[1]), frames[0].pixels.size() / 4) << "refinement frames have fresh VPLs";
  pose.eye = pose.eye + Vec3f(0.05f, 0, 0);
  frame(1);
  frame(2);
  uint32_t light = 0;
  while (!fr.light_enabled(light) || light_power(scene, scene.lights[light]) <= 0) ++light;
  fr.set_light_enabled(light, false);
  frame(1);
  fr.set_light_enabled(light, false);  // already off: nothing changed
  frame(2);
  fr.set_material_color(0, Vec3f(0.3f, 0.6f, 0.2f));
  frame(1);
  frame(2);
  RenderOptions bigger = o;
  bigger.width = 64;
  bigger.height = 48;
  fr.set_options(bigger);
  const Image resized = frame(1);
  EXPECT_EQ(resized.width, 64);
  EXPECT_EQ(resized.height, 48);
  frame(2);
  EXPECT_EQ(third.width, 48);
}

// ---------------------------------------------------------------------------------------------------
// reset() and set_options()

// After frames, edits and new settings, reset() forgets the frame state: the frame index restarts at
// 0, the PDF is the initial one (half power, half uniform over the lights switched on), and the next
// frames and PDFs are, bit for bit, those of a new renderer given the same edits and settings (what
// `render --view` and the viewer's screenshots rely on: a frame that does not depend on how one got
// there). A light switched off is not in the initial PDF after reset(), while a renderer edited before
// its first frame keeps it there until its first estimate, so with a light edit the new renderer is
// reset() too.
TEST(FrameLoop, ResetGivesTheFramesOfANewRendererWithTheSameEditsAndSettings) {
  const CameraDesc pose = camera(load_scene("builtin:default"), "doorway");
  RenderOptions o = small_options(48, 36);
  o.igi.estimate_fraction = 0.5;
  RenderOptions changed = o;
  changed.igi.vpl_paths = 48;
  changed.igi.alpha = 0.3;
  const Vec3f colour(0.8f, 0.3f, 0.3f);
  for (const bool light_edit : {false, true}) {
    SCOPED_TRACE(light_edit ? "a material and a light edited" : "a material edited");
    // Two loads, not a copy: a copied Scene loses the spare vertex Embree reads past the end
    Scene scene = load_scene("builtin:default"), fresh_scene = load_scene("builtin:default");
    const uint32_t light = 1;
    FrameRenderer fr(scene, o);
    for (int f = 0; f < 4; ++f) fr.render_frame(pose);
    if (light_edit) fr.set_light_enabled(light, false);
    fr.set_material_color(0, colour);
    fr.set_options(changed);
    for (int f = 0; f < 2; ++f) fr.render_frame(pose);
    const std::vector<double> before_reset(fr.light_pdf().begin(), fr.light_pdf().end());
    fr.reset();
    EXPECT_EQ(fr.frame_index(), 0u);
    // The initial PDF over the lights switched on
    std::vector<double> expected(scene.lights.size(), 0.0);
    double total = 0, on = 0;
    for (uint32_t i = 0; i < expected.size(); ++i)
      if (fr.light_enabled(i)) total += double(light_power(scene, scene.lights[i])), on += 1;
    for (uint32_t i = 0; i < expected.size(); ++i)
      if (fr.light_enabled(i)) expected[i] = 0.5 * double(light_power(scene, scene.lights[i])) / total + 0.5 / on;
    for (size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(fr.light_pdf()[i], expected[i], 1e-6) << "light " << i;
    EXPECT_EQ(fr.light_pdf()[light] == 0.0, light_edit);
    EXPECT_GT(total_variation_of(before_reset, expected), 0.01) << "the frames before the reset should have moved the PDF";

    FrameRenderer fresh(fresh_scene, o);
    if (light_edit) fresh.set_light_enabled(light, false);
    fresh.set_material_color(0, colour);
    fresh.set_options(changed);
    if (light_edit) fresh.reset();
    EXPECT_TRUE(std::equal(fr.light_pdf().begin(), fr.light_pdf().end(), fresh.light_pdf().begin(), fresh.light_pdf().end()));
    for (int f = 0; f < 3; ++f) {
      const Image a = fr.render_frame(pose), b = fresh.render_frame(pose);
      EXPECT_EQ(differing_pixels(a, b), 0u) << "frame " << f;
      EXPECT_TRUE(std::equal(fr.light_pdf().begin(), fr.light_pdf().end(), fresh.light_pdf().begin(), fresh.light_pdf().end()))
          << "frame " << f;
      EXPECT_EQ(fr.last_vpls().cluster_paths, fresh.last_vpls().cluster_paths) << "frame " << f;
    }
    EXPECT_EQ(fr.frame_index(), 3u);
  }
}

// New settings take effect in the next frame (interleave sets, paths, clusters, resolution, the VPL
// PDF); a bad value is refused with a UserError naming the option and changes nothing.
TEST(FrameLoop, SetOptionsTakesEffectInTheNextFrameAndRefusesBadValues) {
  Scene scene = load_scene("builtin:default");
  const CameraDesc pose = camera(scene, "doorway");
  RenderOptions o = small_options(48, 36);
  FrameRenderer fr(scene, o);
  fr.render_frame(pose);
  EXPECT_EQ(fr.last_vpls().sets.size(), 9u);
  // Per-light counts are dithered with no sum fixing: the budget in expectation, within a few paths
  EXPECT_NEAR(double(fr.stats().vpl_paths), double(o.igi.vpl_paths), 4.0);
  EXPECT_EQ(fr.last_vpls().cluster_paths.size(), scene.lights.size());

  RenderOptions n = o;
  n.igi.interleave = 5;
  n.igi.vpl_paths = 50;
  n.igi.clusters = 4;
  n.igi.vpl_hold = 0;  // counts dealt from the normalised PDF (no held shares), so the bound below holds
  n.width = 40;
  n.height = 32;
  fr.set_options(n);
  const Image& img = fr.render_frame(pose);
  EXPECT_EQ(fr.last_vpls().sets.size(), 25u);
  // Dithered per cluster without fixing the sum (the total is the budget in expectation): each of the
  // 4 clusters' counts is within one of its share, so the total is within 4 of 50 (and far from 32)
  EXPECT_LT(std::abs(double(fr.stats().vpl_paths) - 50.0), 4.0) << fr.stats().vpl_paths;
  EXPECT_EQ(fr.last_vpls().cluster_paths.size(), 4u);
  EXPECT_EQ(img.width, 40);
  EXPECT_EQ(img.height, 32);
  EXPECT_EQ(fr.gbuffer().width, 40);

  n.igi.vpl_pdf = VplPdf::Power;
  fr.set_options(n);
  fr.render_frame(pose);
  EXPECT_EQ(fr.stats().pdf_change, 0.0) << "power VPLs run no estimate";

  RenderOptions bad = n;
  bad.igi.interleave = 4;
  test::expect_user_error([&] { fr.set_options(bad); }, {"--interleave", "4"});
  bad = n;
  bad.width = 0;
  test::expect_user_error([&] { fr.set_options(bad); }, {"--resolution"});
  EXPECT_EQ(fr.options().igi.interleave, 5) << "a refused value changed the settings";
  EXPECT_EQ(fr.options().width, 40);
  fr.render_frame(pose);
  EXPECT_EQ(fr.last_vpls().sets.size(), 25u);
}

// ---------------------------------------------------------------------------------------------------
// The VPL distribution (Wald et al. 2003, sec. 5.1): PDF^temper over the lights above the threshold
// (hysteresis: a light already active stays until a quarter of it), one whole path per active light
// when the budget allows, mixed with the floor (half power, half uniform over the lights switched on)

// Half power, half uniform over the lights switched on in `fr`, normalised
std::vector<double> floor_distribution(const Scene& scene, const FrameRenderer& fr) {
  std::vector<double> b(scene.lights.size(), 0.0);
  double total = 0;
  size_t on = 0;
  for (size_t i = 0; i < b.size(); ++i)
    if (fr.light_enabled(uint32_t(i))) total += double(light_power(scene, scene.lights[i])), ++on;
  for (size_t i = 0; i < b.size(); ++i)
    if (fr.light_enabled(uint32_t(i))) b[i] = 0.5 * double(light_power(scene, scene.lights[i])) / total + 0.5 / double(on);
  const double sum = std::accumulate(b.begin(), b.end(), 0.0);
  for (double& v : b) v /= sum;
  return b;
}

// A renderer on builtin:default in the corridor after three frames: the PDF is the estimates' (the
// first frame's replaces the initial PDF), positive for the lights the view sees, zero for the others
struct Settled {
  Scene scene = load_scene("builtin:default");
  std::unique_ptr<FrameRenderer> fr;
  explicit Settled(const RenderOptions& o) {
    fr = std::make_unique<FrameRenderer>(scene, o);
    for (int f = 0; f < 3; ++f) fr->render_frame(camera(scene, "corridor"));
  }
  size_t seen() const {
    return size_t(std::count_if(fr->light_pdf().begin(), fr->light_pdf().end(), [](double p) { return p > 0; }));
  }
};

TEST(FrameLoop, VplDistributionIsTheTemperedPdfWithItsFloor) {
  RenderOptions o = small_options(48, 36);
  o.igi.estimate_fraction = 1;
  o.igi.vpl_threshold = 0;  // every light switched on is active
  o.igi.vpl_paths = 8;      // fewer paths than lights: no whole path per light
  o.igi.vpl_whole = 1;      // and none for a light with 1% of the PDF either (the whole-path rule): the pure tempered PDF
  o.igi.vpl_floor = 0;
  Settled s(o);
  FrameRenderer& fr = *s.fr;
  const std::vector<double> P(fr.light_pdf().begin(), fr.light_pdf().end());
  ASSERT_GE(s.seen(), 4u) << "too few lights in the PDF to tell a tempered distribution";
  for (const double temper : {1.0, 0.5, 0.25}) {
    SCOPED_TRACE(temper);
    RenderOptions t = o;
    t.igi.vpl_temper = temper;
    fr.set_options(t);
    const std::vector<double> d = fr.vpl_distribution();
    EXPECT_NEAR(std::accumulate(d.begin(), d.end(), 0.0), 1.0, 1e-12);
    double norm = 0;
    for (double p : P) norm += std::pow(p, temper);
    for (size_t i = 0; i < P.size(); ++i) EXPECT_NEAR(d[i], std::pow(P[i], temper) / norm, 1e-12) << "light " << i;
  }
  // The floor: a share f of the floor distribution, the rest tempered importance
  const double f = 0.25;
  RenderOptions t = o;
  t.igi.vpl_floor = f;
  fr.set_options(t);
  const std::vector<double> d = fr.vpl_distribution(), flo = floor_distribution(s.scene, fr);
  double norm = 0;
  for (double p : P) norm += std::pow(p, t.igi.vpl_temper);
  for (size_t i = 0; i < P.size(); ++i)
    EXPECT_NEAR(d[i], (1 - f) * std::pow(P[i], t.igi.vpl_temper) / norm + f * flo[i], 1e-6) << "light " << i;
  // A light switched off gets nothing, not even from the floor
  fr.set_light_enabled(2, false);
  EXPECT_EQ(fr.vpl_distribution()[2], 0.0);
  // Power VPLs (the 2002 system): lights in proportion to their power
  t.igi.vpl_pdf = VplPdf::Power;
  fr.set_options(t);
  const std::vector<double> pw = fr.vpl_distribution();
  double power_total = 0, pw_total = std::accumulate(pw.begin(), pw.end(), 0.0);
  for (size_t i = 0; i < pw.size(); ++i) power_total += i == 2 ? 0.0 : double(light_power(s.scene, s.scene.lights[i]));
  for (size_t i = 0; i < pw.size(); ++i)
    EXPECT_NEAR(pw[i] / pw_total, i == 2 ? 0.0 : double(light_power(s.scene, s.scene.lights[i])) / power_total, 1e-12)
        << "light " << i;
}

// When the budget allows, every light of the PDF that is active has an expected path count of at
// least one (its weight then does not follow the estimate's noise); with fewer paths than active lights
// some have less; the floor gives every light switched on its share.
TEST(FrameLoop, VplDistributionGivesEveryActiveLightOnePath) {
  for (const uint32_t paths : {64u, 4u}) {
    SCOPED_TRACE(paths);
    RenderOptions o = small_options(48, 36);
    o.igi.estimate_fraction = 1;
    o.igi.vpl_paths = paths;
    o.igi.vpl_threshold = 0;
    Settled s(o);
    ASSERT_GE(s.seen(), 6u);
    const std::vector<double> P(s.fr->light_pdf().begin(), s.fr->light_pdf().end());
    const std::vector<double> d = s.fr->vpl_distribution(), flo = floor_distribution(s.scene, *s.fr);
    size_t below_one = 0;
    for (size_t i = 0; i < d.size(); ++i) {
      if (P[i] > 0 && paths == 64) {
        EXPECT_GE(double(paths) * d[i], 1.0 - 1e-9) << "light " << i;
      }
      if (P[i] > 0 && double(paths) * d[i] < 1) ++below_one;
      EXPECT_GE(d[i], o.igi.vpl_floor * flo[i] * (1 - 1e-6)) << "light " << i;
    }
    if (paths == 4) {
      EXPECT_GT(below_one, 0u) << "4 paths cannot give 6 lights one each";
    }
  }
}

// More lights that matter than paths (ellipse's office: 58 active lights for 32 paths, a budget of
// 31.4 after the floor): the lights lifted to a whole path must leave every other active light at
// least half its tempered share, and the expected paths must stay within the budget. (The rule once
// counted what a lifted light needs beyond its full share, not beyond the half it guarantees the
// others: 40 lights were lifted and took all 31.4 paths and more, and 16 lights with about 1% each
// were left the floor alone, a path in 2000 frames, so frames were 15% dark at the median and
// refinement did not converge.)
TEST(FrameLoop, WholePathsLeaveTheOtherActiveLightsHalfTheirShare) {
  for (const uint32_t paths : {3u, 4u, 6u}) {
    SCOPED_TRACE(paths);
    RenderOptions o = small_options(48, 36);
    o.igi.estimate_fraction = 1;
    o.igi.vpl_paths = paths;
    o.igi.vpl_threshold = 0;
    o.igi.vpl_whole = 1e-4;  // every active light asks for a whole path
    Settled s(o);
    const std::vector<double> P(s.fr->light_pdf().begin(), s.fr->light_pdf().end());
    size_t active = 0;
    double norm = 0;
    for (double p : P)
      if (p > 0) ++active, norm += std::pow(p, o.igi.vpl_temper);
    ASSERT_GT(double(active), 1.5 * paths) << "the test needs more active lights than paths";
    const std::vector<double> d = s.fr->vpl_distribution(), flo = floor_distribution(s.scene, *s.fr);
    const double f = o.igi.vpl_floor;
    size_t whole = 0, rest = 0;
    for (size_t i = 0; i < d.size(); ++i) {
      if (!(P[i] > 0)) continue;
      const double tempered = (1 - f) * std::pow(P[i], o.igi.vpl_temper) / norm;
      if (double(paths) * (d[i] - f * flo[i]) >= 1 - 1e-9) {
        ++whole;
        continue;
      }
      ++rest;
      EXPECT_GE(d[i] - f * flo[i], 0.5 * tempered * (1 - 1e-9)) << "light " << i << " lost more than half its share";
    }
    EXPECT_GT(whole, 0u) << "no light got a whole path";
    EXPECT_GT(rest, 0u) << "every light got a whole path: nothing tested";
    EXPECT_LE(std::accumulate(d.begin(), d.end(), 0.0), 1.0 + 1e-9) << "the lifted lights overdraw the budget";
  }
}

// The regime at the budget's edge: while the active lights fit in the budget, every one has a whole
// path; when one more becomes active, the lights that had a whole path stay candidates for one (the
// strongest first, within the half-budget rule above), instead of only those with vpl_whole of the PDF.
// (The lamps-off daylit soda corridor at a still view: a 32nd light entered at frame 46 for 31.4 paths,
// 7 lights lost their whole path at once, and the frames flickered 4.8% over frames 20-79.) Here the
// budget shrinks by one path instead, at a still view (the PDF orders the lights).
TEST(FrameLoop, WholePathsOutliveTheBudgetFillingUp) {
  RenderOptions o = small_options(48, 36);
  o.igi.estimate_fraction = 1;
  o.igi.vpl_threshold = 1e-9;  // every light the PDF has seen is active, and only those
  o.igi.vpl_whole = 0.3;       // by their share alone, only the strongest lights could have a whole path
  Settled s(o);
  auto active_lights = [&] {
    return size_t(std::count_if(s.fr->light_pdf().begin(), s.fr->light_pdf().end(),
                                [&](double p) { return p >= o.igi.vpl_threshold; }));
  };
  const size_t active = active_lights();
  ASSERT_GE(active, 6u);
  const double f = o.igi.vpl_floor;
  auto whole = [&](uint32_t paths) {
    const auto P = s.fr->light_pdf();
    const std::vector<double> d = s.fr->vpl_distribution(), flo = floor_distribution(s.scene, *s.fr);
    size_t n = 0;
    for (size_t i = 0; i < d.size(); ++i) n += P[i] > 0 && double(paths) * (d[i] - f * flo[i]) >= 1 - 1e-9 ? 1 : 0;
    return n;
  };
  // Paths for every active light: each has a whole path. Two frames: the first after the change of
  // settings counts as a moved view, the second is still (the last frame had them all too)
  const uint32_t fits = uint32_t(std::ceil(double(active) / (1 - f)));
  RenderOptions t = o;
  t.igi.vpl_paths = fits;
  s.fr->set_options(t);
  for (int k = 0; k < 2; ++k) s.fr->render_frame(camera(s.scene, "corridor"));
  ASSERT_EQ(active_lights(), active) << "the frames changed which lights the PDF sees";
  ASSERT_EQ(whole(fits), active);
  // One path fewer: the active lights no longer fit, and all but the weakest one or two keep their
  // whole path (as many as the half-budget bound allows here: 9 of 11; the rule before kept 4)
  t.igi.vpl_paths = fits - 1;
  s.fr->set_options(t);
  EXPECT_GE(whole(fits - 1), active - 2) << "the lights that had whole paths lost them at the budget's edge";
}

// The threshold's hysteresis: a light enters at the threshold and leaves below a quarter of it. Two
// renderers with the same PDF, one that had every light active (threshold 0) and one that had none
// (threshold near 1), given the same threshold of twice a light's probability: only the first keeps
// tempering that light; the other gives it the floor's share alone.
TEST(FrameLoop, VplThresholdHasHysteresis) {
  RenderOptions all = small_options(48, 36);
  all.igi.estimate_fraction = 1;
  all.igi.vpl_threshold = 0;
  RenderOptions none = all;
  none.igi.vpl_threshold = 0.999;
  Settled a(all), b(none);
  ASSERT_GE(a.seen(), 4u);
  const std::vector<double> P(a.fr->light_pdf().begin(), a.fr->light_pdf().end());
  ASSERT_TRUE(std::equal(P.begin(), P.end(), b.fr->light_pdf().begin(), b.fr->light_pdf().end()))
      << "the PDF does not depend on the VPLs, so both renderers should have the same";
  // A light with a share small enough to double: the threshold then sits at twice its probability
  size_t light = P.size();
  for (size_t i = 0; i < P.size(); ++i)
    if (P[i] > 0 && P[i] < 0.4 && (light == P.size() || P[i] > P[light])) light = i;
  ASSERT_LT(light, P.size()) << "no light with a share below 0.4";
  const double threshold = 2 * P[light];
  for (FrameRenderer* fr : {a.fr.get(), b.fr.get()}) {
    RenderOptions t = fr->options();
    t.igi.vpl_threshold = threshold;
    fr->set_options(t);
  }
  const std::vector<double> da = a.fr->vpl_distribution(), db = b.fr->vpl_distribution();
  const std::vector<double> flo = floor_distribution(a.scene, *a.fr);
  const double f = all.igi.vpl_floor;
  EXPECT_GT(da[light], 1.5 * f * flo[light]) << "active before, at half the threshold: still tempered";
  EXPECT_NEAR(db[light], f * flo[light], 1e-9) << "inactive before, below the threshold: the floor alone";
  for (size_t i = 0; i < P.size(); ++i) {
    if (P[i] >= threshold) {
      EXPECT_GT(da[i], f * flo[i] * 1.5) << "light " << i << " above the threshold";
      EXPECT_GT(db[i], f * flo[i] * 1.5) << "light " << i << " above the threshold";
    } else if (P[i] < 0.25 * threshold) {
      EXPECT_NEAR(da[i], f * flo[i], 1e-9) << "light " << i << " below a quarter of the threshold";
      EXPECT_NEAR(db[i], f * flo[i], 1e-9) << "light " << i << " below a quarter of the threshold";
    }
  }
}

}  // namespace
}  // namespace candela
