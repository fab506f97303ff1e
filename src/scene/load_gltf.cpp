// glTF 2.0 (.gltf and .glb) through tinygltf (the Debian library; its implementation is compiled there).
// It (with load_gltf_animation.cpp, the camera animations, through their private header
// gltf_importer.h) and save_gltf.cpp (the writer) are the only files that include tiny_gltf.h (through
// scene/tiny_gltf_include.h).
//
// Mapping (docs/SCENE_FORMAT.md, "glTF"):
//  - the default scene's node hierarchy (scene 0 when none is marked), transforms composed parent x child;
//  - every TRIANGLES primitive instance is one world-space Mesh, and, when it emits, one area light;
//  - baseColorFactor and baseColorTexture; emissiveFactor x KHR_materials_emissive_strength as radiance;
//    metallicFactor >= 0.5 -> Glossy (roughnessFactor), Mirror when roughnessFactor < 0.02;
//  - perspective camera nodes look along their -Z with +Y up;
//  - animations that move a camera node (its own channels or its parents') become camera paths, each
//    the camera node's animated world transform (scene/animation.h);
//  - KHR_lights_punctual point and spot lights; intensity read as W/sr per RGB unit (no 683 lm/W).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "scene/gltf_importer.h"
#include "scene/import.h"
#include "scene/loaders.h"

