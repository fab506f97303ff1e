// `export_pbrt` (export/pbrt.h): the .pbrt it writes, read back by a small parser of pbrt-v4's syntax,
// and its binary PLY meshes: the counts of shapes, lights and triangles equal the scene's, every
// light's power equals Candela's `light_power`, the camera is the one asked for (with pbrt's fov of the
// shorter side), the settings are passed on, and materials map as docs/EXPORT.md says.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.h"
#include "export/pbrt.h"
#include "film/image.h"
#include "scene/loaders.h"
#include "support/test_support.h"

namespace candela {
namespace {

namespace fs = std::filesystem;
using test::temp_dir;

constexpr double kPiD = 3.14159265358979323846;

// ---- A parser of the pbrt-v4 syntax the exporter writes ----
struct Param {
  std::string type;
  std::vector<std::string> values;  // numbers and strings (unquoted) as written
  double number(size_t i = 0) const { return std::stod(values.at(i)); }
};
struct Statement {
  std::string directive;
  std::vector<std::string> args;  // positional: quoted strings (unquoted here) and bare numbers
  std::map<std::string, Param> params;
  bool has(const std::string& name) const { return params.count(name) > 0; }
  const Param& param(const std::string& name) const {
    auto it = params.find(name);
    if (it == params.end()) throw std::runtime_error(directive + " has no parameter " + name);
    return it->second;
  }
};

std::vector<Statement> parse_pbrt(const std::string& text) {
  // Tokens: "quoted", [, ], and bare words; # starts a comment to the end of the line
  struct Token {
    std::string text;
    bool quoted;
  };
  std::vector<Token> tokens;
  for (size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (c == '#') {
      i = text.find('\n', i);
      if (i == std::string::npos) break;
    } else if (c == '"') {
      const size_t end = text.find('"', i + 1);
      tokens.push_back({text.substr(i + 1, end - i - 1), true});
      i = end + 1;
    } else if (c == '[' || c == ']') {
      tokens.push_back({std::string(1, c), false});
      ++i;
    } else {
      size_t end = i;
      while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end])) && text[end] != '[' && text[end] != ']' &&
             text[end] != '"')
        ++end;
      tokens.push_back({text.substr(i, end - i), false});
      i = end;
    }
  }
  std::vector<Statement> out;
  for (size_t i = 0; i < tokens.size();) {
    const Token& t = tokens[i];
    if (!t.quoted && std::isalpha(static_cast<unsigned char>(t.text[0])) && t.text != "true" && t.text != "false") {
      out.push_back({t.text, {}, {}});
      ++i;
      continue;
    }
    if (out.empty()) throw std::runtime_error("a value before any directive: " + t.text);
    Statement& s = out.back();
    if (t.quoted && t.text.find(' ') != std::string::npos) {
      // "type name" then a value or a bracketed list
      Param p;
      p.type = t.text.substr(0, t.text.find(' '));
      const std::string name = t.text.substr(t.text.find(' ') + 1);
      ++i;
      if (tokens.at(i).text == "[" && !tokens[i].quoted) {
        for (++i; !(tokens.at(i).text == "]" && !tokens[i].quoted); ++i) p.values.push_back(tokens[i].text);
        ++i;
      } else {
        p.values.push_back(tokens[i++].text);
      }
      s.params[name] = p;
    } else {
      s.args.push_back(t.text);
      ++i;
    }
  }
  return out;
}

// ---- Binary little-endian PLY as the exporter writes it ----
struct Ply {
  std::vector<Vec3f> p;
  std::vector<uint32_t> indices;
  bool normals = false, uvs = false;
};

