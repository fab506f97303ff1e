// The viewer's UI thread state and its steps outside viewer.cpp: input (viewer_input.cpp) and the panel
// (viewer_panel.cpp). Private to src/apps/viewer/.
#pragma once

#include <SDL.h>

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "apps/viewer/viewer_session.h"

namespace candela::viewer {

// What the UI thread keeps from tick to tick.
struct Ui {
  Ui(ViewArgs& args, Shared& shared, SDL_Window* w) : a(args), o(args.options), sh(shared), window(w), panel(args.panel) {}
  ViewArgs& a;       // the panel changes its exposure and resolution scale
  RenderOptions& o;  // a.options: the settings the next request carries
  Shared& sh;
  SDL_Window* window;

  // The camera, the panel and the switches
  Fly fly;
  bool have_pose = false, panel, playing = false, looking = false, quit = false;
  float speed = 2.0f;  // m/s
  double path_time = 0;
  int path_index = 0;
  Mode mode = Mode::Igi;
  float paint[3] = {0.8f, 0.25f, 0.2f};

  // What the render thread said, copied every tick
  std::string status, message, error;
  std::vector<CameraDesc> cameras;
  std::vector<CameraPath> paths;

  // The frame shown
  SDL_Texture* texture = nullptr;
  int tex_w = 0, tex_h = 0;
  uint64_t shown_seq = 0;
  bool announced = false;  // the first frame shown was said on stdout
  std::deque<float> frame_ms;
  Published shown;
  float shown_exposure = a.exposure;

  // Input-to-photon latency: from an input that changes what is rendered to the present of the first
  // frame rendered after it
  std::optional<Clock::time_point> pending_input;
  uint64_t pending_version = 0;
  std::vector<double> latencies_ms, display_ms, render_ms;
};

// The request for the render thread: the pose, settings and mode after every input so far. Called
// with sh.m held, every tick and before every command, so that a command (a screenshot, a pick under
// the cursor) sees every input that came before it, even within one tick.
void publish(Ui& ui);
// This tick's window, mouse and key events: the camera, the switches, and edits queued for the render
// thread. Sets ui.quit on Escape or when the window closes.
void handle_events(Ui& ui);
// Walking (WASD / arrows, Q / E, Shift) and playing the camera path, over dt seconds.
void move_camera(Ui& ui, float dt);
// The panel (Tab), when shown: statistics of the frame shown, the switches, the controls.
void draw_panel(Ui& ui);

}  // namespace candela::viewer
