// Small vector math used everywhere: Vec2f, Vec3f, Frame, Bounds3f, 4x4 affine transforms.
// RGB radiance is a Vec3f too (Candela renders in linear RGB).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace candela {

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr double kPiD = 3.14159265358979323846;
inline constexpr float kInvPi = 0.31830988618379067154f;
inline constexpr float kInv2Pi = 0.15915494309189533577f;
inline constexpr float kInv4Pi = 0.07957747154594766788f;
inline constexpr float kInfinity = std::numeric_limits<float>::infinity();
// Largest float strictly below one: the upper end of every sample in [0, 1).
inline constexpr float kOneMinusEpsilon = 0x1.fffffep-1f;

struct Vec2f {
  float x = 0, y = 0;
  constexpr Vec2f() = default;
  constexpr Vec2f(float x_, float y_) : x(x_), y(y_) {}
  constexpr float operator[](int i) const { return i == 0 ? x : y; }
};

struct Vec3f {
  float x = 0, y = 0, z = 0;
  constexpr Vec3f() = default;
  constexpr explicit Vec3f(float v) : x(v), y(v), z(v) {}
  constexpr Vec3f(float x_, float y_, float z_) : x(x_), y(y_), z(z_) {}
  constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3f operator-() const { return {-x, -y, -z}; }
  constexpr Vec3f& operator+=(const Vec3f& o) { x += o.x; y += o.y; z += o.z; return *this; }
  constexpr Vec3f& operator-=(const Vec3f& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  constexpr Vec3f& operator*=(const Vec3f& o) { x *= o.x; y *= o.y; z *= o.z; return *this; }
  constexpr Vec3f& operator*=(float s) { x *= s; y *= s; z *= s; return *this; }
  constexpr Vec3f& operator/=(float s) { return *this *= 1.0f / s; }
  constexpr bool operator==(const Vec3f& o) const = default;
};

constexpr Vec3f operator+(Vec3f a, const Vec3f& b) { return a += b; }
constexpr Vec3f operator-(Vec3f a, const Vec3f& b) { return a -= b; }
constexpr Vec3f operator*(Vec3f a, const Vec3f& b) { return a *= b; }
constexpr Vec3f operator*(Vec3f a, float s) { return a *= s; }
constexpr Vec3f operator*(float s, Vec3f a) { return a *= s; }
constexpr Vec3f operator/(Vec3f a, float s) { return a /= s; }
constexpr Vec3f operator/(const Vec3f& a, const Vec3f& b) { return {a.x / b.x, a.y / b.y, a.z / b.z}; }

constexpr float dot(const Vec3f& a, const Vec3f& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline float absdot(const Vec3f& a, const Vec3f& b) { return std::abs(dot(a, b)); }
constexpr Vec3f cross(const Vec3f& a, const Vec3f& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length(const Vec3f& v) { return std::sqrt(dot(v, v)); }
constexpr float length_squared(const Vec3f& v) { return dot(v, v); }
inline Vec3f normalize(const Vec3f& v) { return v / length(v); }
inline Vec3f vmin(const Vec3f& a, const Vec3f& b) {
  return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
}
inline Vec3f vmax(const Vec3f& a, const Vec3f& b) {
  return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
}
inline Vec3f vabs(const Vec3f& a) { return {std::abs(a.x), std::abs(a.y), std::abs(a.z)}; }
constexpr float max_component(const Vec3f& v) { return std::max(v.x, std::max(v.y, v.z)); }
constexpr float average(const Vec3f& v) { return (v.x + v.y + v.z) * (1.0f / 3.0f); }
// Rec. 709 luminance of a linear RGB value.
constexpr float luminance(const Vec3f& c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }
inline bool is_finite(const Vec3f& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
constexpr bool is_black(const Vec3f& v) { return v.x == 0 && v.y == 0 && v.z == 0; }
// Reflect wo about n (both pointing away from the surface).
constexpr Vec3f reflect(const Vec3f& wo, const Vec3f& n) { return 2.0f * dot(wo, n) * n - wo; }
inline Vec3f face_forward(const Vec3f& n, const Vec3f& v) { return dot(n, v) < 0 ? -n : n; }

template <typename T>
constexpr T clamp(T v, T lo, T hi) { return v < lo ? lo : (v > hi ? hi : v); }
template <typename T>
constexpr T lerp(float t, const T& a, const T& b) { return (1 - t) * a + t * b; }
inline float safe_sqrt(float x) { return std::sqrt(std::max(0.0f, x)); }
constexpr float sqr(float x) { return x * x; }
inline float smooth_step(float a, float b, float x) {
  if (a == b) return x < a ? 0.0f : 1.0f;
  float t = clamp((x - a) / (b - a), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

// Orthonormal basis with z along n (Duff et al. 2017, "Building an orthonormal basis, revisited").
struct Frame {
  Vec3f s, t, n;
  Frame() = default;
  explicit Frame(const Vec3f& normal) : n(normal) {
    float sign = std::copysign(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float b = n.x * n.y * a;
    s = {1 + sign * n.x * n.x * a, sign * b, -sign * n.x};
    t = {b, sign + n.y * n.y * a, -n.y};
  }
  Vec3f to_local(const Vec3f& v) const { return {dot(v, s), dot(v, t), dot(v, n)}; }
  Vec3f to_world(const Vec3f& v) const { return s * v.x + t * v.y + n * v.z; }
};

struct Bounds3f {
  Vec3f lo{kInfinity}, hi{-kInfinity};
  void extend(const Vec3f& p) { lo = vmin(lo, p); hi = vmax(hi, p); }
  void extend(const Bounds3f& b) { lo = vmin(lo, b.lo); hi = vmax(hi, b.hi); }
  bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
  Vec3f center() const { return (lo + hi) * 0.5f; }
  Vec3f diagonal() const { return hi - lo; }
  bool contains(const Vec3f& p) const {
    return p.x >= lo.x && p.y >= lo.y && p.z >= lo.z && p.x <= hi.x && p.y <= hi.y && p.z <= hi.z;
  }
};

// Affine transform as a row-major 3x4 matrix (the last row of the 4x4 is 0 0 0 1).
struct Transform {
  float m[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};

  Vec3f point(const Vec3f& p) const {
    return {m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z + m[0][3],
            m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z + m[1][3],
            m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z + m[2][3]};
  }
  Vec3f vector(const Vec3f& v) const {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
  }
  float det3() const {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  }
  // Transforms a normal by the cofactor matrix of the linear part, det * inverse transpose: callers
  // normalise, and must negate the result when det3() < 0 to keep the normal on the same side.
  Vec3f normal(const Vec3f& n) const {
    float c[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
        c[i][j] = m[i1][j1] * m[i2][j2] - m[i1][j2] * m[i2][j1];
      }
    return {c[0][0] * n.x + c[0][1] * n.y + c[0][2] * n.z, c[1][0] * n.x + c[1][1] * n.y + c[1][2] * n.z,
            c[2][0] * n.x + c[2][1] * n.y + c[2][2] * n.z};
  }
  friend Transform operator*(const Transform& a, const Transform& b) {
    Transform r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j) {
        float v = (j == 3) ? a.m[i][3] : 0.0f;
        for (int k = 0; k < 3; ++k) v += a.m[i][k] * b.m[k][j];
        r.m[i][j] = v;
      }
    return r;
  }
  static Transform translate(const Vec3f& t) {
    Transform r;
    r.m[0][3] = t.x; r.m[1][3] = t.y; r.m[2][3] = t.z;
    return r;
  }
  static Transform scale(const Vec3f& s) {
    Transform r;
    r.m[0][0] = s.x; r.m[1][1] = s.y; r.m[2][2] = s.z;
    return r;
  }
  // Rotation by a unit quaternion (x, y, z, w), as glTF stores it.
  static Transform rotate_quaternion(float x, float y, float z, float w) {
    Transform r;
    r.m[0][0] = 1 - 2 * (y * y + z * z); r.m[0][1] = 2 * (x * y - z * w);     r.m[0][2] = 2 * (x * z + y * w);
    r.m[1][0] = 2 * (x * y + z * w);     r.m[1][1] = 1 - 2 * (x * x + z * z); r.m[1][2] = 2 * (y * z - x * w);
    r.m[2][0] = 2 * (x * z - y * w);     r.m[2][1] = 2 * (y * z + x * w);     r.m[2][2] = 1 - 2 * (x * x + y * y);
    return r;
  }
  // Rotation by angle_deg degrees about axis (right-handed).
  static Transform rotate_axis(const Vec3f& axis, float angle_deg) {
    Vec3f a = normalize(axis);
    float h = angle_deg * kPi / 360.0f;
    float s = std::sin(h);
    return rotate_quaternion(a.x * s, a.y * s, a.z * s, std::cos(h));
  }
};

}  // namespace candela
