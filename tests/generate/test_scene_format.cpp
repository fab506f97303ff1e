// The JSON scene features the building files rely on (docs/SCENE_FORMAT.md): "camera_paths" (strictly
// increasing key times, interpolation) and the include's "emitters" (per-primitive, the default: one light
// per glTF primitive; per-surface: one light per connected emissive surface). The included .glb is written
// here with save_gltf.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <string>
#include <variant>

#include "core/error.h"
#include "scene/export.h"
#include "scene/loaders.h"
#include "support/test_support.h"

namespace candela {
namespace {

namespace fs = std::filesystem;
using test::expect_user_error;
using test::temp_dir;

void write_text(const fs::path& p, const std::string& content) {
  std::ofstream out(p, std::ios::binary);
  out << content;
  ASSERT_TRUE(out.good()) << p;
}

// A floor and one emissive mesh (one glTF primitive) of two disjoint quads facing down, written as
// dir/quads.glb.
void write_two_quad_glb(const fs::path& dir) {
  Scene s;
  s.source = "test";
  Material floor;
  floor.name = "floor";
  Material emitter;
  emitter.name = "emitter";
  emitter.emission = Vec3f(5.0f);
  s.materials = {floor, emitter};
  Mesh f;
  f.name = "floor";
  f.positions = {{-2, 0, -2}, {2, 0, -2}, {2, 0, 2}, {-2, 0, 2}};
  f.indices = {0, 2, 1, 0, 3, 2};
  f.material = 0;
  Mesh e;
  e.name = "two quads";
  e.material = 1;
  for (float x0 : {-1.5f, 0.5f}) {  // [x0, x0 + 1] x [-0.5, 0.5] at y = 2: no shared vertex
    const uint32_t b = uint32_t(e.positions.size());
    e.positions.insert(e.positions.end(), {{x0, 2, -0.5f}, {x0 + 1, 2, -0.5f}, {x0 + 1, 2, 0.5f}, {x0, 2, 0.5f}});
    e.indices.insert(e.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
  }
  s.meshes = {f, e};
  save_gltf(s, dir / "quads.glb");
}

size_t area_lights(const Scene& s) {
  size_t n = 0;
  for (const Light& l : s.lights) n += std::holds_alternative<AreaLight>(l);
  return n;
}

constexpr const char* kKey0 = R"({"time": 0, "eye": [0, 1, 3], "target": [0, 1, 0]})";

std::string path_json(const std::string& second_key) {
  return std::string(R"({"include": [{"file": "quads.glb"}], "camera_paths": [{"name": "walk", "fps": 24, "keys": [)") +
         kKey0 + ", " + second_key + "]}]}";
}

TEST(GenerateSceneFormat, CameraPathKeysInterpolate) {
  const fs::path dir = temp_dir("fmt-path");
  write_two_quad_glb(dir);
  write_text(dir / "ok.json", path_json(R"({"time": 2, "eye": [2, 1, 3], "target": [2, 1, 0]})"));
  const Scene s = load_scene((dir / "ok.json").string());
  ASSERT_EQ(s.camera_paths.size(), 1u);
  const CameraPath& p = s.find_camera_path("walk");
  ASSERT_EQ(p.keys.size(), 2u);
  EXPECT_FLOAT_EQ(p.fps, 24.0f);
  EXPECT_FLOAT_EQ(p.duration(), 2.0f);
  const CameraDesc mid = p.at(0.5f);
  EXPECT_NEAR(mid.eye.x, 0.5f, 1e-5f);
  EXPECT_NEAR(mid.target.x, 0.5f, 1e-5f);
  EXPECT_NEAR(p.at(10.0f).eye.x, 2.0f, 1e-5f) << "times past the end clamp to the last key";
}

TEST(GenerateSceneFormat, CameraPathTimesMustIncrease) {
  const fs::path dir = temp_dir("fmt-path-bad");
  write_two_quad_glb(dir);
  for (const char* t : {"0", "-1"}) {
    SCOPED_TRACE(std::string("second key at time ") + t);
    write_text(dir / "bad.json", path_json(std::string(R"({"time": )") + t + R"(, "eye": [2, 1, 3], "target": [2, 1, 0]})"));
    expect_user_error([&] { load_scene((dir / "bad.json").string()); }, {"bad.json", "camera_paths[0].keys[1].time"});
  }
}

TEST(GenerateSceneFormat, EmittersBogusIsRejected) {
  const fs::path dir = temp_dir("fmt-emitters-bad");
  write_two_quad_glb(dir);
  write_text(dir / "bad.json", R"({"include": [{"file": "quads.glb", "emitters": "bogus"}]})");
  expect_user_error([&] { load_scene((dir / "bad.json").string()); }, {"bad.json", "emitters", "bogus"});
}

TEST(GenerateSceneFormat, EmittersPerSurfaceSplitsAPrimitive) {
  const fs::path dir = temp_dir("fmt-emitters");
  write_two_quad_glb(dir);
  write_text(dir / "surface.json", R"({"include": [{"file": "quads.glb", "emitters": "per-surface"}]})");
  write_text(dir / "primitive.json", R"({"include": [{"file": "quads.glb", "emitters": "per-primitive"}]})");
  write_text(dir / "default.json", R"({"include": [{"file": "quads.glb"}]})");
  const Scene surface = load_scene((dir / "surface.json").string());
  EXPECT_EQ(area_lights(surface), 2u) << "per-surface: one light per connected quad";
  for (const Light& l : surface.lights)
    if (const auto* a = std::get_if<AreaLight>(&l)) {
      EXPECT_EQ(a->count, 2u) << "each quad's light holds its two triangles";
      EXPECT_NEAR(a->area, 1.0f, 1e-5f);
    }
  const Scene primitive = load_scene((dir / "primitive.json").string());
  EXPECT_EQ(area_lights(primitive), 1u) << "per-primitive: one light for the glTF primitive";
  const Scene by_default = load_scene((dir / "default.json").string());
  EXPECT_EQ(area_lights(by_default), 1u) << "the default is per-primitive";
  if (area_lights(by_default) == 1) {
    EXPECT_NEAR(std::get<AreaLight>(by_default.lights.back()).area, 2.0f, 1e-5f) << "the light covers both quads";
  }
  // The .glb alone: each primitive one light.
  EXPECT_EQ(area_lights(load_scene((dir / "quads.glb").string())), 1u);
}

}  // namespace
}  // namespace candela
