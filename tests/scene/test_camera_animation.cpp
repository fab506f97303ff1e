// glTF camera animations as camera paths (docs/SCENE_FORMAT.md, "Camera animations"): each interpolation
// against analytic values, the parent chain, names and frame rates, a JSON include's transform, the
// poses of a real Blender export against what Blender reported, and one-line errors for bad animations.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "scene/loaders.h"
#include "support/test_support.h"

namespace candela {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using test::expect_user_error;
using test::temp_dir;

constexpr double kPiD = 3.14159265358979323846;

// A glTF document with a triangle and a point light (so that the scene loads), camera nodes and
// animations, its buffer written beside it.
struct AnimatedGltf {
  json doc;
  std::string bin;

  AnimatedGltf() {
    doc = {{"asset", {{"version", "2.0"}}},
           {"extensionsUsed", {"KHR_lights_punctual"}},
           {"extensions", {{"KHR_lights_punctual", {{"lights", {{{"type", "point"}, {"intensity", 5}}}}}}}},
           {"buffers", json::array()},
           {"bufferViews", json::array()},
           {"accessors", json::array()},
           {"meshes", json::array()},
           {"cameras", {{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.1}}}}}},
           {"nodes", json::array()},
           {"animations", json::array()},
           {"scenes", {{{"nodes", json::array()}}}},
           {"scene", 0}};
    const int pos = accessor({0, 0, -3, 1, 0, -3, 0, 1, -3}, "VEC3", 3);
    doc["meshes"].push_back({{"primitives", {{{"attributes", {{"POSITION", pos}}}}}}});
    root(node({{"mesh", 0}}));
    root(node({{"translation", {0, 2, 0}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}}));
  }

  // Appends floats (4-byte aligned) as one accessor of `count` elements of `type`.
  int accessor(const std::vector<float>& v, const std::string& type, size_t count, int component = 5126) {
    const size_t offset = bin.size();
    bin.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
    doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", v.size() * sizeof(float)}});
    json acc = {{"bufferView", doc["bufferViews"].size() - 1}, {"componentType", component}, {"count", count}, {"type", type}};
    if (type == "VEC3" && count > 0) {
      std::vector<float> lo(3, 1e30f), hi(3, -1e30f);
      for (size_t i = 0; i < count; ++i)
        for (size_t c = 0; c < 3; ++c) lo[c] = std::min(lo[c], v[3 * i + c]), hi[c] = std::max(hi[c], v[3 * i + c]);
      acc["min"] = lo;
      acc["max"] = hi;
    }
    doc["accessors"].push_back(acc);
    return int(doc["accessors"].size() - 1);
  }
  int node(json n) {
    doc["nodes"].push_back(std::move(n));
    return int(doc["nodes"].size() - 1);
  }
  void root(int n) { doc["scenes"][0]["nodes"].push_back(n); }
  void child(int parent, int c) { doc["nodes"][size_t(parent)]["children"].push_back(c); }
  int camera(const std::string& name, json extra = json::object()) {
    json n = {{"name", name}, {"camera", 0}};
    n.update(extra);
    return node(n);
  }
  // A sampler (times, values with `width` numbers each) and its channel into animation `anim`.
  void channel(size_t anim, int target, const std::string& path, const std::string& interpolation,
               const std::vector<float>& times, const std::vector<float>& values) {
    while (doc["animations"].size() <= anim) doc["animations"].push_back({{"channels", json::array()}, {"samplers", json::array()}});
    json& a = doc["animations"][anim];
    const int in = accessor(times, "SCALAR", times.size());
    const size_t width = path == "rotation" ? 4 : 3;
    const int out = accessor(values, width == 4 ? "VEC4" : "VEC3", values.size() / width);
    a["samplers"].push_back({{"input", in}, {"output", out}, {"interpolation", interpolation}});
    a["channels"].push_back({{"sampler", a["samplers"].size() - 1}, {"target", {{"node", target}, {"path", path}}}});
  }
  fs::path write(const fs::path& dir, const std::string& name = "anim") {
    json d = doc;
    d["buffers"] = {{{"byteLength", bin.size()}, {"uri", name + ".bin"}}};
    std::ofstream(dir / (name + ".bin"), std::ios::binary) << bin;
    std::ofstream(dir / (name + ".gltf")) << d.dump(1);
    return dir / (name + ".gltf");
  }
};

