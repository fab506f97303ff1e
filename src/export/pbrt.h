// Writing a Scene as a pbrt-v4 scene, for side-by-side renders (docs/EXPORT.md has the mapping and
// what it cannot map exactly). One .pbrt file, and beside it a folder "<stem>/" of binary PLY meshes
// and PFM textures.
//
// The mapping (../shared/scenes/README.md's conventions, which both renderers follow):
//  - camera: `Scale -1 1 1` + `LookAt` (pbrt's camera space is left-handed: without the flip the image
//    is mirrored), perspective `fov` of the shorter image axis (Candela's is vertical: converted when the
//    image is taller than wide); film "rgb" of the size, box pixel filter of radius 0.5 (Candela's
//    samples are uniform in the pixel), sampler "zsobol", integrator "path" (or "bdpt") with `maxdepth`
//    (both count depth the same way) and `regularize` off;
//  - every non-emissive Mesh one "plymesh" (positions, normals and uvs when it has them); every area
//    light (a connected emissive surface, or a glTF primitive) one "plymesh" of its triangles, without
//    normals (pbrt turns the emitting side towards the shading normal; Candela's is the winding's),
//    under `AreaLightSource "diffuse" "rgb L"`, one-sided (pbrt's default);
//  - Diffuse -> "diffuse" reflectance; Glossy -> "conductor" with "reflectance" (pbrt then fits eta = 1
//    and k to it, so the normal-incidence Fresnel equals Candela's Schlick F0) and "roughness" = GGX
//    alpha, `remaproughness` off; Mirror -> the same conductor with roughness 0; a base-colour texture
//    becomes an "imagemap" of a PFM with the material's factor multiplied in; emitters reflect with
//    their material (black for Candela JSON quads);
//  - point lights -> "point" "rgb I", spot lights -> "spot" "rgb I" with `coneangle` = the outer cone
//    and `conedelta` = outer - inner (pbrt-v4's falloff is the same smooth step in cos(angle)).
//    pbrt-v4 divides "rgb I" and "rgb L" by the luminance of its colour space's illuminant, so RGB (1, 1, 1)
//    renders as 1: radiance and intensity per RGB unit, as in Candela.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace candela {

struct PbrtExportSettings {
  CameraDesc camera;  // the view to render
  int width = 640, height = 480;
  int spp = 16;
  int max_depth = 5;                  // pbrt-v4's maxdepth (Candela's --max-depth counts the same)
  std::string integrator = "path";    // pbrt-v4's: "path" or "bdpt"
  std::string light_sampler = "bvh";  // pbrt-v4's path integrator: "bvh", "power" or "uniform"
  std::string image = "scene.exr";    // the film's output file, relative to where pbrt runs
};

// What was written, for the CLI's summary and the tests.
struct PbrtExportSummary {
  size_t shapes = 0, triangles = 0;
  size_t area_lights = 0, point_lights = 0, spot_lights = 0, distant_lights = 0, infinite_lights = 0;
  size_t textures = 0;
  float fov_degrees = 0;  // the `fov` written (of the shorter image axis)
  std::vector<std::filesystem::path> files;  // every file written, the .pbrt last
  // What could not be mapped exactly, one line each (e.g. reflectances clamped to 1).
  std::vector<std::string> notes;
};

// Writes `scene` to `pbrt_file` (and its "<stem>/" folder beside it, created when missing), each file
// atomically, the .pbrt last so that a complete .pbrt has all its meshes. Throws UserError naming the
// file for an unwritable path or settings pbrt cannot take (a size or spp below 1, an integrator or
// light sampler not in the lists above).
PbrtExportSummary export_pbrt(const Scene& scene, const PbrtExportSettings& settings, const std::filesystem::path& pbrt_file);

}  // namespace candela
