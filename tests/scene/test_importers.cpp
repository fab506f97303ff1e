// Scene importers: OBJ, glTF (.gltf and .glb), Candela JSON and the load_scene dispatcher.
//
// Expected values are computed here independently of the loaders: the shared levels' glTF JSON and .bin
// are read with nlohmann and plain byte reads, transforms are composed in double precision, and the
// synthetic files are written by the tests themselves.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "scene/loaders.h"
#include "support/test_support.h"

namespace candela {
namespace {

namespace fs = std::filesystem;
using test::expect_user_error;
using nlohmann::json;
using test::shared_scene;
using test::temp_dir;

// ---- Helpers ----

void write_file(const fs::path& p, const std::string& content) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << content;
  ASSERT_TRUE(out.good()) << p;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

#define EXPECT_VEC3_NEAR(a, b, tol)                              \
  do {                                                          \
    const Vec3f va_ = (a), vb_ = (b);                           \
    EXPECT_NEAR(va_.x, vb_.x, tol) << #a " vs " #b;             \
    EXPECT_NEAR(va_.y, vb_.y, tol) << #a " vs " #b;             \
    EXPECT_NEAR(va_.z, vb_.z, tol) << #a " vs " #b;             \
  } while (0)

// Double-precision affine 4x4, independent of candela::Transform.
struct M4 {
  double m[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  friend M4 operator*(const M4& a, const M4& b) {
    M4 r;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        r.m[i][j] = 0;
        for (int k = 0; k < 4; ++k) r.m[i][j] += a.m[i][k] * b.m[k][j];
      }
    return r;
  }
  Vec3f point(double x, double y, double z) const {
    return Vec3f(float(m[0][0] * x + m[0][1] * y + m[0][2] * z + m[0][3]),
                 float(m[1][0] * x + m[1][1] * y + m[1][2] * z + m[1][3]),
                 float(m[2][0] * x + m[2][1] * y + m[2][2] * z + m[2][3]));
  }
  Vec3f vector(double x, double y, double z) const {
    return Vec3f(float(m[0][0] * x + m[0][1] * y + m[0][2] * z), float(m[1][0] * x + m[1][1] * y + m[1][2] * z),
                 float(m[2][0] * x + m[2][1] * y + m[2][2] * z));
  }
  // Inverse transpose of the linear part applied to n (the way normals transform), normalised.
  Vec3f normal(double x, double y, double z) const {
    const auto& a = m;
    double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                 a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    double c[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
        c[i][j] = (a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]) / det;  // inverse transpose
      }
    double v[3] = {c[0][0] * x + c[0][1] * y + c[0][2] * z, c[1][0] * x + c[1][1] * y + c[1][2] * z,
                   c[2][0] * x + c[2][1] * y + c[2][2] * z};
    double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    return Vec3f(float(v[0] / len), float(v[1] / len), float(v[2] / len));
  }
};

M4 translate(double x, double y, double z) {
  M4 r;
  r.m[0][3] = x, r.m[1][3] = y, r.m[2][3] = z;
  return r;
}
M4 scale(double x, double y, double z) {
  M4 r;
  r.m[0][0] = x, r.m[1][1] = y, r.m[2][2] = z;
  return r;
}
// Rotation matrix of the unit quaternion (x, y, z, w), from the rotated basis vectors.
M4 rotate(double x, double y, double z, double w) {
  auto rot = [&](double vx, double vy, double vz, double out[3]) {
    // v' = v + 2w (q x v) + 2 q x (q x v)
    double cx = y * vz - z * vy, cy = z * vx - x * vz, cz = x * vy - y * vx;
    double ccx = y * cz - z * cy, ccy = z * cx - x * cz, ccz = x * cy - y * cx;
    out[0] = vx + 2 * w * cx + 2 * ccx;
    out[1] = vy + 2 * w * cy + 2 * ccy;
    out[2] = vz + 2 * w * cz + 2 * ccz;
  };
  M4 r;
  double e[3][3];
  rot(1, 0, 0, e[0]);
  rot(0, 1, 0, e[1]);
  rot(0, 0, 1, e[2]);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = e[j][i];
  return r;
}
M4 node_matrix(const json& node) {
  M4 r;
  if (node.contains("matrix")) {
    for (int c = 0; c < 4; ++c)
      for (int row = 0; row < 4; ++row) r.m[row][c] = node["matrix"][size_t(4 * c + row)].get<double>();
    return r;
  }
  if (node.contains("translation")) {
    const auto& t = node["translation"];
    r = r * translate(t[0].get<double>(), t[1].get<double>(), t[2].get<double>());
  }
  if (node.contains("rotation")) {
    const auto& q = node["rotation"];
    r = r * rotate(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
  }
  if (node.contains("scale")) {
    const auto& s = node["scale"];
    r = r * scale(s[0].get<double>(), s[1].get<double>(), s[2].get<double>());
  }
  return r;
}

Vec3f vec3_of(const json& a, double factor = 1) {
  return Vec3f(float(a[0].get<double>() * factor), float(a[1].get<double>() * factor),
               float(a[2].get<double>() * factor));
}

const AreaLight* area_light_of_mesh(const Scene& s, uint32_t mesh) {
  for (const Light& l : s.lights)
    if (auto* a = std::get_if<AreaLight>(&l); a && a->mesh == mesh) return a;
  return nullptr;
}

int mesh_named(const Scene& s, const std::string& name) {
  for (size_t i = 0; i < s.meshes.size(); ++i)
    if (s.meshes[i].name == name) return int(i);
  return -1;
}

Vec3f geometric_normal(const Mesh& m, size_t tri) {
  Vec3f p0 = triangle_vertex(m, tri, 0), p1 = triangle_vertex(m, tri, 1), p2 = triangle_vertex(m, tri, 2);
  return normalize(cross(p1 - p0, p2 - p0));
}

// A 2x2 RGB PNG: top row red, green; bottom row blue, grey 128.
const unsigned char kPng[] = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00, 0x00, 0x00,
    0x02, 0x00, 0x00, 0x00, 0x02, 0x08, 0x02, 0x00, 0x00, 0x00, 0xfd, 0xd4, 0x9a, 0x73, 0x00, 0x00, 0x00, 0x13, 0x49,
    0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xf8, 0xcf, 0xc0, 0xc0, 0x00, 0xc2, 0x0c, 0xff, 0x1b, 0x1a, 0x1a, 0x00, 0x1c,
    0xf4, 0x04, 0x7e, 0x29, 0x80, 0x40, 0xd8, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
const float kGrey128 = 0.21586050f;  // sRGB 128/255 decoded

void write_png(const fs::path& p) { write_file(p, std::string(reinterpret_cast<const char*>(kPng), sizeof(kPng))); }

void expect_test_texture(const Scene& s, int32_t index) {
  ASSERT_GE(index, 0);
  ASSERT_LT(size_t(index), s.textures.size());
  const Texture& t = s.textures[size_t(index)];
  ASSERT_EQ(t.width, 2);
  ASSERT_EQ(t.height, 2);
  ASSERT_EQ(t.texels.size(), 4u);
  EXPECT_VEC3_NEAR(t.texels[0], Vec3f(1, 0, 0), 1e-6f);  // row 0 is the top of the image
  EXPECT_VEC3_NEAR(t.texels[1], Vec3f(0, 1, 0), 1e-6f);
  EXPECT_VEC3_NEAR(t.texels[2], Vec3f(0, 0, 1), 1e-6f);
  EXPECT_VEC3_NEAR(t.texels[3], Vec3f(kGrey128), 1e-5f);
}

// ---- The shared scenes ----

TEST(SharedScenes, CornellBoxObj) {
  const fs::path path = shared_scene("cornell-box/CornellBox-Original.obj");
  Scene s = load_obj(path);
  EXPECT_EQ(s.source, path.string());

  // Triangles: each face of n vertices is n - 2 triangles (read from the file).
  size_t expected = 0;
  std::istringstream in(read_file(path));
  for (std::string line; std::getline(in, line);) {
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw != "f") continue;
    size_t n = 0;
    for (std::string v; ls >> v;) ++n;
    expected += n - 2;
  }
  EXPECT_EQ(expected, 36u);
  EXPECT_EQ(s.triangle_count(), expected);

  LightCounts c = count_lights(s);
  EXPECT_EQ(c.area, 1u);
  EXPECT_EQ(c.point + c.spot, 0u);
  const auto* light = std::get_if<AreaLight>(&s.lights.at(0));
  ASSERT_NE(light, nullptr);
  EXPECT_NEAR(light->area, 0.47f * 0.38f, 1e-5f);  // x -0.24..0.23, z -0.22..0.16
  EXPECT_VEC3_NEAR(light->radiance, Vec3f(17, 12, 4), 0);
  EXPECT_EQ(light->count, 2u);
  // The light faces down into the box.
  const Mesh& lm = s.meshes[light->mesh];
  for (size_t t = 0; t < lm.triangle_count(); ++t) EXPECT_VEC3_NEAR(geometric_normal(lm, t), Vec3f(0, -1, 0), 1e-5f);

  // Materials: Kd, Ks = 0 -> diffuse.
  bool found_left = false;
  for (const Material& m : s.materials)
    if (m.name == "leftWall") {
      found_left = true;
      EXPECT_EQ(m.type, MaterialType::Diffuse);
      EXPECT_VEC3_NEAR(m.base_color, Vec3f(0.63f, 0.065f, 0.05f), 1e-6f);
    }
  EXPECT_TRUE(found_left);
  // No camera in the file: finalize_scene adds the framing camera.
  ASSERT_EQ(s.cameras.size(), 1u);
}

void expect_cornell_camera(const Scene& s) {
  ASSERT_GE(s.cameras.size(), 1u);
  const CameraDesc& cam = s.cameras[s.find_camera("front")];
  EXPECT_VEC3_NEAR(cam.eye, Vec3f(0, 1, 3.6f), 1e-6f);
  EXPECT_VEC3_NEAR(cam.target, Vec3f(0, 1, 0), 1e-6f);
  EXPECT_VEC3_NEAR(cam.up, Vec3f(0, 1, 0), 1e-6f);
  EXPECT_FLOAT_EQ(cam.vfov_degrees, 45);
  EXPECT_EQ(count_lights(s).area, 1u);
  EXPECT_EQ(s.triangle_count(), 36u);
  EXPECT_EQ(s.settings.width, 512);
  EXPECT_EQ(s.settings.height, 512);
}

TEST(SharedScenes, CornellBoxJsonWithCamera) {
  // The data file names the OBJ relative to itself (tests/data/scene -> ../shared).
  const fs::path data = fs::path(CANDELA_TEST_DATA) / "scene" / "cornell.json";
  Scene s = load_scene(data.string());
  EXPECT_EQ(s.source, data.string());
  expect_cornell_camera(s);

  // The same description elsewhere, with the OBJ's absolute path.
  json j = json::parse(read_file(data));
  j["include"][0]["file"] = shared_scene("cornell-box/CornellBox-Original.obj").string();
  const fs::path copy = temp_dir("cornell") / "cornell.json";
  write_file(copy, j.dump(2));
  expect_cornell_camera(load_json_scene(copy));
}

// What a level file declares, read with nlohmann and plain byte reads of the .bin.
struct LevelFacts {
  size_t point = 0, spot = 0, cameras = 0, emissive_primitives = 0, triangles = 0, nondegenerate = 0;
  double emissive_area = 0, emissive_radiance_sum = 0;
  json doc;
};

LevelFacts read_level(const fs::path& path) {
  LevelFacts f;
  f.doc = json::parse(read_file(path));
  const json& d = f.doc;
  const std::string bin = read_file(path.parent_path() / d["buffers"][0]["uri"].get<std::string>());
  const json& lights = d["extensions"]["KHR_lights_punctual"]["lights"];
  const size_t scene_index = d.value("scene", 0);
  auto emission = [&](int material) -> std::array<double, 3> {
    const json& m = d["materials"][size_t(material)];
    double strength = 1;
    if (m.contains("extensions") && m["extensions"].contains("KHR_materials_emissive_strength"))
      strength = m["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"].get<double>();
    std::array<double, 3> e{0, 0, 0};
    if (m.contains("emissiveFactor"))
      for (size_t k = 0; k < 3; ++k) e[k] = m["emissiveFactor"][k].get<double>() * strength;
    return e;
  };
  auto floats = [&](int accessor) {
    const json& a = d["accessors"][size_t(accessor)];
    const json& bv = d["bufferViews"][a["bufferView"].get<size_t>()];
    EXPECT_EQ(a["componentType"].get<int>(), 5126);
    EXPECT_FALSE(bv.contains("byteStride"));
    size_t off = bv.value("byteOffset", size_t(0)) + a.value("byteOffset", size_t(0));
    std::vector<float> v(a["count"].get<size_t>() * 3);
    std::memcpy(v.data(), bin.data() + off, v.size() * 4);
    return v;
  };
  auto indices = [&](int accessor) {
    const json& a = d["accessors"][size_t(accessor)];
    const json& bv = d["bufferViews"][a["bufferView"].get<size_t>()];
    EXPECT_EQ(a["componentType"].get<int>(), 5125);
    size_t off = bv.value("byteOffset", size_t(0)) + a.value("byteOffset", size_t(0));
    std::vector<uint32_t> v(a["count"].get<size_t>());
    std::memcpy(v.data(), bin.data() + off, v.size() * 4);
    return v;
  };
  for (const json& ni : d["scenes"][scene_index]["nodes"]) {
    const json& node = d["nodes"][ni.get<size_t>()];
    EXPECT_FALSE(node.contains("children"));  // flat levels: every node is a root
    if (node.contains("camera") && d["cameras"][node["camera"].get<size_t>()]["type"] == "perspective") ++f.cameras;
    if (node.contains("extensions") && node["extensions"].contains("KHR_lights_punctual")) {
      const json& l = lights[node["extensions"]["KHR_lights_punctual"]["light"].get<size_t>()];
      if (l["type"] == "point") ++f.point;
      if (l["type"] == "spot") ++f.spot;
    }
    if (!node.contains("mesh")) continue;
    EXPECT_FALSE(node.contains("translation") || node.contains("rotation") || node.contains("scale") ||
                 node.contains("matrix"));  // geometry in world space as stored
    for (const json& p : d["meshes"][node["mesh"].get<size_t>()]["primitives"]) {
      if (p.value("mode", 4) != 4) continue;
      std::vector<float> pos = floats(p["attributes"]["POSITION"].get<int>());
      std::vector<uint32_t> idx = indices(p["indices"].get<int>());
      auto e = p.contains("material") ? emission(p["material"].get<int>()) : std::array<double, 3>{0, 0, 0};
      const bool emissive = e[0] > 0 || e[1] > 0 || e[2] > 0;
      double prim_area = 0;
      for (size_t t = 0; t + 2 < idx.size(); t += 3) {
        auto P = [&](size_t k) { return Vec3f(pos[3 * idx[t + k]], pos[3 * idx[t + k] + 1], pos[3 * idx[t + k] + 2]); };
        Vec3f p0 = P(0), p1 = P(1), p2 = P(2);
        float area = 0.5f * length(cross(p1 - p0, p2 - p0));
        ++f.triangles;
        if (area > 0) ++f.nondegenerate, prim_area += double(area);
      }
      if (emissive && prim_area > 0) {
        ++f.emissive_primitives;
        f.emissive_area += prim_area;
        f.emissive_radiance_sum += e[0] + e[1] + e[2];
      }
    }
  }
  return f;
}

struct LevelCase {
  const char* file;
  size_t readme_triangles, readme_punctual, readme_spot, readme_emissive;
};

class SharedLevels : public ::testing::TestWithParam<LevelCase> {};

TEST_P(SharedLevels, LoadsEveryLightAndCamera) {
  const LevelCase& lc = GetParam();
  const fs::path path = shared_scene(lc.file);
  const LevelFacts f = read_level(path);
  // The files agree with the table in ../shared/scenes/README.md.
  EXPECT_EQ(f.triangles, lc.readme_triangles);
  EXPECT_EQ(f.point + f.spot, lc.readme_punctual);
  EXPECT_EQ(f.spot, lc.readme_spot);
  EXPECT_EQ(f.emissive_primitives, lc.readme_emissive);

  // (How long the load takes: bench/bench_build.cpp.)
  Scene s = load_scene(path.string());
  std::printf("%s: %zu triangles, %zu lights\n", lc.file, s.triangle_count(), s.lights.size());

  EXPECT_EQ(s.source, path.string());
  EXPECT_EQ(s.triangle_count(), f.nondegenerate);
  const LightCounts c = count_lights(s);
  EXPECT_EQ(c.point, f.point);
  EXPECT_EQ(c.spot, f.spot);
  EXPECT_EQ(c.area, f.emissive_primitives);  // one light per emissive primitive
  EXPECT_EQ(s.cameras.size(), f.cameras);
  double area = 0, radiance_sum = 0;
  for (const Light& l : s.lights)
    if (auto* a = std::get_if<AreaLight>(&l)) {
      area += double(a->area);
      radiance_sum += double(a->radiance.x + a->radiance.y + a->radiance.z);
    }
  EXPECT_NEAR(area, f.emissive_area, 1e-4 * std::max(1.0, f.emissive_area));
  EXPECT_NEAR(radiance_sum, f.emissive_radiance_sum, 1e-4 * std::max(1.0, f.emissive_radiance_sum));

  // Every glTF light node against the loader's light at its position.
  const json& d = f.doc;
  const json& lights = d["extensions"]["KHR_lights_punctual"]["lights"];
  size_t checked_spot = 0, checked_point = 0;
  for (const json& node : d["nodes"]) {
    if (!node.contains("extensions") || !node["extensions"].contains("KHR_lights_punctual")) continue;
    const json& gl = lights[node["extensions"]["KHR_lights_punctual"]["light"].get<size_t>()];
    const M4 m = node_matrix(node);
    const Vec3f pos = m.point(0, 0, 0);
    const Vec3f intensity = vec3_of(gl.value("color", json::array({1, 1, 1})), gl.value("intensity", 1.0));
    const Light* match = nullptr;
    for (const Light& l : s.lights) {
      if (auto* p = std::get_if<PointLight>(&l); p && length(p->position - pos) < 1e-4f &&
                                                   length(p->intensity - intensity) <= 1e-5f * length(intensity))
        match = &l;
      if (auto* sp = std::get_if<SpotLight>(&l); sp && length(sp->position - pos) < 1e-4f &&
                                                    length(sp->intensity - intensity) <= 1e-5f * length(intensity))
        match = &l;
    }
    ASSERT_NE(match, nullptr) << "no light at node " << node.value("name", "");
    if (gl["type"] == "spot") {
      auto* sp = std::get_if<SpotLight>(match);
      ASSERT_NE(sp, nullptr);
      EXPECT_VEC3_NEAR(sp->direction, normalize(m.vector(0, 0, -1)), 1e-5f);
      EXPECT_NEAR(sp->cos_outer, std::cos(gl["spot"]["outerConeAngle"].get<double>()), 1e-6);
      EXPECT_NEAR(sp->cos_inner, std::cos(gl["spot"].value("innerConeAngle", 0.0)), 1e-6);
      ++checked_spot;
    } else {
      EXPECT_NE(std::get_if<PointLight>(match), nullptr);
      ++checked_point;
    }
  }
  EXPECT_EQ(checked_spot, f.spot);
  EXPECT_EQ(checked_point, f.point);

  // The spawn cameras: eye at the node, looking along its -Z, +Y up, yfov 60 degrees.
  size_t checked_cameras = 0;
  for (const json& node : d["nodes"]) {
    if (!node.contains("camera")) continue;
    const std::string name = node["name"].get<std::string>();
    const CameraDesc& cam = s.cameras[s.find_camera(name)];
    const M4 m = node_matrix(node);
    EXPECT_VEC3_NEAR(cam.eye, m.point(0, 0, 0), 1e-4f);
    EXPECT_VEC3_NEAR(normalize(cam.target - cam.eye), normalize(m.vector(0, 0, -1)), 1e-5f);
    EXPECT_VEC3_NEAR(normalize(cam.up), normalize(m.vector(0, 1, 0)), 1e-5f);
    const double yfov = d["cameras"][node["camera"].get<size_t>()]["perspective"]["yfov"].get<double>();
    EXPECT_NEAR(cam.vfov_degrees, yfov * 180 / 3.14159265358979323846, 1e-4);
    EXPECT_NEAR(cam.vfov_degrees, 60, 1e-4);
    ++checked_cameras;
  }
  EXPECT_EQ(checked_cameras, f.cameras);
  EXPECT_GT(checked_cameras, 0u);
  EXPECT_EQ(s.cameras[s.find_camera("spawn0")].name, "spawn0");

  // Every surface is grey diffuse (0.6) or emits.
  for (const Mesh& mesh : s.meshes) {
    const Material& mat = s.materials[mesh.material];
    EXPECT_EQ(mat.type, MaterialType::Diffuse) << mat.name;
    if (!mat.is_emissive()) EXPECT_VEC3_NEAR(mat.base_color, Vec3f(0.6f), 1e-6f);
  }
}

INSTANTIATE_TEST_SUITE_P(Readme, SharedLevels,
                         ::testing::Values(LevelCase{"nexuiz-eggandbacon/eggandbacon.gltf", 477, 6, 2, 2},
                                           LevelCase{"nexuiz-aggressor/aggressor.gltf", 7515, 84, 47, 19},
                                           LevelCase{"oacmp-oacmpdm2/oacmpdm2.gltf", 12842, 1237, 0, 30},
                                           LevelCase{"nexuiz-bleach/bleach.gltf", 22160, 801, 231, 0}),
                         [](const ::testing::TestParamInfo<LevelCase>& param_info) {
                           return fs::path(param_info.param.file).stem().string();
                         });

// ---- A synthetic glTF: hierarchy, mirroring, strides, index types, cameras, lights ----

// Six vertices (two disconnected triangles in the z = 0 plane, front face +z), interleaved
// position / normal / uv with a 32-byte stride, then ushort and ubyte indices and normalised ubyte uvs.
struct TestGltf {
  std::string bin;
  json doc;
};

const float kLocalPos[6][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {3, 0, 0}, {4, 0, 0}, {3, 1, 0}};
const float kLocalUv[6][2] = {{0, 0}, {1, 0}, {0, 1}, {0, 0}, {1, 0}, {0, 1}};

TestGltf make_test_gltf() {
  TestGltf g;
  auto put = [&](const void* p, size_t n) { g.bin.append(static_cast<const char*>(p), n); };
  for (int v = 0; v < 6; ++v) {
    const float normal[3] = {0, 0, 1};
    put(kLocalPos[v], 12);
    put(normal, 12);
    put(kLocalUv[v], 8);
  }
  const uint16_t us[6] = {0, 1, 2, 3, 4, 5};
  put(us, sizeof(us));  // 192..204
  const uint8_t ub[4] = {0, 1, 2, 0};
  put(ub, 4);  // 204..208 (3 used)
  const uint8_t uv8[12] = {0, 0, 255, 0, 0, 255, 0, 0, 255, 0, 0, 255};
  put(uv8, 12);  // 208..220
  const double h = std::sqrt(0.5);
  g.doc = {
      {"asset", {{"version", "2.0"}}},
      {"extensionsUsed", {"KHR_lights_punctual", "KHR_materials_emissive_strength"}},
      {"buffers", {{{"uri", "test.bin"}, {"byteLength", g.bin.size()}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 192}, {"byteStride", 32}},
        {{"buffer", 0}, {"byteOffset", 192}, {"byteLength", 12}},
        {{"buffer", 0}, {"byteOffset", 204}, {"byteLength", 3}},
        {{"buffer", 0}, {"byteOffset", 208}, {"byteLength", 12}}}},
      {"accessors",
       {{{"bufferView", 0}, {"byteOffset", 0}, {"componentType", 5126}, {"count", 6}, {"type", "VEC3"},
         {"min", {0, 0, 0}}, {"max", {4, 1, 0}}},
        {{"bufferView", 0}, {"byteOffset", 12}, {"componentType", 5126}, {"count", 6}, {"type", "VEC3"}},
        {{"bufferView", 0}, {"byteOffset", 24}, {"componentType", 5126}, {"count", 6}, {"type", "VEC2"}},
        {{"bufferView", 1}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}},
        {{"bufferView", 2}, {"componentType", 5121}, {"count", 3}, {"type", "SCALAR"}},
        {{"bufferView", 3}, {"componentType", 5121}, {"normalized", true}, {"count", 6}, {"type", "VEC2"}}}},
      {"images", {{{"uri", "tex.png"}}}},
      {"textures", {{{"source", 0}}}},
      {"materials",
       {{{"name", "glow"},
         {"pbrMetallicRoughness", {{"baseColorFactor", {0.2, 0.3, 0.4, 1.0}}, {"metallicFactor", 0.0},
                                   {"baseColorTexture", {{"index", 0}}}}},
         {"emissiveFactor", {1.0, 0.5, 0.25}},
         {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 4.0}}}}}},
        {{"name", "metal"},
         {"pbrMetallicRoughness", {{"baseColorFactor", {0.9, 0.8, 0.7, 1.0}}, {"metallicFactor", 1.0}, {"roughnessFactor", 0.3}}}},
        {{"name", "chrome"}, {"pbrMetallicRoughness", {{"metallicFactor", 1.0}, {"roughnessFactor", 0.01}}}}}},
      {"meshes",
       {{{"name", "emitter"},
         {"primitives", {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}, {"TEXCOORD_0", 2}}}, {"indices", 3}, {"material", 0}}}}},
        {{"name", "parts"},
         {"primitives",
          {{{"attributes", {{"POSITION", 0}}}, {"indices", 4}, {"material", 1}},
           {{"attributes", {{"POSITION", 0}}}, {"indices", 3}, {"material", 1}, {"mode", 1}},
           {{"attributes", {{"POSITION", 0}}}, {"indices", 3}, {"material", 2}}}}},
        {{"name", "plain"}, {"primitives", {{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 5}}}}}}}}},
      {"cameras", {{{"name", "glcam"}, {"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.1}, {"aspectRatio", 1.5}}}}}},
      {"extensions",
       {{"KHR_lights_punctual",
         {{"lights",
           {{{"type", "spot"}, {"color", {1.0, 0.9, 0.8}}, {"intensity", 50.0}, {"spot", {{"innerConeAngle", 0.2}, {"outerConeAngle", 0.5}}}},
            {{"type", "point"}, {"color", {1.0, 0.5, 0.25}}, {"intensity", 10.0}},
            {{"type", "directional"}, {"intensity", 3.0}}}}}}}},
      {"nodes",
       {/*0*/ {{"name", "parent"}, {"translation", {10, 0, 0}}, {"rotation", {0, h, 0, h}}, {"scale", {2, 2, 2}}, {"children", {1, 2, 3, 4}}},
        /*1*/ {{"name", "child"}, {"translation", {0, 1, 0}}, {"mesh", 0}},
        /*2*/ {{"name", "mirror"}, {"translation", {0, 0, 5}}, {"scale", {-1, 1, 1}}, {"mesh", 0}},
        /*3*/ {{"name", "cam"}, {"translation", {0, 0, 3}}, {"camera", 0}},
        /*4*/ {{"name", "spot"}, {"translation", {0, 2, 0}}, {"rotation", {-h, 0, 0, h}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}},
        /*5*/ {{"name", "point"}, {"translation", {1, 2, 3}}, {"extensions", {{"KHR_lights_punctual", {{"light", 1}}}}}},
        /*6*/ {{"name", "sun"}, {"extensions", {{"KHR_lights_punctual", {{"light", 2}}}}}},
        /*7*/ {{"name", "matrixnode"}, {"matrix", {0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, 0, -5, 0, 1}}, {"mesh", 1}},
        /*8*/ {{"name", "plain"}, {"mesh", 2}},
        /*9*/ {{"name", "orphan"}, {"mesh", 0}},
        /*10*/ {{"camera", 0}, {"translation", {0, 0, 7}}}}},
      {"scenes", {{{"nodes", {0, 5, 6, 7, 8, 10}}}, {{"nodes", {9}}}}},
      {"scene", 0},
  };
  return g;
}

// World matrices of the test's nodes, composed independently.
M4 world_of(const json& doc, int node) {
  const json& nodes = doc["nodes"];
  M4 m = node_matrix(nodes[size_t(node)]);
  // Find the parent (linear search; the test file is tiny).
  for (size_t p = 0; p < nodes.size(); ++p)
    if (nodes[p].contains("children"))
      for (const json& c : nodes[p]["children"])
        if (c.get<int>() == node) return world_of(doc, int(p)) * m;
  return m;
}

void check_test_gltf_scene(const Scene& s, const json& doc, const M4& extra, bool gltf_alone) {
  // Meshes: one per triangle primitive instance of the default scene; the LINES primitive and the
  // orphan node (in scene 1) are not there.
  const int child = mesh_named(s, "child"), mirror = mesh_named(s, "mirror"), parts0 = mesh_named(s, "matrixnode/0"),
            parts2 = mesh_named(s, "matrixnode/2"), plain = mesh_named(s, "plain");
  ASSERT_GE(child, 0);
  ASSERT_GE(mirror, 0);
  ASSERT_GE(parts0, 0);
  ASSERT_GE(parts2, 0);
  ASSERT_GE(plain, 0);
  EXPECT_EQ(mesh_named(s, "orphan"), -1);
  EXPECT_EQ(mesh_named(s, "matrixnode/1"), -1);
  if (gltf_alone) {
    EXPECT_EQ(s.meshes.size(), 5u);
    EXPECT_EQ(s.triangle_count(), 2u + 2u + 1u + 2u + 2u);
  }

  // World positions, normals and winding of the two emitter instances.
  for (auto [mesh_index, node] : {std::pair{child, 1}, std::pair{mirror, 2}}) {
    const Mesh& m = s.meshes[size_t(mesh_index)];
    const M4 w = extra * world_of(doc, node);
    ASSERT_EQ(m.positions.size(), 6u);
    for (int v = 0; v < 6; ++v)
      EXPECT_VEC3_NEAR(m.positions[size_t(v)], w.point(kLocalPos[v][0], kLocalPos[v][1], kLocalPos[v][2]), 1e-5f);
    const Vec3f front = w.normal(0, 0, 1);  // the original front face (+z), transformed as a normal
    ASSERT_EQ(m.triangle_count(), 2u);
    for (size_t t = 0; t < 2; ++t) EXPECT_GT(dot(geometric_normal(m, t), front), 0.9999f) << m.name << " triangle " << t;
    ASSERT_EQ(m.normals.size(), 6u);
    for (const Vec3f& n : m.normals) EXPECT_VEC3_NEAR(n, front, 1e-5f);
    ASSERT_EQ(m.uvs.size(), 6u);
    for (int v = 0; v < 6; ++v) {
      EXPECT_NEAR(m.uvs[size_t(v)].x, kLocalUv[v][0], 1e-6);
      EXPECT_NEAR(m.uvs[size_t(v)].y, 1 - kLocalUv[v][1], 1e-6);  // glTF v flipped (v = 1 at the top row)
    }
    const Material& mat = s.materials[m.material];
    EXPECT_EQ(mat.name, "glow");
    EXPECT_EQ(mat.type, MaterialType::Diffuse);
    EXPECT_VEC3_NEAR(mat.base_color, Vec3f(0.2f, 0.3f, 0.4f), 1e-6f);
    EXPECT_VEC3_NEAR(mat.emission, Vec3f(4, 2, 1), 1e-6f);
    expect_test_texture(s, mat.base_color_texture);
  }
  // The mirror node flips x: the raw vertex order would face -x after the parent's rotation.
  EXPECT_VEC3_NEAR(geometric_normal(s.meshes[size_t(mirror)], 0), normalize(extra.normal(1, 0, 0)), 1e-5f);
  EXPECT_VEC3_NEAR(geometric_normal(s.meshes[size_t(child)], 0), normalize(extra.normal(1, 0, 0)), 1e-5f);

  // Matrix node, ubyte indices, metallic materials; non-indexed primitive with normalised ubyte uvs.
  {
    const Mesh& m = s.meshes[size_t(parts0)];
    EXPECT_EQ(m.triangle_count(), 1u);
    const M4 w = extra * world_of(doc, 7);
    EXPECT_VEC3_NEAR(m.positions[1], w.point(1, 0, 0), 1e-5f);
    EXPECT_TRUE(m.normals.empty());
    const Material& mat = s.materials[m.material];
    EXPECT_EQ(mat.type, MaterialType::Glossy);
    EXPECT_NEAR(mat.roughness, 0.3f, 1e-6f);
    EXPECT_VEC3_NEAR(mat.base_color, Vec3f(0.9f, 0.8f, 0.7f), 1e-6f);
    EXPECT_EQ(s.materials[s.meshes[size_t(parts2)].material].type, MaterialType::Mirror);
    const Mesh& p = s.meshes[size_t(plain)];
    EXPECT_EQ(p.triangle_count(), 2u);
    ASSERT_EQ(p.uvs.size(), 6u);
    EXPECT_NEAR(p.uvs[1].x, 1.0f, 1e-6f);
    EXPECT_NEAR(p.uvs[1].y, 1.0f, 1e-6f);
    EXPECT_NEAR(p.uvs[2].x, 0.0f, 1e-6f);
    EXPECT_NEAR(p.uvs[2].y, 0.0f, 1e-6f);
    // No material: the glTF default (white, metallic 1, roughness 1).
    const Material& def = s.materials[p.material];
    EXPECT_VEC3_NEAR(def.base_color, Vec3f(1.0f), 0);
    EXPECT_EQ(def.type, MaterialType::Glossy);
    EXPECT_FLOAT_EQ(def.roughness, 1.0f);
    EXPECT_FALSE(def.is_emissive());
  }

  // Cameras: node name, else the camera's name.
  {
    const CameraDesc& cam = s.cameras[s.find_camera("cam")];
    const M4 w = extra * world_of(doc, 3);
    EXPECT_VEC3_NEAR(cam.eye, w.point(0, 0, 0), 1e-5f);
    EXPECT_VEC3_NEAR(normalize(cam.target - cam.eye), normalize(w.vector(0, 0, -1)), 1e-5f);
    EXPECT_VEC3_NEAR(normalize(cam.up), normalize(w.vector(0, 1, 0)), 1e-5f);
    EXPECT_NEAR(cam.vfov_degrees, 0.8 * 180 / 3.14159265358979323846, 1e-4);
    if (gltf_alone) EXPECT_VEC3_NEAR(cam.eye, Vec3f(16, 0, 0), 1e-5f);  // (10,0,0) + R_y(90) (0,0,6)
    const CameraDesc& named = s.cameras[s.find_camera("glcam")];
    EXPECT_VEC3_NEAR(named.eye, extra.point(0, 0, 7), 1e-5f);
  }

  // Lights: the spot, the point, and the directional light as a distant light towards the node's +Z.
  {
    const M4 ws = extra * world_of(doc, 4);
    const SpotLight* spot = nullptr;
    const PointLight* point = nullptr;
    for (const Light& l : s.lights) {
      if (auto* sp = std::get_if<SpotLight>(&l); sp && length(sp->position - ws.point(0, 0, 0)) < 1e-5f) spot = sp;
      if (auto* p = std::get_if<PointLight>(&l); p && length(p->position - extra.point(1, 2, 3)) < 1e-5f) point = p;
    }
    ASSERT_NE(spot, nullptr);
    ASSERT_NE(point, nullptr);
    EXPECT_VEC3_NEAR(spot->direction, normalize(ws.vector(0, 0, -1)), 1e-5f);
    EXPECT_VEC3_NEAR(spot->intensity, Vec3f(50, 45, 40), 1e-4f);
    EXPECT_NEAR(spot->cos_inner, std::cos(0.2), 1e-6);
    EXPECT_NEAR(spot->cos_outer, std::cos(0.5), 1e-6);
    EXPECT_VEC3_NEAR(point->intensity, Vec3f(10, 5, 2.5f), 1e-5f);
    if (gltf_alone) {
      EXPECT_VEC3_NEAR(spot->direction, Vec3f(0, -1, 0), 1e-5f);  // rotated -90 deg about x: -z -> -y
      const LightCounts c = count_lights(s);
      EXPECT_EQ(c.point, 1u);
      EXPECT_EQ(c.spot, 1u);
      EXPECT_EQ(c.area, 2u);  // one per emissive primitive instance, though each has two parts
      ASSERT_EQ(c.distant, 1u);
      for (const Light& l : s.lights)
        if (const auto* d = std::get_if<DistantLight>(&l)) {
          EXPECT_VEC3_NEAR(d->direction, Vec3f(0, 0, 1), 1e-6f);
          EXPECT_VEC3_NEAR(d->irradiance, Vec3f(3.0f), 1e-6f);
          EXPECT_TRUE(d->delta());
        }
      ASSERT_EQ(s.cameras.size(), 2u);
    }
  }
  // The emitters' area lights: 2 triangles of 0.5 scaled by 2 x 2 each.
  if (gltf_alone) {
    for (int mi : {child, mirror}) {
      const AreaLight* a = area_light_of_mesh(s, uint32_t(mi));
      ASSERT_NE(a, nullptr);
      EXPECT_EQ(a->count, 2u);
      EXPECT_NEAR(a->area, 4.0f, 1e-5f);
      EXPECT_VEC3_NEAR(a->radiance, Vec3f(4, 2, 1), 1e-6f);
    }
  }
}

fs::path write_test_gltf(const fs::path& dir) {
  TestGltf g = make_test_gltf();
  write_file(dir / "test.bin", g.bin);
  write_png(dir / "tex.png");
  write_file(dir / "test.gltf", g.doc.dump(1));
  return dir / "test.gltf";
}

TEST(Gltf, TransformsCamerasLightsMaterials) {
  const fs::path dir = temp_dir("gltf");
  const fs::path path = write_test_gltf(dir);
  Scene s = load_gltf(path);
  EXPECT_EQ(s.source, path.string());
  check_test_gltf_scene(s, make_test_gltf().doc, M4{}, true);
}

TEST(Gltf, BinaryGlb) {
  const fs::path dir = temp_dir("glb");
  TestGltf g = make_test_gltf();
  write_png(dir / "tex.png");
  g.doc["buffers"][0].erase("uri");
  std::string js = g.doc.dump();
  while (js.size() % 4) js += ' ';
  std::string bin = g.bin;
  while (bin.size() % 4) bin += '\0';
  auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  std::string glb = u32(0x46546C67) + u32(2) + u32(uint32_t(12 + 8 + js.size() + 8 + bin.size()));
  glb += u32(uint32_t(js.size())) + u32(0x4E4F534A) + js;
  glb += u32(uint32_t(bin.size())) + u32(0x004E4942) + bin;
  write_file(dir / "test.GLB", glb);  // extensions are matched case-insensitively
  Scene s = load_scene((dir / "test.GLB").string());
  check_test_gltf_scene(s, g.doc, M4{}, true);
}

TEST(Gltf, Errors) {
  const fs::path dir = temp_dir("gltf-errors");
  expect_user_error([&] { load_gltf(dir / "nope.gltf"); }, {"nope.gltf", "no such file"});
  write_file(dir / "broken.gltf", "{ \"asset\": ");
  expect_user_error([&] { load_gltf(dir / "broken.gltf"); }, {"broken.gltf"});
  // A missing .bin.
  TestGltf g = make_test_gltf();
  g.doc["buffers"][0]["uri"] = "gone.bin";
  write_file(dir / "nobin.gltf", g.doc.dump());
  expect_user_error([&] { load_gltf(dir / "nobin.gltf"); }, {"nobin.gltf"});
  // An accessor past the end of its buffer view.
  g = make_test_gltf();
  write_file(dir / "test.bin", g.bin);
  write_png(dir / "tex.png");
  g.doc["accessors"][0]["count"] = 7;
  write_file(dir / "overrun.gltf", g.doc.dump());
  expect_user_error([&] { load_gltf(dir / "overrun.gltf"); }, {"overrun.gltf", "past the end"});
  // A required extension Candela does not implement.
  g = make_test_gltf();
  g.doc["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  g.doc["extensionsUsed"].push_back("KHR_draco_mesh_compression");
  write_file(dir / "draco.gltf", g.doc.dump());
  expect_user_error([&] { load_gltf(dir / "draco.gltf"); }, {"draco.gltf", "KHR_draco_mesh_compression"});
}

// ---- OBJ ----

const char* kBoxObj = R"(# test box
mtllib box.mtl
v -1 0 -1
v 1 0 -1
v 1 0 1
v -1 0 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 1 0
o floor
usemtl tex
f 1/1/1 4/4/1 3/3/1 2/2/1
o shiny
v 0 1 0
v 1 1 0
v 0 2 0
usemtl glossy
f 5 6 7
usemtl mirror
f 5 7 6
o lamps
v -1 3 -1
v -0.5 3 -1
v -0.5 3 -0.5
v -1 3 -0.5
v 0.5 3 0.5
v 1 3 0.5
v 1 3 1
v 0.5 3 1
usemtl lamp
f 8 9 10 11
f 12 13 14 15
o partial
v 0 0 3
v 1 0 3
v 0 1 3
v 1 1 3
usemtl matte
f 16//1 17//1 18//1
f 17 19 18
)";

const char* kBoxMtl = R"(newmtl tex
Kd 1 1 1
map_Kd tex.png
newmtl glossy
Kd 0.5 0.5 0.5
Ks 0.4 0.4 0.4
Ns 100
illum 2
newmtl mirror
Kd 0 0 0
Ks 0.9 0.9 0.9
illum 3
newmtl lamp
Kd 0 0 0
Ke 5 5 5
newmtl matte
Kd 0.3 0.3 0.3
)";

fs::path write_box_obj(const fs::path& dir) {
  write_file(dir / "box.obj", kBoxObj);
  write_file(dir / "box.mtl", kBoxMtl);
  write_png(dir / "tex.png");
  return dir / "box.obj";
}

TEST(Obj, MaterialsMeshesAndLights) {
  const fs::path path = write_box_obj(temp_dir("obj"));
  Scene s = load_obj(path);
  EXPECT_EQ(s.source, path.string());
  EXPECT_EQ(s.meshes.size(), 5u);
  EXPECT_EQ(s.triangle_count(), 2u + 1u + 1u + 4u + 2u);

  const int floor = mesh_named(s, "floor"), glossy = mesh_named(s, "shiny/glossy"), mirror = mesh_named(s, "shiny/mirror"),
            lamps = mesh_named(s, "lamps"), partial = mesh_named(s, "partial");
  ASSERT_GE(floor, 0);
  ASSERT_GE(glossy, 0);
  ASSERT_GE(mirror, 0);
  ASSERT_GE(lamps, 0);
  ASSERT_GE(partial, 0);

  // Floor: quad triangulated, normals and uvs kept, map_Kd texture.
  const Mesh& f = s.meshes[size_t(floor)];
  EXPECT_EQ(f.triangle_count(), 2u);
  EXPECT_EQ(f.normals.size(), f.positions.size());
  EXPECT_EQ(f.uvs.size(), f.positions.size());
  for (size_t t = 0; t < 2; ++t) EXPECT_VEC3_NEAR(geometric_normal(f, t), Vec3f(0, 1, 0), 1e-6f);
  for (const Vec3f& n : f.normals) EXPECT_VEC3_NEAR(n, Vec3f(0, 1, 0), 1e-6f);
  const Material& tex = s.materials[f.material];
  EXPECT_EQ(tex.type, MaterialType::Diffuse);
  EXPECT_VEC3_NEAR(tex.base_color, Vec3f(1), 0);
  expect_test_texture(s, tex.base_color_texture);
  // The uv of the vertex at (1, 0, 1) is (1, 1) as written (OBJ's v is up).
  for (size_t i = 0; i < f.positions.size(); ++i)
    if (length(f.positions[i] - Vec3f(1, 0, 1)) == 0) {
      EXPECT_FLOAT_EQ(f.uvs[i].x, 1);
      EXPECT_FLOAT_EQ(f.uvs[i].y, 1);
    }

  // Ks > 0: glossy (roughness from Ns) or, with illum 3, mirror; base colour Ks.
  const Material& g = s.materials[s.meshes[size_t(glossy)].material];
  EXPECT_EQ(g.type, MaterialType::Glossy);
  EXPECT_VEC3_NEAR(g.base_color, Vec3f(0.4f), 1e-6f);
  EXPECT_NEAR(g.roughness, std::pow(2.0 / 102.0, 0.25), 1e-6);
  const Material& m = s.materials[s.meshes[size_t(mirror)].material];
  EXPECT_EQ(m.type, MaterialType::Mirror);
  EXPECT_VEC3_NEAR(m.base_color, Vec3f(0.9f), 1e-6f);

  // Two disconnected emissive quads in one mesh: two lights of 0.25 m^2 facing down.
  const LightCounts c = count_lights(s);
  EXPECT_EQ(c.area, 2u);
  EXPECT_EQ(c.point + c.spot, 0u);
  for (const Light& l : s.lights) {
    const auto& a = std::get<AreaLight>(l);
    EXPECT_EQ(a.mesh, uint32_t(lamps));
    EXPECT_NEAR(a.area, 0.25f, 1e-6f);
    EXPECT_VEC3_NEAR(a.radiance, Vec3f(5), 0);
  }
  const Mesh& lm = s.meshes[size_t(lamps)];
  for (size_t t = 0; t < lm.triangle_count(); ++t) EXPECT_VEC3_NEAR(geometric_normal(lm, t), Vec3f(0, -1, 0), 1e-6f);

  // One face without normals: the mesh has none.
  EXPECT_TRUE(s.meshes[size_t(partial)].normals.empty());
  EXPECT_TRUE(s.meshes[size_t(partial)].uvs.empty());
  EXPECT_VEC3_NEAR(s.materials[s.meshes[size_t(partial)].material].base_color, Vec3f(0.3f), 1e-6f);
}

TEST(Obj, Errors) {
  const fs::path dir = temp_dir("obj-errors");
  expect_user_error([&] { load_obj(dir / "absent.obj"); }, {"absent.obj", "no such file"});

  write_file(dir / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_user_error([&] { load_obj(dir / "nan.obj"); }, {"nan.obj:2", "nan"});
  write_file(dir / "garbage.obj", "v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n");
  expect_user_error([&] { load_obj(dir / "garbage.obj"); }, {"garbage.obj:2", "'x'"});
  write_file(dir / "short.obj", "v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_user_error([&] { load_obj(dir / "short.obj"); }, {"short.obj:1"});

  write_file(dir / "nomtl.obj", "mtllib nothere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_user_error([&] { load_obj(dir / "nomtl.obj"); }, {"nomtl.obj", "nothere.mtl"});

  write_file(dir / "dark.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_user_error([&] { load_obj(dir / "dark.obj"); }, {"dark.obj", "no lights"});

  write_file(dir / "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 3 2\n");
  expect_user_error([&] { load_obj(dir / "flat.obj"); }, {"flat.obj", "degenerate"});

  write_file(dir / "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  expect_user_error([&] { load_obj(dir / "range.obj"); }, {"range.obj", "vertex 9"});

  write_file(dir / "notex.mtl", "newmtl a\nKd 1 1 1\nKe 1 1 1\nmap_Kd missing.png\n");
  write_file(dir / "notex.obj", "mtllib notex.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n");
  expect_user_error([&] { load_obj(dir / "notex.obj"); }, {"notex.mtl", "missing.png"});
}

// ---- Candela JSON ----

TEST(Json, IncludesLightsCamerasSettings) {
  const fs::path dir = temp_dir("json");
  write_box_obj(dir);
  write_test_gltf(dir / "sub");
  const char* text = R"({
    // comments are allowed
    "cameras": [{"name": "main", "eye": [0, 1, 5], "target": [0, 1, 0], "fov": 50}],
    "include": [
      {"file": "box.obj", "transform": {"translate": [1, 2, 3], "rotate": {"axis": [0, 1, 0], "degrees": 90}, "scale": 2}},
      {"file": "sub/test.gltf", "matrix": [1, 0, 0, 0,  0, 1, 0, 10,  0, 0, 1, 0,  0, 0, 0, 1]}
    ],
    "lights": [
      {"type": "point", "position": [0, 3, 0], "intensity": 5},
      {"type": "spot", "position": [0, 4, 0], "target": [0, 0, 0], "intensity": [1, 2, 3], "cone_degrees": 30, "inner_degrees": 10},
      {"type": "quad", "corner": [-1, 5, -1], "edge1": [2, 0, 0], "edge2": [0, 0, 2], "radiance": [10, 10, 10]}
    ],
    "render": {"width": 320, "height": 240, "spp": 16, "max_depth": 5, "integrator": "path", "light_sampler": "power"}
  })";
  write_file(dir / "scene.json", text);
  Scene s = load_scene((dir / "scene.json").string());
  EXPECT_EQ(s.source, (dir / "scene.json").string());

  // Render settings
  EXPECT_EQ(s.settings.width, 320);
  EXPECT_EQ(s.settings.height, 240);
  EXPECT_EQ(s.settings.spp, 16);
  EXPECT_EQ(s.settings.max_depth, 5);
  EXPECT_EQ(s.settings.integrator, "path");
  EXPECT_EQ(s.settings.light_sampler, "power");

  // Cameras: this file's first, then the included glTF's, transformed.
  ASSERT_EQ(s.cameras.size(), 3u);
  EXPECT_EQ(s.cameras[0].name, "main");
  EXPECT_VEC3_NEAR(s.cameras[0].eye, Vec3f(0, 1, 5), 0);
  EXPECT_VEC3_NEAR(s.cameras[0].up, Vec3f(0, 1, 0), 0);
  EXPECT_FLOAT_EQ(s.cameras[0].vfov_degrees, 50);
  EXPECT_VEC3_NEAR(s.cameras[s.find_camera("cam")].eye, Vec3f(16, 10, 0), 1e-5f);

  // The OBJ, scaled by 2, turned 90 degrees about +y (x -> -z), moved by (1, 2, 3).
  const int floor = mesh_named(s, "floor");
  ASSERT_GE(floor, 0);
  bool found = false;
  for (const Vec3f& p : s.meshes[size_t(floor)].positions)
    if (length(p - Vec3f(1 + 2, 2, 3 - 2)) < 1e-5f) found = true;  // (1, 0, 1) -> (2, 0, -2) + (1, 2, 3)
  EXPECT_TRUE(found);
  for (const Vec3f& n : s.meshes[size_t(floor)].normals) EXPECT_VEC3_NEAR(n, Vec3f(0, 1, 0), 1e-6f);
  const AreaLight* lamp = area_light_of_mesh(s, uint32_t(mesh_named(s, "lamps")));
  ASSERT_NE(lamp, nullptr);
  EXPECT_NEAR(lamp->area, 0.25f * 4, 1e-5f);

  // The included glTF, moved up by 10.
  M4 up10 = translate(0, 10, 0);
  check_test_gltf_scene(s, make_test_gltf().doc, up10, false);

  // This file's lights.
  const PointLight* point = nullptr;
  const SpotLight* spot = nullptr;
  const AreaLight* quad = nullptr;
  for (const Light& l : s.lights) {
    if (auto* p = std::get_if<PointLight>(&l); p && p->position == Vec3f(0, 3, 0)) point = p;
    if (auto* sp = std::get_if<SpotLight>(&l); sp && sp->position == Vec3f(0, 4, 0)) spot = sp;
    if (auto* a = std::get_if<AreaLight>(&l); a && s.meshes[a->mesh].name == "quad light 0") quad = a;
  }
  ASSERT_NE(point, nullptr);
  EXPECT_VEC3_NEAR(point->intensity, Vec3f(5), 0);
  ASSERT_NE(spot, nullptr);
  EXPECT_VEC3_NEAR(spot->direction, Vec3f(0, -1, 0), 1e-6f);
  EXPECT_VEC3_NEAR(spot->intensity, Vec3f(1, 2, 3), 0);
  EXPECT_NEAR(spot->cos_outer, std::cos(30 * 3.14159265358979323846 / 180), 1e-6);
  EXPECT_NEAR(spot->cos_inner, std::cos(10 * 3.14159265358979323846 / 180), 1e-6);
  ASSERT_NE(quad, nullptr);
  EXPECT_NEAR(quad->area, 4.0f, 1e-6f);
  EXPECT_VEC3_NEAR(quad->radiance, Vec3f(10), 0);
  const Mesh& qm = s.meshes[quad->mesh];
  for (size_t t = 0; t < qm.triangle_count(); ++t) EXPECT_VEC3_NEAR(geometric_normal(qm, t), Vec3f(0, -1, 0), 1e-6f);

  // Counts. Area lights: 2 OBJ lamps + 1 quad + the 2 glTF emitter primitives: each primitive stays
  // one light (Mesh::one_light) although its two triangles are disconnected, as in load_gltf.
  const LightCounts c = count_lights(s);
  EXPECT_EQ(c.point, 2u);
  EXPECT_EQ(c.spot, 2u);
  EXPECT_EQ(c.area, 2u + 1u + 2u);
}

TEST(Json, Errors) {
  const fs::path dir = temp_dir("json-errors");
  write_box_obj(dir);
  auto write_and_expect = [&](const std::string& name, const std::string& text, std::initializer_list<std::string> parts) {
    write_file(dir / name, text);
    std::vector<std::string> all(parts);
    all.push_back(name);
    try {
      load_json_scene(dir / name);
      ADD_FAILURE() << name << ": no UserError";
    } catch (const UserError& e) {
      const std::string what = e.what();
      for (const std::string& p : all) EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  };
  expect_user_error([&] { load_json_scene(dir / "missing.json"); }, {"missing.json", "no such file"});
  write_and_expect("malformed.json", "{\"cameras\": [ }", {"parse error"});
  write_and_expect("unknown.json", R"({"camera": []})", {"'camera'"});
  write_and_expect("nested.json", R"({"cameras": [{"eye": [0, 0, 1], "target": [0, 0, 0], "fvo": 40}]})", {"cameras[0].fvo"});
  write_and_expect("type.json", R"({"cameras": [{"eye": [1, 2], "target": [0, 0, 0]}]})",
                   {"cameras[0].eye: expected 3 numbers"});
  write_and_expect("width.json", R"({"render": {"width": "640"}})", {"render.width"});
  write_and_expect("spp.json", R"({"render": {"spp": 1.5}})", {"render.spp"});
  write_and_expect("lighttype.json", R"({"lights": [{"type": "sun"}]})", {"lights[0].type", "sun"});
  write_and_expect("cone.json",
                   R"({"lights": [{"type": "spot", "position": [0,0,0], "direction": [0,-1,0], "intensity": 1}]})",
                   {"lights[0]", "cone_degrees"});
  write_and_expect("noinclude.json", R"({"include": [{"file": "missing.obj"}]})", {"include[0]", "missing.obj", "no such file"});
  write_and_expect("jsoninclude.json", R"({"include": [{"file": "other.json"}]})", {"include[0].file"});
  write_and_expect("both.json", R"({"include": [{"file": "box.obj", "transform": {}, "matrix": []}]})", {"include[0]"});
  write_and_expect("matrix.json", R"({"include": [{"file": "box.obj", "matrix": [1, 2, 3]}]})", {"include[0].matrix"});
  write_and_expect("empty.json", R"({"cameras": []})", {"no triangles"});
  write_file(dir / "dark.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write_and_expect("dark.json", R"({"include": [{"file": "dark.obj"}]})", {"no lights"});
  write_file(dir / "nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write_and_expect("nanobj.json", R"({"include": [{"file": "nan.obj"}]})", {"nan.obj:1"});
  write_and_expect("array.json", R"([1, 2])", {"object"});
}

// ---- load_scene ----

TEST(LoadScene, Dispatch) {
  const fs::path dir = temp_dir("dispatch");
  write_box_obj(dir);
  fs::copy_file(dir / "box.obj", dir / "BOX.OBJ");
  Scene s = load_scene((dir / "BOX.OBJ").string());
  EXPECT_EQ(s.source, (dir / "BOX.OBJ").string());
  EXPECT_EQ(s.meshes.size(), 5u);

  write_file(dir / "scene.xyz", "whatever");
  expect_user_error([&] { load_scene((dir / "scene.xyz").string()); }, {"scene.xyz", ".xyz"});
  write_file(dir / "noext", "whatever");
  expect_user_error([&] { load_scene((dir / "noext").string()); }, {"noext", "extension"});
  expect_user_error([&] { load_scene((dir / "nope.gltf").string()); }, {"nope.gltf", "no such file"});
  expect_user_error([&] { load_scene((dir / "nope.obj").string()); }, {"nope.obj", "no such file"});
  fs::create_directories(dir / "folder.obj");
  expect_user_error([&] { load_scene((dir / "folder.obj").string()); }, {"folder.obj", "directory"});
  expect_user_error([&] { load_scene("builtin:no-such-builtin-scene"); }, {"no-such-builtin-scene"});
}

}  // namespace
}  // namespace candela
