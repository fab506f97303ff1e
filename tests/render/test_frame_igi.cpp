// The frame loop with IGI (render/frame_renderer.h) against the path tracer and itself: refinement
// frames converge to the path tracer (no clamp: IGI is then unbiased), frames are identical for any
// thread count and tile size, and scene edits between frames (a light off and on again, material
// colours) give the frames of a renderer built on the edited scene. (tests/integrators/test_igi.cpp
// has the VPL counts, their stability and weights, the latency of the estimate and the filter.)
//
// Statistical tests use fixed seeds and state their false-positive rate (for a correct implementation,
// under the normal approximation) next to their threshold.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <vector>

#include "lights/emission.h"
#include "render/frame_renderer.h"
#include "render/renderer.h"
#include "core/error.h"
#include "scene/daylight.h"
#include "scene/loaders.h"
#include "support/scene_builder.h"

namespace candela {
namespace {

double image_mean(const Image& img) {
  double s = 0;
  for (const Vec3f& p : img.pixels) s += double(average(p));
  return s / double(img.pixels.size());
}

bool same_bits(float a, float b) { return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b); }
bool same_bits(const Vec3f& a, const Vec3f& b) { return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z); }

size_t differing_pixels(const Image& a, const Image& b) {
  if (a.pixels.size() != b.pixels.size()) return std::max(a.pixels.size(), b.pixels.size());
  size_t n = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) n += same_bits(a.pixels[i], b.pixels[i]) ? 0 : 1;
  return n;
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
// e. Refinement frames converge to the path tracer (no clamp: IGI is then unbiased)

// Per-block means of an image (B x B blocks; the image size a multiple of B).
std::vector<double> block_means(const Image& img, int B) {
  const int bw = img.width / B, bh = img.height / B;
  std::vector<double> m(size_t(bw * bh), 0.0);
  for (int y = 0; y < bh * B; ++y)
    for (int x = 0; x < bw * B; ++x) m[size_t((y / B) * bw + x / B)] += double(average(img.at(x, y)));
  for (double& v : m) v /= double(B * B);
  return m;
}

struct BlockStats {
  std::vector<double> mean, var_of_mean;  // per block, then the whole image last
};

// R refinement frames (frame_image: each on its own, with fresh VPLs and camera jitter) at a fixed
// pose: the mean over frames of each block and of the whole image, and the variance of that mean from
// the spread between frames. The first `keep` frames are returned too.
BlockStats igi_frames(FrameRenderer& fr, const CameraDesc& pose, int R, int B, std::vector<Image>* kept, int keep) {
  std::vector<double> s, s2;
  for (int r = 0; r < R; ++r) {
    fr.render_frame(pose);
    EXPECT_EQ(fr.stats().accumulated, uint32_t(r + 1)) << "refinement restarted";
    const Image& f = fr.frame_image();
    if (kept && r < keep) kept->push_back(f);
    std::vector<double> m = block_means(f, B);
    m.push_back(image_mean(f));
    if (s.empty()) s.assign(m.size(), 0.0), s2.assign(m.size(), 0.0);
    for (size_t b = 0; b < m.size(); ++b) {
      s[b] += m[b];
      s2[b] += m[b] * m[b];
    }
  }
  BlockStats st;
  for (size_t b = 0; b < s.size(); ++b) {
    const double mean = s[b] / R;
    st.mean.push_back(mean);
    st.var_of_mean.push_back(std::max(0.0, (s2[b] - R * mean * mean) / (R - 1)) / R);
  }
  return st;
}