// A quaternion (x, y, z, w) of `degrees` about the unit axis.
std::vector<float> quat(Vec3f axis, double degrees) {
  const double h = degrees * kPiD / 360.0;
  return {float(double(axis.x) * std::sin(h)), float(double(axis.y) * std::sin(h)), float(double(axis.z) * std::sin(h)), float(std::cos(h))};
}
std::vector<float> cat(std::initializer_list<std::vector<float>> parts) {
  std::vector<float> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

Vec3f forward(const CameraDesc& c) { return normalize(c.target - c.eye); }

void expect_near(const Vec3f& got, const Vec3f& want, float tol, const std::string& what) {
  EXPECT_NEAR(got.x, want.x, tol) << what;
  EXPECT_NEAR(got.y, want.y, tol) << what;
  EXPECT_NEAR(got.z, want.z, tol) << what;
}

// A camera rotated by `degrees` about +Y looks along (-sin, 0, -cos).
Vec3f yaw_forward(double degrees) {
  const double a = degrees * kPiD / 180.0;
  return Vec3f(float(-std::sin(a)), 0.0f, float(-std::cos(a)));
}

TEST(CameraAnimation, LinearTranslationAndSlerp) {
  const fs::path dir = temp_dir("anim-linear");
  AnimatedGltf g;
  const int cam = g.camera("cam");
  g.root(cam);
  g.channel(0, cam, "translation", "LINEAR", {0.5f, 2.5f}, {0, 1, 0, 4, 3, -2});
  // The second key negated: the same rotation, and slerp must take the short way (45 degrees at the middle)
  std::vector<float> q90 = quat({0, 1, 0}, 90);
  for (float& c : q90) c = -c;
  g.channel(0, cam, "rotation", "LINEAR", {0.5f, 2.5f}, cat({quat({0, 1, 0}, 0), q90}));
  g.doc["animations"][0]["name"] = "dolly";
  const Scene s = load_gltf(g.write(dir));
  ASSERT_EQ(s.camera_paths.size(), 1u);
  const CameraPath& p = s.find_camera_path("dolly");  // named after the animation
  ASSERT_TRUE(p.animation.has_value());
  EXPECT_FLOAT_EQ(p.start_time(), 0.5f);
  EXPECT_FLOAT_EQ(p.end_time(), 2.5f);
  EXPECT_FLOAT_EQ(p.fps, 30.0f);  // the default
  EXPECT_EQ(p.frame_count(), 61);
  EXPECT_NEAR(p.vfov_degrees, 0.8 * 180 / kPiD, 1e-4);
  for (double t : {0.0, 0.5, 1.0, 1.5, 2.2, 2.5, 9.0}) {
    const double u = std::clamp((t - 0.5) / 2.0, 0.0, 1.0);
    const CameraDesc c = p.at(float(t));
    expect_near(c.eye, Vec3f(float(4 * u), float(1 + 2 * u), float(-2 * u)), 1e-5f, "eye at " + std::to_string(t));
    expect_near(forward(c), yaw_forward(90 * u), 1e-5f, "forward at " + std::to_string(t));
    expect_near(c.up, Vec3f(0, 1, 0), 1e-5f, "up at " + std::to_string(t));
  }
}

TEST(CameraAnimation, StepHoldsEachKeyUntilTheNext) {
  const fs::path dir = temp_dir("anim-step");
  AnimatedGltf g;
  const int cam = g.camera("cam");
  g.root(cam);
  g.channel(0, cam, "translation", "STEP", {0, 1, 2}, {0, 0, 0, 1, 0, 0, 1, 5, 0});
  g.channel(0, cam, "rotation", "STEP", {0, 1.5f}, cat({quat({0, 1, 0}, 0), quat({0, 1, 0}, 30)}));
  const Scene s = load_gltf(g.write(dir));
  const CameraPath& p = s.find_camera_path("animation0");  // unnamed: "animation<index>"
  expect_near(p.at(0.99f).eye, {0, 0, 0}, 1e-6f, "before the second key");
  expect_near(p.at(1.0f).eye, {1, 0, 0}, 1e-6f, "at the second key");
  expect_near(p.at(1.9f).eye, {1, 0, 0}, 1e-6f, "before the third key");
  expect_near(p.at(2.0f).eye, {1, 5, 0}, 1e-6f, "at the last key");
  expect_near(forward(p.at(1.49f)), yaw_forward(0), 1e-6f, "rotation before its second key");
  expect_near(forward(p.at(1.5f)), yaw_forward(30), 1e-6f, "rotation at its second key");
}

TEST(CameraAnimation, CubicSplineScalesTangentsByTheIntervalAndNormalises) {
  const fs::path dir = temp_dir("anim-cubic");
  AnimatedGltf g;
  const int cam = g.camera("cam");
  g.root(cam);
  // Keys at t = 1 and 3 (td = 2): x from 0 to 0 with out-tangent 3 and in-tangent 0, y from 0 to 1 with
  // zero tangents; per key: in-tangent, value, out-tangent
  g.channel(0, cam, "translation", "CUBICSPLINE", {1, 3}, {0, 0, 0, 0, 0, 0, 3, 0, 0, /**/ 0, 0, 0, 0, 1, 0, 0, 0, 0});
  // Rotation from 0 to 90 degrees about Y, zero tangents: normalise(h00 q0 + h01 q1)
  g.channel(0, cam, "rotation", "CUBICSPLINE", {1, 3},
            cat({{0, 0, 0, 0}, quat({0, 1, 0}, 0), {0, 0, 0, 0}, {0, 0, 0, 0}, quat({0, 1, 0}, 90), {0, 0, 0, 0}}));
  const Scene s = load_gltf(g.write(dir));
  const CameraPath& p = s.camera_paths.at(0);
  for (double s_ : {0.0, 0.25, 0.5, 0.8, 1.0}) {
    const double t = 1 + 2 * s_, s2 = s_ * s_, s3 = s2 * s_;
    const double h00 = 2 * s3 - 3 * s2 + 1, h01 = -2 * s3 + 3 * s2;
    // x = td (s^3 - 2 s^2 + s) * 3: 0.75 at the middle (0.375 if the tangent were not scaled by td)
    const double x = 2 * (s3 - 2 * s2 + s_) * 3, y = h01;
    const CameraDesc c = p.at(float(t));
    expect_near(c.eye, Vec3f(float(x), float(y), 0), 1e-5f, "eye at s = " + std::to_string(s_));
    // normalise(h00 (0, 0, 0, 1) + h01 (0, sin 45, 0, cos 45)) is a rotation by 2 atan2(...)
    const double angle = 2 * std::atan2(h01 * std::sin(kPiD / 4), h00 + h01 * std::cos(kPiD / 4)) * 180 / kPiD;
    expect_near(forward(c), yaw_forward(angle), 1e-5f, "forward at s = " + std::to_string(s_));
  }
  EXPECT_NEAR(p.at(2.0f).eye.x, 0.75f, 1e-6f);
}

TEST(CameraAnimation, ParentChainAndStaticTransforms) {
  const fs::path dir = temp_dir("anim-chain");
  AnimatedGltf g;
  // root (animated translation) > mid (static: rotated 90 degrees about Y, scale 2) > cam (static
  // translation (0, 0, 1), animated rotation)
  const int cam = g.camera("cam", {{"translation", {0, 0, 1}}});
  const int mid = g.node({{"name", "mid"}, {"rotation", quat({0, 1, 0}, 90)}, {"scale", {2, 2, 2}}});
  const int top = g.node({{"name", "top"}, {"translation", {100, 100, 100}}});  // replaced by the animation
  g.child(top, mid);
  g.child(mid, cam);
  g.root(top);
  g.channel(0, top, "translation", "LINEAR", {0, 1}, {0, 0, 0, 10, 0, 0});
  g.channel(0, cam, "rotation", "LINEAR", {0, 1}, cat({quat({0, 1, 0}, 0), quat({0, 1, 0}, 60)}));
  const Scene s = load_gltf(g.write(dir));
  const CameraPath& p = s.camera_paths.at(0);
  ASSERT_EQ(p.animation->nodes.size(), 2u);  // the two animated nodes; mid is folded into the static part
  for (double t : {0.0, 0.25, 1.0}) {
    const CameraDesc c = p.at(float(t));
    // eye = top(t) + R_y(90) * 2 * (0, 0, 1) = (10 t + 2, 0, 0); forward = R_y(90 + 60 t) (-Z)
    expect_near(c.eye, Vec3f(float(10 * t + 2), 0, 0), 1e-5f, "eye at " + std::to_string(t));
    expect_near(forward(c), yaw_forward(90 + 60 * t), 1e-5f, "forward at " + std::to_string(t));
  }
  // The static camera keeps the node's own pose
  const CameraDesc& still = s.cameras[s.find_camera("cam")];
  expect_near(still.eye, Vec3f(102, 100, 100), 1e-4f, "the still camera");
}

TEST(CameraAnimation, NamesFrameRatesAndJsonIncludes) {
  const fs::path dir = temp_dir("anim-names");
  AnimatedGltf g;
  const int a = g.camera("left"), b = g.camera("right", {{"translation", {1, 0, 0}}});
  const int rig = g.node({{"name", "rig"}});
  g.child(rig, a);
  g.child(rig, b);
  g.root(rig);
  // One animation moving both cameras (through their parent), one moving "right" only, at 24 fps
  g.channel(0, rig, "translation", "LINEAR", {0, 2}, {0, 0, 0, 0, 0, -4});
  g.doc["animations"][0]["name"] = "walk";
  g.channel(1, b, "translation", "LINEAR", {0, 1}, {1, 0, 0, 1, 1, 0});
  g.doc["animations"][1]["name"] = "lift";
  g.doc["animations"][1]["extras"] = {{"fps", 24}};
  g.doc["scenes"][0]["extras"] = {{"fps", 25}};  // the animation's own fps comes first
  // An animation of the mesh alone is no camera path
  g.channel(2, 0, "translation", "LINEAR", {0, 1}, {0, 0, 0, 0, 1, 0});
  g.write(dir);
  const Scene s = load_gltf(dir / "anim.gltf");
  ASSERT_EQ(s.camera_paths.size(), 3u);
  EXPECT_EQ(s.camera_paths[0].name, "walk/left");
  EXPECT_EQ(s.camera_paths[1].name, "walk/right");
  EXPECT_EQ(s.camera_paths[2].name, "lift");
  EXPECT_FLOAT_EQ(s.camera_paths[0].fps, 25.0f);  // the scene's
  EXPECT_FLOAT_EQ(s.camera_paths[2].fps, 24.0f);
  EXPECT_EQ(s.camera_paths[2].frame_count(), 25);
  expect_near(s.camera_paths[1].at(1.0f).eye, {1, 0, -2}, 1e-6f, "walk/right");

  // Included from a JSON scene: the include's transform applies, and a name the JSON file already uses
  // gets a suffix
  std::ofstream(dir / "s.json") << R"({"include": [{"file": "anim.gltf", "transform": {"translate": [0, 10, 0], "scale": 2}}],
    "camera_paths": [{"name": "lift", "keys": [{"time": 0, "eye": [0, 1, 5], "target": [0, 1, 0]}]}]})";
  const Scene j = load_scene((dir / "s.json").string());
  ASSERT_EQ(j.camera_paths.size(), 4u);
  EXPECT_EQ(j.camera_paths[0].name, "lift");
  EXPECT_EQ(j.camera_paths[3].name, "lift#2");
  expect_near(j.find_camera_path("walk/right").at(1.0f).eye, {2, 10, -4}, 1e-5f, "through the include transform");
  expect_near(forward(j.find_camera_path("walk/right").at(1.0f)), {0, 0, -1}, 1e-6f, "forward stays unit");
}

