#include "render/frame_mirror.h"

#include <tbb/parallel_for.h>

#include <functional>
#include <string>
#include <type_traits>

#include "core/error.h"
#include "core/fpmode.h"
#include "integrators/path/path.h"
#include "render/wire.h"

namespace candela {

namespace {

enum class Op : uint32_t { Init = 1, Frame, Light, Material, Options, Reset, PathPass, Quit, TimeOfDay };

void put_pose(WireWriter& w, const CameraDesc& c) {
  w.put_string(c.name);
  w.put(c.eye);
  w.put(c.target);
  w.put(c.up);
  w.put(c.vfov_degrees);
}

CameraDesc get_pose(WireReader& r) {
  CameraDesc c;
  c.name = r.get_string();
  c.eye = r.get<Vec3f>();
  c.target = r.get<Vec3f>();
  c.up = r.get<Vec3f>();
  c.vfov_degrees = r.get<float>();
  return c;
}

// What the frame loop and the path passes read of the options, field by field
void put_options(WireWriter& w, const RenderOptions& o) {
  w.put(o.width);
  w.put(o.height);
  w.put(o.tile_size);
  w.put(o.seed);
  w.put(o.max_depth);
  w.put(o.packet_width);
  w.put(o.cache);
  // The IGI settings in visit_igi_fields' order
  visit_igi_fields(o.igi, [&w](const auto& v, const IgiField&) { w.put(v); });  // an enum as its integer
}

RenderOptions get_options(WireReader& r, TileFarm* farm) {
  RenderOptions o;
  o.width = r.get<int>();
  o.height = r.get<int>();
  o.tile_size = r.get<int>();
  o.seed = r.get<uint64_t>();
  o.max_depth = r.get<int>();
  o.packet_width = r.get<int>();
  o.cache = r.get<LightCacheSettings>();
  visit_igi_fields(o.igi, [&r](auto& v, const IgiField&) { v = r.get<std::decay_t<decltype(v)>>(); });
  o.integrator = IntegratorKind::Igi;
  o.farm = farm;
  return o;
}

// A call of the server's mirror to the workers (nothing without a farm): the operation, then its arguments
void mirror(TileFarm* farm, Op op, const std::function<void(WireWriter&)>& args = {}) {
  if (!farm) return;
  WireWriter w;
  w.put(op);
  if (args) args(w);
  TileFarm::Bytes b = w.take();
  farm->broadcast(b, true);
}

}  // namespace

FrameMirror::FrameMirror(Scene& scene, const RenderOptions& options, TileFarm* farm)
    : scene_(&scene), farm_(farm && farm->distributed() ? farm : nullptr) {
  RenderOptions o = options;
  o.farm = farm_;
  mirror(farm_, Op::Init, [&](WireWriter& w) { put_options(w, o); });
  fr_ = std::make_unique<FrameRenderer>(scene, o);
}

FrameMirror::~FrameMirror() {
  mirror(farm_, Op::Quit);
}

const Image& FrameMirror::render_frame(const CameraDesc& pose) {
  mirror(farm_, Op::Frame, [&](WireWriter& w) { put_pose(w, pose); });
  return fr_->render_frame(pose);
}

// Each call is checked before it is sent: what fails here must not fail on the workers after them.
void FrameMirror::set_light_enabled(uint32_t light, bool on) {
  if (light >= scene_->lights.size()) throw_user_error("light {}: the scene has {} lights", light, scene_->lights.size());
  mirror(farm_, Op::Light, [&](WireWriter& w) {
    w.put(light);
    w.put(on);
  });
  fr_->set_light_enabled(light, on);
  bvh_.reset();
}

void FrameMirror::set_material_color(uint32_t material, const Vec3f& color) {
  if (material >= scene_->materials.size())
    throw_user_error("material {}: the scene has {} materials", material, scene_->materials.size());
  mirror(farm_, Op::Material, [&](WireWriter& w) {
    w.put(material);
    w.put(color);
  });
  fr_->set_material_color(material, color);
}

void FrameMirror::set_time_of_day(double hours) {
  if (!scene_->daylight) throw_user_error("{}: the scene's sun is not placed by date and time", scene_->source);
  if (!(hours >= 0 && hours <= 24)) throw_user_error("{}: time of day {} is outside [0, 24] hours", scene_->source, hours);
  mirror(farm_, Op::TimeOfDay, [&](WireWriter& w) { w.put(hours); });
  fr_->set_time_of_day(hours);
  bvh_.reset();
}

void FrameMirror::set_options(const RenderOptions& options) {
  validate_igi_settings(options.igi);
  RenderOptions o = options;
  o.farm = farm_;
  mirror(farm_, Op::Options, [&](WireWriter& w) { put_options(w, o); });
  fr_->set_options(o);
}

void FrameMirror::reset() {
  mirror(farm_, Op::Reset);
  fr_->reset();
}

void FrameMirror::path_pass(const CameraDesc& pose, const RenderOptions& options, uint32_t spp, Film& film) {
  mirror(farm_, Op::PathPass, [&](WireWriter& w) {
    put_pose(w, pose);
    put_options(w, options);
    w.put(spp);
  });
  path_tiles(pose, options, spp, film);
}

void FrameMirror::path_tiles(const CameraDesc& pose, const RenderOptions& o, uint32_t spp, Film& film) {
  if (!bvh_) bvh_.emplace(create_light_sampler(LightSamplerKind::Bvh, *scene_));
  Camera cam(pose, o.width, o.height);
  IntegratorSettings is;
  is.max_depth = o.max_depth;
  is.seed = o.seed;
  is.packet_width = o.packet_width != 0 ? o.packet_width : (Accel::native_packet_width() >= 16 ? 16 : 8);
  RenderContext ctx{*scene_, fr_->accel(), cam, *bvh_, is};
  PathIntegrator path(ctx);
  const auto tiles = make_tiles(o.width, o.height, o.tile_size);
  // Distributed, a tile's pixels go to the worker and come back; in one process they render in place
  ThreadFarm local;
  TileFarm& farm = farm_or_local(farm_, local);
  const bool ship = farm.distributed();
  farm.run(
      tiles.size(), [&](size_t i) { return film.tile_bytes(tiles[i]); },
      [&](size_t i, std::span<const std::byte> in) {
        enable_flush_to_zero();
        if (ship) film.set_tile_bytes(tiles[i], in);
        RayCounters rc(0);
        path.render_tile(tiles[i], spp, spp + 1, film, rc);
        return ship ? film.tile_bytes(tiles[i]) : Bytes{};
      },
      [&](size_t i, std::span<const std::byte> out) {
        if (ship) film.set_tile_bytes(tiles[i], out);
      },
      [] { return false; });
}

void FrameMirror::follow(Scene& scene, TileFarm& farm) {
  FrameMirror m;
  m.scene_ = &scene;
  m.farm_ = nullptr;  // a worker only applies what it receives (its frames still use the farm below)
  std::optional<Film> film;
  while (true) {
    TileFarm::Bytes b;
    farm.broadcast(b, true);
    WireReader r(b);
    switch (r.get<Op>()) {
      case Op::Init:
        m.fr_ = std::make_unique<FrameRenderer>(scene, get_options(r, &farm));
        break;
      case Op::Frame:
        CANDELA_CHECK(m.fr_);
        m.fr_->render_frame(get_pose(r));
        break;
      case Op::Light: {
        const uint32_t l = r.get<uint32_t>();
        m.fr_->set_light_enabled(l, r.get<bool>());
        m.bvh_.reset();
        break;
      }
      case Op::Material: {
        const uint32_t mat = r.get<uint32_t>();
        m.fr_->set_material_color(mat, r.get<Vec3f>());
        break;
      }
      case Op::Options:
        m.fr_->set_options(get_options(r, &farm));
        break;
      case Op::TimeOfDay:
        m.fr_->set_time_of_day(r.get<double>());
        m.bvh_.reset();
        break;
      case Op::Reset:
        m.fr_->reset();
        break;
      case Op::PathPass: {
        const CameraDesc pose = get_pose(r);
        const RenderOptions o = get_options(r, &farm);
        const uint32_t spp = r.get<uint32_t>();
        if (!film || film->width() != o.width || film->height() != o.height) film.emplace(o.width, o.height);
        m.farm_ = &farm;  // the pass's tiles run on the farm
        m.path_tiles(pose, o, spp, *film);
        m.farm_ = nullptr;
        break;
      }
      case Op::Quit:
        return;
      default:
        throw std::runtime_error("FrameMirror: an unknown call from the server");
    }
  }
}

}  // namespace candela
