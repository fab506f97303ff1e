#include "apps/viewer/viewer.h"

#include <SDL.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fmt/format.h>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "apps/candela/cli_common.h"
#include "apps/candela/distributed.h"
#include "apps/candela/view_state.h"
#include "apps/candela/walk.h"
#include "core/error.h"
#include "core/files.h"
#include "core/fpmode.h"
#include "film/film.h"
#include "film/image.h"
#include "imgui.h"
#include "imgui_impl_sdl.h"
#include "imgui_impl_sdlrenderer.h"
#include "integrators/path/path.h"
#include "lights/lightsamplers.h"
#include "render/frame_mirror.h"
#include "render/frame_renderer.h"
#include "render/visibility.h"
#include "scene/interaction.h"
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
  add_igi_options(*view, o.igi);
  return view;
}

namespace {

using Clock = std::chrono::steady_clock;

// Free-flying camera: position, yaw about +y and pitch (radians).
struct Fly {
  Vec3f eye;
  float yaw = 0, pitch = 0, vfov = 60;
  Vec3f forward() const {
    return {std::cos(pitch) * std::sin(yaw), std::sin(pitch), std::cos(pitch) * std::cos(yaw)};
  }
  Vec3f right() const { return normalize(cross(forward(), Vec3f(0, 1, 0))); }
  CameraDesc desc() const {
    CameraDesc d;
    d.name = "viewer";
    d.eye = eye;
    d.target = eye + forward();
    d.up = Vec3f(0, 1, 0);
    d.vfov_degrees = vfov;
    return d;
  }
  static Fly from(const CameraDesc& c) {
    Fly f;
    f.eye = c.eye;
    const Vec3f d = normalize(c.target - c.eye);
    f.pitch = std::asin(std::clamp(d.y, -1.0f, 1.0f));
    f.yaw = std::atan2(d.x, d.z);
    f.vfov = c.vfov_degrees;
    return f;
  }
};

enum class Mode { Igi, Path };

// The settings the viewer's switches change (resolution and IGI panel), equal in a and b.
bool same_switches(const RenderOptions& a, const RenderOptions& b) {
  const IgiSettings &x = a.igi, &y = b.igi;
  return a.width == b.width && a.height == b.height && x.vpl_paths == y.vpl_paths && x.vpl_pdf == y.vpl_pdf &&
         x.interleave == y.interleave && x.filter == y.filter && x.clamp_distance == y.clamp_distance &&
         x.alpha == y.alpha && x.refine == y.refine;
}

struct Request {
  CameraDesc pose;
  RenderOptions options;
  Mode mode = Mode::Igi;
};

struct Published {
  Image image;  // linear
  uint64_t seq = 0;
  uint64_t req_version = 0;  // the request it was rendered for
  FrameStats stats;
  uint32_t spp = 0;  // path mode: samples per pixel so far
  std::vector<std::pair<uint32_t, double>> top_lights;
  size_t lights_off = 0;
};

// The render thread's world: the scene, the frame renderer, the progressive path tracer.
struct Session {
  Scene scene;
  std::string scene_fingerprint;  // of the scene as loaded, before any edit (view files record it)
  std::unique_ptr<FrameMirror> fr;  // the frame renderer (mirrored on the other ranks under mpirun)
  std::vector<uint32_t> lights_off;
  std::vector<std::pair<uint32_t, Vec3f>> material_colors;
  std::vector<uint32_t> room_lights;  // the lights R switched off last
  // Path tracing mode
  std::optional<Film> film;
  uint32_t spp = 0;
  bool path_dirty = true;
  Image last;
};

struct Shared {
  std::mutex m;
  std::condition_variable cv;
  Request req;
  uint64_t req_version = 0;
  bool quit = false;
  std::deque<std::function<void(Session&, const Request&)>> commands;
  Published out;
  std::string status = "loading the scene";
  std::string message;  // the last command's result, shown in the panel
  std::string error;    // a fatal error of the render thread
  std::vector<CameraDesc> cameras;
  std::vector<CameraPath> paths;
  bool ready = false;
};

void set_message(Shared& sh, std::string msg) {
  std::lock_guard lock(sh.m);
  sh.message = std::move(msg);
}

std::string next_shot(const std::string& dir) {
  for (int i = 0;; ++i) {
    const auto base = std::filesystem::path(dir) / fmt::format("shot-{:04d}", i);
    if (!std::filesystem::exists(base.string() + ".json")) return base.string();
  }
}

void toggle_light(Session& s, uint32_t l, bool on) {
  s.fr->set_light_enabled(l, on);
  auto it = std::find(s.lights_off.begin(), s.lights_off.end(), l);
  if (!on && it == s.lights_off.end()) s.lights_off.push_back(l);
  if (on && it != s.lights_off.end()) s.lights_off.erase(it);
  s.path_dirty = true;
}

// The surface under film point (fx, fy) of the pose.
std::optional<SurfacePoint> pick(const Session& s, const Request& r, float fx, float fy) {
  Camera cam(r.pose, r.options.width, r.options.height);
  Hit hit = s.fr->accel().intersect(cam.generate_ray(fx, fy));
  if (!hit.valid()) return std::nullopt;
  return surface_point(s.scene, hit.mesh, hit.triangle, hit.u, hit.v);
}

// The light under film point (fx, fy): the area light hit by the pick ray, else the point or spot
// light nearest to the ray in angle (within 5 degrees) in front of the first surface. kInvalidId: none.
uint32_t pick_light(const Session& s, const Request& r, float fx, float fy) {
  Camera cam(r.pose, r.options.width, r.options.height);
  const Ray ray = cam.generate_ray(fx, fy);
  const Hit hit = s.fr->accel().intersect(ray);
  if (hit.valid()) {
    const SurfacePoint sp = surface_point(s.scene, hit.mesh, hit.triangle, hit.u, hit.v);
    if (sp.is_emitter()) return sp.light;
  }
  uint32_t best = kInvalidId;
  float best_angle = 5.0f * kPi / 180.0f;
  for (uint32_t i = 0; i < s.scene.lights.size(); ++i) {
    const Light& li = s.scene.lights[i];
    Vec3f pos;
    if (const auto* pl = std::get_if<PointLight>(&li)) pos = pl->position;
    else if (const auto* sl = std::get_if<SpotLight>(&li)) pos = sl->position;
    else continue;
    const Vec3f d = pos - ray.o;
    const float t = dot(d, ray.d);
    if (!(t > 0) || (hit.valid() && t > hit.t + 0.5f)) continue;
    const float angle = std::acos(std::clamp(t / length(d), -1.0f, 1.0f));
    if (angle < best_angle) best_angle = angle, best = i;
  }
  return best;
}

void render_thread(Shared& sh, const ViewArgs& args) {
  Session s;
  try {
    s.scene = load_scene(args.scene);
    s.scene_fingerprint = scene_fingerprint(s.scene);
    check_ranks_agree(s.scene, command_line());  // under mpirun: every rank the same scene and options
    {
      std::lock_guard lock(sh.m);
      sh.status = "building the BVH";
      sh.cameras = s.scene.cameras;
      sh.paths = s.scene.camera_paths;
    }
    Request r;
    {
      std::lock_guard lock(sh.m);
      r = sh.req;
    }
    s.fr = std::make_unique<FrameMirror>(s.scene, r.options, distributed_farm());
    {
      std::lock_guard lock(sh.m);
      sh.status = "";
      sh.ready = true;
    }
  } catch (const std::exception& e) {
    std::lock_guard lock(sh.m);
    sh.error = e.what();
    sh.quit = true;
    return;
  }
  uint64_t seen_version = ~0ull;
  Request last;
  while (true) {
    Request r;
    std::deque<std::function<void(Session&, const Request&)>> cmds;
    {
      std::unique_lock lock(sh.m);
      // Path mode idles once converged enough; everything else renders continuously
      sh.cv.wait(lock, [&] {
        return sh.quit || !sh.commands.empty() || sh.req_version != seen_version || sh.req.mode == Mode::Igi ||
               s.spp < 4096;
      });
      if (sh.quit) return;
      r = sh.req;
      cmds.swap(sh.commands);
      if (sh.req_version != seen_version) s.path_dirty = true;
      seen_version = sh.req_version;
      if (!cmds.empty()) ++sh.req_version, seen_version = sh.req_version;  // edits: the next frame shows them
    }
    try {
      for (auto& c : cmds) c(s, r);
      if (!same_switches(s.fr->options(), r.options)) s.fr->set_options(r.options);
      Published p;
      p.req_version = seen_version;
      if (r.mode == Mode::Igi) {
        p.image = s.fr->render_frame(r.pose);
        p.stats = s.fr->stats();
        const auto P = s.fr->light_pdf();
        std::vector<uint32_t> idx(P.size());
        for (uint32_t i = 0; i < idx.size(); ++i) idx[i] = i;
        const size_t k = std::min<size_t>(5, idx.size());
        std::partial_sort(idx.begin(), idx.begin() + long(k), idx.end(), [&](uint32_t a, uint32_t b) { return P[a] > P[b]; });
        for (size_t i = 0; i < k; ++i) p.top_lights.emplace_back(idx[i], P[idx[i]]);
      } else {
        // Progressive path tracing with the light BVH, one sample per pixel per pass
        const auto t0 = Clock::now();
        if (s.path_dirty || !s.film || s.film->width() != r.options.width || s.film->height() != r.options.height) {
          s.film.emplace(r.options.width, r.options.height);
          s.spp = 0;
          s.path_dirty = false;
        }
        s.fr->path_pass(r.pose, r.options, s.spp, *s.film);
        ++s.spp;
        p.image = s.film->image();
        p.stats.ms_total = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      }
      s.last = p.image;
      p.spp = s.spp;
      p.lights_off = s.lights_off.size();
      std::lock_guard lock(sh.m);
      p.seq = sh.out.seq + 1;
      sh.out = std::move(p);
    } catch (const UserError& e) {
      set_message(sh, e.what());
    }
  }
}

// Screenshot: the frame the headless renderer gives for this pose, settings and edits (IGI: a fresh
// warm-up at the pose; path tracing: the samples so far), as EXR + PNG + the view JSON.
void screenshot(Shared& sh, Session& s, const Request& r, const std::string& dir, float exposure, const std::string& scene_path) {
  ViewState v;
  v.scene = scene_path;
  v.scene_fingerprint = s.scene_fingerprint;
  v.pose = r.pose;
  v.pose.name = "view";
  v.options = r.options;
  v.exposure = exposure;
  for (uint32_t l : s.lights_off) v.edits.lights.emplace_back(l, false);
  v.edits.material_colors = s.material_colors;
  Image img;
  if (r.mode == Mode::Igi) {
    v.options.integrator = "igi";
    v.options.spp = 1;
    RenderOptions o = r.options;
    o.igi.refine = false;
    s.fr->set_options(o);
    s.fr->reset();
    for (int i = 0; i <= o.igi.warmup; ++i) img = s.fr->render_frame(r.pose);
    s.fr->set_options(r.options);
  } else {
    v.options.integrator = "path";
    v.options.light_sampler = "bvh";
    v.options.spp = int(s.spp);
    img = s.last;
  }
  const std::string base = next_shot(dir);
  write_image(base + ".exr", img);
  ImageWriteOptions wo;
  wo.exposure = exposure;
  write_image(base + ".png", img, wo);
  save_view_state(base + ".json", v);
  set_message(sh, fmt::format("screenshot {}.png (.exr, .json)", base));
}

std::pair<int, int> window_size(const std::string& s) {
  auto [w, h] = parse_size(s);
  if (w < 64 || h < 64 || w > 8192 || h > 8192) throw_user_error("--window: {} must be between 64x64 and 8192x8192", s);
  return {w, h};
}

}  // namespace

