#include "scene/animation.h"

#include <algorithm>
#include <cmath>

namespace candela {

namespace {

void normalize4(double* q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (n > 0)
    for (int c = 0; c < 4; ++c) q[c] /= n;
}

}  // namespace

void AnimationCurve::evaluate(double time, double* out) const {
  const size_t w = size_t(width);
  const size_t n = times.size();
  const size_t stride = interpolation == Interpolation::CubicSpline ? 3 * w : w;
  const size_t value_offset = interpolation == Interpolation::CubicSpline ? w : 0;  // past the in-tangent
  auto value = [&](size_t k, size_t c) { return double(values[k * stride + value_offset + c]); };
  auto finish = [&] {
    if (width == 4) normalize4(out);
  };

  // Clamped ends (and a single key)
  if (n == 0) return;
  if (n == 1 || time <= double(times.front()) || time >= double(times.back())) {
    const size_t k = (n == 1 || time <= double(times.front())) ? 0 : n - 1;
    for (size_t c = 0; c < w; ++c) out[c] = value(k, c);
    return finish();
  }
  // The key interval [t_k, t_k+1) holding `time`
  // (upper_bound compares in float: a time just below the last key may round onto it, so k is clamped)
  const size_t k = std::min(size_t(std::upper_bound(times.begin(), times.end(), float(time)) - times.begin()), n - 1) - 1;
  const double t0 = double(times[k]), t1 = double(times[k + 1]);
  const double td = t1 - t0;
  const double s = std::clamp((time - t0) / td, 0.0, 1.0);

  switch (interpolation) {
    case Interpolation::Step:
      for (size_t c = 0; c < w; ++c) out[c] = value(k, c);
      break;
    case Interpolation::Linear:
      if (width == 4) {
        // Slerp along the shorter arc (glTF 2.0, Appendix C): a = acos(|q0.q1|), the sign of q0.q1 on q1
        double d = 0;
        for (size_t c = 0; c < 4; ++c) d += value(k, c) * value(k + 1, c);
        const double sign = d < 0 ? -1.0 : 1.0;
        const double a = std::acos(std::min(1.0, std::abs(d)));
        double w0 = 1 - s, w1 = s;
        if (a > 1e-6) {  // else the keys coincide and lerp is exact to double precision
          w0 = std::sin(a * (1 - s)) / std::sin(a);
          w1 = std::sin(a * s) / std::sin(a);
        }
        for (size_t c = 0; c < 4; ++c) out[c] = w0 * value(k, c) + sign * w1 * value(k + 1, c);
      } else {
        for (size_t c = 0; c < w; ++c) out[c] = (1 - s) * value(k, c) + s * value(k + 1, c);
      }
      break;
    case Interpolation::CubicSpline: {
      // p(s) = (2s^3 - 3s^2 + 1) v_k + td (s^3 - 2s^2 + s) b_k + (-2s^3 + 3s^2) v_k+1 + td (s^3 - s^2) a_k+1,
      // b_k the out-tangent of key k, a_k+1 the in-tangent of key k+1 (glTF 2.0, Appendix C)
      const double s2 = s * s, s3 = s2 * s;
      const double h00 = 2 * s3 - 3 * s2 + 1, h10 = td * (s3 - 2 * s2 + s), h01 = -2 * s3 + 3 * s2, h11 = td * (s3 - s2);
      const float* key0 = &values[k * stride];
      const float* key1 = &values[(k + 1) * stride];
      for (size_t c = 0; c < w; ++c) {
        const double v0 = double(key0[w + c]), b0 = double(key0[2 * w + c]);
        const double v1 = double(key1[w + c]), a1 = double(key1[c]);
        out[c] = h00 * v0 + h10 * b0 + h01 * v1 + h11 * a1;
      }
      break;
    }
  }
  finish();
}

Transform AnimatedNode::local(double time) const {
  double t[3] = {translation[0], translation[1], translation[2]};
  double r[4] = {rotation[0], rotation[1], rotation[2], rotation[3]};
  double s[3] = {scale[0], scale[1], scale[2]};
  if (!translation_curve.empty()) translation_curve.evaluate(time, t);
  if (!rotation_curve.empty()) rotation_curve.evaluate(time, r);
  if (!scale_curve.empty()) scale_curve.evaluate(time, s);
  return Transform::translate(Vec3f(float(t[0]), float(t[1]), float(t[2]))) *
         Transform::rotate_quaternion(float(r[0]), float(r[1]), float(r[2]), float(r[3])) *
         Transform::scale(Vec3f(float(s[0]), float(s[1]), float(s[2])));
}

Transform NodeAnimation::world(double time) const {
  Transform xf;
  for (const AnimatedNode& node : nodes) xf = xf * node.above * node.local(time);
  return xf * below;
}

}  // namespace candela