Ply read_ply(const fs::path& path) {
  const std::string bytes = test::slurp(path);
  const size_t end = bytes.find("end_header\n");
  if (bytes.rfind("ply\nformat binary_little_endian 1.0\n", 0) != 0 || end == std::string::npos)
    throw std::runtime_error(path.string() + ": not a binary little-endian PLY");
  std::istringstream header(bytes.substr(0, end));
  size_t vertices = 0, faces = 0, floats = 0;
  Ply ply;
  std::string line, element;
  while (std::getline(header, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "element") {
      ls >> element;
      (element == "vertex" ? vertices : faces) = 0;
      ls >> (element == "vertex" ? vertices : faces);
    } else if (word == "property" && element == "vertex") {
      std::string type, name;
      ls >> type >> name;
      if (type != "float") throw std::runtime_error("vertex property " + name + " is not float");
      ++floats;
      ply.normals |= name == "nx";
      ply.uvs |= name == "u";
    } else if (word == "property" && element == "face" && line != "property list uchar int vertex_indices") {
      throw std::runtime_error("unexpected face property: " + line);
    }
  }
  const char* data = bytes.data() + end + std::strlen("end_header\n");
  const size_t need = vertices * floats * 4 + faces * 13;
  if (bytes.size() - (end + 11) != need) throw std::runtime_error(path.string() + ": size does not match its header");
  for (size_t v = 0; v < vertices; ++v) {
    float xyz[3];
    std::memcpy(xyz, data + v * floats * 4, 12);
    ply.p.push_back({xyz[0], xyz[1], xyz[2]});
  }
  const char* f = data + vertices * floats * 4;
  for (size_t i = 0; i < faces; ++i, f += 13) {
    if (f[0] != 3) throw std::runtime_error("a face that is not a triangle");
    int32_t idx[3];
    std::memcpy(idx, f + 1, 12);
    for (int32_t k : idx) {
      if (k < 0 || size_t(k) >= vertices) throw std::runtime_error("a face index out of range");
      ply.indices.push_back(uint32_t(k));
    }
  }
  return ply;
}

double ply_area(const Ply& ply) {
  double a = 0;
  for (size_t t = 0; t + 2 < ply.indices.size(); t += 3) {
    const Vec3f p0 = ply.p[ply.indices[t]], p1 = ply.p[ply.indices[t + 1]], p2 = ply.p[ply.indices[t + 2]];
    a += 0.5 * double(length(cross(p1 - p0, p2 - p0)));
  }
  return a;
}

double lum(const Param& rgb) { return 0.2126 * rgb.number(0) + 0.7152 * rgb.number(1) + 0.0722 * rgb.number(2); }

struct Exported {
  std::vector<Statement> statements;
  fs::path dir;
  PbrtExportSummary summary;
  std::vector<const Statement*> all(const std::string& directive) const {
    std::vector<const Statement*> v;
    for (const Statement& s : statements)
      if (s.directive == directive) v.push_back(&s);
    return v;
  }
  const Statement& one(const std::string& directive) const {
    auto v = all(directive);
    if (v.size() != 1) throw std::runtime_error(directive + " appears " + std::to_string(v.size()) + " times");
    return *v[0];
  }
};

Exported export_and_parse(const Scene& scene, const PbrtExportSettings& settings, const std::string& tag) {
  Exported e;
  e.dir = temp_dir(tag);
  e.summary = export_pbrt(scene, settings, e.dir / "scene.pbrt");
  e.statements = parse_pbrt(test::slurp(e.dir / "scene.pbrt"));
  return e;
}

