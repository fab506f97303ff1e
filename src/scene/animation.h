// Node animation as glTF 2.0 defines it (sec. 3.11, "Animations", and Appendix C, "Interpolation"):
// what a camera path read from a glTF file's animations holds. Plain data; the glTF loader fills and
// checks it (times finite, at least 0 and strictly increasing; values finite; rotations non-zero), so
// evaluation does not fail.
#pragma once

#include <cstdint>
#include <vector>

#include "core/math.h"

namespace candela {

enum class Interpolation : uint8_t { Step, Linear, CubicSpline };

// One animated property of a node: key times in seconds (strictly increasing) and the values, `width`
// numbers each: 3 for a translation or a scale, 4 for a rotation quaternion (x, y, z, w; unit for Step
// and Linear). CubicSpline keeps three values per key in glTF's order: in-tangent, value, out-tangent.
struct AnimationCurve {
  Interpolation interpolation = Interpolation::Linear;
  int width = 3;
  std::vector<float> times;
  std::vector<float> values;  // times.size() * width, x3 for CubicSpline

  bool empty() const { return times.empty(); }
  // The value at `time` into out[0 .. width). Before the first key and after the last, the first and
  // last key's value (glTF clamps). Step: the value of the last key at or before `time`. Linear: lerp,
  // and for rotations slerp along the shorter arc. CubicSpline: the cubic Hermite spline whose tangents
  // are scaled by the key interval t[k+1] - t[k]. Rotations come out as unit quaternions.
  void evaluate(double time, double* out) const;
};

// A node on the chain from the scene's root down to a camera, driven by an animation. Properties
// without a curve keep the node's own (rest) translation, rotation or scale.
struct AnimatedNode {
  Transform above;  // static: from the previous animated node (or the world) to this node's parent
  double translation[3] = {0, 0, 0};
  double rotation[4] = {0, 0, 0, 1};  // unit quaternion x, y, z, w
  double scale[3] = {1, 1, 1};
  AnimationCurve translation_curve, rotation_curve, scale_curve;

  // This node's local transform translate x rotate x scale at `time`.
  Transform local(double time) const;
};

// The world transform of an animated camera node:
//   nodes[0].above x nodes[0].local(t) x nodes[1].above x nodes[1].local(t) x ... x below.
struct NodeAnimation {
  std::vector<AnimatedNode> nodes;  // from the root down; at least one
  Transform below;  // static: from the last animated node to the camera node, the camera's own included
  float start = 0, end = 0;  // first and last key time over every curve

  Transform world(double time) const;
};

}  // namespace candela