// The path tracer's block means with the variance of each (pixels are independent; the variance of a
// pixel's RGB average is bounded by the average of its channel variances, which makes the test
// slightly conservative).
BlockStats path_tracer_blocks(const Scene& scene, const RenderOptions& igi_options, int spp, int B) {
  RenderOptions o = igi_options;
  o.integrator = IntegratorKind::Path;
  o.light_sampler = LightSamplerKind::Power;
  o.spp = spp;
  o.seed = 1234;
  const RenderResult r = render(scene, o);
  const Image mean = r.film.image(), var = r.film.variance_of_mean();
  BlockStats st;
  st.mean = block_means(mean, B);
  st.mean.push_back(image_mean(mean));
  std::vector<double> v = block_means(var, B);
  for (double& x : v) x /= double(B * B);
  v.push_back(image_mean(var) / double(var.pixels.size()));
  st.var_of_mean = v;
  return st;
}

RenderOptions unbiased_igi_options(int w, int h) {
  RenderOptions o = small_igi_options(w, h);
  o.igi.clamp_distance = 0;
  o.igi.interleave = 1;
  o.igi.filter = false;
  o.igi.vpl_pdf = VplPdf::Power;
  o.igi.vpl_paths = 512;
  o.igi.refine = true;
  o.max_depth = 5;
  return o;
}

// z = (IGI - PT) / sqrt(var_IGI + var_PT) per block and for the whole image, |z| < 6 each. The IGI
// variance comes from R >= 32 frames, so z follows roughly Student's t with R - 1 >= 31 degrees of
// freedom: a two-sided probability of at most 1.4e-6 per comparison, below 1e-4 for the 49 of an image
// (Bonferroni). Unclamped VPL contributions are heavy-tailed, which skews z (most runs miss the rare
// bright spots and come out slightly low); measured over 34 seeds while writing these tests: largest
// block |z| 4.0, largest image |z| 3.8.
void expect_matches(const BlockStats& igi, const BlockStats& pt, const char* what) {
  ASSERT_EQ(igi.mean.size(), pt.mean.size());
  const size_t nb = igi.mean.size() - 1;
  for (size_t b = 0; b <= nb; ++b) {
    const double z = (igi.mean[b] - pt.mean[b]) / std::sqrt(igi.var_of_mean[b] + pt.var_of_mean[b]);
    EXPECT_LT(std::abs(z), 6.0)
        << what << (b == nb ? ": whole image" : ": block ") << (b == nb ? "" : std::to_string(b)) << ": IGI "
        << igi.mean[b] << " +- " << std::sqrt(igi.var_of_mean[b]) << ", path tracer " << pt.mean[b] << " +- "
        << std::sqrt(pt.var_of_mean[b]);
  }
}

// builtin:default has a glossy and a mirror material: IGI leaves no VPL on a mirror and shades no
// caustics through it, which the path tracer does; made diffuse, the building is a fair comparison.
Scene diffuse_building() {
  Scene s = load_scene("builtin:default");
  for (Material& m : s.materials) m.type = MaterialType::Diffuse;
  return s;
}

// The path tracer's reference of the diffuse building from the corridor, 1024 spp (rendered once per
// process and resolution).
const BlockStats& diffuse_building_reference(const Scene& scene, const RenderOptions& o, int B) {
  static std::map<std::pair<int, int>, BlockStats> cache;
  const auto key = std::pair{o.width, o.height};
  if (!cache.count(key)) cache[key] = path_tracer_blocks(scene, o, 1024, B);
  return cache.at(key);
}

