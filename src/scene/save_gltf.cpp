// save_gltf: a Scene as glTF 2.0 binary through tinygltf's writer (see export.h).
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "scene/export.h"
#include "scene/tiny_gltf_include.h"

namespace candela {

namespace {

// Unit quaternion (x, y, z, w) of the rotation whose matrix has columns x_axis, y_axis, z_axis
// (Shepperd's method).
std::vector<double> quaternion_from_axes(const Vec3f& x_axis, const Vec3f& y_axis, const Vec3f& z_axis) {
  const double m00 = x_axis.x, m01 = y_axis.x, m02 = z_axis.x;
  const double m10 = x_axis.y, m11 = y_axis.y, m12 = z_axis.y;
  const double m20 = x_axis.z, m21 = y_axis.z, m22 = z_axis.z;
  double x, y, z, w;
  const double trace = m00 + m11 + m22;
  if (trace > 0) {
    double s = 0.5 / std::sqrt(trace + 1.0);
    w = 0.25 / s; x = (m21 - m12) * s; y = (m02 - m20) * s; z = (m10 - m01) * s;
  } else if (m00 > m11 && m00 > m22) {
    double s = 2.0 * std::sqrt(1.0 + m00 - m11 - m22);
    w = (m21 - m12) / s; x = 0.25 * s; y = (m01 + m10) / s; z = (m02 + m20) / s;
  } else if (m11 > m22) {
    double s = 2.0 * std::sqrt(1.0 + m11 - m00 - m22);
    w = (m02 - m20) / s; x = (m01 + m10) / s; y = 0.25 * s; z = (m12 + m21) / s;
  } else {
    double s = 2.0 * std::sqrt(1.0 + m22 - m00 - m11);
    w = (m10 - m01) / s; x = (m02 + m20) / s; y = (m12 + m21) / s; z = 0.25 * s;
  }
  const double n = std::sqrt(x * x + y * y + z * z + w * w);
  return {x / n, y / n, z / n, w / n};
}

// Rotation taking -Z to `forward` with +Y as close to `up` as possible.
std::vector<double> look_rotation(const Vec3f& forward, const Vec3f& up) {
  Vec3f z = -normalize(forward);
  Vec3f x = cross(up, z);
  if (length_squared(x) < 1e-12f) x = cross(std::abs(z.y) < 0.9f ? Vec3f(0, 1, 0) : Vec3f(1, 0, 0), z);
  x = normalize(x);
  Vec3f y = cross(z, x);
  return quaternion_from_axes(x, y, z);
}

class GltfWriter {
 public:
  explicit GltfWriter(const Scene& scene) : scene_(scene) {}

  tinygltf::Model build() {
    model_.asset.version = "2.0";
    model_.asset.generator = "Candela";
    model_.buffers.emplace_back();
    size_t bytes = 0;
    for (const Mesh& m : scene_.meshes)
      bytes += m.positions.size() * 12 * (m.normals.empty() ? 1 : 2) + m.indices.size() * 4;
    model_.buffers[0].data.reserve(bytes);
    // Only the materials some mesh uses (the glTF validator reports unused ones), in scene order.
    material_index_.assign(scene_.materials.size(), -1);
    for (const Mesh& m : scene_.meshes) material_index_[m.material] = 0;
    for (size_t i = 0; i < scene_.materials.size(); ++i)
      if (material_index_[i] == 0) {
        material_index_[i] = int(model_.materials.size());
        add_material(scene_.materials[i]);
      }
    tinygltf::Scene gscene;
    for (const Mesh& m : scene_.meshes) gscene.nodes.push_back(add_mesh(m));
    for (const Light& l : scene_.lights)
      // Area lights are their meshes; lights at infinity are not saved (the JSON scene holds the sun and sky)
      if (!std::holds_alternative<AreaLight>(l) && !is_infinite_light(l)) gscene.nodes.push_back(add_light(l));
    for (const CameraDesc& c : scene_.cameras) gscene.nodes.push_back(add_camera(c));
    model_.scenes.push_back(std::move(gscene));
    model_.defaultScene = 0;
    if (emissive_strength_used_) model_.extensionsUsed.push_back("KHR_materials_emissive_strength");
    return std::move(model_);
  }

 private:
  const Scene& scene_;
  tinygltf::Model model_;
  bool emissive_strength_used_ = false;
  std::vector<int> material_index_;  // scene material -> glTF material, -1 when unused

  int add_view(const void* data, size_t size, int target) {
    auto& buf = model_.buffers[0].data;
    while (buf.size() % 4) buf.push_back(0);
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = buf.size();
    v.byteLength = size;
    v.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buf.insert(buf.end(), p, p + size);
    model_.bufferViews.push_back(v);
    return int(model_.bufferViews.size() - 1);
  }