int run_view(ViewArgs& a) {
  RenderOptions& o = a.options;
  auto [win_w, win_h] = window_size(a.window);
  if (!(a.resolution_scale >= 0.1f && a.resolution_scale <= 1.0f))
    throw_user_error("--resolution-scale: {} must be between 0.1 and 1", a.resolution_scale);
  if (!is_worker() && !std::filesystem::is_directory(a.screenshot_dir))
    throw_user_error("--screenshot-dir: '{}' is not a directory", a.screenshot_dir);
  if (!a.log.empty() && !is_worker()) check_output_file("--log", a.log, {".json"});
  validate_igi_settings(o.igi);
  o.integrator = "igi";
  o.spp = 1;
  o.tile_size = 16;
  // Under mpirun the other ranks open no window: they follow rank 0's renderer and render its tiles
  if (is_worker()) {
    Scene scene = load_scene(a.scene);
    check_ranks_agree(scene, command_line());
    FrameMirror::follow(scene, *distributed_farm());
    return 0;
  }

  // The window first: without a display there is nothing to do (SDL would otherwise fall back to a
  // driver with no screen, such as KMSDRM or offscreen, and run unseen)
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

  std::optional<tbb::global_control> limit;
  if (o.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, size_t(o.threads));

  Shared sh;
  auto render_size = [&](int ww, int wh) {
    return std::pair{std::max(16, int(std::lround(float(ww) * a.resolution_scale))),
                     std::max(16, int(std::lround(float(wh) * a.resolution_scale)))};
  };
  std::tie(o.width, o.height) = render_size(win_w, win_h);
  sh.req.options = o;
  std::thread worker(render_thread, std::ref(sh), std::cref(a));

  // UI state
  Fly fly;
  bool have_pose = false, panel = a.panel, playing = false, looking = false, quit = false;
  float speed = 2.0f;  // m/s
  double path_time = 0;
  int path_index = 0;
  Mode mode = Mode::Igi;
  float paint[3] = {0.8f, 0.25f, 0.2f};
  SDL_Texture* texture = nullptr;
  int tex_w = 0, tex_h = 0;
  uint64_t shown_seq = 0;
  bool announced = false;  // the first frame shown was said on stdout
  std::deque<float> frame_ms;
  Published shown;
  float shown_exposure = a.exposure;
  auto last_tick = Clock::now();
  std::string status, message, error;
  std::vector<CameraDesc> cameras;
  std::vector<CameraPath> paths;

  // Input-to-photon latency: from an input that changes what is rendered to the present of the first
  // frame rendered after it
  std::optional<Clock::time_point> pending_input;
  uint64_t pending_version = 0;
  std::vector<double> latencies_ms, display_ms, render_ms;
  // The request for the render thread: the pose, settings and mode after every input so far. Called
  // with sh.m held, every tick and before every command, so that a command (a screenshot, a pick under
  // the cursor) sees every input that came before it, even within one tick.
  auto publish = [&] {
    if (!have_pose) return;
    const CameraDesc pose = fly.desc();
    Request& r = sh.req;
    const bool changed =
        pose.eye != r.pose.eye || pose.target != r.pose.target || r.mode != mode || !same_switches(r.options, o);
    if (changed) {
      r.pose = pose;
      r.options = o;
      r.mode = mode;
      ++sh.req_version;
      if (!pending_input) pending_input = Clock::now(), pending_version = sh.req_version;
      sh.cv.notify_one();
    }
  };
  auto push = [&](std::function<void(Session&, const Request&)> cmd) {
    std::lock_guard lock(sh.m);
    publish();
    sh.commands.push_back(std::move(cmd));
    if (!pending_input) pending_input = Clock::now(), pending_version = sh.req_version + 1;
    sh.cv.notify_one();
  };
  // The film point under the mouse
  auto film_point = [&](int mx, int my) {
    int ww, wh;
    SDL_GetWindowSize(window, &ww, &wh);
    return std::pair{(float(mx) + 0.5f) * float(o.width) / float(ww), (float(my) + 0.5f) * float(o.height) / float(wh)};
  };

  while (!quit) {
    const auto now = Clock::now();
    const float dt = std::min(0.1f, std::chrono::duration<float>(now - last_tick).count());
    last_tick = now;
    {
      std::lock_guard lock(sh.m);
      status = sh.status;
      message = sh.message;
      error = sh.error;
      if (sh.quit && !sh.error.empty()) quit = true;
      if (!have_pose && sh.ready) {
        cameras = sh.cameras;
        paths = sh.paths;
        size_t ci = 0;
        for (size_t i = 0; i < cameras.size(); ++i)
          if (cameras[i].name == a.camera) ci = i;
        if (!a.camera.empty() && cameras[ci].name != a.camera) {
          sh.error = fmt::format("{}: no camera named '{}'", a.scene, a.camera);
          quit = true;
        }
        for (size_t i = 0; i < paths.size(); ++i)
          if (paths[i].name == a.camera_path) path_index = int(i);
        fly = Fly::from(cameras[ci]);
        have_pose = true;
      }
    }
    if (quit) break;

    SDL_Event e;
    ImGuiIO& io = ImGui::GetIO();
    while (SDL_PollEvent(&e)) {
      ImGui_ImplSDL2_ProcessEvent(&e);
      if (e.type == SDL_QUIT) quit = true;
      if (e.type == SDL_WINDOWEVENT && e.window.event == SDL_WINDOWEVENT_CLOSE) quit = true;
      if (e.type == SDL_MOUSEWHEEL && !io.WantCaptureMouse) speed = std::clamp(speed * std::pow(1.25f, float(e.wheel.y)), 0.05f, 200.0f);
      if (e.type == SDL_MOUSEBUTTONDOWN && !io.WantCaptureMouse && (e.button.button == SDL_BUTTON_LEFT || e.button.button == SDL_BUTTON_RIGHT))
        looking = true;
      if (e.type == SDL_MOUSEBUTTONUP) looking = false;
      if (e.type == SDL_MOUSEMOTION && looking && have_pose) {
        fly.yaw -= 0.004f * float(e.motion.xrel);
        fly.pitch = std::clamp(fly.pitch - 0.004f * float(e.motion.yrel), -1.55f, 1.55f);
        playing = false;
      }
      if (e.type == SDL_KEYDOWN && !io.WantCaptureKeyboard && have_pose) {
        const SDL_Keycode k = e.key.keysym.sym;
        int mx, my;
        SDL_GetMouseState(&mx, &my);
        auto [fx, fy] = film_point(mx, my);
        if (k == SDLK_ESCAPE) quit = true;
        else if (k == SDLK_TAB) panel = !panel;
        else if (k >= SDLK_1 && k <= SDLK_9 && size_t(k - SDLK_1) < cameras.size()) {
          fly = Fly::from(cameras[size_t(k - SDLK_1)]);
          playing = false;
        } else if (k == SDLK_SPACE && !paths.empty()) playing = !playing;
        else if ((k == SDLK_LEFTBRACKET || k == SDLK_RIGHTBRACKET) && !paths.empty()) {
          const CameraPath& p = paths[size_t(path_index)];
          path_time = std::clamp(path_time + (k == SDLK_RIGHTBRACKET ? 1.0 : -1.0), 0.0, double(p.duration()));
          fly = Fly::from(p.at(p.start_time() + float(path_time)));
        } else if (k == SDLK_f) o.igi.filter = !o.igi.filter;
        else if (k == SDLK_i) o.igi.vpl_pdf = o.igi.vpl_pdf == "importance" ? "power" : "importance";
        else if (k == SDLK_m) mode = mode == Mode::Igi ? Mode::Path : Mode::Igi;
        else if (k == SDLK_l) {
          push([&sh, fx = fx, fy = fy](Session& s, const Request& r) {
            const uint32_t l = pick_light(s, r, fx, fy);
            if (l == kInvalidId) return set_message(sh, "no light under the cursor");
            const bool on = !s.fr->light_enabled(l);
            toggle_light(s, l, on);
            set_message(sh, fmt::format("light {} {}", l, on ? "on" : "off"));
          });
        } else if (k == SDLK_r) {
          push([&sh](Session& s, const Request& r) {
            if (s.room_lights.empty()) {
              const auto seen = unoccluded_lights(s.scene, s.fr->accel(), r.pose.eye, 4);
              for (uint32_t i = 0; i < seen.size(); ++i)
                if (seen[i] && s.fr->light_enabled(i)) s.room_lights.push_back(i);
              for (uint32_t l : s.room_lights) toggle_light(s, l, false);
              set_message(sh, fmt::format("{} lights of this room off (R again: on)", s.room_lights.size()));
            } else {
              for (uint32_t l : s.room_lights) toggle_light(s, l, true);
              set_message(sh, fmt::format("{} lights on again", s.room_lights.size()));
              s.room_lights.clear();
            }
          });
        } else if (k == SDLK_c) {
          const Vec3f color(paint[0], paint[1], paint[2]);
          push([&sh, fx = fx, fy = fy, color](Session& s, const Request& r) {
            auto sp = pick(s, r, fx, fy);
            if (!sp) return set_message(sh, "no surface under the cursor");
            s.fr->set_material_color(sp->material, color);
            auto it = std::find_if(s.material_colors.begin(), s.material_colors.end(),
                                   [&](const auto& mc) { return mc.first == sp->material; });
            if (it != s.material_colors.end()) it->second = color;
            else s.material_colors.emplace_back(sp->material, color);
            s.path_dirty = true;
            set_message(sh, fmt::format("material {} '{}' painted", sp->material, s.scene.materials[sp->material].name));
          });
        } else if (k == SDLK_k || k == SDLK_F12) {
          const std::string dir = a.screenshot_dir, scene = a.scene;
          const float exposure = a.exposure;
          {
            std::lock_guard lock(sh.m);
            sh.message = "taking a screenshot...";
          }
          push([&sh, dir, scene, exposure](Session& s, const Request& r) { screenshot(sh, s, r, dir, exposure, scene); });
        }
      }
    }
    if (quit) break;

    // Walking: WASD / arrows, Q / E down and up, Shift faster
    if (have_pose && !io.WantCaptureKeyboard) {
      const Uint8* keys = SDL_GetKeyboardState(nullptr);
      Vec3f move(0.0f);
      if (keys[SDL_SCANCODE_W] || keys[SDL_SCANCODE_UP]) move += fly.forward();
      if (keys[SDL_SCANCODE_S] || keys[SDL_SCANCODE_DOWN]) move -= fly.forward();
      if (keys[SDL_SCANCODE_D] || keys[SDL_SCANCODE_RIGHT]) move += fly.right();
      if (keys[SDL_SCANCODE_A] || keys[SDL_SCANCODE_LEFT]) move -= fly.right();
      if (keys[SDL_SCANCODE_E]) move += Vec3f(0, 1, 0);
      if (keys[SDL_SCANCODE_Q]) move -= Vec3f(0, 1, 0);
      if (!is_black(move)) {
        const float boost = (keys[SDL_SCANCODE_LSHIFT] || keys[SDL_SCANCODE_RSHIFT]) ? 4.0f : 1.0f;
        fly.eye += normalize(move) * (speed * boost * dt);
        playing = false;
      }
    }
    if (playing && !paths.empty()) {
      const CameraPath& p = paths[size_t(path_index)];
      path_time += double(dt);
      if (path_time > double(p.duration())) path_time = 0;
      fly = Fly::from(p.at(p.start_time() + float(path_time)));
    }

    // The request for the render thread
    int ww, wh;
    SDL_GetWindowSize(window, &ww, &wh);
    std::tie(o.width, o.height) = render_size(ww, wh);
    {
      std::lock_guard lock(sh.m);
      publish();
    }

    // A new frame: to 8-bit sRGB, into the texture
    bool fresh = false;
    {
      std::lock_guard lock(sh.m);
      if (sh.out.seq != shown_seq) {
        shown = sh.out;
        shown_seq = shown.seq;
        fresh = true;
      }
    }
    bool photon = false;
    if (fresh) {
      frame_ms.push_back(float(shown.stats.ms_total));
      if (frame_ms.size() > 120) frame_ms.pop_front();
      render_ms.push_back(shown.stats.ms_total);
      photon = pending_input && shown.req_version >= pending_version;
    }
    display_ms.push_back(1000.0 * double(dt));
    if ((fresh || shown_exposure != a.exposure) && shown.image.width > 0) {
      shown_exposure = a.exposure;
      const Image& img = shown.image;
      if (!texture || tex_w != img.width || tex_h != img.height) {
        if (texture) SDL_DestroyTexture(texture);
        texture = SDL_CreateTexture(sdl, SDL_PIXELFORMAT_RGB24, SDL_TEXTUREACCESS_STREAMING, img.width, img.height);
        tex_w = img.width;
        tex_h = img.height;
      }
      const std::vector<unsigned char> rgb = encode_srgb8(img.pixels, a.exposure);
      SDL_UpdateTexture(texture, nullptr, rgb.data(), img.width * 3);
      // Once, on stdout: scripts (tests/viewer/) wait for this rather than for a timer
      if (!announced) {
        std::printf("candela view: first frame shown (%dx%d)\n", img.width, img.height);
        std::fflush(stdout);
        announced = true;
      }
    }

    // The panel
    ImGui_ImplSDLRenderer_NewFrame();
    ImGui_ImplSDL2_NewFrame();
    ImGui::NewFrame();
    if (panel) {
      ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
      ImGui::SetNextWindowSize(ImVec2(330, 0), ImGuiCond_FirstUseEver);
      ImGui::Begin("Candela", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
      if (!status.empty()) ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "%s...", status.c_str());
      const float render_fps = shown.stats.ms_total > 0 ? float(1000.0 / shown.stats.ms_total) : 0.0f;
      ImGui::Text("display %.0f fps, render %.2f fps (%.0f ms)", double(io.Framerate), double(render_fps), shown.stats.ms_total);
      std::vector<float> ms(frame_ms.begin(), frame_ms.end());
      if (!ms.empty()) ImGui::PlotLines("##ms", ms.data(), int(ms.size()), 0, "frame ms", 0.0f, 2 * *std::max_element(ms.begin(), ms.end()), ImVec2(300, 50));
      if (mode == Mode::Igi) {
        ImGui::Text("%zu VPLs, %zu paths, %zu active lights", shown.stats.vpls, shown.stats.vpl_paths, shown.stats.active_lights);
        ImGui::Text("estimate %.1f ms (%.0f%% of the frame)", shown.stats.ms_estimate,
                    shown.stats.ms_total > 0 ? 100 * shown.stats.ms_estimate / shown.stats.ms_total : 0.0);
        ImGui::Text("VPLs kept %.0f%%, PDF change %.3f", 100 * shown.stats.vpls_kept, shown.stats.pdf_change);
        if (ImGui::TreeNode("top lights of the PDF")) {
          for (const auto& [l, p] : shown.top_lights) ImGui::Text("light %u: %.1f%%", l, 100 * p);
          ImGui::TreePop();
        }
      } else {
        ImGui::Text("path tracer: %u spp", shown.spp);
      }
      ImGui::Text("%zu lights switched off", shown.lights_off);
      ImGui::Separator();
      int m = mode == Mode::Igi ? 0 : 1;
      ImGui::RadioButton("IGI", &m, 0);
      ImGui::SameLine();
      ImGui::RadioButton("path tracer (M)", &m, 1);
      mode = m == 0 ? Mode::Igi : Mode::Path;
      bool importance = o.igi.vpl_pdf == "importance";
      if (ImGui::Checkbox("importance VPLs (I; off: original IGI)", &importance)) o.igi.vpl_pdf = importance ? "importance" : "power";
      ImGui::Text("interleave");
      for (int n : {1, 3, 5}) {
        ImGui::SameLine();
        ImGui::RadioButton(fmt::format("{}x{}", n, n).c_str(), &o.igi.interleave, n);
      }
      ImGui::Checkbox("discontinuity filter (F)", &o.igi.filter);
      ImGui::Checkbox("refine when still", &o.igi.refine);
      int paths_n = int(o.igi.vpl_paths);
      if (ImGui::SliderInt("VPL paths", &paths_n, 1, 256)) o.igi.vpl_paths = uint32_t(paths_n);
      float alpha = float(o.igi.alpha);
      if (ImGui::SliderFloat("alpha", &alpha, 0.01f, 1.0f)) o.igi.alpha = alpha;
      ImGui::SliderFloat("clamp (m)", &o.igi.clamp_distance, 0.0f, 1.0f);
      ImGui::SliderFloat("resolution", &a.resolution_scale, 0.1f, 1.0f);
      ImGui::SliderFloat("exposure", &a.exposure, -6.0f, 6.0f);
      ImGui::SliderFloat("speed (m/s)", &speed, 0.05f, 50.0f, "%.2f", ImGuiSliderFlags_Logarithmic);
      ImGui::ColorEdit3("paint (C)", paint);
      ImGui::Separator();
      ImGui::TextWrapped("WASD/arrows walk, Q/E down/up, Shift faster, drag to look, wheel: speed; 1-9 cameras; "
                         "Space play, [ ] scrub; L light under cursor, R room lights, C paint; K screenshot; Tab panel");
      if (!message.empty()) ImGui::TextColored(ImVec4(0.6f, 0.9f, 1, 1), "%s", message.c_str());
      ImGui::End();
    }
    ImGui::Render();
    SDL_SetRenderDrawColor(sdl, 20, 20, 24, 255);
    SDL_RenderClear(sdl);
    if (texture) SDL_RenderCopy(sdl, texture, nullptr, nullptr);
    ImGui_ImplSDLRenderer_RenderDrawData(ImGui::GetDrawData());
    SDL_RenderPresent(sdl);
    if (photon) {
      latencies_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - *pending_input).count());
      pending_input.reset();
    }
    SDL_Delay(fresh ? 1 : 8);
  }

  {
    std::lock_guard lock(sh.m);
    sh.quit = true;
    sh.cv.notify_all();
  }
  worker.join();
  if (texture) SDL_DestroyTexture(texture);
  ImGui_ImplSDLRenderer_Shutdown();
  ImGui_ImplSDL2_Shutdown();
  ImGui::DestroyContext();
  SDL_DestroyRenderer(sdl);
  SDL_DestroyWindow(window);
  SDL_Quit();
  if (!error.empty()) throw_user_error("{}", error);
  if (!a.log.empty()) {
    std::string j = "{\n \"display_ms\": [";
    for (size_t i = 0; i < display_ms.size(); ++i) j += fmt::format("{}{:.2f}", i ? ", " : "", display_ms[i]);
    j += "],\n \"render_ms\": [";
    for (size_t i = 0; i < render_ms.size(); ++i) j += fmt::format("{}{:.2f}", i ? ", " : "", render_ms[i]);
    j += "],\n \"latency_ms\": [";
    for (size_t i = 0; i < latencies_ms.size(); ++i) j += fmt::format("{}{:.2f}", i ? ", " : "", latencies_ms[i]);
    j += "]\n}\n";
    write_file_atomic(a.log, j);
  }
  return 0;
}

}  // namespace candela
