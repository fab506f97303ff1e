// Pinhole perspective camera. Film coordinates: x right, y down, in pixels; (0,0) is the top-left
// corner of the top-left pixel. The field of view is vertical.
#pragma once

#include "accel/accel.h"
#include "core/math.h"
#include "scene/scene.h"

namespace candela {

class Camera {
 public:
  Camera(const CameraDesc& desc, int width, int height) : width_(width), height_(height) {
    eye_ = desc.eye;
    Vec3f forward = normalize(desc.target - desc.eye);
    Vec3f right = normalize(cross(forward, desc.up));
    Vec3f up = cross(right, forward);
    float tan_half = std::tan(0.5f * desc.vfov_degrees * kPi / 180.0f);
    float aspect = float(width) / float(height);
    // Direction for film point (x, y) = forward + (2x/w - 1) * dx + (1 - 2y/h) * dy.
    dx_ = right * (tan_half * aspect);
    dy_ = up * tan_half;
    forward_ = forward;
  }

  // Primary ray through film point (x, y) in pixels; the direction is unit length.
  Ray generate_ray(float x, float y) const {
    float sx = 2 * x / float(width_) - 1, sy = 1 - 2 * y / float(height_);
    Ray r;
    r.o = eye_;
    r.d = normalize(forward_ + sx * dx_ + sy * dy_);
    return r;
  }

  // Film point (x, y) in pixels that world point p projects to (generate_ray's inverse); false when p
  // is not in front of the eye or projects outside the film.
  bool project(const Vec3f& p, float& x, float& y) const {
    const Vec3f d = p - eye_;
    const float z = dot(d, forward_);
    if (!(z > 0)) return false;
    const Vec3f q = d / z;
    const float sx = dot(q, dx_) / length_squared(dx_), sy = dot(q, dy_) / length_squared(dy_);
    x = (sx + 1) * 0.5f * float(width_);
    y = (1 - sy) * 0.5f * float(height_);
    return x >= 0 && y >= 0 && x < float(width_) && y < float(height_);
  }

  int width() const { return width_; }
  int height() const { return height_; }
  const Vec3f& position() const { return eye_; }
  const Vec3f& forward() const { return forward_; }
  // Half-extent vectors of the image on the plane at distance 1 in front of the eye: a ray's direction
  // is forward + sx * film_dx + sy * film_dy with sx, sy in [-1, 1] (x right, y up).
  const Vec3f& film_dx() const { return dx_; }
  const Vec3f& film_dy() const { return dy_; }

 private:
  int width_, height_;
  Vec3f eye_, forward_, dx_, dy_;
};

}  // namespace candela