// The counts and powers of the .pbrt against the scene's.
void check_shapes_and_lights(const Scene& scene, const Exported& e) {
  LightCounts lc = count_lights(scene);
  size_t meshes = 0;
  for (const Mesh& m : scene.meshes) meshes += m.triangle_count() > 0 && !scene.materials[m.material].is_emissive();
  const auto shapes = e.all("Shape"), area = e.all("AreaLightSource"), sources = e.all("LightSource");
  EXPECT_EQ(shapes.size(), meshes + lc.area);
  EXPECT_EQ(area.size(), lc.area);
  EXPECT_EQ(sources.size(), lc.point + lc.spot);

  // Triangles, from the PLY files; area lights' powers from their PLY's area
  size_t triangles = 0;
  std::vector<double> area_powers, point_powers, spot_powers;
  const Statement* pending_area = nullptr;
  for (const Statement& s : e.statements) {
    if (s.directive == "AttributeBegin") pending_area = nullptr;
    if (s.directive == "AreaLightSource") {
      EXPECT_EQ(s.args.at(0), "diffuse");
      EXPECT_FALSE(s.has("twosided")) << "area lights are one-sided (pbrt's default)";
      pending_area = &s;
    }
    if (s.directive == "Shape") {
      EXPECT_EQ(s.args.at(0), "plymesh");
      const Ply ply = read_ply(e.dir / s.param("filename").values.at(0));
      triangles += ply.indices.size() / 3;
      if (pending_area) {
        EXPECT_FALSE(ply.normals) << "emitters carry no normals (pbrt would turn their emitting side towards them)";
        area_powers.push_back(kPiD * ply_area(ply) * lum(pending_area->param("L")));
      }
    }
    if (s.directive == "LightSource" && s.args.at(0) == "point") point_powers.push_back(4 * kPiD * lum(s.param("I")));
    if (s.directive == "LightSource" && s.args.at(0) == "spot") {
      // pbrt-v4's SpotLight::Phi: I 2 pi ((1 - cos_start) + (cos_start - cos_end) / 2)
      const double end = s.param("coneangle").number() * kPiD / 180;
      const double start = end - s.param("conedelta").number() * kPiD / 180;
      spot_powers.push_back(lum(s.param("I")) * 2 * kPiD * ((1 - std::cos(start)) + (std::cos(start) - std::cos(end)) / 2));
    }
  }
  EXPECT_EQ(triangles, scene.triangle_count());
  EXPECT_EQ(e.summary.triangles, scene.triangle_count());

  std::vector<double> want_area, want_point, want_spot;
  for (const Light& l : scene.lights) {
    const double p = double(light_power(scene, l));
    if (std::holds_alternative<AreaLight>(l)) want_area.push_back(p);
    else if (std::holds_alternative<PointLight>(l)) want_point.push_back(p);
    else want_spot.push_back(p);
  }
  // Written in the scene's light order
  for (auto [got, want, kind] : {std::tuple{&area_powers, &want_area, "area"}, std::tuple{&point_powers, &want_point, "point"},
                                 std::tuple{&spot_powers, &want_spot, "spot"}}) {
    ASSERT_EQ(got->size(), want->size()) << kind;
    for (size_t i = 0; i < got->size(); ++i) EXPECT_NEAR((*got)[i], (*want)[i], 1e-4 * (*want)[i] + 1e-9) << kind << " light " << i;
  }
}

void check_camera(const Exported& e, const CameraDesc& c, int width, int height) {
  // Scale -1 1 1 comes right before LookAt: pbrt's left-handed camera space would mirror the image
  size_t look_at = 0;
  for (size_t i = 0; i < e.statements.size(); ++i)
    if (e.statements[i].directive == "LookAt") look_at = i;
  ASSERT_GT(look_at, 0u);
  const Statement& scale = e.statements[look_at - 1];
  ASSERT_EQ(scale.directive, "Scale");
  EXPECT_EQ(scale.args, (std::vector<std::string>{"-1", "1", "1"}));
  const Statement& la = e.statements[look_at];
  ASSERT_EQ(la.args.size(), 9u);
  auto vec = [&](size_t i) { return Vec3f(std::stof(la.args[i]), std::stof(la.args[i + 1]), std::stof(la.args[i + 2])); };
  const Vec3f eye = vec(0), at = vec(3), up = vec(6);
  EXPECT_NEAR(length(eye - c.eye), 0, 1e-5);
  EXPECT_NEAR(length(normalize(at - eye) - normalize(c.target - c.eye)), 0, 1e-5);
  EXPECT_NEAR(length(cross(normalize(up), normalize(c.up))), 0, 1e-5);
  const Statement& cam = e.one("Camera");
  EXPECT_EQ(cam.args.at(0), "perspective");
  const double tan_half_v = std::tan(double(c.vfov_degrees) * kPiD / 360);
  const double fov = width >= height ? double(c.vfov_degrees) : 2 * std::atan(tan_half_v * width / height) * 180 / kPiD;
  EXPECT_NEAR(cam.param("fov").number(), fov, 1e-4);
  const Statement& film = e.one("Film");
  EXPECT_EQ(film.param("xresolution").values.at(0), std::to_string(width));
  EXPECT_EQ(film.param("yresolution").values.at(0), std::to_string(height));
}

