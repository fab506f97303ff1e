// Wavefront OBJ + MTL through tinyobjloader (the Debian library; its implementation is compiled there).
//
// Mapping (docs/SCENE_FORMAT.md, "OBJ"):
//  - one Mesh per (shape, material) pair, faces triangulated as fans by tinyobjloader;
//  - Kd and map_Kd -> base colour and its texture, Ke -> emitted radiance;
//  - Ks > 0 with illum 3 or 5 -> Mirror, Ks > 0 otherwise -> Glossy (base colour Ks, roughness from the
//    Phong exponent Ns), Ks == 0 -> Diffuse;
//  - per-vertex normals and texture coordinates when every face vertex of the mesh has them;
//  - each connected emissive surface is one light (finalize_scene(scene, false)).
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wcast-align"
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <stb_image.h>
#include <tiny_obj_loader.h>
#pragma GCC diagnostic pop

#include "core/error.h"
#include "core/parse.h"
#include "scene/import.h"
#include "scene/loaders.h"

namespace candela {

namespace {

namespace fs = std::filesystem;

// tinyobjloader reads face indices into an int without checking for overflow ("f 1 2
// 99999999999999999999" becomes some vertex that exists). Every index of a face (v, v/vt, v//vn,
// v/vt/vn) that is written as an integer must be one an int holds (parse_integer); anything else is
// left to tinyobjloader's own errors.
void check_face_indices(std::string_view rest, const std::string& file, size_t line_no) {
  if (size_t hash = rest.find('#'); hash != std::string_view::npos) rest = rest.substr(0, hash);
  for (size_t i = 0; i < rest.size();) {
    const size_t j = rest.find_first_of(" \t\r/", i);
    const std::string_view tok = rest.substr(i, (j == std::string_view::npos ? rest.size() : j) - i);
    i = j == std::string_view::npos ? rest.size() : j + 1;
    const bool integer_text = tok.find_first_of("0123456789") != std::string_view::npos &&
                              tok.find_first_not_of("-0123456789") == std::string_view::npos;
    if (integer_text && !parse_integer<int>(tok))
      throw_user_error("{}:{}: face index '{}' is out of range (an index must lie within -2147483648 .. 2147483647)", file,
                       line_no, tok);
  }
}

// tinyobjloader reads "v nan 0 0" or "v 1 x 2" as zeros without a word, and fills missing coordinates
// with zeros. Check every number of the vertex statements first, so such files fail with a line number.
void check_vertex_statements(const std::string& text, const std::string& file) {
  size_t line_no = 0;
  for (size_t pos = 0; pos < text.size();) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_no;

    size_t first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos) continue;
    line.remove_prefix(first);
    size_t need;
    std::string_view keyword;
    auto starts = [&](std::string_view kw) {
      return line.size() > kw.size() && line.substr(0, kw.size()) == kw &&
             (line[kw.size()] == ' ' || line[kw.size()] == '\t');
    };
    if (starts("v")) keyword = "v", need = 3;
    else if (starts("vn")) keyword = "vn", need = 3;
    else if (starts("vt")) keyword = "vt", need = 1;
    else if (starts("f")) {
      check_face_indices(line.substr(1), file, line_no);
      continue;
    } else continue;

    // Numbers up to the end of the line or a comment.
    std::string_view rest = line.substr(keyword.size());
    if (size_t hash = rest.find('#'); hash != std::string_view::npos) rest = rest.substr(0, hash);
    size_t count = 0;
    for (size_t i = 0; i < rest.size();) {
      if (rest[i] == ' ' || rest[i] == '\t' || rest[i] == '\r') {
        ++i;
        continue;
      }
      size_t j = rest.find_first_of(" \t\r", i);
      if (j == std::string_view::npos) j = rest.size();
      std::string_view tok = rest.substr(i, j - i);
      i = j;
      std::string_view digits = tok;
      if (digits.size() > 1 && digits[0] == '+') digits.remove_prefix(1);  // from_chars rejects '+'
      double value = 0;
      auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
      if (ptr != digits.data() + digits.size() || (ec != std::errc() && ec != std::errc::result_out_of_range))
        throw_user_error("{}:{}: '{}' in a '{}' statement is not a number", file, line_no, tok, keyword);
      if (ec == std::errc::result_out_of_range && std::abs(value) < 1) value = 0;  // underflow: fine
      else if (ec == std::errc::result_out_of_range || !std::isfinite(value))
        throw_user_error("{}:{}: '{}' in a '{}' statement is not a finite number", file, line_no, tok, keyword);
      ++count;
    }
    if (count < need)
      throw_user_error("{}:{}: '{}' statement with {} numbers (needs at least {})", file, line_no, keyword, count, need);
  }
}

