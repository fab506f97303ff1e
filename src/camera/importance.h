// Importance of the pinhole camera: the functions light tracing and bidirectional path tracing need to
// treat the camera as the adjoint of a light (Veach 1997, sec. 4.5; pbrt-v4's PerspectiveCamera::We,
// PDF_We and SampleWi with lens radius 0).
//
// Conventions. The camera sits at one point, the eye (a delta in position: pdf_pos = 1, and no ray can hit
// it). Directions are unit vectors leaving the eye, in world space. The image is the rectangle
// forward + sx * dx + sy * dy, sx, sy in [-1, 1], on the plane at distance 1 in front of the eye; its
// area is A = |2 dx| |2 dy|. Camera::generate_ray picks a point uniformly on that rectangle for a uniform
// film point, so the direction density is 1 / (A cos^3 theta) per unit solid angle, and the importance
// normalised over the whole image is We = 1 / (A cos^4 theta): a splat of value C adds C to the pixel its
// raster position falls in, and the pixel's estimate is the sum of its splats over the samples per pixel
// (pbrt-v4: Film::AddSplat, then scale 1 / spp).
#pragma once

#include <optional>

#include "camera/camera.h"
#include "core/math.h"

namespace candela {

struct CameraImportance {
  Vec3f eye, forward;  // eye position; unit viewing direction
  Vec3f dx, dy;        // half extents of the image rectangle at distance 1 (right, up)
  int width = 0, height = 0;
  float film_area = 0;  // A = 4 |dx| |dy|

  CameraImportance() = default;
  explicit CameraImportance(const Camera& camera)
      : eye(camera.position()), forward(camera.forward()), width(camera.width()), height(camera.height()) {
    dx = camera.film_dx();
    dy = camera.film_dy();
    film_area = 4 * length(dx) * length(dy);
  }

  // Film position (pixels, x right, y down) that unit direction w from the eye passes through; empty
  // when w points behind the camera or outside the image.
  std::optional<Vec2f> raster(const Vec3f& w) const {
    float cos_theta = dot(w, forward);
    if (!(cos_theta > 0)) return std::nullopt;
    Vec3f q = w / cos_theta - forward;
    float sx = dot(q, dx) / length_squared(dx), sy = dot(q, dy) / length_squared(dy);
    float x = 0.5f * (sx + 1) * float(width), y = 0.5f * (1 - sy) * float(height);
    if (!(x >= 0 && y >= 0 && x < float(width) && y < float(height))) return std::nullopt;
    return Vec2f(x, y);
  }

  // Importance emitted from the eye along unit w: 1 / (A cos^4 theta) inside the image, 0 outside.
  float We(const Vec3f& w) const {
    if (!raster(w)) return 0.0f;
    float c = dot(w, forward);
    return 1.0f / (film_area * sqr(sqr(c)));
  }

  // Solid-angle density of the direction of a camera ray (generate_ray at a uniform film point) along
  // unit w: 1 / (A cos^3 theta) inside the image, 0 outside. The position density is a delta (1).
  float pdf_dir(const Vec3f& w) const {
    if (!raster(w)) return 0.0f;
    float c = dot(w, forward);
    return 1.0f / (film_area * c * sqr(c));
  }
};

// A connection from a point in the scene to the eye (pbrt-v4's CameraWiSample).
struct CameraWiSample {
  Vec3f wi;        // unit direction from the reference point to the eye
  float dist = 0;  // distance from the reference point to the eye
  float We = 0;    // importance along -wi (see CameraImportance::We)
  float pdf = 0;   // density of the eye as seen from the reference point, per unit solid angle:
                   // dist^2 / cos theta_eye (pbrt-v4 with lens area 1 for a pinhole)
  Vec2f raster;    // film position of the connection, pixels
};

// Connects point p_ref to the eye, as sample_li connects a point to a point light: the importance
// arriving at p_ref along wi is We / pdf, so a light subpath vertex with throughput beta and BSDF value f
// contributes beta * f * |cos at p_ref| * We / pdf at film position `raster` (visibility not tested).
// Empty when p_ref is at the eye, behind the camera or outside the image. A pinhole needs no random
// numbers.
inline std::optional<CameraWiSample> sample_camera_wi(const CameraImportance& cam, const Vec3f& p_ref) {
  Vec3f d = cam.eye - p_ref;
  float dist2 = length_squared(d);
  if (!(dist2 > 0)) return std::nullopt;
  CameraWiSample s;
  s.dist = std::sqrt(dist2);
  s.wi = d / s.dist;
  auto r = cam.raster(-s.wi);
  if (!r) return std::nullopt;
  float cos_eye = dot(-s.wi, cam.forward);
  s.raster = *r;
  s.We = 1.0f / (cam.film_area * sqr(sqr(cos_eye)));
  s.pdf = dist2 / cos_eye;
  if (!std::isfinite(s.We) || !std::isfinite(s.pdf)) return std::nullopt;
  return s;
}

}  // namespace candela