namespace candela {

namespace {
namespace fs = std::filesystem;
}  // namespace

namespace importers {

namespace {

int component_size(int component_type) {
  switch (component_type) {
    case kComponentByte:
    case kComponentUnsignedByte: return 1;
    case kComponentShort:
    case kComponentUnsignedShort: return 2;
    case kComponentUnsignedInt:
    case kComponentFloat: return 4;
    default: return 0;
  }
}

// tinygltf's own FileExists opens the file, which blocks on a FIFO; stat does not
bool file_exists(const std::string& path, void*) {
  std::error_code ec;
  return fs::exists(path, ec);
}

bool read_regular_file(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    if (err) *err += "'" + path + "' is not a regular file\n";
    return false;
  }
  return tinygltf::ReadWholeFile(out, err, path, user);
}

double emissive_strength(const tinygltf::Material& m) {
  auto it = m.extensions.find("KHR_materials_emissive_strength");
  if (it == m.extensions.end() || !it->second.IsObject() || !it->second.Has("emissiveStrength")) return 1.0;
  const tinygltf::Value& v = it->second.Get("emissiveStrength");
  return v.IsNumber() ? v.GetNumberAsDouble() : 1.0;
}

}  // namespace

void GltfImporter::run(const Transform& to_world) {
  load_model();
  check_required_extensions();
  traverse(to_world);
  add_camera_paths(to_world);
  print_summary_warnings();
}

// ---- Reading the file ----
void GltfImporter::load_model() {
  importers::require_regular_file(path_);
  tinygltf::TinyGLTF loader;
  // Buffers and images a file names are read only when they are regular files: a FIFO would block
  // forever, a directory reads as garbage ("out of memory")
  tinygltf::FsCallbacks fs_callbacks{&file_exists, &tinygltf::ExpandFilePath, &read_regular_file,
                                     &tinygltf::WriteWholeFile, nullptr};
  loader.SetFsCallbacks(fs_callbacks);
  std::string err, warn_text;
  const bool binary = importers::lower_extension(path_) == ".glb";
  bool ok = binary ? loader.LoadBinaryFromFile(&model_, &err, &warn_text, file_)
                   : loader.LoadASCIIFromFile(&model_, &err, &warn_text, file_);
  if (!ok) {
    std::string message = err.empty() ? "cannot be parsed as glTF" : importers::one_line(err);
    if (!warn_text.empty()) message += " (warnings: " + importers::one_line(warn_text) + ")";
    throw_user_error("{}: {}", file_, message);
  }
  if (!err.empty()) importers::warn(fmt::format("{}: {}", file_, importers::one_line(err)));
  if (!warn_text.empty()) importers::warn(fmt::format("{}: {}", file_, importers::one_line(warn_text)));
  material_index_.assign(model_.materials.size(), -1);
  texture_index_.assign(model_.images.size(), -1);
}

// A file may only be read by a loader that implements every extension it requires (glTF 2.0, 3.12).
void GltfImporter::check_required_extensions() const {
  static const std::set<std::string> supported = {"KHR_lights_punctual", "KHR_materials_emissive_strength",
                                                  "KHR_mesh_quantization"};
  for (const std::string& ext : model_.extensionsRequired)
    if (!supported.count(ext))
      throw_user_error("{}: requires the glTF extension {}, which Candela does not support", file_, ext);
}

AccessorView GltfImporter::view(int accessor_index, const std::string& what) const {
  if (accessor_index < 0 || size_t(accessor_index) >= model_.accessors.size())
    throw_user_error("{}: {}: accessor {} does not exist", file_, what, accessor_index);
  const tinygltf::Accessor& acc = model_.accessors[size_t(accessor_index)];
  if (acc.sparse.isSparse) throw_user_error("{}: {}: sparse accessors are not supported", file_, what);
  AccessorView v;
  v.count = acc.count;
  v.component_type = acc.componentType;
  v.normalized = acc.normalized;
  v.components = tinygltf::GetNumComponentsInType(uint32_t(acc.type));
  const int csize = component_size(acc.componentType);
  if (csize == 0 || v.components <= 0 || v.components > 4)
    throw_user_error("{}: {}: accessor {} has an unsupported type or component type", file_, what, accessor_index);
  const size_t element = size_t(csize) * size_t(v.components);
  if (acc.bufferView < 0) return v;  // all zeros
  if (size_t(acc.bufferView) >= model_.bufferViews.size())
    throw_user_error("{}: {}: buffer view {} does not exist", file_, what, acc.bufferView);
  const tinygltf::BufferView& bv = model_.bufferViews[size_t(acc.bufferView)];
  if (bv.buffer < 0 || size_t(bv.buffer) >= model_.buffers.size())
    throw_user_error("{}: {}: buffer {} does not exist", file_, what, bv.buffer);
  const tinygltf::Buffer& buf = model_.buffers[size_t(bv.buffer)];
  v.stride = bv.byteStride ? bv.byteStride : element;
  if (v.stride < element) throw_user_error("{}: {}: byteStride {} is smaller than an element", file_, what, v.stride);
  const size_t start = bv.byteOffset + acc.byteOffset;
  const size_t view_end = bv.byteOffset + bv.byteLength;
  const size_t end = v.count ? start + v.stride * (v.count - 1) + element : start;
  if (end > view_end || view_end > buf.data.size())
    throw_user_error("{}: {}: accessor {} reaches past the end of its buffer", file_, what, accessor_index);
  v.data = buf.data.data() + start;
  return v;
}

// ---- Materials and textures ----
int GltfImporter::texture(int gltf_texture, const std::string& material_name) {
  if (gltf_texture < 0 || size_t(gltf_texture) >= model_.textures.size())
    throw_user_error("{}: material '{}': texture {} does not exist", file_, material_name, gltf_texture);
  const int source = model_.textures[size_t(gltf_texture)].source;
  if (source < 0 || size_t(source) >= model_.images.size())
    throw_user_error("{}: material '{}': texture {} has no image", file_, material_name, gltf_texture);
  int& index = texture_index_[size_t(source)];
  if (index >= 0) return index;

  const tinygltf::Image& img = model_.images[size_t(source)];
  const int comps = img.component, bytes = img.bits / 8;
  if (img.width <= 0 || img.height <= 0 || comps < 1 || comps > 4 || (bytes != 1 && bytes != 2) ||
      img.image.size() < size_t(img.width) * size_t(img.height) * size_t(comps) * size_t(bytes))
    throw_user_error("{}: image {} ('{}'): no usable 8- or 16-bit pixel data", file_, source, img.uri);
  Texture tex;
  tex.name = !img.name.empty() ? img.name : (!img.uri.empty() && img.uri.size() < 200 ? img.uri : fmt::format("image{}", source));
  tex.width = img.width;
  tex.height = img.height;
  tex.texels.resize(size_t(img.width) * size_t(img.height));
  // Base colour textures are sRGB-encoded (glTF 2.0, 3.9.2); rows are stored top row first.
  auto channel = [&](size_t texel, int c) -> float {
    const size_t at = (texel * size_t(comps) + size_t(c)) * size_t(bytes);
    if (bytes == 1) return importers::srgb8_to_linear(img.image[at]);
    uint16_t u;
    std::memcpy(&u, &img.image[at], 2);
    double x = u / 65535.0;
    return float(x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4));
  };
  for (size_t i = 0; i < tex.texels.size(); ++i) {
    if (comps >= 3) tex.texels[i] = {channel(i, 0), channel(i, 1), channel(i, 2)};
    else tex.texels[i] = Vec3f(channel(i, 0));
  }
  scene_.textures.push_back(std::move(tex));
  index = int(scene_.textures.size() - 1);
  return index;
}

