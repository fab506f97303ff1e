// The glTF importer's private header (load_gltf.cpp's comment gives the mapping): GltfImporter, shared by
// load_gltf.cpp (the file, materials, textures, the node hierarchy, meshes, cameras, lights) and
// load_gltf_animation.cpp (camera animations -> camera paths). Include only from those two files.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/math.h"
#include "scene/scene.h"
#include "scene/tiny_gltf_include.h"

namespace candela::importers {

constexpr int kComponentByte = 5120, kComponentUnsignedByte = 5121, kComponentShort = 5122,
              kComponentUnsignedShort = 5123, kComponentUnsignedInt = 5125, kComponentFloat = 5126;

// A validated window onto an accessor's elements. `data` is null for an accessor without a bufferView,
// whose elements are all zero (glTF 2.0, 3.6.2.1).
struct AccessorView {
  const unsigned char* data = nullptr;
  size_t stride = 0, count = 0;
  int component_type = kComponentFloat;
  int components = 1;
  bool normalized = false;

  // Element i as floats (normalised integers mapped to [0, 1] or [-1, 1]).
  void read(size_t i, float* out) const {
    for (int c = 0; c < components; ++c) out[c] = 0.0f;
    if (!data) return;
    const unsigned char* p = data + i * stride;
    for (int c = 0; c < components; ++c) {
      float v = 0;
      switch (component_type) {
        case kComponentFloat: std::memcpy(&v, p + 4 * c, 4); break;
        case kComponentUnsignedByte: v = normalized ? p[c] / 255.0f : float(p[c]); break;
        case kComponentByte: {
          auto s = static_cast<signed char>(p[c]);
          v = normalized ? std::max(s / 127.0f, -1.0f) : float(s);
          break;
        }
        case kComponentUnsignedShort: {
          uint16_t u;
          std::memcpy(&u, p + 2 * c, 2);
          v = normalized ? u / 65535.0f : float(u);
          break;
        }
        case kComponentShort: {
          int16_t s;
          std::memcpy(&s, p + 2 * c, 2);
          v = normalized ? std::max(s / 32767.0f, -1.0f) : float(s);
          break;
        }
        case kComponentUnsignedInt: {
          uint32_t u;
          std::memcpy(&u, p + 4 * c, 4);
          v = float(u);
          break;
        }
        default: break;
      }
      out[c] = v;
    }
  }
  uint32_t read_index(size_t i) const {
    if (!data) return 0;
    const unsigned char* p = data + i * stride;
    switch (component_type) {
      case kComponentUnsignedByte: return p[0];
      case kComponentUnsignedShort: {
        uint16_t u;
        std::memcpy(&u, p, 2);
        return u;
      }
      default: {
        uint32_t u;
        std::memcpy(&u, p, 4);
        return u;
      }
    }
  }
};

class GltfImporter {
 public:
  GltfImporter(Scene& scene, const std::filesystem::path& path) : scene_(scene), path_(path), file_(path.string()) {}
  // Appends the file to the scene: model, required extensions, the default scene's nodes, camera paths,
  // then one warning per kind of thing skipped.
  void run(const Transform& to_world);

 private:
  Scene& scene_;
  std::filesystem::path path_;
  std::string file_;
  tinygltf::Model model_;
  std::vector<int> material_index_;  // glTF material -> Scene material, -1 until used
  int default_material_ = -1;
  std::vector<int> texture_index_;  // glTF image -> Scene texture, -1 until used
  size_t skipped_primitives_ = 0, skipped_orthographic_ = 0, ignored_range_ = 0;
  std::set<std::string> ignored_features_;
  // Set by the traversal: each reached node's parent (-1: a root), and the perspective camera nodes
  // with the index of their camera in scene_.cameras, in traversal order.
  std::vector<int> parent_of_;
  std::vector<std::pair<int, size_t>> camera_nodes_;

  // ---- Reading the file (load_gltf.cpp) ----
  // Parses the file into model_ (buffers and images only from regular files); UserError on failure.
  void load_model();
  void check_required_extensions() const;
  // Accessor `accessor_index`, checked against its buffer view and buffer; `what` names it in errors.
  AccessorView view(int accessor_index, const std::string& what) const;

  // ---- Materials and textures ----
  // The Scene texture of a glTF texture (sRGB-decoded, read once).
  int texture(int gltf_texture, const std::string& material_name);
  // The Scene material of a glTF material (-1: the glTF default material), made once.
  uint32_t material(int gltf_material);

  // ---- Node hierarchy ----
  Transform local_transform(const tinygltf::Node& node, int index) const;
  // The default scene's nodes, depth first: meshes, cameras and lights in world space; sets parent_of_
  // and camera_nodes_.
  void traverse(const Transform& to_world);

  // ---- Meshes, cameras, lights ----
  void add_mesh_instance(const tinygltf::Node& node, int node_index, const Transform& world);
  void add_camera(const tinygltf::Node& node, int node_index, const Transform& world);
  void add_light(const tinygltf::Node& node, int node_index, const Transform& world);
  void print_summary_warnings() const;

  // ---- Camera animations -> camera paths (load_gltf_animation.cpp) ----
  // "animation N" or "animation 'name'", for messages.
  std::string animation_label(size_t ai) const;
  float frame_rate(size_t ai) const;
  AnimationCurve read_curve(const tinygltf::Animation& anim, int sampler_index, bool rotation, const std::string& what) const;
  // One CameraPath per camera each animation moves, named after the animation.
  void add_camera_paths(const Transform& to_world);
  // A camera-chain node's curves in one animation, and the channel each came from (-1: none).
  struct NodeCurves {
    AnimationCurve curve[3];  // translation, rotation, scale
    int channel[3] = {-1, -1, -1};
  };
  // Animation `ai`'s curves that drive nodes with `on_chain` set, read and checked, by node.
  std::map<int, NodeCurves> driven_curves(size_t ai, const std::vector<char>& on_chain) const;
  // The path along which `driven` moves the camera at `camera_node` (scene_.cameras[camera]), its poses
  // checked; nullopt when no node of the camera's chain is driven.
  std::optional<CameraPath> camera_path(size_t ai, const std::map<int, NodeCurves>& driven, int camera_node, size_t camera,
                                        float fps, const Transform& to_world) const;
  // Moves `paths` into the scene named after animation `ai` ("<animation>/<camera>" when there are
  // several), a taken name made unique with "#2", "#3", ... and a warning.
  void add_named_paths(size_t ai, std::vector<CameraPath>& paths, const std::vector<std::string>& camera_names);
  void check_poses(const CameraPath& p, const std::string& label, const std::string& camera) const;
};

}  // namespace candela::importers