TEST(PbrtExport, BuiltinSceneCountsPowersCameraAndSettings) {
  const Scene scene = load_scene("builtin:default");
  ASSERT_GT(count_lights(scene).point, 0u);
  ASSERT_GT(count_lights(scene).spot, 0u);
  ASSERT_GT(count_lights(scene).area, 0u);
  PbrtExportSettings s;
  s.camera = scene.cameras.at(scene.find_camera("corridor"));
  s.width = 320, s.height = 200, s.spp = 64, s.max_depth = 3;
  const Exported e = export_and_parse(scene, s, "pbrt-builtin");
  check_shapes_and_lights(scene, e);
  check_camera(e, s.camera, 320, 200);
  const Statement& integrator = e.one("Integrator");
  EXPECT_EQ(integrator.args.at(0), "path");
  EXPECT_EQ(integrator.param("maxdepth").number(), 3);
  EXPECT_EQ(integrator.param("regularize").values.at(0), "false");
  EXPECT_EQ(integrator.param("lightsampler").values.at(0), "bvh");
  EXPECT_EQ(e.one("Sampler").param("pixelsamples").number(), 64);
  const Statement& filter = e.one("PixelFilter");
  EXPECT_EQ(filter.args.at(0), "box");
  EXPECT_EQ(filter.param("xradius").number(), 0.5);
  EXPECT_EQ(e.summary.files.back(), e.dir / "scene.pbrt") << "the .pbrt is written last";
}

// A portrait image: pbrt's fov spans the shorter side, the horizontal one here.
TEST(PbrtExport, PortraitFovIsTheHorizontalAngle) {
  const Scene scene = load_scene("builtin:default");
  PbrtExportSettings s;
  s.camera = scene.cameras.at(0);
  s.width = 200, s.height = 400;
  const Exported e = export_and_parse(scene, s, "pbrt-portrait");
  check_camera(e, s.camera, 200, 400);
  EXPECT_LT(e.summary.fov_degrees, s.camera.vfov_degrees);
}