// The Blender export (tests/data/blender/make_animated_scene.py): Candela's poses against the world
// matrices Blender evaluated, at frames and subframes, through LINEAR, STEP and CUBICSPLINE channels
// on the camera and its parent, under a static scaled and rotated grandparent.
TEST(CameraAnimation, BlenderExportMatchesBlendersPoses) {
  const fs::path data = fs::path(CANDELA_TEST_DATA) / "blender";
  const json report = json::parse(test::slurp(data / "animated_room_poses.json"));
  const Scene s = load_scene((data / report["gltf"].get<std::string>()).string());
  const CameraPath& p = s.find_camera_path(report["animation"].get<std::string>());
  ASSERT_TRUE(p.animation.has_value());
  EXPECT_FLOAT_EQ(p.fps, report["fps"].get<float>());  // scenes[0].extras.fps, from the Blender scene's custom property
  const double fps = report["fps"].get<double>();
  EXPECT_NEAR(p.start_time(), report["first_frame"].get<double>() / fps, 1e-6);
  EXPECT_NEAR(p.end_time(), report["last_frame"].get<double>() / fps, 1e-6);
  EXPECT_EQ(p.frame_count(), report["last_frame"].get<int>() - report["first_frame"].get<int>() + 1);
  EXPECT_NEAR(p.vfov_degrees, report["yfov_degrees"].get<double>(), 1e-4);
  const auto vec = [](const json& j) { return Vec3f(j[0].get<float>(), j[1].get<float>(), j[2].get<float>()); };
  ASSERT_GE(report["poses"].size(), 8u);
  float max_eye = 0, max_direction = 0;
  for (const json& pose : report["poses"]) {
    const std::string what = "frame " + pose["frame"].dump();
    const CameraDesc c = p.at(pose["time"].get<float>());
    expect_near(c.eye, vec(pose["eye"]), 1e-4f, what + " eye");
    expect_near(forward(c), vec(pose["forward"]), 1e-4f, what + " forward");
    expect_near(c.up, vec(pose["up"]), 1e-4f, what + " up");
    max_eye = std::max(max_eye, length(c.eye - vec(pose["eye"])));
    max_direction = std::max({max_direction, length(forward(c) - vec(pose["forward"])), length(c.up - vec(pose["up"]))});
  }
  std::printf("largest differences from Blender over %zu poses: eye %.3g m, forward/up %.3g\n", report["poses"].size(),
              double(max_eye), double(max_direction));
  // Frame f of the path is Blender's frame first_frame + f
  const json& last = report["poses"].back();
  expect_near(p.at(p.start_time() + float(p.frame_count() - 1) / p.fps).eye, vec(last["eye"]), 1e-4f, "the last frame");
}