TEST(IgiConvergesToPathTracer, DiffuseBuilding) {
  Scene scene = diffuse_building();
  const int W = 64, H = 48, B = 8, R = 32;
  RenderOptions o = unbiased_igi_options(W, H);
  o.camera = "corridor";
  const CameraDesc& pose = camera(scene, o.camera);
  const BlockStats& pt = diffuse_building_reference(scene, o, B);
  std::vector<Image> unclamped;
  BlockStats igi;
  {
    FrameRenderer fr(scene, o);
    igi = igi_frames(fr, pose, R, B, &unclamped, 4);
    EXPECT_EQ(fr.last_vpls().cluster_paths.size(), scene.lights.size());
  }
  EXPECT_GT(pt.mean.back(), 0.05) << "the view should be lit";
  expect_matches(igi, pt, "diffuse building, corridor");

  // The default clamp only ever lowers a VPL's contribution: with the same VPLs and jitter, every pixel
  // of every frame is at most its unclamped value (float rounding is monotone), and some are lower.
  RenderOptions oc = o;
  oc.igi.clamp_distance = RenderOptions().igi.clamp_distance;
  ASSERT_GT(oc.igi.clamp_distance, 0.0f);
  FrameRenderer fc(scene, oc);
  size_t above = 0, below = 0;
  double mean_c = 0, mean_u = 0;
  for (size_t r = 0; r < unclamped.size(); ++r) {
    fc.render_frame(pose);
    const Image& c = fc.frame_image();
    for (size_t i = 0; i < c.pixels.size(); ++i)
      for (int ch = 0; ch < 3; ++ch) {
        above += c.pixels[i][ch] > unclamped[r].pixels[i][ch] ? 1 : 0;
        below += c.pixels[i][ch] < unclamped[r].pixels[i][ch] ? 1 : 0;
      }
    mean_c += image_mean(c);
    mean_u += image_mean(unclamped[r]);
  }
  EXPECT_EQ(above, 0u);
  EXPECT_GT(below, 0u) << "the clamp changed nothing";
  EXPECT_LE(mean_c, mean_u);
}

// Eight paths per frame over 15 lights: most lights have an ideal count below one and a weight of
// K / (B p_l), which is unbiased only if their expected count is B p_l; the refinement average of
// R = 2048 such frames must still converge to the path tracer (thresholds and rates as above; z is
// about normal here: 16 seeds gave image |z| <= 2.1 and block |z| <= 3.6 while writing it).
// Then the frame loop's own VPLs: the importance PDF from the frames' estimates (moving from frame to
// frame, every light kept above zero by the floor), 3 x 3 interleaved sets (each pixel shades with a
// ninth of the VPLs, weighted 9 x), the default path budget, unfiltered and unclamped (the filter and
// the clamp are the biased parts); thresholds and rates as above.
// One test, so that the three share one path-traced reference (1024 spp, rendered once per process).
// The importance PDF's frames: 1024. While writing it, 6 seeds at 1024 frames and 4 at 4096 gave block
// |z| <= 2.1 and image z from -2.2 to -0.7, no larger at 4096 frames than at 1024: the common sign is
// consistent with the reference's own error (its variance is in the denominator), not with a bias.
constexpr int kImportanceFrames = 1024;

TEST(IgiConvergesToPathTracer, FewPathsPerFrameAndTheImportancePdfWithInterleaving) {
  Scene scene = diffuse_building();
  const int W = 32, H = 24, B = 8;
  RenderOptions base = unbiased_igi_options(W, H);
  base.camera = "corridor";
  const BlockStats& pt = diffuse_building_reference(scene, base, B);
  for (const VplCounts counts : {VplCounts::ErrorDiffusion, VplCounts::Dithered}) {
    RenderOptions o = base;
    o.igi.vpl_paths = 8;
    o.igi.vpl_counts = counts;
    FrameRenderer fr(scene, o);
    const BlockStats igi = igi_frames(fr, camera(scene, o.camera), 2048, B, nullptr, 0);
    expect_matches(igi, pt, name(counts));
  }
  RenderOptions o = base;
  o.igi.vpl_pdf = VplPdf::Importance;
  o.igi.interleave = 3;
  o.igi.vpl_paths = RenderOptions().igi.vpl_paths;
  ASSERT_EQ(o.igi.vpl_pdf, RenderOptions().igi.vpl_pdf) << "the default PDF";
  ASSERT_EQ(o.igi.interleave, RenderOptions().igi.interleave) << "the default interleave";
  FrameRenderer fr(scene, o);
  const BlockStats igi = igi_frames(fr, camera(scene, o.camera), kImportanceFrames, B, nullptr, 0);
  EXPECT_GT(fr.stats().pdf_change, 0.0) << "the importance PDF should still be learning";
  expect_matches(igi, pt, "importance PDF, 3 x 3 interleave");
}

