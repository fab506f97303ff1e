// `candela view`: the options, then run_view's steps on the UI thread (the window, the tick loop of
// render-thread state, input, request, frame and present, the shutdown). Input: viewer_input.cpp; the
// panel: viewer_panel.cpp; the render thread: viewer_render.cpp; what they share: viewer_session.h.
#include "apps/viewer/viewer.h"

#include <SDL.h>
#include <tbb/global_control.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <mutex>
#include <optional>
#include <thread>
#include <tuple>
#include <vector>

#include "apps/candela/cli_common.h"
#include "apps/candela/distributed.h"
#include "apps/candela/walk.h"
#include "apps/viewer/viewer_ui.h"
#include "core/error.h"
#include "core/files.h"
#include "film/image.h"
#include "imgui.h"
#include "imgui_impl_sdl.h"
#include "imgui_impl_sdlrenderer.h"
#include "render/frame_mirror.h"
#include "scene/loaders.h"

namespace candela {

CLI::App* add_view_command(CLI::App& app, ViewArgs& a) {
  RenderOptions& o = a.options;
  auto* view = app.add_subcommand("view", "Walk through a scene in a window, with interactive global illumination");
  view->add_option("scene", a.scene, "Scene file or builtin:NAME")->capture_default_str();
  view->add_option("--camera", a.camera, "Start at this camera [the scene's first]");
  view->add_option("--camera-path", a.camera_path, "Camera path to play with Space [the scene's first]");
  view->add_option("--window", a.window, "Initial window size WIDTHxHEIGHT")->capture_default_str();
  view->add_option("--resolution-scale", a.resolution_scale, "Render resolution over window resolution (0.1 to 1)")
      ->capture_default_str();
  view->add_option("--exposure", a.exposure, "Exposure in stops")->check(CLI::Range(-kMaxExposureStops, kMaxExposureStops))->capture_default_str();
  view->add_option("--screenshot-dir", a.screenshot_dir, "Directory for screenshots (K or F12)")->capture_default_str();
  view->add_option("--log", a.log, "At exit, write display and render frame times and input latencies (.json)");
  view->add_flag_callback("--no-panel", [&a] { a.panel = false; }, "Start with the panel hidden (Tab shows it)");
  view->add_option("--seed", o.seed, "Random seed")->capture_default_str();
  view->add_option("--threads", o.threads, "Render threads (0: all cores)")->capture_default_str();
  view->add_option("--max-depth", o.max_depth, "Maximum path depth, as pbrt-v4's maxdepth")->capture_default_str();
  // The temporal reuse is on unless --reuse 0: it lowers the error along soda's tour, and a still view
  // settles (docs/BENCHMARKS.md, "Temporal reuse by default")
  o.igi.reuse = true;
  add_igi_options(*view, o.igi, a.igi_bad_name);
  return view;
}

namespace viewer {
namespace {

std::pair<int, int> window_size(const std::string& s) {
  auto [w, h] = parse_size(s);
  if (w < 64 || h < 64 || w > 8192 || h > 8192) throw_user_error("--window: {} must be between 64x64 and 8192x8192", s);
  return {w, h};
}

// Checks the options (a user error names the bad one) and fixes the ones the viewer renders with: IGI
// frames of one sample per pixel in 16-pixel tiles. Returns the window size.
std::pair<int, int> prepare_options(ViewArgs& a) {
  RenderOptions& o = a.options;
  auto [win_w, win_h] = window_size(a.window);
  if (!(a.resolution_scale >= 0.1f && a.resolution_scale <= 1.0f))
    throw_user_error("--resolution-scale: {} must be between 0.1 and 1", a.resolution_scale);
  if (!is_worker() && !std::filesystem::is_directory(a.screenshot_dir))
    throw_user_error("--screenshot-dir: '{}' is not a directory", a.screenshot_dir);
  if (!a.log.empty() && !is_worker()) check_output_file("--log", a.log, {".json"});
  validate_igi_settings(o.igi, a.igi_bad_name);
  o.integrator = IntegratorKind::Igi;
  o.spp = 1;
  o.tile_size = 16;
  return {win_w, win_h};
}

// The render resolution for a window of ww x wh pixels: the window's over the resolution scale.
std::pair<int, int> render_size(const ViewArgs& a, int ww, int wh) {
  return std::pair{std::max(16, int(std::lround(float(ww) * a.resolution_scale))),
                   std::max(16, int(std::lround(float(wh) * a.resolution_scale)))};
}

struct Window {
  SDL_Window* window = nullptr;
  SDL_Renderer* sdl = nullptr;
};

// The window, its SDL renderer and Dear ImGui on them. A user error without a display: SDL would
// otherwise fall back to a driver with no screen, such as KMSDRM or offscreen, and run unseen.
Window open_window(const ViewArgs& a, int win_w, int win_h) {
  const char* display = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((!display || !*display) && (!wayland || !*wayland))
    throw_user_error("view: no display (DISPLAY is not set; run it on a desktop, or under xvfb-run for tests)");
  if (SDL_Init(SDL_INIT_VIDEO) != 0)
    throw_user_error("view: cannot open a window: {} (no display? set DISPLAY, or run under xvfb-run)", SDL_GetError());
  SDL_Window* window = SDL_CreateWindow(fmt::format("Candela - {}", a.scene).c_str(), SDL_WINDOWPOS_CENTERED,
                                        SDL_WINDOWPOS_CENTERED, win_w, win_h, SDL_WINDOW_RESIZABLE | SDL_WINDOW_ALLOW_HIGHDPI);
  if (!window) {
    std::string err = SDL_GetError();
    SDL_Quit();
    throw_user_error("view: cannot open a window: {}", err);
  }
  SDL_Renderer* sdl = SDL_CreateRenderer(window, -1, SDL_RENDERER_ACCELERATED);
  if (!sdl) sdl = SDL_CreateRenderer(window, -1, SDL_RENDERER_SOFTWARE);
  if (!sdl) {
    std::string err = SDL_GetError();
    SDL_DestroyWindow(window);
    SDL_Quit();
    throw_user_error("view: cannot create a renderer for the window: {}", err);
  }
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui::StyleColorsDark();
  ImGui_ImplSDL2_InitForSDLRenderer(window);
  ImGui_ImplSDLRenderer_Init(sdl);
  return {window, sdl};
}

void close_window(Window& w, SDL_Texture* texture) {
  if (texture) SDL_DestroyTexture(texture);
  ImGui_ImplSDLRenderer_Shutdown();
  ImGui_ImplSDL2_Shutdown();
  ImGui::DestroyContext();
  SDL_DestroyRenderer(w.sdl);
  SDL_DestroyWindow(w.window);
  SDL_Quit();
}

// What the render thread says: its status, message and error, and once the scene is loaded its cameras
// and paths and the start pose (--camera, --camera-path). Sets ui.quit on its fatal error or an unknown
// --camera.
void take_render_state(Ui& ui) {
  const ViewArgs& a = ui.a;
  Shared& sh = ui.sh;
  std::lock_guard lock(sh.m);
  ui.status = sh.status;
  ui.message = sh.message;
  ui.error = sh.error;
  if (sh.quit && !sh.error.empty()) ui.quit = true;
  if (!ui.have_pose && sh.ready) {
    ui.cameras = sh.cameras;
    ui.paths = sh.paths;
    size_t ci = 0;
    for (size_t i = 0; i < ui.cameras.size(); ++i)
      if (ui.cameras[i].name == a.camera) ci = i;
    if (!a.camera.empty() && ui.cameras[ci].name != a.camera) {
      sh.error = ui.error = fmt::format("{}: no camera named '{}'", a.scene, a.camera);
      ui.quit = true;
    }
    for (size_t i = 0; i < ui.paths.size(); ++i)
      if (ui.paths[i].name == a.camera_path) ui.path_index = int(i);
    ui.fly = Fly::from(ui.cameras[ci]);
    ui.have_pose = true;
  }
}

// The request for the render thread, at the render size of the window as it is now.
void send_request(Ui& ui) {
  int ww, wh;
  SDL_GetWindowSize(ui.window, &ww, &wh);
  std::tie(ui.o.width, ui.o.height) = render_size(ui.a, ww, wh);
  {
    std::lock_guard lock(ui.sh.m);
    publish(ui);
  }
}

// A new frame from the render thread, if there is one: its times recorded, and (or on an exposure
// change) to 8-bit sRGB, into the texture. True when it was new; photon: it is the first frame
// rendered after the pending input.
bool take_frame(Ui& ui, SDL_Renderer* sdl, float dt, bool& photon) {
  bool fresh = false;
  {
    std::lock_guard lock(ui.sh.m);
    if (ui.sh.out.seq != ui.shown_seq) {
      ui.shown = ui.sh.out;
      ui.shown_seq = ui.shown.seq;
      fresh = true;
    }
  }
  photon = false;
  if (fresh) {
    ui.frame_ms.push_back(float(ui.shown.stats.ms_total));
    if (ui.frame_ms.size() > 120) ui.frame_ms.pop_front();
    ui.render_ms.push_back(ui.shown.stats.ms_total);
    photon = ui.pending_input && ui.shown.req_version >= ui.pending_version;
  }
  ui.display_ms.push_back(1000.0 * double(dt));
  // A new frame (or a new exposure): to 8-bit sRGB, into the texture
  if ((fresh || ui.shown_exposure != ui.a.exposure) && ui.shown.image.width > 0) {
    ui.shown_exposure = ui.a.exposure;
    const Image& img = ui.shown.image;
    if (!ui.texture || ui.tex_w != img.width || ui.tex_h != img.height) {
      if (ui.texture) SDL_DestroyTexture(ui.texture);
      ui.texture = SDL_CreateTexture(sdl, SDL_PIXELFORMAT_RGB24, SDL_TEXTUREACCESS_STREAMING, img.width, img.height);
      ui.tex_w = img.width;
      ui.tex_h = img.height;
    }
    const std::vector<unsigned char> rgb = encode_srgb8(img.pixels, ui.a.exposure);
    SDL_UpdateTexture(ui.texture, nullptr, rgb.data(), img.width * 3);
    // Once, on stdout: scripts (tests/viewer/) wait for this rather than for a timer
    if (!ui.announced) {
      std::printf("candela view: first frame shown (%dx%d)\n", img.width, img.height);
      std::fflush(stdout);
      ui.announced = true;
    }
  }
  return fresh;
}

// The texture and the panel on screen; photon: the pending input's latency ends with this present.
void present(Ui& ui, SDL_Renderer* sdl, bool photon) {
  ImGui_ImplSDLRenderer_NewFrame();
  ImGui_ImplSDL2_NewFrame();
  ImGui::NewFrame();
  draw_panel(ui);
  ImGui::Render();
  SDL_SetRenderDrawColor(sdl, 20, 20, 24, 255);
  SDL_RenderClear(sdl);
  if (ui.texture) SDL_RenderCopy(sdl, ui.texture, nullptr, nullptr);
  ImGui_ImplSDLRenderer_RenderDrawData(ImGui::GetDrawData());
  SDL_RenderPresent(sdl);
  if (photon) {
    ui.latencies_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - *ui.pending_input).count());
    ui.pending_input.reset();
  }
}

// --log: the displayed frame times, render frame times and input-to-photon latencies as JSON.
void write_log(const std::string& path, const Ui& ui) {
  auto list = [](const std::vector<double>& v) {
    std::string l;
    for (size_t i = 0; i < v.size(); ++i) l += fmt::format("{}{:.2f}", i ? ", " : "", v[i]);
    return l;
  };
  const std::string j = "{\n \"display_ms\": [" + list(ui.display_ms) + "],\n \"render_ms\": [" + list(ui.render_ms) +
                        "],\n \"latency_ms\": [" + list(ui.latencies_ms) + "]\n}\n";
  write_file_atomic(path, j);
}

}  // namespace
}  // namespace viewer

