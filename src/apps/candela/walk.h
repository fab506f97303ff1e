// `candela walk`: a headless walkthrough with the interactive frame loop (render/frame_renderer.h):
// every frame of a camera path (or a still camera), written as images, a per-frame CSV of times and
// counts, optionally an MP4 through Debian's ffmpeg, and a summary of the frame rate.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "apps/candela/scene_edits.h"
#include "render/renderer.h"

namespace CLI {
class App;
}

namespace candela {

struct WalkArgs {
  std::string scene = "builtin:default";
  std::string camera_path, camera;
  std::optional<std::string> frames;  // "A:B", half-open; default: the whole path, or 0:60 for a still camera
  std::string output;   // printf-style pattern with one integer conversion, e.g. out/%04d.png (.png, .exr, .pfm)
  std::string csv;      // per-frame CSV; default: frames.csv beside the frames when -o is given
  std::string video;    // .mp4 through ffmpeg
  std::string edits;    // JSON list of timed scene edits
  std::string resolution;
  std::optional<IgiBadName> igi_bad_name;  // an IGI mode's name outside its table (told by validate_igi_settings)
  float exposure = 0;
  double fps = 0;       // frames per second of the walk along the path (0: the path's own)
  int image_every = 1;  // -o writes every this many frames (the video and the CSV get them all)
  RenderOptions options;
};

CLI::App* add_walk_command(CLI::App& app, WalkArgs& args);
int run_walk(WalkArgs& args);

// A timed scene edit (walk --edits): at frame `frame`, switch a light on or off, or set the base
// colour of a material (by name or index): `edits` holds that one change.
struct TimedSceneEdits {
  int frame = 0;
  SceneEdits edits;
};
// Reads the edits file: [{"frame": 10, "light": 3, "on": false}, {"frame": 20, "material": "wall",
// "color": [0.8, 0.2, 0.2]}], which must be a regular file (a FIFO is refused without waiting), with the
// scene JSON's strictness (scene/json_fields.h): unknown keys, frames and indices that are not integers
// the types hold (no wrap, no truncation), colours outside [0, 1] fail with one UserError naming the
// file and the entry ("e.json: [2].frame: 4294967296 is not an integer from 0 to 2147483647").
std::vector<TimedSceneEdits> load_scene_edits(const std::string& path, const Scene& scene);

}  // namespace candela