// The furnace: every surface an area light of radiance 1 and albedo 1/2, so the answer is known:
// sum_{k=0}^{5} 2^-k at max depth 5 (and 1.5 at max depth 1), the same in every pixel.
TEST(IgiConvergesToPathTracer, Furnace) {
  Scene scene = load_scene("builtin:furnace");
  const int W = 32, H = 32, B = 8, R = 64;
  for (int depth : {1, 5}) {
    RenderOptions o = unbiased_igi_options(W, H);
    o.max_depth = depth;
    o.igi.vpl_paths = 256;
    FrameRenderer fr(scene, o);
    BlockStats igi = igi_frames(fr, scene.cameras[0], R, B, nullptr, 0);
    double expected = 0;
    for (int k = 0; k <= depth; ++k) expected += std::pow(0.5, k);
    BlockStats exact;
    exact.mean.assign(igi.mean.size(), expected);
    exact.var_of_mean.assign(igi.mean.size(), 0.0);
    expect_matches(igi, exact, depth == 1 ? "furnace, max depth 1" : "furnace, max depth 5");
  }
}

// Daylight (issue 24): a room lit only through its window by a sky map and a sun disc, with and without
// the window's portal. IGI's light paths from the sky start on the disc beyond the scene or (with the
// portal) on the window, its generation-0 VPLs are directions or window points; unclamped, the frames
// converge to the path tracer, with the importance PDF and interleaving too.
TEST(IgiConvergesToPathTracer, DaylitRoomWithAndWithoutItsPortal) {
  const int W = 48, H = 32, B = 8, R = 48;
  struct Case {
    bool portal, sun, importance;
    const char* what;
    bool second_portal = false;
  };
  for (const Case& c : {Case{true, false, false, "sky through the portal"}, Case{true, true, false, "sky and sun, portal"},
                        Case{false, true, false, "sky and sun, no portal"},
                        Case{true, true, true, "sky and sun, portal, importance PDF, 3 x 3 interleave"},
                        Case{true, true, false, "sky and sun, two portals chosen by their nearness", true}}) {
    Scene scene = test::window_room(c.portal, c.sun, 0.5f);
    if (c.second_portal) {
      // A portal out in the open facing away (its paths leave the scene): the frame loop then chooses
      // portals by their nearness to the camera, not by area, and the densities must follow
      Portal far{{{8, 1, 1}, {8, 2, 1}, {8, 2, 3}, {8, 1, 3}}};
      portal_frame(far);
      scene.portals.push_back(far);
      scene.sphere = SceneSphere{};
      scene.sphere = scene_sphere(scene);
      ASSERT_GT(portal_pmf_near(scene, camera(scene, "in").eye)[0], 0.6f);
    }
    RenderOptions o = unbiased_igi_options(W, H);
    o.camera = "in";
    if (c.importance) {
      o.igi.vpl_pdf = VplPdf::Importance;
      o.igi.interleave = 3;
      o.igi.vpl_paths = 128;
    }
    const BlockStats pt = path_tracer_blocks(scene, o, 512, B);
    EXPECT_GT(pt.mean.back(), 0.02) << c.what << ": the room should be lit";
    FrameRenderer fr(scene, o);
    const BlockStats igi = igi_frames(fr, camera(scene, o.camera), R, B, nullptr, 0);
    EXPECT_EQ(fr.stats().rays.nonfinite, 0u) << c.what;
    std::printf("%s: IGI %.5f +- %.5f, path tracer %.5f +- %.5f\n", c.what, igi.mean.back(),
                std::sqrt(igi.var_of_mean.back()), pt.mean.back(), std::sqrt(pt.var_of_mean.back()));
    expect_matches(igi, pt, c.what);
  }
}