// Finds MTL files beside the OBJ (tinyobjloader's own reader splits its search path at ':', which breaks
// on such paths) and remembers what it found and what it missed.
class MtlReader : public tinyobj::MaterialReader {
 public:
  explicit MtlReader(fs::path dir) : dir_(std::move(dir)) {}
  bool operator()(const std::string& mat_id, std::vector<tinyobj::material_t>* materials,
                  std::map<std::string, int>* mat_map, std::string* warn_text, std::string* err) override {
    std::string name = mat_id;
    for (char& c : name)
      if (c == '\\') c = '/';
    fs::path p = fs::path(name).is_absolute() ? fs::path(name) : dir_ / name;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) {
      missing.push_back(p);
      return false;
    }
    std::ifstream in(p);
    if (!in) {
      missing.push_back(p);
      return false;
    }
    tinyobj::LoadMtl(mat_map, materials, &in, warn_text, err);
    loaded.push_back(p);
    return true;
  }
  std::vector<fs::path> missing, loaded;

 private:
  fs::path dir_;
};

// Reads an image file as linear RGB; 8-bit files are sRGB-encoded, Radiance .hdr files linear already.
Texture load_texture_file(const fs::path& path, const std::string& referrer) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw_user_error("{}: texture '{}': no such file", referrer, path.string());
  Texture tex;
  tex.name = path.filename().string();
  int w = 0, h = 0, n = 0;
  const std::string p = path.string();
  if (stbi_is_hdr(p.c_str())) {
    float* data = stbi_loadf(p.c_str(), &w, &h, &n, 3);
    if (!data) throw_user_error("{}: texture '{}': {}", referrer, p, stbi_failure_reason());
    tex.texels.resize(size_t(w) * size_t(h));
    for (size_t i = 0; i < tex.texels.size(); ++i) tex.texels[i] = {data[3 * i], data[3 * i + 1], data[3 * i + 2]};
    stbi_image_free(data);
  } else {
    unsigned char* data = stbi_load(p.c_str(), &w, &h, &n, 3);
    if (!data) throw_user_error("{}: texture '{}': {}", referrer, p, stbi_failure_reason());
    tex.texels.resize(size_t(w) * size_t(h));
    for (size_t i = 0; i < tex.texels.size(); ++i)
      tex.texels[i] = {importers::srgb8_to_linear(data[3 * i]), importers::srgb8_to_linear(data[3 * i + 1]),
                       importers::srgb8_to_linear(data[3 * i + 2])};
    stbi_image_free(data);
  }
  tex.width = w;
  tex.height = h;
  return tex;
}

struct VertexKey {
  int v, n, t;
  bool operator==(const VertexKey&) const = default;
};
struct VertexKeyHash {
  size_t operator()(const VertexKey& k) const {
    return (size_t(uint32_t(k.v)) * 73856093u) ^ (size_t(uint32_t(k.n)) * 19349663u) ^
           (size_t(uint32_t(k.t)) * 83492791u);
  }
};

// Accumulates one (shape, material) mesh.
struct MeshBuilder {
  int material_id = -1;
  Mesh mesh;
  std::unordered_map<VertexKey, uint32_t, VertexKeyHash> vertex_of;
  bool all_normals = true, all_uvs = true;
};

// Prints tinyobjloader's warnings: the first few lines, then how many more there were.
void print_warnings(const std::string& file, const std::string& text) {
  std::istringstream in(text);
  std::string line;
  int shown = 0, more = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line == "\r") continue;
    if (shown < 3) {
      importers::warn(fmt::format("{}: {}", file, importers::one_line(line)));
      ++shown;
    } else {
      ++more;
    }
  }
  if (more > 0) importers::warn(fmt::format("{}: {} more warnings from the OBJ reader", file, more));
}

// A parsed OBJ file: tinyobjloader's output, its remarks, and where its materials' textures lie.
struct ObjFile {
  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warn_text, err;
  fs::path texture_dir;  // the first MTL file's folder, else the OBJ's
  std::string mtl_file;  // the first MTL file, else the OBJ (for messages)
};