// Bad animations: one line naming the file and the animation.
TEST(CameraAnimation, BadAnimationsAreOneLineNamingTheAnimation) {
  const fs::path dir = temp_dir("anim-bad");
  struct Case {
    std::string name;
    std::function<void(AnimatedGltf&, int cam)> make;
    std::string phrase;
  };
  const std::vector<Case> cases = {
      {"decreasing", [](AnimatedGltf& g, int cam) { g.channel(0, cam, "translation", "LINEAR", {0, 2, 1}, std::vector<float>(9, 0)); },
       "key times are not strictly increasing (time 2 is 1 s, after 2 s)"},
      {"equal_times", [](AnimatedGltf& g, int cam) { g.channel(0, cam, "translation", "STEP", {1, 1}, std::vector<float>(6, 0)); },
       "not strictly increasing"},
      {"negative_time", [](AnimatedGltf& g, int cam) { g.channel(0, cam, "translation", "LINEAR", {-1, 1}, std::vector<float>(6, 0)); },
       "key time 0 is negative"},
      {"nan_time", [](AnimatedGltf& g, int cam) { g.channel(0, cam, "translation", "LINEAR", {0, NAN}, std::vector<float>(6, 0)); },
       "key time 1 is not a finite number"},
      {"nan_value", [](AnimatedGltf& g, int cam) { g.channel(0, cam, "translation", "LINEAR", {0, 1}, {0, 0, 0, 1, NAN, 0}); },
       "output value 1 is not finite"},
      {"inf_tangent",
       [](AnimatedGltf& g, int cam) { g.channel(0, cam, "translation", "CUBICSPLINE", {0, 1}, {0, 0, 0, 0, 0, 0, INFINITY, 0, 0, 0, 0, 0, 1, 1, 1, 0, 0, 0}); },
       "output value 2 is not finite"},
      {"too_few_values", [](AnimatedGltf& g, int cam) { g.channel(0, cam, "translation", "LINEAR", {0, 1, 2}, std::vector<float>(6, 0)); },
       "has 2 values for 3 key times (needs 3)"},
      {"cubic_without_tangents", [](AnimatedGltf& g, int cam) { g.channel(0, cam, "translation", "CUBICSPLINE", {0, 1}, std::vector<float>(6, 0)); },
       "has 2 values for 2 key times (needs 6: CUBICSPLINE keeps"},
      {"zero_quaternion", [](AnimatedGltf& g, int cam) { g.channel(0, cam, "rotation", "LINEAR", {0, 1}, {0, 0, 0, 1, 0, 0, 0, 0}); },
       "rotation 1 is a zero quaternion"},
      {"rotation_as_vec3",
       [](AnimatedGltf& g, int cam) {
         g.channel(0, cam, "rotation", "LINEAR", {0, 1}, {0, 0, 0, 1, 0, 0, 0, 1});
         g.doc["accessors"].back()["type"] = "VEC3";
         g.doc["accessors"].back()["count"] = 2;
       },
       "must be VEC4 float or normalised integers"},
      {"times_as_vec3",
       [](AnimatedGltf& g, int cam) {
         g.channel(0, cam, "translation", "LINEAR", {0, 1, 2}, std::vector<float>(3, 0));
         const int in = g.doc["animations"][0]["samplers"][0]["input"];
         g.doc["accessors"][size_t(in)]["type"] = "VEC3";
         g.doc["accessors"][size_t(in)]["count"] = 1;
       },
       "must be SCALAR float (key times)"},
      {"translation_as_bytes",
       [](AnimatedGltf& g, int cam) {
         g.channel(0, cam, "translation", "LINEAR", {0, 1}, std::vector<float>(6, 0));
         g.doc["accessors"].back()["componentType"] = 5121;
       },
       "must be VEC3 float"},
      {"times_without_buffer",
       [](AnimatedGltf& g, int cam) {
         g.channel(0, cam, "translation", "STEP", {0, 1}, std::vector<float>(6, 0));
         const int in = g.doc["animations"][0]["samplers"][0]["input"];
         g.doc["accessors"][size_t(in)].erase("bufferView");
         g.doc["accessors"][size_t(in)]["count"] = 1000000000;
       },
       "input accessor 1 has no buffer view (no key times)"},
      {"unknown_interpolation", [](AnimatedGltf& g, int cam) { g.channel(0, cam, "translation", "SMOOTH", {0, 1}, std::vector<float>(6, 0)); },
       "interpolation 'SMOOTH' is not LINEAR, STEP or CUBICSPLINE"},
      {"sampler_missing",
       [](AnimatedGltf& g, int cam) {
         g.channel(0, cam, "translation", "LINEAR", {0, 1}, std::vector<float>(6, 0));
         g.doc["animations"][0]["channels"][0]["sampler"] = 7;
       },
       "sampler 7 does not exist"},
      {"node_missing",
       [](AnimatedGltf& g, int cam) { g.channel(0, cam + 40, "translation", "LINEAR", {0, 1}, std::vector<float>(6, 0)); },
       "targets node 42, which does not exist"},
      {"twice",
       [](AnimatedGltf& g, int cam) {
         g.channel(0, cam, "translation", "LINEAR", {0, 1}, std::vector<float>(6, 0));
         g.channel(0, cam, "translation", "STEP", {0, 1}, std::vector<float>(6, 0));
       },
       "channels 0 and 1 both drive the translation of node 2"},
      {"matrix_node",
       [](AnimatedGltf& g, int cam) {
         g.doc["nodes"][size_t(cam)]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
         g.channel(0, cam, "translation", "LINEAR", {0, 1}, std::vector<float>(6, 0));
       },
       "which has a matrix"},
      {"zero_scale",
       [](AnimatedGltf& g, int cam) { g.channel(0, cam, "scale", "LINEAR", {0, 1}, {1, 1, 1, 0, 0, 0}); },
       "camera 'cam' has no viewing direction at 1 s"},
      {"bad_fps",
       [](AnimatedGltf& g, int cam) {
         g.channel(0, cam, "translation", "LINEAR", {0, 1}, std::vector<float>(6, 0));
         g.doc["animations"][0]["extras"] = {{"fps", "fast"}};
       },
       "extras.fps must be a number in (0, 1000]"},
      {"endless",
       [](AnimatedGltf& g, int cam) { g.channel(0, cam, "translation", "LINEAR", {0, 1e30f}, std::vector<float>(6, 0)); },
       "more than 10^7 frames"},
  };
  for (const Case& c : cases) {
    AnimatedGltf g;
    const int cam = g.camera("cam");
    g.root(cam);
    c.make(g, cam);
    if (c.name != "bad_fps") g.doc["animations"][0]["name"] = "shot";
    const fs::path file = g.write(dir, c.name);
    SCOPED_TRACE(c.name);
    expect_user_error([&] { load_gltf(file); },
                      {file.string() + ": ", c.name == "bad_fps" ? "animation 0" : "animation 'shot'", c.phrase});
  }
}

// Animations Candela does not use are not read: a broken animation of a mesh does not stop the load.
TEST(CameraAnimation, AnimationsOfOtherNodesAreNotRead) {
  const fs::path dir = temp_dir("anim-other");
  AnimatedGltf g;
  const int cam = g.camera("cam");
  g.root(cam);
  g.channel(0, 0, "translation", "LINEAR", {0, 2, 1}, std::vector<float>(9, 0));  // node 0: the mesh
  const Scene s = load_gltf(g.write(dir));
  EXPECT_TRUE(s.camera_paths.empty());
}

}  // namespace
}  // namespace candela
