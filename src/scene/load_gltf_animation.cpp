// glTF camera animations -> camera paths (glTF 2.0, 3.11; docs/ARCHITECTURE.md, "Data flow of camera
// paths"): every animation whose channels drive a node on a camera's chain (the camera node and its
// parents) becomes one CameraPath per camera it moves, holding the chain as a NodeAnimation.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "scene/gltf_importer.h"
#include "scene/import.h"

namespace candela::importers {

// ---- Camera animations -> camera paths (glTF 2.0, 3.11) ----
// Only the channels that drive a node on some camera's chain (the camera node and its parents) are
// read and checked: animations of anything else do not matter to Candela.
std::string GltfImporter::animation_label(size_t ai) const {
  const std::string& name = model_.animations[ai].name;
  return name.empty() ? fmt::format("animation {}", ai) : fmt::format("animation '{}'", name);
}

// The frame rate a file may state: "extras": {"fps": N} on the animation, else on the default scene.
float GltfImporter::frame_rate(size_t ai) const {
  auto read = [&](const tinygltf::Value& extras, const std::string& where) -> std::optional<float> {
    if (!extras.IsObject() || !extras.Has("fps")) return std::nullopt;
    const tinygltf::Value& v = extras.Get("fps");
    const double fps = v.IsNumber() ? v.GetNumberAsDouble() : -1.0;
    if (!(fps > 0 && fps <= 1000)) throw_user_error("{}: {}: extras.fps must be a number in (0, 1000]", file_, where);
    return float(fps);
  };
  if (auto fps = read(model_.animations[ai].extras, animation_label(ai))) return *fps;
  if (!model_.scenes.empty()) {
    const size_t s = model_.defaultScene >= 0 && size_t(model_.defaultScene) < model_.scenes.size() ? size_t(model_.defaultScene) : 0;
    if (auto fps = read(model_.scenes[s].extras, fmt::format("scene {}", s))) return *fps;
  }
  return 30.0f;
}

// The curve of one channel's sampler, checked: input SCALAR float times, finite, from 0 and strictly
// increasing; output VEC3 float (translation, scale) or VEC4 float or normalised integers (rotation),
// one value per time (three for CUBICSPLINE), finite, rotations not zero (and unit for STEP and LINEAR).
AnimationCurve GltfImporter::read_curve(const tinygltf::Animation& anim, int sampler_index, bool rotation, const std::string& what) const {
  if (sampler_index < 0 || size_t(sampler_index) >= anim.samplers.size())
    throw_user_error("{}: {}: sampler {} does not exist", file_, what, sampler_index);
  const tinygltf::AnimationSampler& smp = anim.samplers[size_t(sampler_index)];
  AnimationCurve curve;
  curve.width = rotation ? 4 : 3;
  if (smp.interpolation == "LINEAR") curve.interpolation = Interpolation::Linear;
  else if (smp.interpolation == "STEP") curve.interpolation = Interpolation::Step;
  else if (smp.interpolation == "CUBICSPLINE") curve.interpolation = Interpolation::CubicSpline;
  else throw_user_error("{}: {}: interpolation '{}' is not LINEAR, STEP or CUBICSPLINE", file_, what, smp.interpolation);
  auto accessor_type = [&](int index) { return model_.accessors[size_t(index)].type; };

  // Key times
  const AccessorView in = view(smp.input, what + " input");
  if (accessor_type(smp.input) != TINYGLTF_TYPE_SCALAR || in.component_type != kComponentFloat)
    throw_user_error("{}: {}: input accessor {} must be SCALAR float (key times)", file_, what, smp.input);
  if (in.count == 0) throw_user_error("{}: {}: input accessor {} has no key times", file_, what, smp.input);
  // An accessor without a buffer view is all zeros (times that cannot increase), and its count is
  // bounded by nothing in the file: refuse it before allocating
  if (!in.data) throw_user_error("{}: {}: input accessor {} has no buffer view (no key times)", file_, what, smp.input);
  curve.times.resize(in.count);
  for (size_t k = 0; k < in.count; ++k) {
    in.read(k, &curve.times[k]);
    const float t = curve.times[k];
    if (!std::isfinite(t)) throw_user_error("{}: {}: key time {} is not a finite number", file_, what, k);
    if (k == 0 && t < 0) throw_user_error("{}: {}: key time 0 is negative ({} s)", file_, what, t);
    if (k > 0 && !(t > curve.times[k - 1]))
      throw_user_error("{}: {}: key times are not strictly increasing (time {} is {} s, after {} s)", file_, what, k, t,
                       curve.times[k - 1]);
  }

  // Values
  const AccessorView out = view(smp.output, what + " output");
  const bool cubic = curve.interpolation == Interpolation::CubicSpline;
  if (rotation) {
    const bool ok_type = out.component_type == kComponentFloat ||
                         (out.normalized && out.component_type != kComponentUnsignedInt);
    if (accessor_type(smp.output) != TINYGLTF_TYPE_VEC4 || !ok_type)
      throw_user_error("{}: {}: output accessor {} must be VEC4 float or normalised integers (quaternions)", file_, what, smp.output);
  } else if (accessor_type(smp.output) != TINYGLTF_TYPE_VEC3 || out.component_type != kComponentFloat) {
    throw_user_error("{}: {}: output accessor {} must be VEC3 float", file_, what, smp.output);
  }
  if (!out.data) throw_user_error("{}: {}: output accessor {} has no buffer view (no values)", file_, what, smp.output);
  const size_t per_key = cubic ? 3 : 1;
  if (out.count != in.count * per_key)
    throw_user_error("{}: {}: output accessor {} has {} values for {} key times (needs {}{})", file_, what, smp.output,
                     out.count, in.count, in.count * per_key, cubic ? ": CUBICSPLINE keeps in-tangent, value, out-tangent" : "");
  const size_t w = size_t(curve.width);
  curve.values.resize(out.count * w);
  for (size_t i = 0; i < out.count; ++i) {
    float* v = &curve.values[i * w];
    out.read(i, v);
    for (size_t c = 0; c < w; ++c)
      if (!std::isfinite(v[c])) throw_user_error("{}: {}: output value {} is not finite", file_, what, i);
    const bool is_value = !cubic || i % 3 == 1;  // not a tangent
    if (rotation && is_value) {
      double len = 0;
      for (size_t c = 0; c < 4; ++c) len += double(v[c]) * double(v[c]);
      len = std::sqrt(len);
      if (!(len > 1e-6)) throw_user_error("{}: {}: rotation {} is a zero quaternion", file_, what, cubic ? i / 3 : i);
      if (!cubic)  // slerp and step take unit quaternions; splines are normalised after interpolation
        for (size_t c = 0; c < 4; ++c) v[c] = float(double(v[c]) / len);
    }
  }
  return curve;
}

void GltfImporter::add_camera_paths(const Transform& to_world) {
  if (camera_nodes_.empty() || model_.animations.empty()) return;
  std::vector<char> on_chain(model_.nodes.size(), 0);
  for (const auto& [node, camera] : camera_nodes_)
    for (int n = node; n >= 0; n = parent_of_[size_t(n)]) on_chain[size_t(n)] = 1;

  for (size_t ai = 0; ai < model_.animations.size(); ++ai) {
    // The curves that drive nodes on a camera's chain, by node
    const std::map<int, NodeCurves> driven = driven_curves(ai, on_chain);
    if (driven.empty()) continue;

    // One path for each camera the animation moves
    std::vector<CameraPath> paths;
    std::vector<std::string> camera_names;
    const float fps = frame_rate(ai);
    for (const auto& [camera_node, camera] : camera_nodes_) {
      std::optional<CameraPath> p = camera_path(ai, driven, camera_node, camera, fps, to_world);
      if (!p) continue;
      paths.push_back(std::move(*p));
      camera_names.push_back(scene_.cameras[camera].name);
    }

    // Named after the animation
    add_named_paths(ai, paths, camera_names);
  }
}

std::map<int, GltfImporter::NodeCurves> GltfImporter::driven_curves(size_t ai, const std::vector<char>& on_chain) const {
  const tinygltf::Animation& anim = model_.animations[ai];
  const std::string label = animation_label(ai);
  std::map<int, NodeCurves> driven;
  for (size_t ci = 0; ci < anim.channels.size(); ++ci) {
    const tinygltf::AnimationChannel& ch = anim.channels[ci];
    const int node = ch.target_node;
    if (node < 0) continue;  // no node: an extension's target
    if (size_t(node) >= model_.nodes.size())
      throw_user_error("{}: {}: channel {} targets node {}, which does not exist", file_, label, ci, node);
    if (!on_chain[size_t(node)] || ch.target_path == "weights") continue;
    int slot = ch.target_path == "translation" ? 0 : ch.target_path == "rotation" ? 1 : ch.target_path == "scale" ? 2 : -1;
    if (slot < 0) throw_user_error("{}: {}: channel {}: unknown target path '{}'", file_, label, ci, ch.target_path);
    if (!model_.nodes[size_t(node)].matrix.empty())
      throw_user_error("{}: {}: channel {} animates node {}, which has a matrix (glTF animates only translation, rotation "
                       "and scale)", file_, label, ci, node);
    NodeCurves& nc = driven[node];
    if (nc.channel[slot] >= 0)
      throw_user_error("{}: {}: channels {} and {} both drive the {} of node {}", file_, label, nc.channel[slot], ci,
                       ch.target_path, node);
    nc.channel[slot] = int(ci);
    nc.curve[slot] = read_curve(anim, ch.sampler, slot == 1, fmt::format("{} channel {} ({} of node {})", label, ci, ch.target_path, node));
  }
  return driven;
}

std::optional<CameraPath> GltfImporter::camera_path(size_t ai, const std::map<int, NodeCurves>& driven, int camera_node,
                                                    size_t camera, float fps, const Transform& to_world) const {
  std::vector<int> chain;  // root first
  for (int n = camera_node; n >= 0; n = parent_of_[size_t(n)]) chain.push_back(n);
  std::reverse(chain.begin(), chain.end());
  if (std::none_of(chain.begin(), chain.end(), [&](int n) { return driven.count(n) > 0; })) return std::nullopt;

  // The chain's animated nodes, with the static transforms between them folded in
  NodeAnimation na;
  na.start = kInfinity;
  na.end = -kInfinity;
  Transform above = to_world;
  for (int n : chain) {
    const tinygltf::Node& node = model_.nodes[size_t(n)];
    auto it = driven.find(n);
    if (it == driven.end()) {
      above = above * local_transform(node, n);
      continue;
    }
    AnimatedNode an;
    an.above = above;
    above = Transform{};
    if (node.translation.size() == 3) std::copy(node.translation.begin(), node.translation.end(), an.translation);
    if (node.scale.size() == 3) std::copy(node.scale.begin(), node.scale.end(), an.scale);
    if (node.rotation.size() == 4) {
      const auto& r = node.rotation;
      const double len = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
      if (len > 0)
        for (int c = 0; c < 4; ++c) an.rotation[c] = r[size_t(c)] / len;
    }
    AnimationCurve* curves[3] = {&an.translation_curve, &an.rotation_curve, &an.scale_curve};
    for (int slot = 0; slot < 3; ++slot) {
      *curves[slot] = it->second.curve[slot];
      if (curves[slot]->empty()) continue;
      na.start = std::min(na.start, curves[slot]->times.front());
      na.end = std::max(na.end, curves[slot]->times.back());
    }
    na.nodes.push_back(std::move(an));
  }
  na.below = above;

  // The path, checked
  const std::string label = animation_label(ai);
  CameraPath p;
  p.animation = std::move(na);
  p.fps = fps;
  p.vfov_degrees = scene_.cameras[camera].vfov_degrees;
  if (double(p.duration()) * double(p.fps) > 1e7)
    throw_user_error("{}: {}: lasts {:.4g} s, more than 10^7 frames at {:g} fps", file_, label, p.duration(), p.fps);
  check_poses(p, label, scene_.cameras[camera].name);
  return p;
}

void GltfImporter::add_named_paths(size_t ai, std::vector<CameraPath>& paths, const std::vector<std::string>& camera_names) {
  const tinygltf::Animation& anim = model_.animations[ai];
  const std::string label = animation_label(ai);
  // Named after the animation; when it moves several cameras, "<animation>/<camera>"
  const std::string base = anim.name.empty() ? fmt::format("animation{}", ai) : anim.name;
  for (size_t i = 0; i < paths.size(); ++i) {
    std::string name = paths.size() == 1 ? base : base + "/" + camera_names[i];
    auto taken = [&](const std::string& n) {
      return std::any_of(scene_.camera_paths.begin(), scene_.camera_paths.end(), [&](const CameraPath& q) { return q.name == n; });
    };
    if (taken(name)) {
      std::string unique;
      for (int k = 2; taken(unique = fmt::format("{}#{}", name, k)); ++k) {
      }
      importers::warn(fmt::format("{}: {}: a camera path named '{}' exists already; this one is '{}'", file_, label, name, unique));
      name = unique;
    }
    paths[i].name = name;
    scene_.camera_paths.push_back(std::move(paths[i]));
  }
}

// Every key time, the midpoint of every key interval and (up to 10^5) every frame give a camera that
// can render: a finite eye within Candela's range, and a forward and up that are neither zero nor
// parallel (a zero scale collapses them).
void GltfImporter::check_poses(const CameraPath& p, const std::string& label, const std::string& camera) const {
  std::vector<double> times;
  for (const AnimatedNode& n : p.animation->nodes)
    for (const AnimationCurve* c : {&n.translation_curve, &n.rotation_curve, &n.scale_curve})
      for (size_t k = 0; k < c->times.size(); ++k) {
        times.push_back(double(c->times[k]));
        if (k + 1 < c->times.size()) times.push_back(0.5 * (double(c->times[k]) + double(c->times[k + 1])));
      }
  if (p.frame_count() <= 100000)
    for (int f = 0; f < p.frame_count(); ++f) times.push_back(double(p.start_time()) + f / double(p.fps));
  for (double t : times) {
    const Transform world = p.animation->world(t);
    const Vec3f eye = world.point(Vec3f(0, 0, 0));
    const Vec3f forward = world.vector(Vec3f(0, 0, -1)), up = world.vector(Vec3f(0, 1, 0));
    if (!is_finite(eye) || !is_finite(forward) || !is_finite(up) || length(eye) > 1e15f)
      throw_user_error("{}: {}: camera '{}' at {:.4g} s lies outside what Candela can trace", file_, label, camera, t);
    const float fl = length(forward), ul = length(up);
    if (!(fl > 0 && ul > 0) || length(cross(forward / fl, up / ul)) < 1e-6f)
      throw_user_error("{}: {}: camera '{}' has no viewing direction at {:.4g} s (a zero scale?)", file_, label, camera, t);
    // And the one check every pose goes through (scene.h), as CameraPath::at builds the pose
    const CameraDesc pose{camera, eye, eye + forward / fl, up / ul, p.vfov_degrees};
    if (const std::string problem = pose_problem(pose); !problem.empty())
      throw_user_error("{}: {}: camera '{}' at {:.4g} s: {}", file_, label, camera, t, problem);
  }
}

}  // namespace candela::importers