// ---------------------------------------------------------------------------------------------------
// f. Determinism

TEST(IgiDeterminism, ThreadsAndTileSizesGiveIdenticalFrames) {
  struct Run {
    std::vector<Image> frames;
    std::vector<std::vector<double>> pdfs;
  };
  auto run = [](int threads, int tile, uint64_t seed) {
    Scene scene = load_scene("builtin:default");
    RenderOptions o = small_igi_options(70, 46);  // not a multiple of the tiles or of the 3x3 sets
    o.tile_size = tile;
    o.seed = seed;
    o.igi.estimate_fraction = 0.25;
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    FrameRenderer fr(scene, o);
    Run r;
    for (int f = 0; f < 3; ++f) {
      r.frames.push_back(fr.render_frame(camera(scene, "doorway")));
      r.pdfs.emplace_back(fr.light_pdf().begin(), fr.light_pdf().end());
    }
    return r;
  };
  const Run ref = run(1, 8, 5);
  ASSERT_NE(ref.pdfs[0], ref.pdfs[2]) << "the estimate should move the PDF";
  for (auto [threads, tile] : {std::pair{2, 8}, std::pair{1, 16}, std::pair{2, 16}, std::pair{2, 32}, std::pair{1, 32}}) {
    const Run r = run(threads, tile, 5);
    for (size_t f = 0; f < ref.frames.size(); ++f) {
      EXPECT_EQ(differing_pixels(r.frames[f], ref.frames[f]), 0u) << threads << " threads, tile " << tile << ", frame " << f;
      EXPECT_EQ(r.pdfs[f], ref.pdfs[f]) << threads << " threads, tile " << tile << ", frame " << f;
    }
  }
  // Another seed: another image (the comparison can fail)
  const Run other = run(2, 16, 6);
  EXPECT_GT(differing_pixels(other.frames[2], ref.frames[2]), ref.frames[2].pixels.size() / 4);
}

// ---------------------------------------------------------------------------------------------------
// g. Scene edits between frames

// The light that matters most to the view switched off and on again. Off: it gets no paths and the
// image darkens by a good share. On again: after a few frames (the PDF recovers with alpha) it has its
// paths back and the image is that of a renderer that never switched it off, at the same frame, to
// within a small share of what switching it off took away.
TEST(IgiSceneEdits, LightOffAndOnAgain) {
  Scene scene = load_scene("builtin:default"), untouched = load_scene("builtin:default");  // not a copy: Embree reads past the end
  RenderOptions o = small_igi_options(64, 48);
  o.igi.vpl_paths = 64;
  o.igi.estimate_fraction = 1;  // a settled estimate by frame 2: the light with most paths matters to the view
  o.igi.alpha = 0.5;
  FrameRenderer fr(scene, o), ref(untouched, o);
  const CameraDesc& pose = camera(scene, "doorway");
  auto both = [&] {
    const double a = image_mean(fr.render_frame(pose)), b = image_mean(ref.render_frame(pose));
    return std::pair{a, b};
  };
  for (int f = 0; f < 3; ++f) both();
  const std::vector<uint32_t> paths = fr.last_vpls().light_paths;
  const uint32_t L = uint32_t(std::max_element(paths.begin(), paths.end()) - paths.begin());
  const auto [mean_on, ref_on] = both();
  EXPECT_EQ(mean_on, ref_on) << "no edit yet: the same frames";
  EXPECT_GT(fr.last_vpls().light_paths[L], 0u);

  fr.set_light_enabled(L, false);
  EXPECT_FALSE(fr.light_enabled(L));
  double mean_off = 0;
  for (int f = 0; f < 2; ++f) {
    mean_off = both().first;
    EXPECT_EQ(fr.last_vpls().light_paths[L], 0u) << "light " << L << " is off";
    EXPECT_LT(mean_off, 0.9 * mean_on) << "switching off light " << L << " (" << paths[L] << " paths) barely changed the image";
  }
  const double drop = mean_on - mean_off;

  fr.set_light_enabled(L, true);
  EXPECT_TRUE(fr.light_enabled(L));
  std::pair<double, double> back{0, 0};
  for (int f = 0; f < 5; ++f) back = both();
  EXPECT_GE(fr.last_vpls().light_paths[L], ref.last_vpls().light_paths[L] / 2)
      << "light " << L << " has not got its paths back after 5 frames";
  EXPECT_LT(std::abs(back.first - back.second), 0.1 * drop)
      << "light " << L << " back on: mean " << back.first << ", never switched off " << back.second << ", off " << mean_off;
}

