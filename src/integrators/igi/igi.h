// Instant Global Illumination shading (Wald, Kollig, Benthin, Keller & Slusallek 2002; Wald, Benthin &
// Slusallek 2003, sec. 5): every pixel is lit by the VPLs of its interleave set, one shadow ray each,
// traced in packets of 16 pixels towards the same VPL ("all rays do exactly the same"); then the
// discontinuity filter averages the demodulated irradiance over each N x M block between pixels whose
// depth, normal and material agree.
//
// Per pixel, camera rays follow mirrors (tracing the reflected ray) to the first non-specular surface,
// the shading point. Emitters seen directly or through mirrors are added unfiltered.
#pragma once

#include <cstdint>
#include <vector>

#include "accel/accel.h"
#include "film/film.h"
#include "film/image.h"
#include "integrators/igi/vpl.h"
#include "integrators/integrator.h"
#include "lights/frame_estimate.h"
#include "materials/bsdf.h"
#include "scene/interaction.h"

namespace candela {

// A camera ray's mirror bounce (igi.cpp's shading points, vpl_accept.cpp's view points): the reflected
// ray from sp into `ray` and its throughput into T; false where the chain ends (no reflection, or black).
inline bool follow_mirror(const BSDF& bsdf, const SurfacePoint& sp, const Vec3f& wo, Vec3f& T, Ray& ray) {
  auto bs = bsdf.sample(wo, Vec2f(0.5f, 0.5f));
  if (!bs) return false;
  T *= bs->f * (absdot(bs->wi, sp.ns) / bs->pdf);
  if (is_black(T)) return false;
  ray.o = offset_ray_origin(sp.p, face_forward(sp.ng, bs->wi));
  ray.d = bs->wi;
  ray.tmin = 0;
  ray.tmax = kInfinity;
  return true;
}

// The per-pixel channels the filter and the final composition read (row-major): the full frame, or a
// window of it at (x0, y0) (a distributed tile and the apron its filter reads). Pixels are addressed
// by their image coordinates.
struct GBuffer {
  int x0 = 0, y0 = 0;  // the image pixel of the first entry
  int width = 0, height = 0;
  std::vector<float> depth;         // path length from the eye to the shading point; infinity: none
  std::vector<Vec3f> position;      // the shading point
  std::vector<Vec3f> normal;        // shading normal at the shading point
  std::vector<uint32_t> material;   // material id at the shading point; kInvalidId: none
  std::vector<Vec3f> albedo;        // reflectance at the shading point times the mirror throughput
  std::vector<Vec3f> irradiance;    // VPL light divided by albedo (per channel; 0 where albedo is 0)
  std::vector<Vec3f> emission;      // emitters seen directly or through mirrors

  void resize(int w, int h) { resize(TileRect{0, 0, w, h}); }
  void resize(const TileRect& window);
  size_t index(int x, int y) const { return size_t(y - y0) * size_t(width) + size_t(x - x0); }
};

struct IgiShadeSettings {
  int interleave = 3;          // N = M: 1, 3 or 5
  float clamp_distance = 0.1f;  // metres; the VPL's squared distance is clamped below by its square (0: off)
  int max_depth = 5;
  uint32_t sample_index = 0;   // camera sample (pixel jitter): 0 for the stable frame, r in refinement
  int set_offset = 0;          // pixel (x, y) sees interleave set ((x + ox) mod N) + N ((y + oy) mod N), with
                               // ox = k mod N, oy = (k + k / N) mod N for k = set_offset: k = 0 .. N^2 - 1
                               // give every pixel every set once (the temporal reuse rotates k by frame)
  double estimate_fraction = 0;  // share of pixels that trace an estimation path (0: none)
  TileRect estimate_tile{0, 0, 1 << 30, 1 << 30};  // and only pixels inside (not the apron a distributed tile
                                                   // shades for its own filter: its neighbour traces those)
  uint64_t estimate_seed = 0;    // the estimate's own seed (its frame index folded in)
};

// Shades one tile into gbuffer: camera rays (packets), mirror chains, the VPL sum of each pixel's set,
// and, for a hashed subset of its pixels, an estimation path from the same primary hit into `credit`
// (est_ctx: the estimation light sampler; may be null when estimate_fraction is 0), whose rays go to
// est_counters and whose time (thread seconds) is added to est_seconds. Deterministic per pixel: the
// result does not depend on the tile's size or neighbours.
void igi_shade_tile(const RenderContext& ctx, const VplFrame& vpls, const IgiShadeSettings& settings, const TileRect& tile,
                    GBuffer& gbuffer, const RenderContext* est_ctx, TileCredit* credit, RayCounters& counters,
                    RayCounters& est_counters, double& est_seconds);

// The discontinuity filter over rows [y0, y1) (or the pixels of `rect`): for each pixel with a shading
// point, the mean of the irradiance of the pixels of its N x N window (centred; clipped at the border
// of the G-buffer's window, which for a tile's window is its apron or the image border) whose material is
// the same, whose normal is within acos(normal_cos), and which lie on the same surface: depth within
// `depth_tolerance` relative, or (for walls seen at grazing angles, whose depth changes fast from pixel
// to pixel) the neighbour's point within `plane_tolerance` x depth of the pixel's tangent plane; then
// image = emission + albedo * that mean. n = 1 or filter off: no averaging.
struct FilterSettings {
  int n = 3;
  float depth_tolerance = 0.05f;
  float plane_tolerance = 0.01f;
  float normal_cos = 0.9f;
};
// What the temporal reuse needs of the filter besides the image, per image pixel (sized as `out` by the
// caller): the filtered irradiance (the mean above), and per channel the smallest and largest
// irradiance among the window's pixels it averaged (the range the history is clamped to).
struct FilterExtras {
  std::vector<Vec3f> mean, lo, hi;
};
void discontinuity_filter(const GBuffer& gbuffer, const FilterSettings& settings, const TileRect& rect, Image& out,
                          FilterExtras* extras = nullptr);
inline void discontinuity_filter(const GBuffer& gbuffer, const FilterSettings& settings, int y0, int y1, Image& out,
                                 FilterExtras* extras = nullptr) {
  discontinuity_filter(gbuffer, settings, TileRect{gbuffer.x0, y0, gbuffer.x0 + gbuffer.width, y1}, out, extras);
}
// The pixels a tile's filter reads around it: the window radius N / 2 (0 with the filter off), within the image.
TileRect filter_apron(const TileRect& tile, int n, int width, int height);

// The interleave set pixel (x, y) sees (IgiShadeSettings::set_offset).
inline int interleave_set(int x, int y, int n, int offset) {
  const int ox = offset % n, oy = (offset + offset / n) % n;
  return (x + ox) % n + n * ((y + oy) % n);
}

}  // namespace candela
