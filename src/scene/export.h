// Writing a Scene as a glTF 2.0 binary file (.glb), for other renderers (Blender Cycles, pbrt-v4 through
// its importers) and for Candela's own JSON scenes to include.
#pragma once

#include <filesystem>

#include "scene/scene.h"

namespace candela {

// Writes `scene` as one .glb: each Mesh one glTF mesh of one indexed TRIANGLES primitive (POSITION,
// NORMAL when present, 32-bit indices) under its own node; each Material a metallic-roughness material
// (Diffuse: metallic 0; Glossy: metallic 1 and its roughness; Mirror: metallic 1, roughness 0) with
// emissiveFactor x KHR_materials_emissive_strength carrying the radiance; point and spot lights as
// KHR_lights_punctual nodes (intensity = the largest RGB component, colour = the normalised RGB); cameras
// as perspective camera nodes (aspect 4:3, -Z forward). Area lights travel as their emissive meshes.
// The file is written atomically; the same Scene always gives the same bytes. Throws UserError naming
// the file when it cannot be written.
void save_gltf(const Scene& scene, const std::filesystem::path& path);

}  // namespace candela
