// The viewer's render thread: it owns the Session (scene, frame renderer, path tracer film), runs the
// edit commands the UI queues, and publishes one frame per request (IGI) or one path-tracing pass.
#include <algorithm>
#include <filesystem>
#include <fmt/format.h>

#include "apps/candela/distributed.h"
#include "apps/candela/view_state.h"
#include "apps/viewer/viewer_session.h"
#include "core/error.h"
#include "render/visibility.h"
#include "scene/loaders.h"

namespace candela::viewer {

bool same_switches(const RenderOptions& a, const RenderOptions& b) {
  const IgiSettings &x = a.igi, &y = b.igi;
  return a.width == b.width && a.height == b.height && x.vpl_paths == y.vpl_paths && x.vpl_pdf == y.vpl_pdf &&
         x.interleave == y.interleave && x.filter == y.filter && x.clamp_distance == y.clamp_distance &&
         x.alpha == y.alpha && x.refine == y.refine;
}

void set_message(Shared& sh, std::string msg) {
  std::lock_guard lock(sh.m);
  sh.message = std::move(msg);
}

namespace {

std::string next_shot(const std::string& dir) {
  for (int i = 0;; ++i) {
    const auto base = std::filesystem::path(dir) / fmt::format("shot-{:04d}", i);
    if (!std::filesystem::exists(base.string() + ".json")) return base.string();
  }
}

// Loads the scene and builds the frame renderer for the first request, telling the UI how far it got.
// False (with sh.error and sh.quit set) when that fails.
bool open_session(Shared& sh, const ViewArgs& args, Session& s) {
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
    return false;
  }
  return true;
}

// Waits for work and takes it: the current request into r, the queued edits into cmds. seen_version is
// the request version the next frame is for. False: quit.
bool take_work(Shared& sh, Session& s, uint64_t& seen_version, Request& r, std::deque<Command>& cmds) {
  std::unique_lock lock(sh.m);
  // Path mode idles once converged enough; everything else renders continuously
  sh.cv.wait(lock, [&] {
    return sh.quit || !sh.commands.empty() || sh.req_version != seen_version || sh.req.mode == Mode::Igi ||
           s.spp < 4096;
  });
  if (sh.quit) return false;
  r = sh.req;
  cmds.swap(sh.commands);
  if (sh.req_version != seen_version) s.path_dirty = true;
  seen_version = sh.req_version;
  if (!cmds.empty()) ++sh.req_version, seen_version = sh.req_version;  // edits: the next frame shows them
  return true;
}

// One IGI frame of the request into p, with the five lights the VPL PDF favours most.
void igi_frame(Session& s, const Request& r, Published& p) {
  p.image = s.fr->render_frame(r.pose);
  p.stats = s.fr->stats();
  const auto P = s.fr->light_pdf();
  std::vector<uint32_t> idx(P.size());
  for (uint32_t i = 0; i < idx.size(); ++i) idx[i] = i;
  const size_t k = std::min<size_t>(5, idx.size());
  std::partial_sort(idx.begin(), idx.begin() + long(k), idx.end(), [&](uint32_t a, uint32_t b) { return P[a] > P[b]; });
  for (size_t i = 0; i < k; ++i) p.top_lights.emplace_back(idx[i], P[idx[i]]);
}

// Progressive path tracing with the light BVH, one sample per pixel per pass: the next pass into the
// session's film (restarted when the view, an edit or the size changed), its image into p.
void path_pass(Session& s, const Request& r, Published& p) {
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

}  // namespace

void toggle_light(Session& s, uint32_t l, bool on) {
  s.fr->set_light_enabled(l, on);
  auto it = std::find(s.lights_off.begin(), s.lights_off.end(), l);
  if (!on && it == s.lights_off.end()) s.lights_off.push_back(l);
  if (on && it != s.lights_off.end()) s.lights_off.erase(it);
  s.path_dirty = true;
}

std::optional<SurfacePoint> pick(const Session& s, const Request& r, float fx, float fy) {
  Camera cam(r.pose, r.options.width, r.options.height);
  Hit hit = s.fr->accel().intersect(cam.generate_ray(fx, fy));
  if (!hit.valid()) return std::nullopt;
  return surface_point(s.scene, hit.mesh, hit.triangle, hit.u, hit.v);
}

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
  // Load the scene and build the frame renderer
  Session s;
  if (!open_session(sh, args, s)) return;
  uint64_t seen_version = ~0ull;
  while (true) {
    // Wait for a request or an edit
    Request r;
    std::deque<Command> cmds;
    if (!take_work(sh, s, seen_version, r, cmds)) return;
    try {
      // The edits, then the settings, then one frame (IGI) or pass (path tracing)
      for (auto& c : cmds) c(s, r);
      if (!same_switches(s.fr->options(), r.options)) s.fr->set_options(r.options);
      Published p;
      p.req_version = seen_version;
      if (r.mode == Mode::Igi && s.scene.infinite_lights.empty()) igi_frame(s, r, p);
      else path_pass(s, r, p);
      // Publish it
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
  v.edits.time_of_day = s.time_of_day;
  Image img;
  if (r.mode == Mode::Igi) {
    v.options.integrator = IntegratorKind::Igi;
    v.options.spp = 1;
    // The stable frame `render --view` gives (the one function both call), then the viewer's settings again
    RenderOptions o = r.options;
    o.igi.refine = false;
    s.fr->set_options(o);
    img = render_stable_frame(*s.fr, r.pose);
    s.fr->set_options(r.options);
  } else {
    v.options.integrator = IntegratorKind::Path;
    v.options.light_sampler = LightSamplerKind::Bvh;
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

}  // namespace candela::viewer