int run_view(ViewArgs& a) {
  using namespace viewer;
  // The options; under mpirun the other ranks open no window: they follow rank 0's renderer and render
  // its tiles
  auto [win_w, win_h] = prepare_options(a);
  if (is_worker()) {
    Scene scene = load_scene(a.scene);
    check_ranks_agree(scene, command_line());
    FrameMirror::follow(scene, *distributed_farm());
    return 0;
  }

  // The window first: without a display there is nothing to do
  Window win = open_window(a, win_w, win_h);
  RenderOptions& o = a.options;
  std::optional<tbb::global_control> limit;
  if (o.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, size_t(o.threads));

  // The render thread, started on the first request's settings
  Shared sh;
  std::tie(o.width, o.height) = render_size(a, win_w, win_h);
  sh.req.options = o;
  std::thread worker(render_thread, std::ref(sh), std::cref(a));

  // The UI loop, one tick per frame displayed
  Ui ui(a, sh, win.window);
  auto last_tick = Clock::now();
  while (!ui.quit) {
    const auto now = Clock::now();
    const float dt = std::min(0.1f, std::chrono::duration<float>(now - last_tick).count());
    last_tick = now;
    take_render_state(ui);
    if (ui.quit) break;

    // Input: events, then the held keys and the camera path
    handle_events(ui);
    if (ui.quit) break;
    move_camera(ui, dt);

    // The request for the render thread, the frame it published, the screen
    send_request(ui);
    bool photon = false;
    const bool fresh = take_frame(ui, win.sdl, dt, photon);
    present(ui, win.sdl, photon);
    SDL_Delay(fresh ? 1 : 8);
  }

  // Shutting down: the render thread, the window, then the render thread's error or the log
  {
    std::lock_guard lock(sh.m);
    sh.quit = true;
    sh.cv.notify_all();
  }
  worker.join();
  close_window(win, ui.texture);
  if (!ui.error.empty()) throw_user_error("{}", ui.error);
  if (!a.log.empty()) write_log(a.log, ui);
  return 0;
}

}  // namespace candela
