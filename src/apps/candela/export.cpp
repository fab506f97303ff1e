#include "apps/candela/export.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "apps/candela/cli_common.h"
#include "core/error.h"
#include "export/pbrt.h"
#include "scene/loaders.h"

namespace candela {

CLI::App* add_export_command(CLI::App& app, ExportArgs& a) {
  auto* exp = app.add_subcommand("export", "Write a scene for another renderer");
  exp->require_subcommand(1);
  auto* p = exp->add_subcommand("pbrt", "A pbrt-v4 scene (.pbrt + binary PLY meshes) of one view (docs/EXPORT.md)");
  p->add_option("scene", a.scene, "Scene file (.obj, .gltf, .glb, .json) or builtin:NAME")->required();
  p->add_option("-o,--output", a.output, "The .pbrt file; its meshes and textures go into the folder <stem>/ beside it")
      ->required();
  p->add_option("--camera", a.camera, "Camera name [the scene's first camera]");
  p->add_option("--camera-path", a.camera_path, "A pose of this camera path instead of a camera");
  p->add_option("--path-time", a.path_time, "With --camera-path: time in seconds along the path [its start]");
  p->add_option("--path-frame", a.path_frame, "With --camera-path: frame index (time = frame / the path's fps)")
      ->check(CLI::NonNegativeNumber);
  add_resolution_option(*p, a.resolution);
  p->add_option("--spp", a.spp, "Samples per pixel [scene setting, else 16]")->check(CLI::Range(1, 1 << 24));
  p->add_option("--max-depth", a.max_depth, "pbrt-v4's maxdepth, as Candela's --max-depth [scene setting, else 5]")
      ->check(CLI::Range(0, 1000));
  p->add_option("--integrator", a.integrator, "path or bdpt [the scene's, when it is one of them; else path]")
      ->check(CLI::IsMember({"path", "bdpt"}));
  p->add_option("--light-sampler", a.light_sampler, "pbrt-v4's light sampler: bvh, power or uniform [bvh]")
      ->check(CLI::IsMember({"bvh", "power", "uniform"}));
  p->add_option("--image", a.image, "The film's file name in the .pbrt [<stem>.exr]");
  return p;
}

int run_export(const ExportArgs& a) {
  check_output_file("-o", a.output, {".pbrt"});
  Scene scene = load_scene(a.scene);

  // The view, as `render` picks it
  PbrtExportSettings s;
  if (!a.camera_path.empty()) {
    if (!a.camera.empty()) throw_user_error("--camera and --camera-path: give one of them");
    s.camera = camera_path_pose(scene, a.camera_path, a.path_time, a.path_frame);
  } else {
    if (a.path_time || a.path_frame) throw_user_error("--path-time and --path-frame need --camera-path");
    s.camera = a.camera.empty() ? scene.cameras.at(0) : scene.cameras[scene.find_camera(a.camera)];
  }

  // The scene's render section where the command line is silent, as for `render`
  const RenderSettings& rs = scene.settings;
  std::tie(s.width, s.height) = image_size(parse_resolution(a.resolution), scene, {s.width, s.height});
  s.spp = a.spp.value_or(rs.spp.value_or(s.spp));
  s.max_depth = a.max_depth.value_or(rs.max_depth.value_or(s.max_depth));
  if (s.max_depth > 1000) throw_user_error("{}: render.max_depth {} is more than 1000", scene.source, s.max_depth);
  std::vector<std::string> notes;
  if (a.integrator) {
    s.integrator = *a.integrator;
  } else if (rs.integrator && *rs.integrator != "path") {
    if (*rs.integrator == "bdpt") s.integrator = "bdpt";
    else notes.push_back(fmt::format("the scene's integrator '{}' has no pbrt-v4 counterpart: exported as \"path\"", *rs.integrator));
  }
  if (a.light_sampler) s.light_sampler = *a.light_sampler;
  else if (rs.light_sampler && (*rs.light_sampler == "power" || *rs.light_sampler == "uniform")) s.light_sampler = *rs.light_sampler;
  const std::filesystem::path out(a.output);
  s.image = a.image.empty() ? out.stem().string() + ".exr" : a.image;
  // It goes into a pbrt string as it is: a quote or a control character would end or break it
  if (std::any_of(s.image.begin(), s.image.end(), [](char c) { return c == '"' || c == '\\' || static_cast<unsigned char>(c) < 0x20; }))
    throw_user_error("--image: '{}' holds a quote, a backslash or a control character, which a pbrt string cannot", s.image);

  const PbrtExportSummary sum = export_pbrt(scene, s, out);
  const std::string at_infinity =
      sum.distant_lights + sum.infinite_lights > 0
          ? fmt::format(", {} distant, {} environment", sum.distant_lights, sum.infinite_lights)
          : "";
  fmt::print("wrote {} ({} files in {}/): {} shapes, {} triangles; {} lights ({} area, {} point, {} spot{}); {} textures\n",
             out.string(), sum.files.size() - 1, (out.parent_path() / out.stem()).string(), sum.shapes, sum.triangles,
             sum.area_lights + sum.point_lights + sum.spot_lights + sum.distant_lights + sum.infinite_lights,
             sum.area_lights, sum.point_lights, sum.spot_lights, at_infinity, sum.textures);
  fmt::print("  camera '{}': {}x{}, fov {:.4g} degrees (pbrt's, of the shorter side); {} spp, {} with maxdepth {}, "
             "light sampler {}; film {}\n",
             s.camera.name, s.width, s.height, sum.fov_degrees, s.spp, s.integrator, s.max_depth, s.light_sampler, s.image);
  for (const std::string& n : notes) fmt::print("  note: {}\n", n);
  for (const std::string& n : sum.notes) fmt::print("  note: {}\n", n);
  return 0;
}

}  // namespace candela