uint32_t GltfImporter::material(int gltf_material) {
  if (gltf_material < 0) {
    // The glTF default material (glTF 2.0, 3.9.6): white, metallic 1, roughness 1.
    if (default_material_ < 0) {
      Material m;
      m.name = "default";
      m.type = MaterialType::Glossy;
      m.base_color = Vec3f(1.0f);
      m.roughness = 1.0f;
      scene_.materials.push_back(m);
      default_material_ = int(scene_.materials.size() - 1);
    }
    return uint32_t(default_material_);
  }
  if (size_t(gltf_material) >= model_.materials.size())
    throw_user_error("{}: material {} does not exist", file_, gltf_material);
  int& index = material_index_[size_t(gltf_material)];
  if (index >= 0) return uint32_t(index);

  const tinygltf::Material& gm = model_.materials[size_t(gltf_material)];
  const tinygltf::PbrMetallicRoughness& pbr = gm.pbrMetallicRoughness;
  Material m;
  m.name = gm.name.empty() ? fmt::format("material{}", gltf_material) : gm.name;
  const auto& bc = pbr.baseColorFactor;
  m.base_color = bc.size() >= 3 ? Vec3f(float(bc[0]), float(bc[1]), float(bc[2])) : Vec3f(1.0f);
  const double strength = emissive_strength(gm);
  const auto& ef = gm.emissiveFactor;
  if (ef.size() >= 3) m.emission = Vec3f(float(ef[0] * strength), float(ef[1] * strength), float(ef[2] * strength));
  else m.emission = Vec3f(0.0f);
  const float roughness = float(std::clamp(pbr.roughnessFactor, 0.0, 1.0));
  if (pbr.metallicFactor >= 0.5) {
    m.type = roughness < 0.02f ? MaterialType::Mirror : MaterialType::Glossy;
    m.roughness = roughness;
  } else {
    m.type = MaterialType::Diffuse;
  }
  if (pbr.baseColorTexture.index >= 0) {
    if (pbr.baseColorTexture.texCoord != 0) ignored_features_.insert("base colour textures on TEXCOORD_1 or higher");
    else m.base_color_texture = texture(pbr.baseColorTexture.index, m.name);
  }
  if (pbr.metallicRoughnessTexture.index >= 0) ignored_features_.insert("metallic-roughness textures");
  if (gm.emissiveTexture.index >= 0) ignored_features_.insert("emissive textures");
  if (gm.normalTexture.index >= 0) ignored_features_.insert("normal textures");
  scene_.materials.push_back(std::move(m));
  index = int(scene_.materials.size() - 1);
  return uint32_t(index);
}