// With the power distribution the frames at a still pose do not change; an edit shows in the next frame,
// and undoing it gives the original frame back.
TEST(IgiSceneEdits, MaterialColourAndLightsWithStableFrames) {
  Scene scene = load_scene("builtin:default");
  RenderOptions o = small_igi_options(64, 48);
  o.igi.vpl_pdf = VplPdf::Power;
  FrameRenderer fr(scene, o);
  const CameraDesc& pose = camera(scene, "corridor");
  const Image first = fr.render_frame(pose);
  EXPECT_EQ(differing_pixels(fr.render_frame(pose), first), 0u) << "still pose, power PDF: the same frame";

  uint32_t wall = kInvalidId;
  for (size_t m = 0; m < scene.materials.size(); ++m)
    if (scene.materials[m].name == "wall") wall = uint32_t(m);
  ASSERT_NE(wall, kInvalidId);
  const Vec3f original = scene.materials[wall].base_color;
  fr.set_material_color(wall, Vec3f(0.9f, 0.2f, 0.2f));
  const Image red = fr.render_frame(pose);
  EXPECT_GT(differing_pixels(red, first), first.pixels.size() / 2);
  double r = 0, g = 0;
  for (size_t i = 0; i < red.pixels.size(); ++i) {
    r += double(red.pixels[i].x) - double(first.pixels[i].x);
    g += double(red.pixels[i].y) - double(first.pixels[i].y);
  }
  EXPECT_GT(r, 0.0) << "walls 0.9 red (from 0.6): redder";
  EXPECT_LT(g, 0.0) << "walls 0.2 green (from 0.6): less green";
  fr.set_material_color(wall, original);
  EXPECT_EQ(differing_pixels(fr.render_frame(pose), first), 0u) << "colour restored";

  // A light off and on again (the power PDF: only the counts' hysteresis remembers the edit): the
  // corridor's point light nearest the camera (the most powerful light is sealed in the storage room)
  uint32_t L = kInvalidId;
  float nearest = kInfinity;
  for (uint32_t l = 0; l < scene.lights.size(); ++l)
    if (const auto* pl = std::get_if<PointLight>(&scene.lights[l]); pl && length(pl->position - pose.eye) < nearest) {
      nearest = length(pl->position - pose.eye);
      L = l;
    }
  ASSERT_NE(L, kInvalidId);
  const std::vector<uint32_t> paths = fr.last_vpls().light_paths;
  ASSERT_GT(paths[L], 0u);
  fr.set_light_enabled(L, false);
  const double off = image_mean(fr.render_frame(pose));
  EXPECT_EQ(fr.last_vpls().light_paths[L], 0u);
  EXPECT_LT(off, 0.9 * image_mean(first));
  fr.set_light_enabled(L, true);
  const double on = image_mean(fr.render_frame(pose));
  EXPECT_GE(fr.last_vpls().light_paths[L] + 1, paths[L]) << "light " << L << " back on";
  EXPECT_NEAR(on, image_mean(first), 0.05 * image_mean(first));
}

