// The viewer's input: SDL events and held keys into the camera, the switches and the request for the
// render thread, and the edits (L, R, C, K) queued as commands for it. Controls: docs/VIEWER.md.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <mutex>
#include <utility>

#include "apps/viewer/viewer_ui.h"
#include "imgui.h"
#include "imgui_impl_sdl.h"
#include "render/visibility.h"
#include "scene/daylight.h"

namespace candela::viewer {

void publish(Ui& ui) {
  if (!ui.have_pose) return;
  const CameraDesc pose = ui.fly.desc();
  Request& r = ui.sh.req;
  const bool changed =
      pose.eye != r.pose.eye || pose.target != r.pose.target || r.mode != ui.mode || !same_switches(r.options, ui.o);
  if (changed) {
    r.pose = pose;
    r.options = ui.o;
    r.mode = ui.mode;
    ++ui.sh.req_version;
    if (!ui.pending_input) ui.pending_input = Clock::now(), ui.pending_version = ui.sh.req_version;
    ui.sh.cv.notify_one();
  }
}

namespace {

// Queues an edit for the render thread, after the request with every input so far.
void push(Ui& ui, Command cmd) {
  std::lock_guard lock(ui.sh.m);
  publish(ui);
  ui.sh.commands.push_back(std::move(cmd));
  if (!ui.pending_input) ui.pending_input = Clock::now(), ui.pending_version = ui.sh.req_version + 1;
  ui.sh.cv.notify_one();
}

// The film point under the mouse
std::pair<float, float> film_point(const Ui& ui, int mx, int my) {
  int ww, wh;
  SDL_GetWindowSize(ui.window, &ww, &wh);
  return std::pair{(float(mx) + 0.5f) * float(ui.o.width) / float(ww), (float(my) + 0.5f) * float(ui.o.height) / float(wh)};
}

// L: the light under film point (fx, fy) on or off.
Command switch_light(Shared& sh, float fx, float fy) {
  return [&sh, fx, fy](Session& s, const Request& r) {
    const uint32_t l = pick_light(s, r, fx, fy);
    if (l == kInvalidId) return set_message(sh, "no light under the cursor");
    const bool on = !s.fr->light_enabled(l);
    toggle_light(s, l, on);
    set_message(sh, fmt::format("light {} {}", l, on ? "on" : "off"));
  };
}

// R: the lights the eye sees switched off, or (pressed again) those lights on again.
Command switch_room_lights(Shared& sh) {
  return [&sh](Session& s, const Request& r) {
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
  };
}

// , and .: the sun half an hour earlier or later (a sun placed by date and time: its sky follows).
Command shift_time_of_day(Shared& sh, double hours) {
  return [&sh, hours](Session& s, const Request&) {
    if (!s.scene.daylight) return set_message(sh, "no time of day: the scene's sun is not placed by date and time");
    const double t = std::clamp(s.scene.daylight->place.local_hours + hours, 0.0, 24.0);
    s.fr->set_time_of_day(t);
    s.time_of_day = t;
    s.path_dirty = true;
    const Vec3f d = std::get<DistantLight>(s.scene.lights[s.scene.daylight->sun]).direction;
    set_message(sh, fmt::format("sun at {} ({:.1f} degrees up)", clock_text(t),
                                std::asin(std::clamp(double(d.y), -1.0, 1.0)) * 180 / kPiD));
  };
}

// C: the material under film point (fx, fy) painted with color.
Command paint_material(Shared& sh, float fx, float fy, const Vec3f& color) {
  return [&sh, fx, fy, color](Session& s, const Request& r) {
    auto sp = pick(s, r, fx, fy);
    if (!sp) return set_message(sh, "no surface under the cursor");
    s.fr->set_material_color(sp->material, color);
    auto it = std::find_if(s.material_colors.begin(), s.material_colors.end(),
                           [&](const auto& mc) { return mc.first == sp->material; });
    if (it != s.material_colors.end()) it->second = color;
    else s.material_colors.emplace_back(sp->material, color);
    s.path_dirty = true;
    set_message(sh, fmt::format("material {} '{}' painted", sp->material, s.scene.materials[sp->material].name));
  };
}

// One key press (once the pose is known): cameras, path playing and scrubbing, switches, edits.
void handle_key(Ui& ui, SDL_Keycode k) {
  RenderOptions& o = ui.o;
  int mx, my;
  SDL_GetMouseState(&mx, &my);
  auto [fx, fy] = film_point(ui, mx, my);
  if (k == SDLK_ESCAPE) ui.quit = true;
  else if (k == SDLK_TAB) ui.panel = !ui.panel;
  else if (k >= SDLK_1 && k <= SDLK_9 && size_t(k - SDLK_1) < ui.cameras.size()) {
    ui.fly = Fly::from(ui.cameras[size_t(k - SDLK_1)]);
    ui.playing = false;
  } else if (k == SDLK_SPACE && !ui.paths.empty()) ui.playing = !ui.playing;
  else if ((k == SDLK_LEFTBRACKET || k == SDLK_RIGHTBRACKET) && !ui.paths.empty()) {
    const CameraPath& p = ui.paths[size_t(ui.path_index)];
    ui.path_time = std::clamp(ui.path_time + (k == SDLK_RIGHTBRACKET ? 1.0 : -1.0), 0.0, double(p.duration()));
    ui.fly = Fly::from(p.at(p.start_time() + float(ui.path_time)));
  } else if (k == SDLK_f) o.igi.filter = !o.igi.filter;
  else if (k == SDLK_i) o.igi.vpl_pdf = o.igi.vpl_pdf == VplPdf::Importance ? VplPdf::Power : VplPdf::Importance;
  else if (k == SDLK_m) ui.mode = ui.mode == Mode::Igi ? Mode::Path : Mode::Igi;
  else if (k == SDLK_l) push(ui, switch_light(ui.sh, fx, fy));
  else if (k == SDLK_r) push(ui, switch_room_lights(ui.sh));
  else if (k == SDLK_COMMA || k == SDLK_PERIOD) push(ui, shift_time_of_day(ui.sh, k == SDLK_PERIOD ? 0.5 : -0.5));
  else if (k == SDLK_c) push(ui, paint_material(ui.sh, fx, fy, Vec3f(ui.paint[0], ui.paint[1], ui.paint[2])));
  else if (k == SDLK_k || k == SDLK_F12) {
    const std::string dir = ui.a.screenshot_dir, scene = ui.a.scene;
    const float exposure = ui.a.exposure;
    {
      std::lock_guard lock(ui.sh.m);
      ui.sh.message = "taking a screenshot...";
    }
    Shared& sh = ui.sh;
    push(ui, [&sh, dir, scene, exposure](Session& s, const Request& r) { screenshot(sh, s, r, dir, exposure, scene); });
  }
}

}  // namespace

void handle_events(Ui& ui) {
  SDL_Event e;
  ImGuiIO& io = ImGui::GetIO();
  while (SDL_PollEvent(&e)) {
    ImGui_ImplSDL2_ProcessEvent(&e);
    if (e.type == SDL_QUIT) ui.quit = true;
    if (e.type == SDL_WINDOWEVENT && e.window.event == SDL_WINDOWEVENT_CLOSE) ui.quit = true;
    if (e.type == SDL_MOUSEWHEEL && !io.WantCaptureMouse) ui.speed = std::clamp(ui.speed * std::pow(1.25f, float(e.wheel.y)), 0.05f, 200.0f);
    if (e.type == SDL_MOUSEBUTTONDOWN && !io.WantCaptureMouse && (e.button.button == SDL_BUTTON_LEFT || e.button.button == SDL_BUTTON_RIGHT))
      ui.looking = true;
    if (e.type == SDL_MOUSEBUTTONUP) ui.looking = false;
    if (e.type == SDL_MOUSEMOTION && ui.looking && ui.have_pose) {
      ui.fly.yaw -= 0.004f * float(e.motion.xrel);
      ui.fly.pitch = std::clamp(ui.fly.pitch - 0.004f * float(e.motion.yrel), -1.55f, 1.55f);
      ui.playing = false;
    }
    if (e.type == SDL_KEYDOWN && !io.WantCaptureKeyboard && ui.have_pose) handle_key(ui, e.key.keysym.sym);
  }
}

void move_camera(Ui& ui, float dt) {
  // Walking: WASD / arrows, Q / E down and up, Shift faster
  if (ui.have_pose && !ImGui::GetIO().WantCaptureKeyboard) {
    const Uint8* keys = SDL_GetKeyboardState(nullptr);
    Vec3f move(0.0f);
    if (keys[SDL_SCANCODE_W] || keys[SDL_SCANCODE_UP]) move += ui.fly.forward();
    if (keys[SDL_SCANCODE_S] || keys[SDL_SCANCODE_DOWN]) move -= ui.fly.forward();
    if (keys[SDL_SCANCODE_D] || keys[SDL_SCANCODE_RIGHT]) move += ui.fly.right();
    if (keys[SDL_SCANCODE_A] || keys[SDL_SCANCODE_LEFT]) move -= ui.fly.right();
    if (keys[SDL_SCANCODE_E]) move += Vec3f(0, 1, 0);
    if (keys[SDL_SCANCODE_Q]) move -= Vec3f(0, 1, 0);
    if (!is_black(move)) {
      const float boost = (keys[SDL_SCANCODE_LSHIFT] || keys[SDL_SCANCODE_RSHIFT]) ? 4.0f : 1.0f;
      ui.fly.eye += normalize(move) * (ui.speed * boost * dt);
      ui.playing = false;
    }
  }
  // Playing the camera path (Space)
  if (ui.playing && !ui.paths.empty()) {
    const CameraPath& p = ui.paths[size_t(ui.path_index)];
    ui.path_time += double(dt);
    if (ui.path_time > double(p.duration())) ui.path_time = 0;
    ui.fly = Fly::from(p.at(p.start_time() + float(ui.path_time)));
  }
}

}  // namespace candela::viewer