// ---- Node hierarchy ----
// A node's transform. tinygltf stops reading a number array at its first non-number and leaves what
// it read, so a wrong length here is also how an array holding strings or nulls shows up.
Transform GltfImporter::local_transform(const tinygltf::Node& node, int index) const {
  auto check_length = [&](const std::vector<double>& v, size_t want, const char* what) {
    if (!v.empty() && v.size() != want)
      throw_user_error("{}: node {}: '{}' must be {} numbers (found {} usable)", file_, index, what, want, v.size());
  };
  check_length(node.matrix, 16, "matrix");
  check_length(node.translation, 3, "translation");
  check_length(node.rotation, 4, "rotation");
  check_length(node.scale, 3, "scale");
  Transform t;
  if (node.matrix.size() == 16) {
    // glTF requires a matrix that decomposes into translation, rotation and scale: affine.
    if (node.matrix[3] != 0 || node.matrix[7] != 0 || node.matrix[11] != 0 || node.matrix[15] != 1)
      throw_user_error("{}: node {}: 'matrix' is not affine (its last row must be 0 0 0 1)", file_, index);
    // Column-major 4x4 (glTF 2.0, 3.5.2).
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) t.m[r][c] = float(node.matrix[size_t(4 * c + r)]);
    return t;
  }
  if (node.translation.size() == 3)
    t = Transform::translate(Vec3f(float(node.translation[0]), float(node.translation[1]), float(node.translation[2])));
  if (node.rotation.size() == 4) {
    double x = node.rotation[0], y = node.rotation[1], z = node.rotation[2], w = node.rotation[3];
    double len = std::sqrt(x * x + y * y + z * z + w * w);
    if (len > 0) t = t * Transform::rotate_quaternion(float(x / len), float(y / len), float(z / len), float(w / len));
  }
  if (node.scale.size() == 3)
    t = t * Transform::scale(Vec3f(float(node.scale[0]), float(node.scale[1]), float(node.scale[2])));
  return t;
}

void GltfImporter::traverse(const Transform& to_world) {
  std::vector<int> roots;
  if (!model_.scenes.empty()) {
    int s = model_.defaultScene >= 0 && size_t(model_.defaultScene) < model_.scenes.size() ? model_.defaultScene : 0;
    roots = model_.scenes[size_t(s)].nodes;
  } else {
    // No scene: every node that is nobody's child is a root.
    std::vector<char> is_child(model_.nodes.size(), 0);
    for (const tinygltf::Node& n : model_.nodes)
      for (int c : n.children)
        if (c >= 0 && size_t(c) < model_.nodes.size()) is_child[size_t(c)] = 1;
    for (size_t i = 0; i < model_.nodes.size(); ++i)
      if (!is_child[i]) roots.push_back(int(i));
  }

  // Depth first, without recursion (levels can nest deeply); a node reached twice is an error.
  std::vector<char> visited(model_.nodes.size(), 0);
  parent_of_.assign(model_.nodes.size(), -1);
  struct Entry {
    int index, parent_index;
    Transform parent;
  };
  std::vector<Entry> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, -1, to_world});
  while (!stack.empty()) {
    const auto [index, parent_index, parent] = stack.back();
    stack.pop_back();
    if (index < 0 || size_t(index) >= model_.nodes.size())
      throw_user_error("{}: node {} does not exist", file_, index);
    if (visited[size_t(index)]) throw_user_error("{}: node {} is reached twice (the node hierarchy must be a forest)", file_, index);
    visited[size_t(index)] = 1;
    parent_of_[size_t(index)] = parent_index;
    const tinygltf::Node& node = model_.nodes[size_t(index)];
    const Transform world = parent * local_transform(node, index);
    if (node.mesh >= 0) add_mesh_instance(node, index, world);
    if (node.camera >= 0) add_camera(node, index, world);
    add_light(node, index, world);
    for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.push_back({*c, index, world});
  }
}