// Parses `text`, the contents of `path`, with the MTL files it names; throws UserError naming the file
// when it cannot be parsed or a material library is missing.
ObjFile parse_obj(const fs::path& path, const std::string& text) {
  const std::string file = path.string();
  ObjFile obj;
  std::istringstream in(text);
  MtlReader mtl_reader(path.parent_path());
  bool ok = tinyobj::LoadObj(&obj.attrib, &obj.shapes, &obj.materials, &obj.warn_text, &obj.err, &in, &mtl_reader,
                             /*triangulate=*/true, /*default_vcols_fallback=*/false);
  if (!ok) throw_user_error("{}: {}", file, obj.err.empty() ? "cannot be parsed" : importers::one_line(obj.err));
  if (obj.warn_text.find("Failed to load material file") != std::string::npos) {
    std::string names;
    for (const fs::path& m : mtl_reader.missing) names += (names.empty() ? "" : ", ") + m.string();
    throw_user_error("{}: material library not found: {}", file, names.empty() ? "(unnamed)" : names);
  }
  obj.texture_dir = mtl_reader.loaded.empty() ? path.parent_path() : mtl_reader.loaded.front().parent_path();
  obj.mtl_file = mtl_reader.loaded.empty() ? file : mtl_reader.loaded.front().string();
  return obj;
}

// An OBJ file's materials as Scene materials, created when first used; textures, loaded once per file.
class ObjMaterials {
 public:
  ObjMaterials(Scene& scene, const ObjFile& obj) : scene_(scene), obj_(obj) {}

  // The Scene material of tinyobjloader's material `id` (the default material when out of range).
  uint32_t operator()(int id) {
    const std::vector<tinyobj::material_t>& materials = obj_.materials;
    if (id < 0 || size_t(id) >= materials.size()) id = -1;
    if (auto it = material_index_.find(id); it != material_index_.end()) return it->second;
    Material m;
    if (id < 0) {
      m.name = "default";
    } else {
      const tinyobj::material_t& mt = materials[size_t(id)];
      m.name = mt.name;
      const Vec3f kd(float(mt.diffuse[0]), float(mt.diffuse[1]), float(mt.diffuse[2]));
      const Vec3f ks(float(mt.specular[0]), float(mt.specular[1]), float(mt.specular[2]));
      m.emission = Vec3f(float(mt.emission[0]), float(mt.emission[1]), float(mt.emission[2]));
      if (max_component(ks) > 0) {
        m.type = (mt.illum == 3 || mt.illum == 5) ? MaterialType::Mirror : MaterialType::Glossy;
        m.base_color = ks;
        // Phong exponent to Beckmann alpha, alpha = sqrt(2 / (Ns + 2)) (Walter et al. 2007, sec. 5.2),
        // and perceptual roughness = sqrt(alpha).
        double ns = std::max(0.0, double(mt.shininess));
        m.roughness = float(std::pow(2.0 / (ns + 2.0), 0.25));
      } else {
        m.type = MaterialType::Diffuse;
        m.base_color = kd;
      }
      if (!mt.diffuse_texname.empty()) add_diffuse_texture(m, mt.diffuse_texname);
    }
    scene_.materials.push_back(std::move(m));
    uint32_t index = uint32_t(scene_.materials.size() - 1);
    material_index_.emplace(id, index);
    return index;
  }

 private:
  // map_Kd: the texture `texname` (loaded once) as m's base colour texture; ignored, with one warning per
  // file, on a specular material.
  void add_diffuse_texture(Material& m, const std::string& texname) {
    if (m.type != MaterialType::Diffuse) {
      // base_color is Ks here: a diffuse texture would tint the specular reflectance.
      if (!warned_specular_texture_)
        importers::warn(fmt::format("{}: material '{}': map_Kd ignored on a specular (Ks > 0) material", obj_.mtl_file, m.name));
      warned_specular_texture_ = true;
      return;
    }
    std::string name = texname;
    for (char& c : name)
      if (c == '\\') c = '/';
    fs::path tp = fs::path(name).is_absolute() ? fs::path(name) : obj_.texture_dir / name;
    auto [it, inserted] = texture_index_.try_emplace(tp.lexically_normal().string(), -1);
    if (inserted) {
      scene_.textures.push_back(load_texture_file(tp, fmt::format("{}: material '{}'", obj_.mtl_file, m.name)));
      it->second = int32_t(scene_.textures.size() - 1);
    }
    m.base_color_texture = it->second;
  }

  Scene& scene_;
  const ObjFile& obj_;
  std::unordered_map<int, uint32_t> material_index_;
  std::map<std::string, int32_t> texture_index_;
  bool warned_specular_texture_ = false;
};

