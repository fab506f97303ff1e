// The interactive frame loop (render/frame_renderer.h) in motion: how fast lights that come to matter
// get VPLs, and the temporal reuse (its history converges at a still view, and is dropped after an
// edit). On the small generated building (143 lights, most behind walls), where lights compete for few
// paths as they do in a large building.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "generate/building.h"
#include "render/frame_renderer.h"
#include "scene/loaders.h"
#include "support/test_support.h"

namespace candela {
namespace {

// Written and loaded back (finalized), once; each test loads its own copy, since renderers edit their
// scene (and a copy of a Scene loses the vertex buffers' padding Embree needs)
Scene small_building() {
  static const std::filesystem::path json = [] {
    const std::filesystem::path p = test::temp_dir("frame-small") / "small.json";
    write_building(generate_building(building_preset("small"), 1), p);
    return p;
  }();
  return load_scene(json.string());
}

const CameraDesc& camera(const Scene& scene, const std::string& name) { return scene.cameras[scene.find_camera(name)]; }

RenderOptions frame_options(int w, int h) {
  RenderOptions o;
  o.width = w;
  o.height = h;
  o.tile_size = 16;
  o.seed = 5;
  o.integrator = IntegratorKind::Igi;
  return o;
}

// The lights that carry at least `share` of the renderer's last estimate.
std::vector<uint32_t> lights_above(const FrameRenderer& fr, double share) {
  std::vector<uint32_t> out;
  const FrameEstimate& e = fr.last_estimate();
  const double total = double(e.total());
  for (uint32_t l = 0; l < e.sum.size(); ++l)
    if (total > 0 && double(e.sum[l]) / total >= share) out.push_back(l);
  return out;
}

// A light switched on, and the lights of a room the camera jumps into, have VPLs within two frames: the
// first frame after the change estimates them, and the second places VPLs from that estimate, where
// the fast attack has lifted them to their fresh share and the whole-path set has given each one a
// whole path (ideal count >= 1, so that it surely has VPLs). 16 paths for the office's lights (about
// 40 of them credited, 10 with 5% or more), so that a light has to earn its path. Without the fast attack the same lights
// wait for the smoothing: the test checks that their ideal counts then stay below one, so that it can
// tell the two apart.
TEST(FrameLatency, ALightSwitchedOnOrARoomComingIntoViewHasVplsWithinTwoFrames) {
  for (bool attack : {true, false}) {
    SCOPED_TRACE(attack ? "fast attack" : "no fast attack");
    Scene scene = small_building();
    RenderOptions o = frame_options(64, 48);
    o.igi.vpl_paths = 16;
    o.igi.estimate_fraction = 1;
    o.igi.fast_attack = attack;
    FrameRenderer fr(scene, o);
    const double B = o.igi.vpl_paths;
    const CameraDesc& office = camera(scene, "office");
    for (int f = 0; f < 20; ++f) fr.render_frame(office);
    const std::vector<uint32_t> matter = lights_above(fr, 0.05);
    ASSERT_GE(matter.size(), 2u);

    // Switched on: one of them, off since the renderer started (never estimated)
    const uint32_t lamp = matter[0];
    fr.set_light_enabled(lamp, false);
    fr.reset();
    for (int f = 0; f < 20; ++f) fr.render_frame(office);
    ASSERT_EQ(fr.light_pdf()[lamp], 0.0);
    fr.set_light_enabled(lamp, true);
    fr.render_frame(office);  // estimates it
    const double ideal = B * fr.vpl_distribution()[lamp];
    fr.render_frame(office);  // places VPLs from that estimate
    if (attack) {
      EXPECT_GE(ideal, 1.0) << "light " << lamp << " switched on";
      EXPECT_GT(fr.last_vpls().light_paths[lamp], 0u) << "light " << lamp << " switched on has no VPL in the second frame";
    } else {
      EXPECT_LT(ideal, 1.0) << "without the fast attack the test cannot tell it apart";
    }

    // A jump from the corridor into the office: every light that matters there
    fr.reset();
    for (int f = 0; f < 20; ++f) fr.render_frame(camera(scene, "corridor"));
    fr.render_frame(office);
    const std::vector<double> dist = fr.vpl_distribution();
    fr.render_frame(office);
    double least = kInfinity;
    for (uint32_t l : matter) {
      least = std::min(least, B * dist[l]);
      if (attack) {
        EXPECT_GE(B * dist[l], 1.0) << "light " << l << " of the office";
        EXPECT_GT(fr.last_vpls().light_paths[l], 0u) << "light " << l << " of the office has no VPL in the second frame";
      }
    }
    if (!attack) {
      EXPECT_LT(least, 1.0) << "without the fast attack the test cannot tell it apart";
    }
  }
}

double rms_difference(const Image& a, const Image& b) {
  double s = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    const Vec3f d = a.pixels[i] - b.pixels[i];
    s += double(dot(d, d));
  }
  return std::sqrt(s / double(3 * a.pixels.size()));
}

double mean_of(const Image& img) {
  double s = 0;
  for (const Vec3f& p : img.pixels) s += double(average(p));
  return s / double(img.pixels.size());
}

// With the temporal reuse, a still camera converges to the refined image: refinement (fresh VPL sets
// frame by frame) averaged through the history, against refinement's own average without reuse. Both
// are estimates of the same image, so their difference falls as 1 / sqrt(frames): from 8 to 64 frames
// by sqrt(8) = 2.8 (asserted: by more than 1.7). A history that stopped averaging (held to
// reuse_frames) would leave it at the noise of 8 frames.
TEST(FrameReuse, AStillCameraConvergesToTheRefinedImage) {
  Scene a_scene = small_building(), b_scene = small_building();
  RenderOptions o = frame_options(64, 48);
  o.igi.refine = true;
  o.igi.vpl_paths = 16;
  RenderOptions r = o;
  r.igi.reuse = true;
  FrameRenderer plain(a_scene, o), reused(b_scene, r);
  const CameraDesc& office = camera(a_scene, "office");
  double at8 = 0;
  for (int f = 1; f <= 64; ++f) {
    const Image& x = plain.render_frame(office);
    const Image& y = reused.render_frame(office);
    if (f == 8) at8 = rms_difference(x, y);
    if (f == 64) {
      const double at64 = rms_difference(x, y);
      EXPECT_LT(at64 * 1.7, at8) << "difference after 8 frames " << at8 << ", after 64 " << at64;
      EXPECT_NEAR(mean_of(x), mean_of(y), 0.02 * mean_of(x));
      EXPECT_GT(reused.stats().history_pixels, size_t(64 * 48) / 2);
    }
  }
}

// Without refinement a still camera settles: the frames differ only by the interleave set and the
// position in the pixel, which rotate, and once the frames that placed the same VPLs cover a whole
// rotation of the sets (9) the image is their average and stands still while the VPLs stay (the
// frames are then bit-identical, and the stats say they are held). That image has no interleaving
// noise: it is nearer the refined image (256 frames of fresh VPL sets) than the plain frame of the same
// settings is, by more than 1.3x. Averaging on without the hold, frame 64 still differed from frame 63;
// holding the current frame instead of the average, the image would be as far from the refined one as
// the plain frame.
TEST(FrameReuse, AStillCameraSettlesOnItsVplsWithoutInterleaving) {
  Scene a_scene = small_building(), b_scene = small_building(), c_scene = small_building();
  RenderOptions o = frame_options(64, 48);
  RenderOptions r = o, q = o;
  r.igi.reuse = true;
  q.igi.refine = true;
  FrameRenderer plain(a_scene, o), reused(b_scene, r), refined(c_scene, q);
  const CameraDesc& office = camera(a_scene, "office");
  Image prev, x, y;
  int held = 0, moved_while_held = 0;
  bool was_held = false;
  double at8 = 0;
  for (int f = 1; f <= 64; ++f) {
    x = reused.render_frame(office);
    y = plain.render_frame(office);
    if (f == 8) at8 = rms_difference(x, prev);
    const bool is_held = reused.stats().history_held;
    held += is_held ? 1 : 0;
    moved_while_held += is_held && was_held && rms_difference(x, prev) > 0 ? 1 : 0;
    was_held = is_held;
    prev = x;
  }
  EXPECT_GT(at8, 0.0) << "the frames do not rotate their sets: the test proves nothing";
  EXPECT_GE(held, 32) << "the still view did not settle";
  EXPECT_EQ(moved_while_held, 0) << "held frames changed";
  EXPECT_TRUE(reused.stats().history_held);
  Image reference;
  for (int f = 0; f < 256; ++f) reference = refined.render_frame(office);
  const double e_reused = rms_difference(x, reference), e_plain = rms_difference(y, reference);
  EXPECT_LT(e_reused * 1.3, e_plain) << "settled " << e_reused << ", plain frame " << e_plain;
  std::printf("held %d of 64 frames; RMSE to the refined image: settled %.4f, plain %.4f\n", held, e_reused, e_plain);
}

// The history after an edit, a jump and a step: a light switched off (or any edit) drops all of it, so
// that the light is gone from the next frame on; a jump to another room finds almost none that
// matches; a small step reprojects most of it.
TEST(FrameReuse, HistoryIsDroppedAfterAnEditAndFollowsTheCamera) {
  Scene scene = small_building();
  RenderOptions o = frame_options(64, 48);
  o.igi.reuse = true;
  FrameRenderer fr(scene, o);
  const size_t pixels = 64 * 48;
  const CameraDesc& office = camera(scene, "office");
  for (int f = 0; f < 10; ++f) fr.render_frame(office);
  EXPECT_GT(fr.stats().history_pixels, pixels / 2);
  // A light switched off
  const std::vector<uint32_t> lit = lights_above(fr, 0.05);
  ASSERT_FALSE(lit.empty());
  fr.set_light_enabled(lit[0], false);
  fr.render_frame(office);
  EXPECT_EQ(fr.stats().history_pixels, 0u) << "the history outlived an edit";
  fr.render_frame(office);
  EXPECT_GT(fr.stats().history_pixels, pixels / 2);
  // A small step forward: most of the image is seen again
  CameraDesc step = office;
  const Vec3f d = normalize(office.target - office.eye) * 0.05f;
  step.eye += d;
  step.target += d;
  fr.render_frame(step);
  EXPECT_GT(fr.stats().history_pixels, pixels / 2);
  // A jump into the corridor: little matches
  fr.render_frame(camera(scene, "corridor"));
  EXPECT_LT(fr.stats().history_pixels, pixels / 10);
}

}  // namespace
}  // namespace candela