// ---- Meshes, cameras, lights ----
void GltfImporter::add_mesh_instance(const tinygltf::Node& node, int node_index, const Transform& world) {
  if (size_t(node.mesh) >= model_.meshes.size())
    throw_user_error("{}: node {}: mesh {} does not exist", file_, node_index, node.mesh);
  const tinygltf::Mesh& gmesh = model_.meshes[size_t(node.mesh)];
  std::string label = !node.name.empty() ? node.name : !gmesh.name.empty() ? gmesh.name : fmt::format("node{}", node_index);
  for (size_t pi = 0; pi < gmesh.primitives.size(); ++pi) {
    const tinygltf::Primitive& prim = gmesh.primitives[pi];
    if (prim.mode != -1 && prim.mode != 4) {
      ++skipped_primitives_;
      continue;
    }
    Mesh mesh;
    mesh.one_light = true;  // each emissive glTF primitive is one light, connected or not
    mesh.name = gmesh.primitives.size() > 1 ? fmt::format("{}/{}", label, pi) : label;
    const std::string what = fmt::format("mesh '{}'", mesh.name);

    // Attributes
    auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end()) throw_user_error("{}: {}: primitive without POSITION", file_, what);
    const AccessorView pos = view(pos_it->second, what + " POSITION");
    if (pos.components != 3) throw_user_error("{}: {}: POSITION is not VEC3", file_, what);
    mesh.positions.resize(pos.count);
    for (size_t i = 0; i < pos.count; ++i) pos.read(i, &mesh.positions[i].x);

    if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
      const AccessorView nrm = view(it->second, what + " NORMAL");
      if (nrm.components != 3 || nrm.count != pos.count)
        throw_user_error("{}: {}: NORMAL must be VEC3 with one per vertex", file_, what);
      mesh.normals.resize(nrm.count);
      for (size_t i = 0; i < nrm.count; ++i) nrm.read(i, &mesh.normals[i].x);
    }
    if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
      const AccessorView uv = view(it->second, what + " TEXCOORD_0");
      if (uv.components != 2 || uv.count != pos.count)
        throw_user_error("{}: {}: TEXCOORD_0 must be VEC2 with one per vertex", file_, what);
      mesh.uvs.resize(uv.count);
      // glTF puts v = 0 at the image's top row; Candela's texture lookup has v = 1 there (OBJ's
      // convention, Texture::texels row 0 = top), so flip v.
      for (size_t i = 0; i < uv.count; ++i) {
        float t[2];
        uv.read(i, t);
        mesh.uvs[i] = Vec2f(t[0], 1.0f - t[1]);
      }
    }

    // Indices
    if (prim.indices >= 0) {
      const AccessorView idx = view(prim.indices, what + " indices");
      if (idx.components != 1 || (idx.component_type != kComponentUnsignedByte &&
                                  idx.component_type != kComponentUnsignedShort &&
                                  idx.component_type != kComponentUnsignedInt))
        throw_user_error("{}: {}: indices must be unsigned byte, short or int scalars", file_, what);
      mesh.indices.resize(idx.count);
      for (size_t i = 0; i < idx.count; ++i) mesh.indices[i] = idx.read_index(i);
    } else {
      mesh.indices.resize(pos.count);
      for (size_t i = 0; i < pos.count; ++i) mesh.indices[i] = uint32_t(i);
    }

    mesh.material = material(prim.material);
    importers::transform_mesh(mesh, world, file_);
    scene_.meshes.push_back(std::move(mesh));
  }
}

void GltfImporter::add_camera(const tinygltf::Node& node, int node_index, const Transform& world) {
  if (size_t(node.camera) >= model_.cameras.size())
    throw_user_error("{}: node '{}': camera {} does not exist", file_, node.name, node.camera);
  const tinygltf::Camera& cam = model_.cameras[size_t(node.camera)];
  if (cam.type != "perspective") {
    ++skipped_orthographic_;
    return;
  }
  CameraDesc c;
  c.name = !node.name.empty() ? node.name : !cam.name.empty() ? cam.name : fmt::format("camera{}", node.camera);
  c.eye = world.point(Vec3f(0, 0, 0));
  // Cameras look along their local -Z with +Y up (glTF 2.0, 3.10.1).
  Vec3f forward = world.vector(Vec3f(0, 0, -1));
  float len = length(forward);
  c.target = c.eye + (len > 0 ? forward / len : forward);
  Vec3f up = world.vector(Vec3f(0, 1, 0));
  float up_len = length(up);
  c.up = up_len > 0 ? up / up_len : up;
  c.vfov_degrees = float(cam.perspective.yfov * 180.0 / 3.14159265358979323846);
  scene_.cameras.push_back(c);
  camera_nodes_.emplace_back(node_index, scene_.cameras.size() - 1);
}

