// `candela view`: the walkthrough viewer. A window (SDL2, SDL_Renderer) with a Dear ImGui panel on the
// interactive frame loop (render/frame_renderer.h), which runs on a render thread of its own: the
// window repaints, takes input and closes at any time, and shows frames as they complete.
// The only code in Candela that includes SDL2 or Dear ImGui. Controls: docs/VIEWER.md.
#pragma once

#include <optional>
#include <string>

#include "render/renderer.h"

namespace CLI {
class App;
}

namespace candela {

struct ViewArgs {
  std::string scene = "builtin:default";
  std::string camera, camera_path;
  std::string window = "960x640";    // initial window size
  float resolution_scale = 0.5f;     // render resolution / window resolution
  float exposure = 0;
  std::string screenshot_dir = ".";  // where screenshots go (shot-NNNN.exr/.png/.json)
  bool panel = true;
  std::optional<IgiBadName> igi_bad_name;  // an IGI mode's name outside its table (told by validate_igi_settings)
  std::string log;  // at exit, a JSON of displayed frame times, render frame times and input-to-photon latencies
  RenderOptions options;
};

CLI::App* add_view_command(CLI::App& app, ViewArgs& args);
// Exit codes: 0 closed by the user, 2 bad input or no display (one line).
int run_view(ViewArgs& args);

}  // namespace candela
