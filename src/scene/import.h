// Private helpers shared by the scene importers (load_obj.cpp, load_gltf.cpp, load_json.cpp,
// load_scene.cpp). Not part of the scene module's interface: include only from src/scene/load_*.cpp.
//
// The importers are split in two steps so that Candela's JSON format can combine several files into
// one Scene: append_obj / append_gltf add a file's meshes, materials, textures, lights and cameras to an
// existing Scene (after an extra transform) without finalizing it; load_obj / load_gltf /
// load_json_scene create the Scene, append, and call finalize_scene once.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "core/math.h"
#include "scene/scene.h"

namespace candela::importers {

// Appends the OBJ file's contents (meshes in world space after `to_world`) to `scene`. Material and
// texture indices are offset past the ones already in `scene`. Throws UserError naming the file.
void append_obj(Scene& scene, const std::filesystem::path& path, const Transform& to_world);

// Appends the glTF file's default scene (meshes, lights, cameras), with `to_world` applied on top of
// the node hierarchy. Every primitive instance becomes one Mesh. Throws UserError naming the file.
void append_gltf(Scene& scene, const std::filesystem::path& path, const Transform& to_world);

// Lower-case extension with the dot (".obj"), or "" when there is none.
std::string lower_extension(const std::filesystem::path& path);

// Throws UserError "<path>: no such file" or "<path>: is a directory, not a scene file" unless `path`
// names an existing regular file (or a symlink to one).
void require_regular_file(const std::filesystem::path& path);

// Reads the whole file; throws UserError naming it when it cannot be read.
std::string read_text_file(const std::filesystem::path& path);

// 8-bit sRGB-encoded value to linear (IEC 61966-2-1), through a table.
float srgb8_to_linear(uint8_t v);

// Replaces line breaks by "; " and trims trailing separators, so that library messages (tinygltf,
// tinyobjloader) fit the one-line UserError rule.
std::string one_line(const std::string& text);

// Prints "candela: warning: <what>" as one line on stderr.
void warn(const std::string& what);

// Mesh helpers for loaders that read geometry in object space.
//  - positions go through `xf.point`;
//  - normals through the inverse transpose (Transform::normal, sign-corrected when det < 0) and are
//    normalised (a mesh with a zero-length normal loses its normals, with a warning naming `file`);
//  - when det(xf) < 0 the triangle winding is reversed, so that the front face (counter-clockwise,
//    emitting side) stays on the same side of the surface (glTF 2.0 spec, 3.7.4 "Transformations").
void transform_mesh(Mesh& mesh, const Transform& xf, const std::string& file);

}  // namespace candela::importers