// The window room with a sun placed by date (the spring equinox at Berkeley) and its sky baked for it,
// at clock time `hours`: the window faces east, so the morning sun shines in and the afternoon's does not.
Scene daylit_room(double hours) {
  Scene s = test::window_room(true, true, 0.5f);
  Daylight d;
  d.sun = 0;
  d.place.year = 2026, d.place.month = 3, d.place.day = 20;
  d.sky = 0;
  d.sky_width = 64;
  s.daylight = d;
  EXPECT_EQ(set_time_of_day(s, hours), "");
  return s;
}

// FrameRenderer::set_time_of_day: after it (and a reset) the frames are those of a renderer built on
// the scene at the new time, bit for bit; a sun switched off stays off; a sun with a fixed direction
// has no time of day (one line naming the scene).
TEST(IgiSceneEdits, TimeOfDayMovesTheSunAndItsSky) {
  Scene scene = daylit_room(9.5), at16 = daylit_room(16), off16 = daylit_room(16), at930 = daylit_room(9.5);
  RenderOptions o = small_igi_options(48, 32);
  o.camera = "in";
  o.igi.vpl_paths = 64;
  FrameRenderer fr(scene, o), ref(at16, o);
  const CameraDesc& pose = camera(scene, o.camera);
  const double morning = image_mean(fr.render_frame(pose));
  fr.set_time_of_day(16);
  fr.reset();
  const Image& a = fr.render_frame(pose);
  const Image& b = ref.render_frame(pose);
  EXPECT_EQ(differing_pixels(a, b), 0u) << "the frame at 16:00 is not a fresh renderer's at 16:00";
  EXPECT_LT(image_mean(a), 0.7 * morning) << "the morning sun through the east window should be gone";

  // Switched off, moved, on again: the sun of the new time
  FrameRenderer fo(off16, o);
  fo.set_light_enabled(0, false);
  fo.set_time_of_day(9.5);
  EXPECT_FALSE(fo.light_enabled(0));
  EXPECT_TRUE(is_black(std::get<DistantLight>(off16.lights[0]).irradiance));
  fo.set_light_enabled(0, true);
  EXPECT_EQ(std::get<DistantLight>(off16.lights[0]).direction, std::get<DistantLight>(at930.lights[0]).direction);
  EXPECT_EQ(std::get<DistantLight>(off16.lights[0]).irradiance, std::get<DistantLight>(at930.lights[0]).irradiance);

  Scene fixed = test::window_room(true, true, 0.5f);
  FrameRenderer ff(fixed, o);
  try {
    ff.set_time_of_day(12);
    ADD_FAILURE() << "a sun with a fixed direction got a time of day";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("test:window-room"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not placed by date"), std::string::npos) << e.what();
  }
}

// The sun, seen at all, has a whole path in every frame: a weak sun in a room lit by a strong lamp has
// a small share of the estimate, and a chance of one path (weight 1 / chance) would light the whole
// frame's sun patch in some frames and not in others.
TEST(IgiDaylight, TheSunSeenAtAllHasAPathInEveryFrame) {
  Scene scene = test::window_room(true, true, 0.5f);
  std::get<DistantLight>(scene.lights[0]).irradiance = Vec3f(0.05f);
  scene.lights.emplace_back(PointLight{{2, 2.5f, 2}, Vec3f(40.0f)});
  finalize_scene(scene, false);
  RenderOptions o = small_igi_options(48, 32);
  o.camera = "in";
  FrameRenderer fr(scene, o);
  const CameraDesc& pose = camera(scene, o.camera);
  int seen = 0;
  for (int f = 0; f < 12; ++f) {
    fr.render_frame(pose);
    if (!(fr.light_pdf()[0] > 0)) continue;
    ++seen;
    EXPECT_LT(fr.light_pdf()[0], 0.05) << "the sun should be a small share here";
    EXPECT_GE(fr.last_vpls().light_paths[0], 1u) << "frame " << f << ": the sun (share " << fr.light_pdf()[0] << ") has no path";
  }
  EXPECT_GE(seen, 6) << "the estimate should see the sun";
}

}  // namespace
}  // namespace candela