  int add_vec3_accessor(const std::vector<Vec3f>& values, bool with_bounds) {
    tinygltf::Accessor a;
    a.bufferView = add_view(values.data(), values.size() * sizeof(Vec3f), TINYGLTF_TARGET_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.type = TINYGLTF_TYPE_VEC3;
    a.count = values.size();
    if (with_bounds) {
      Bounds3f b;
      for (const Vec3f& p : values) b.extend(p);
      a.minValues = {b.lo.x, b.lo.y, b.lo.z};
      a.maxValues = {b.hi.x, b.hi.y, b.hi.z};
    }
    model_.accessors.push_back(a);
    return int(model_.accessors.size() - 1);
  }

  int add_mesh(const Mesh& m) {
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.material = material_index_[m.material];
    prim.attributes["POSITION"] = add_vec3_accessor(m.positions, true);
    if (!m.normals.empty()) prim.attributes["NORMAL"] = add_vec3_accessor(m.normals, false);
    tinygltf::Accessor idx;
    idx.bufferView = add_view(m.indices.data(), m.indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    idx.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    idx.type = TINYGLTF_TYPE_SCALAR;
    idx.count = m.indices.size();
    model_.accessors.push_back(idx);
    prim.indices = int(model_.accessors.size() - 1);
    tinygltf::Mesh gm;
    gm.name = m.name;
    gm.primitives.push_back(std::move(prim));
    model_.meshes.push_back(std::move(gm));
    tinygltf::Node node;
    node.name = m.name;
    node.mesh = int(model_.meshes.size() - 1);
    model_.nodes.push_back(std::move(node));
    return int(model_.nodes.size() - 1);
  }

  void add_material(const Material& m) {
    tinygltf::Material g;
    g.name = m.name;
    g.doubleSided = true;
    g.pbrMetallicRoughness.baseColorFactor = {m.base_color.x, m.base_color.y, m.base_color.z, 1.0};
    g.pbrMetallicRoughness.metallicFactor = m.type == MaterialType::Diffuse ? 0.0 : 1.0;
    g.pbrMetallicRoughness.roughnessFactor = m.type == MaterialType::Glossy ? double(m.roughness) : m.type == MaterialType::Mirror ? 0.0 : 1.0;
    if (m.is_emissive()) {
      const float peak = max_component(m.emission);
      g.emissiveFactor = {m.emission.x / peak, m.emission.y / peak, m.emission.z / peak};
      if (peak != 1.0f) {
        tinygltf::Value::Object strength;
        strength["emissiveStrength"] = tinygltf::Value(double(peak));
        g.extensions["KHR_materials_emissive_strength"] = tinygltf::Value(strength);
        emissive_strength_used_ = true;
      }
    }
    model_.materials.push_back(std::move(g));
  }

  int add_light(const Light& light) {
    tinygltf::Light g;
    tinygltf::Node node;
    Vec3f intensity, position;
    if (const auto* p = std::get_if<PointLight>(&light)) {
      g.type = "point";
      intensity = p->intensity;
      position = p->position;
    } else {
      const auto& s = std::get<SpotLight>(light);
      g.type = "spot";
      intensity = s.intensity;
      position = s.position;
      g.spot.outerConeAngle = std::acos(double(s.cos_outer));
      g.spot.innerConeAngle = std::acos(double(s.cos_inner));
      node.rotation = look_rotation(s.direction, std::abs(s.direction.y) < 0.9f ? Vec3f(0, 1, 0) : Vec3f(0, 0, -1));
    }
    const float peak = max_component(intensity);
    g.intensity = peak;
    g.color = peak > 0 ? std::vector<double>{intensity.x / peak, intensity.y / peak, intensity.z / peak}
                       : std::vector<double>{1.0, 1.0, 1.0};
    model_.lights.push_back(std::move(g));
    node.name = fmt::format("light{}", model_.lights.size() - 1);
    node.translation = {position.x, position.y, position.z};
    tinygltf::Value::Object ext;
    ext["light"] = tinygltf::Value(int(model_.lights.size() - 1));
    node.extensions["KHR_lights_punctual"] = tinygltf::Value(ext);
    model_.nodes.push_back(std::move(node));
    return int(model_.nodes.size() - 1);
  }

  int add_camera(const CameraDesc& c) {
    tinygltf::Camera g;
    g.type = "perspective";
    g.name = c.name;
    g.perspective.yfov = double(c.vfov_degrees) * 3.14159265358979323846 / 180.0;
    g.perspective.aspectRatio = 4.0 / 3.0;
    g.perspective.znear = 0.01;
    g.perspective.zfar = 10000.0;  // tinygltf would write 0, which the glTF validator rejects
    model_.cameras.push_back(std::move(g));
    tinygltf::Node node;
    node.name = c.name;
    node.camera = int(model_.cameras.size() - 1);
    node.translation = {c.eye.x, c.eye.y, c.eye.z};
    node.rotation = look_rotation(c.target - c.eye, c.up);
    model_.nodes.push_back(std::move(node));
    return int(model_.nodes.size() - 1);
  }
};

}  // namespace

void save_gltf(const Scene& scene, const std::filesystem::path& path) {
  tinygltf::Model model = GltfWriter(scene).build();
  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/false, /*writeBinary=*/true))
    throw_user_error("{}: cannot encode the glTF file", path.string());
  write_file_atomic(path, out.view());
}

}  // namespace candela
