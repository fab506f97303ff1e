// `candela export pbrt SCENE -o DIR/scene.pbrt`: a scene (any Candela reads) and one view as a pbrt-v4
// scene, for side-by-side renders (export/pbrt.h, docs/EXPORT.md; bench/compare_pbrt.sh runs both).
#pragma once

#include <optional>
#include <string>

namespace CLI {
class App;
}

namespace candela {

struct ExportArgs {
  std::string scene;
  std::string output;  // .pbrt
  std::string camera, camera_path;
  std::optional<float> path_time;
  std::optional<int> path_frame;
  std::string resolution;
  std::optional<int> spp, max_depth;
  std::optional<std::string> integrator, light_sampler;
  std::string image;  // the film's file name [the .pbrt's stem + .exr]
};

// Adds `export` with its `pbrt` subcommand to `app`; returns the `pbrt` subcommand.
CLI::App* add_export_command(CLI::App& app, ExportArgs& args);
int run_export(const ExportArgs& args);

}  // namespace candela