// Materials: diffuse, glossy and mirror (conductors with the reflectance and GGX alpha), emitters'
// own material; a base-colour texture as an imagemap of a PFM with the factor multiplied in.
TEST(PbrtExport, MaterialsAndTextures) {
  const fs::path dir = temp_dir("pbrt-materials");
  Image tex(2, 1);
  tex.pixels = {{1, 0, 0}, {0, 0, 1}};
  write_image(dir / "tex.png", tex);
  std::ofstream(dir / "m.mtl") << "newmtl matte\nKd 0.6 0.6 0.6\nnewmtl tex\nKd 0.5 0.5 0.5\nmap_Kd tex.png\n"
                                  "newmtl glossy\nKs 0.8 0.7 0.6\nNs 100\nillum 2\nnewmtl mirror\nKs 0.9 0.9 0.9\nillum 3\n"
                                  "newmtl lamp\nKd 0.3 0.3 0.3\nKe 4 4 4\n";
  std::ofstream(dir / "m.obj") << "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                  "o a\nusemtl matte\nf 1 2 3\no b\nusemtl tex\nf 1/1 2/2 3/3 4/4\no c\nusemtl glossy\nf 1 3 4\n"
                                  "o d\nusemtl mirror\nf 1 2 4\no e\nv 0 2 0\nv 1 2 0\nv 0 2 1\nusemtl lamp\nf 5 7 6\n";
  const Scene scene = load_scene((dir / "m.obj").string());
  PbrtExportSettings s;
  s.camera = scene.cameras.at(0);
  const Exported e = export_and_parse(scene, s, "pbrt-materials-out");
  check_shapes_and_lights(scene, e);
  std::map<std::string, const Statement*> by_name;
  for (const Statement* m : e.all("MakeNamedMaterial")) by_name[m->args.at(0)] = m;
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    const Material& m = scene.materials[i];
    SCOPED_TRACE(m.name);
    const Statement& st = *by_name.at("m" + std::to_string(i));
    const std::string type = st.param("type").values.at(0);
    if (m.type == MaterialType::Diffuse) {
      EXPECT_EQ(type, "diffuse");
    } else {
      EXPECT_EQ(type, "conductor");
      EXPECT_EQ(st.param("remaproughness").values.at(0), "false");
      const double alpha = m.type == MaterialType::Mirror ? 0.0 : double(std::max(sqr(m.roughness), 1e-4f));
      EXPECT_NEAR(st.param("roughness").number(), alpha, 1e-6);
    }
    if (m.base_color_texture >= 0) {
      const Statement* t = nullptr;
      for (const Statement* x : e.all("Texture"))
        if (x->args.at(0) == st.param("reflectance").values.at(0)) t = x;
      ASSERT_NE(t, nullptr);
      EXPECT_EQ(t->args.at(2), "imagemap");
      const Image img = read_image(e.dir / t->param("filename").values.at(0));
      const Texture& src = scene.textures[size_t(m.base_color_texture)];
      ASSERT_EQ(img.pixels.size(), src.texels.size());
      for (size_t k = 0; k < img.pixels.size(); ++k)
        EXPECT_NEAR(length(img.pixels[k] - src.texels[k] * m.base_color), 0, 1e-6) << "texel " << k;
    } else {
      const Param& r = st.param("reflectance");
      EXPECT_EQ(r.type, "rgb");
      EXPECT_NEAR(r.number(0), m.base_color.x, 1e-6);
      EXPECT_NEAR(r.number(2), m.base_color.z, 1e-6);
    }
  }
  EXPECT_EQ(e.summary.textures, 1u);
}

// The Blender file and a pose of its camera path, as `candela export pbrt --camera-path` writes it.
TEST(PbrtExport, BlenderSceneAndAPathPose) {
  const Scene scene = load_scene((fs::path(CANDELA_TEST_DATA) / "blender" / "animated_room.gltf").string());
  PbrtExportSettings s;
  s.camera = scene.find_camera_path("walkthrough").at(1.5f);
  const Exported e = export_and_parse(scene, s, "pbrt-blender");
  check_shapes_and_lights(scene, e);
  check_camera(e, s.camera, s.width, s.height);
}

TEST(PbrtExport, SettingsPbrtCannotTakeAreRefused) {
  const Scene scene = load_scene("builtin:furnace");
  const fs::path dir = temp_dir("pbrt-bad");
  PbrtExportSettings s;
  s.camera = scene.cameras.at(0);
  s.integrator = "igi";
  test::expect_user_error([&] { export_pbrt(scene, s, dir / "x.pbrt"); }, {"x.pbrt", "integrator 'igi'"});
  s.integrator = "path";
  s.light_sampler = "cache";
  test::expect_user_error([&] { export_pbrt(scene, s, dir / "x.pbrt"); }, {"x.pbrt", "light sampler 'cache'"});
  EXPECT_FALSE(fs::exists(dir / "x.pbrt"));
}

}  // namespace
}  // namespace candela