// One shape's triangles gathered into one MeshBuilder per material, in order of first use, with shared
// vertices per (position, normal, uv) index triple; throws UserError naming `file` for an index out of range.
std::vector<MeshBuilder> shape_meshes(const tinyobj::shape_t& shape, const tinyobj::attrib_t& attrib, const std::string& file) {
  const size_t num_positions = attrib.vertices.size() / 3;
  const size_t num_normals = attrib.normals.size() / 3;
  const size_t num_uvs = attrib.texcoords.size() / 2;
  std::vector<MeshBuilder> builders;
  std::unordered_map<int, size_t> builder_of;
  size_t offset = 0;
  const auto& idx = shape.mesh.indices;
  for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
    const size_t fv = shape.mesh.num_face_vertices[f];
    const size_t first = offset;
    offset += fv;
    if (fv != 3 || first + 3 > idx.size()) continue;  // triangulation leaves only triangles; skip leftovers
    const int mat = f < shape.mesh.material_ids.size() ? shape.mesh.material_ids[f] : -1;
    auto [bit, inserted] = builder_of.try_emplace(mat, builders.size());
    if (inserted) {
      builders.emplace_back();
      builders.back().material_id = mat;
    }
    MeshBuilder& b = builders[bit->second];
    for (size_t k = 0; k < 3; ++k) {
      const tinyobj::index_t& ix = idx[first + k];
      if (ix.vertex_index < 0 || size_t(ix.vertex_index) >= num_positions)
        throw_user_error("{}: shape '{}': a face refers to vertex {} of {}", file, shape.name,
                         ix.vertex_index + 1, num_positions);
      if (ix.normal_index >= 0 && size_t(ix.normal_index) >= num_normals)
        throw_user_error("{}: shape '{}': a face refers to normal {} of {}", file, shape.name,
                         ix.normal_index + 1, num_normals);
      if (ix.texcoord_index >= 0 && size_t(ix.texcoord_index) >= num_uvs)
        throw_user_error("{}: shape '{}': a face refers to texture coordinate {} of {}", file, shape.name,
                         ix.texcoord_index + 1, num_uvs);
      const VertexKey key{ix.vertex_index, ix.normal_index, ix.texcoord_index};
      auto [vit, fresh] = b.vertex_of.try_emplace(key, uint32_t(b.mesh.positions.size()));
      if (fresh) {
        const size_t v = size_t(ix.vertex_index);
        b.mesh.positions.emplace_back(float(attrib.vertices[3 * v]), float(attrib.vertices[3 * v + 1]),
                                      float(attrib.vertices[3 * v + 2]));
        if (ix.normal_index >= 0) {
          const size_t n = size_t(ix.normal_index);
          b.mesh.normals.emplace_back(float(attrib.normals[3 * n]), float(attrib.normals[3 * n + 1]),
                                      float(attrib.normals[3 * n + 2]));
        } else {
          b.all_normals = false;
          b.mesh.normals.emplace_back();
        }
        if (ix.texcoord_index >= 0) {
          const size_t t = size_t(ix.texcoord_index);
          b.mesh.uvs.emplace_back(float(attrib.texcoords[2 * t]), float(attrib.texcoords[2 * t + 1]));
        } else {
          b.all_uvs = false;
          b.mesh.uvs.emplace_back();
        }
      }
      b.mesh.indices.push_back(vit->second);
    }
  }
  return builders;
}

}  // namespace

namespace importers {

void append_obj(Scene& scene, const fs::path& path, const Transform& to_world) {
  const std::string file = path.string();
  const std::string text = read_text_file(path);
  check_vertex_statements(text, file);

  // Parse
  const ObjFile obj = parse_obj(path, text);

  // Materials, created when first used; textures, loaded once per file.
  ObjMaterials scene_material(scene, obj);

  // Meshes: one per (shape, material)
  for (const tinyobj::shape_t& shape : obj.shapes) {
    std::vector<MeshBuilder> builders = shape_meshes(shape, obj.attrib, file);
    for (MeshBuilder& b : builders) {
      if (!b.all_normals) b.mesh.normals.clear();
      if (!b.all_uvs) b.mesh.uvs.clear();
      b.mesh.material = scene_material(b.material_id);
      b.mesh.name = shape.name.empty() ? path.stem().string() : shape.name;
      if (builders.size() > 1) b.mesh.name += "/" + scene.materials[b.mesh.material].name;
      transform_mesh(b.mesh, to_world, file);
      scene.meshes.push_back(std::move(b.mesh));
    }
  }

  // The reader's remarks, once the file has proved usable (out-of-range indices threw above).
  if (!obj.err.empty()) print_warnings(file, obj.err);
  if (!obj.warn_text.empty()) print_warnings(file, obj.warn_text);
}

}  // namespace importers

Scene load_obj(const fs::path& path) {
  Scene scene;
  scene.source = path.string();
  importers::append_obj(scene, path, Transform{});
  finalize_scene(scene, /*one_light_per_mesh=*/false);
  return scene;
}

}  // namespace candela