void GltfImporter::add_light(const tinygltf::Node& node, int node_index, const Transform& world) {
  auto ext = node.extensions.find("KHR_lights_punctual");
  if (ext == node.extensions.end()) return;
  if (!ext->second.IsObject() || !ext->second.Has("light") || !ext->second.Get("light").IsNumber())
    throw_user_error("{}: node {}: KHR_lights_punctual without a light index", file_, node_index);
  const int li = int(ext->second.Get("light").GetNumberAsDouble());
  if (li < 0 || size_t(li) >= model_.lights.size())
    throw_user_error("{}: node {}: light {} does not exist", file_, node_index, li);
  const tinygltf::Light& gl = model_.lights[size_t(li)];
  const std::string what = fmt::format("{}: light {}{}", file_, li, gl.name.empty() ? "" : " ('" + gl.name + "')");
  if (!(gl.intensity >= 0) || std::any_of(gl.color.begin(), gl.color.end(), [](double c) { return !(c >= 0); }))
    throw_user_error("{}: negative or non-finite intensity or colour", what);
  Vec3f color(1.0f);
  if (gl.color.size() >= 3) color = Vec3f(float(gl.color[0]), float(gl.color[1]), float(gl.color[2]));
  const Vec3f intensity = color * float(gl.intensity);
  if (gl.range > 0) ++ignored_range_;
  const Vec3f position = world.point(Vec3f(0, 0, 0));
  if (gl.type == "point") {
    scene_.lights.emplace_back(PointLight{position, intensity});
  } else if (gl.type == "spot") {
    SpotLight s;
    s.position = position;
    s.direction = normalize(world.vector(Vec3f(0, 0, -1)));  // spots shine along local -Z
    s.intensity = intensity;
    // KHR_lights_punctual: 0 <= innerConeAngle < outerConeAngle <= pi/2 (equal angles accepted: a hard edge)
    const double outer = gl.spot.outerConeAngle, inner = gl.spot.innerConeAngle;
    if (!(outer > 0 && outer <= 3.14159265358979323846 / 2 + 1e-6))
      throw_user_error("{}: spot outerConeAngle {} is outside (0, pi/2]", what, outer);
    if (!(inner >= 0 && inner <= outer))
      throw_user_error("{}: spot innerConeAngle {} is not between 0 and outerConeAngle {}", what, inner, outer);
    s.cos_inner = float(std::cos(inner));
    s.cos_outer = float(std::cos(outer));
    scene_.lights.emplace_back(s);
  } else if (gl.type == "directional") {
    // A distant light along the node's -Z: intensity as irradiance per RGB unit (W/m^2, as punctual
    // intensities are W/sr with no 683 lm/W), a delta direction as pbrt-v4's distant light
    DistantLight d;
    d.direction = normalize(world.vector(Vec3f(0, 0, 1)));  // towards the light: against the light's -Z
    d.irradiance = intensity;
    if (!is_finite(d.direction)) throw_user_error("{}: directional light with a degenerate transform", what);
    scene_.lights.emplace_back(d);
  } else {
    throw_user_error("{}: light {} has unknown type '{}'", file_, li, gl.type);
  }
}

void GltfImporter::print_summary_warnings() const {
  if (skipped_primitives_)
    importers::warn(fmt::format("{}: skipped {} primitives that are not triangle lists (mode 4)", file_, skipped_primitives_));
  if (skipped_orthographic_)
    importers::warn(fmt::format("{}: skipped {} orthographic cameras (not supported)", file_, skipped_orthographic_));
  if (ignored_range_)
    importers::warn(fmt::format("{}: ignored the range of {} lights (falloff is inverse-square)", file_, ignored_range_));
  if (!ignored_features_.empty()) {
    std::string list;
    for (const std::string& f : ignored_features_) list += (list.empty() ? "" : ", ") + f;
    importers::warn(fmt::format("{}: ignored {}", file_, list));
  }
}

void append_gltf(Scene& scene, const fs::path& path, const Transform& to_world) {
  GltfImporter(scene, path).run(to_world);
}

}  // namespace importers

Scene load_gltf(const fs::path& path) {
  Scene scene;
  scene.source = path.string();
  importers::append_gltf(scene, path, Transform{});
  finalize_scene(scene, /*one_light_per_mesh=*/true);
  return scene;
}

}  // namespace candela
