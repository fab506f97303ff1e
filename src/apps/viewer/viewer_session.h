// The viewer's private types: what the UI thread (viewer.cpp, viewer_input.cpp, viewer_panel.cpp) and the
// render thread (viewer_render.cpp) share. The two talk through `Shared` only: one mutex-guarded request /
// result pair and a queue of edit commands that run on the render thread against its `Session`.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "apps/viewer/viewer.h"
#include "film/film.h"
#include "film/image.h"
#include "render/frame_mirror.h"
#include "render/frame_renderer.h"
#include "scene/interaction.h"
#include "scene/scene.h"

namespace candela::viewer {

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
bool same_switches(const RenderOptions& a, const RenderOptions& b);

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
  std::optional<double> time_of_day;  // the sun's clock time once , or . moved it
  // Path tracing mode
  std::optional<Film> film;
  uint32_t spp = 0;
  bool path_dirty = true;
  Image last;
};

// An edit the UI queues (a light switched, a material painted, a screenshot): run on the render thread,
// before its next frame, with the request that was current when it was queued or later.
using Command = std::function<void(Session&, const Request&)>;

struct Shared {
  std::mutex m;
  std::condition_variable cv;
  Request req;
  uint64_t req_version = 0;
  bool quit = false;
  std::deque<Command> commands;
  Published out;
  std::string status = "loading the scene";
  std::string message;  // the last command's result, shown in the panel
  std::string error;    // a fatal error of the render thread
  std::vector<CameraDesc> cameras;
  std::vector<CameraPath> paths;
  bool ready = false;
};

void set_message(Shared& sh, std::string msg);

// The render thread (viewer_render.cpp): loads the scene, builds the frame renderer, then renders the
// latest request until sh.quit. A fatal error goes to sh.error (with sh.quit set).
void render_thread(Shared& sh, const ViewArgs& args);

// The edits behind the keys (viewer_render.cpp), run as commands on the render thread.
void toggle_light(Session& s, uint32_t l, bool on);
// The surface under film point (fx, fy) of the pose.
std::optional<SurfacePoint> pick(const Session& s, const Request& r, float fx, float fy);
// The light under film point (fx, fy): the area light hit by the pick ray, else the point or spot
// light nearest to the ray in angle (within 5 degrees) in front of the first surface. kInvalidId: none.
uint32_t pick_light(const Session& s, const Request& r, float fx, float fy);
// Screenshot: the frame the headless renderer gives for this pose, settings and edits (IGI: a fresh
// warm-up at the pose; path tracing: the samples so far), as EXR + PNG + the view JSON.
void screenshot(Shared& sh, Session& s, const Request& r, const std::string& dir, float exposure, const std::string& scene_path);

}  // namespace candela::viewer
