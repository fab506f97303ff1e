// Scene loaders. Each returns a finalized Scene (see finalize_scene) or throws UserError with one line
// naming the file and what is wrong.
#pragma once

#include <filesystem>
#include <string>

#include "scene/scene.h"

namespace candela {

// Dispatches on the extension: .obj, .gltf, .glb, .json (Candela's scene description). A path of the
// form "builtin:NAME" gives a built-in scene (see builtin_scene).
Scene load_scene(const std::string& path);

// OBJ + MTL through tinyobjloader. Kd (and map_Kd) is the base colour, Ke the emitted radiance; illum 3
// or 5 with Ks > 0 is a mirror, Ks > 0 otherwise a glossy material with roughness from Ns. Each connected
// emissive surface is one light.
Scene load_obj(const std::filesystem::path& path);

// glTF 2.0 (.gltf or .glb) through tinygltf: node transforms, cameras, KHR_lights_punctual,
// emissiveFactor x KHR_materials_emissive_strength, base colour and its texture. Each emissive primitive
// is one light.
Scene load_gltf(const std::filesystem::path& path);

// Candela's JSON scene description (docs/SCENE_FORMAT.md).
Scene load_json_scene(const std::filesystem::path& path);

// Built-in scenes, by name ("default": a small building of occluded rooms; "furnace": a closed diffuse
// emissive box). Throws UserError for an unknown name.
Scene builtin_scene(const std::string& name);

}  // namespace candela
