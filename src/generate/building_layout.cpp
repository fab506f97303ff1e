// The building generator's layout (generator.h): the office block's storeys (slabs, lobby, outer walls),
// wings (corridor, rooms with their doors and windows, partitions), the stair tower, and the conference
// hall. Rooms are planned from the layout's stream and furnished from their own (building_furnish.cpp).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "generate/generator.h"

namespace candela::generator {

void Generator::build_offices() {
  // Parameters and the block's dimensions
  check_office_params();
  set_office_layout();
  const bool tower = p_.storeys > 1;
  uint32_t tower_space = 0;
  if (tower) tower_space = add_tower_space();

  // Storeys: the shell and lobby, then each wing's corridor and rooms
  std::vector<std::vector<RoomPlan>> first_storey_rooms;
  for (int k = 0; k < p_.storeys; ++k) {
    group_ = k;
    const float y = float(k) * p_.storey_height;
    const uint32_t lobby_space = build_storey_shell(k, y, tower, tower_space);
    for (int w = 0; w < p_.wings; ++w) build_wing(k, w, y, lobby_space, first_storey_rooms);
    if (p_.daylight.enabled) build_outer_walls(y);
  }

  // The stair tower, cameras and walkthroughs
  if (tower) build_tower();
  group_ = 0;
  add_office_cameras(first_storey_rooms.at(0), tower);
  add_office_paths(first_storey_rooms.at(0), tower);
}

void Generator::check_office_params() const {
  const BuildingParams& p = p_;
  if (p.storeys < 1 || p.storeys > 100 || p.wings < 1 || p.wings > 100 || p.rooms_per_side < 1 || p.rooms_per_side > 1000)
    throw_user_error("building: storeys, wings and rooms per side must be at least 1 (and at most 100, 100, 1000)");
  if (!(p.room_width >= 2.5f && p.room_depth >= 4.0f && p.corridor_width >= 1.5f && p.storey_height >= 2.8f))
    throw_user_error("building: rooms must be at least 2.5 m wide and 4 m deep, corridors 1.5 m, storeys 2.8 m");
}

void Generator::set_office_layout() {
  const BuildingParams& p = p_;
  const float H = p.storey_height, t = kWall, Dr = p.room_depth, Wc = p.corridor_width;
  Hc_ = H - kSlab;
  x0_ = 2 * t + kLobbyW;
  row_len_ = float(p.rooms_per_side) * p.room_width;
  X_ = x0_ + row_len_ + t;
  pitch_ = 2 * Dr + 3 * t + Wc;
  Z_ = t + float(p.wings) * pitch_;
  lobby_x_ = t + kLobbyW / 2;
  tower_len_ = 2 * kLanding + kFlightRun;
  // The tower stands west of the lobby, level with wing 0's corridor.
  tower_z_ = t + Dr + t + Wc / 2 - (kLaneW + kDivider / 2);
}

uint32_t Generator::add_tower_space() {
  Space s;
  s.name = "stairs";
  s.kind = SpaceKind::Stairs;
  s.storey = -1;
  s.bounds.lo = {-tower_len_, 0, tower_z_};
  s.bounds.hi = {0, float(p_.storeys) * p_.storey_height - kSlab, tower_z_ + 2 * kLaneW + kDivider};
  return add_space(s);
}

uint32_t Generator::build_storey_shell(int k, float y, bool tower, uint32_t tower_space) {
  const BuildingParams& p = p_;
  const float t = kWall, Dr = p.room_depth, Wc = p.corridor_width;
  // Slabs: the floor (ground only; upper floors are the slab above the storey below) and ceiling.
  if (k == 0) Geo::box(mesh(stairs_), {0, -kSlab, 0}, {X_, 0, Z_});
  Geo::box(mesh(ceiling_), {0, y + Hc_, 0}, {X_, y + p.storey_height, Z_});
  Geo::box(mesh(floor_), {t, y, t}, {X_ - t, y + 0.005f, Z_ - t});  // carpet
  // Lobby
  Space lobby;
  lobby.name = fmt::format("s{}-lobby", k);
  lobby.kind = SpaceKind::Lobby;
  lobby.storey = k;
  lobby.bounds.lo = {t, y, t};
  lobby.bounds.hi = {t + kLobbyW, y + Hc_, Z_ - t};
  const uint32_t lobby_space = add_space(lobby);
  if (tower) join(lobby_space, tower_space);
  // Outer walls: west (with the stair door), east, north (z = 0), south (z = Z_). With daylight the last
  // three come once the rooms, and so their windows, are known (build_outer_walls).
  std::vector<Opening> west;
  if (tower) west.push_back({tower_z_ + 0.15f, tower_z_ + 0.15f + kDoorW, y, y + kDoorH});
  wall(false, 0, Z_, 0, t, y, y + Hc_, west, wall_);
  if (!p.daylight.enabled) {
    wall(false, 0, Z_, X_ - t, X_, y, y + Hc_, {}, wall_);
    wall(true, t, X_ - t, 0, t, y, y + Hc_, {}, wall_);
    wall(true, t, X_ - t, Z_ - t, Z_, y, y + Hc_, {}, wall_);
  }
  for (float z = t + 2.0f; z < Z_ - t - 1.0f; z += p.corridor_light_spacing)
    point_light({lobby_x_, 0, z}, y + Hc_, rng_.uniform(1.0f, 2.0f));
  // The lobby's east wall, open where the corridors meet it
  std::vector<Opening> junctions;
  for (int w = 0; w < p.wings; ++w) {
    const float zc0 = t + float(w) * pitch_ + Dr + t;
    junctions.push_back({zc0, zc0 + Wc, y, y + Hc_});
  }
  wall(false, t, Z_ - t, t + kLobbyW, x0_, y, y + Hc_, junctions, wall_);
  return lobby_space;
}

void Generator::build_wing(int k, int w, float y, uint32_t lobby_space,
                           std::vector<std::vector<RoomPlan>>& first_storey_rooms) {
  const BuildingParams& p = p_;
  const float t = kWall, Dr = p.room_depth, Wc = p.corridor_width;
  const float zb = t + float(w) * pitch_;
  const float zc0 = zb + Dr + t, zc1 = zc0 + Wc;
  // The corridor and its lights
  Space corr;
  corr.name = fmt::format("s{}-w{}-corridor", k, w);
  corr.kind = SpaceKind::Corridor;
  corr.storey = k;
  corr.bounds.lo = {t + kLobbyW, y, zc0};
  corr.bounds.hi = {X_ - t, y + Hc_, zc1};
  const uint32_t corr_space = add_space(corr);
  join(corr_space, lobby_space);
  for (float x = x0_ + 1.5f; x < X_ - t - 0.5f; x += p.corridor_light_spacing)
    point_light({x, 0, (zc0 + zc1) / 2}, y + Hc_, rng_.uniform(1.0f, 2.0f));
  // Back wall between this wing's north rooms and the next wing's south rooms
  if (w + 1 < p.wings) wall(true, x0_ - t, X_ - t, zb + pitch_ - t, zb + pitch_, y, y + Hc_, {}, wall_);
  // The rooms south of the corridor, then north
  for (int side = 0; side < 2; ++side) {
    std::vector<RoomPlan> plans = build_room_row(k, w, side, y, corr_space);
    if (k == 0 && w == 0 && side == 0) first_storey_rooms.push_back(plans);
  }
}

std::vector<Generator::RoomPlan> Generator::build_room_row(int k, int w, int side, float y, uint32_t corr_space) {
  const BuildingParams& p = p_;
  const float t = kWall, Dr = p.room_depth, Wc = p.corridor_width;
  const float zb = t + float(w) * pitch_;
  const float zc0 = zb + Dr + t, zc1 = zc0 + Wc;
  const bool north = side == 1;
  const float rz0 = north ? zc1 + t : zb, rz1 = rz0 + Dr;
  // Room widths: jittered, summing to the corridor's length
  std::vector<float> widths(size_t(p.rooms_per_side));
  float sum = 0;
  for (float& wd : widths) sum += (wd = rng_.uniform(0.7f, 1.3f));
  // Plan each room; the partitions between them; the room's space
  std::vector<RoomPlan> plans;
  float px = x0_;
  std::vector<Opening> corridor_wall;
  for (int r = 0; r < p.rooms_per_side; ++r) {
    const float pw = widths[size_t(r)] / sum * row_len_;
    RoomPlan rp = plan_room(k, w, north, r, px, pw, rz0, rz1);
    const float da = rp.x0 + rp.door_u;
    corridor_wall.push_back({da, da + kDoorW, y, y + kDoorH});
    if (rp.window) corridor_wall.push_back({rp.window_a, rp.window_b, y + 1.0f, y + 2.1f});
    if (r + 1 < p.rooms_per_side) wall(false, rz0, rz1, px + pw - t / 2, px + pw + t / 2, y, y + Hc_, {}, wall_);
    Space rs;
    rs.name = fmt::format("s{}-w{}-{}{}", k, w, north ? "n" : "s", r);
    rs.kind = SpaceKind::Room;
    rs.storey = k;
    rs.bounds.lo = {rp.x0, y, rz0};
    rs.bounds.hi = {rp.x1, y + Hc_, rz1};
    rs.door_closed = rp.closed;
    rs.window = rp.window;
    rs.lights_off = rp.off;
    rp.space = add_space(rs);
    if (!rp.closed || rp.window) join(rp.space, corr_space);
    plans.push_back(rp);
    px += pw;
  }
  // The corridor wall with the doors and windows
  const float wz0 = north ? zc1 : zc0 - t;
  wall(true, x0_ - t, X_ - t, wz0, wz0 + t, y, y + Hc_, corridor_wall, wall_);
  // Furniture
  for (size_t r = 0; r < plans.size(); ++r) {
    // Each room's own stream: switching its lights off (or any other room's) changes no furniture.
    const Rng layout = rng_;
    rng_ = Rng(hash_values(seed_, uint64_t(k), uint64_t(w), uint64_t(side), uint64_t(r)));
    plans[r].shelves_u = furnish(plans[r], y, wz0);
    rng_ = layout;
  }
  // Windows in the outer walls, clear of the bookcases
  if (p.daylight.enabled) plan_outer_windows(w, side, y, plans);
  return plans;
}

Generator::RoomPlan Generator::plan_room(int k, int w, bool north, int r, float px, float pw, float rz0, float rz1) {
  const BuildingParams& p = p_;
  const float t = kWall;
  RoomPlan rp;
  rp.x0 = px + (r > 0 ? t / 2 : 0);
  rp.x1 = px + pw - (r + 1 < p.rooms_per_side ? t / 2 : 0);
  rp.z0 = rz0;
  rp.z1 = rz1;
  rp.north = north;
  const float rw = rp.x1 - rp.x0;
  rp.door_u = rng_.uniform(0.3f, rw - 0.3f - kDoorW);
  rp.closed = rng_.chance(p.closed_share);
  rp.window = rng_.chance(p.window_share) && rw > 2.9f;
  rp.off = rng_.chance(p.lights_off_share);
  // Fixed roles on the ground floor's first corridor: room 0 (south) is an open, lit office with
  // a window (the "office" camera), room 1 (south) a closed, lit room without windows.
  if (k == 0 && w == 0 && !north && r == 0) rp.closed = false, rp.window = rw > 2.9f, rp.off = false;
  if (k == 0 && w == 0 && !north && r == 1) rp.closed = true, rp.window = false, rp.off = false;
  if (rp.window) {
    // The window sits on the side of the door with more room.
    const float left = rp.door_u, right = rw - rp.door_u - kDoorW;
    const float ww = std::min(2.0f, std::max(left, right) - 0.6f);
    if (ww < 0.8f) {
      rp.window = false;
    } else if (left > right) {
      rp.window_a = rp.x0 + (left - ww) / 2;
    } else {
      rp.window_a = rp.x0 + rp.door_u + kDoorW + (right - ww) / 2;
    }
    rp.window_b = rp.window_a + ww;
  }
  return rp;
}

// The stair tower: two flights per storey (lane 0 up to the half landing, lane 1 up to the next storey's
// landing), a divider between the lanes, a light over every landing.
void Generator::build_tower() {
  group_ = -1;
  const float H = p_.storey_height, t = kWall;
  const int n = p_.storeys;
  const float zt0 = tower_z_, zt1 = tower_z_ + 2 * kLaneW + kDivider, top = float(n) * H;
  const float xw = -tower_len_;
  Geo::box(mesh(stairs_), {xw - t, -kSlab, zt0 - t}, {0, 0, zt1 + t});
  Geo::box(mesh(stairs_), {xw - t, top - kSlab, zt0 - t}, {0, top, zt1 + t});
  wall(false, zt0 - t, zt1 + t, xw - t, xw, -kSlab, top, {}, wall_);
  wall(true, xw - t, 0, zt0 - t, zt0, -kSlab, top, {}, wall_);
  wall(true, xw - t, 0, zt1, zt1 + t, -kSlab, top, {}, wall_);
  Geo::box(mesh(wall_), {xw + kLanding, 0, zt0 + kLaneW}, {-kLanding, top - kSlab, zt0 + kLaneW + kDivider});
  const float rise = H / 2 / float(kSteps), run = kFlightRun / float(kSteps);
  for (int k = 0; k < n; ++k) {
    const float y = float(k) * H;
    if (k > 0) Geo::box(mesh(stairs_), {-kLanding, y - kSlab, zt0}, {0, y, zt1});
    point_light({-kLanding / 2, 0, (zt0 + zt1) / 2}, y + Hc_, rng_.uniform(0.8f, 1.5f));
    if (k + 1 == n) break;
    const float ym = y + H / 2;
    Geo::box(mesh(stairs_), {xw, ym - kSlab, zt0}, {xw + kLanding, ym, zt1});
    point_light({xw + kLanding / 2, 0, (zt0 + zt1) / 2}, ym + Hc_ - 0.3f, rng_.uniform(0.8f, 1.5f));
    for (int i = 0; i < kSteps; ++i) {
      // Flight 1 (lane 0, going west) and flight 2 (lane 1, going east)
      const float a1 = -kLanding - float(i + 1) * run;
      Geo::box(mesh(stairs_), {a1, y + float(i + 1) * rise - 0.25f, zt0}, {a1 + run, y + float(i + 1) * rise, zt0 + kLaneW});
      const float a2 = xw + kLanding + float(i) * run;
      Geo::box(mesh(stairs_), {a2, ym + float(i + 1) * rise - 0.25f, zt1 - kLaneW}, {a2 + run, ym + float(i + 1) * rise, zt1});
    }
  }
}

// ---- The conference hall ----
void Generator::build_hall() {
  const float t = kWall, W = 30.0f, D = 20.0f, Hh = 4.0f;
  group_ = 0;
  Space s;
  s.name = "hall";
  s.kind = SpaceKind::Hall;
  s.bounds.lo = {t, 0, t};
  s.bounds.hi = {t + W, Hh, t + D};
  add_space(s);
  Geo::box(mesh(stairs_), {0, -kSlab, 0}, {W + 2 * t, 0, D + 2 * t});
  Geo::box(mesh(floor_), {t, 0, t}, {t + W, 0.005f, t + D});
  Geo::box(mesh(ceiling_), {0, Hh, 0}, {W + 2 * t, Hh + kSlab, D + 2 * t});
  wall(false, 0, D + 2 * t, 0, t, 0, Hh, {}, wall_);
  wall(false, 0, D + 2 * t, W + t, W + 2 * t, 0, Hh, {}, wall_);
  wall(true, t, W + t, 0, t, 0, Hh, {}, wall_);
  wall(true, t, W + t, D + t, D + 2 * t, 0, Hh, {}, wall_);
  // Panels over the whole ceiling, one radiance per row of fixtures
  const float px = W / float(p_.hall_panels_x), pz = D / float(p_.hall_panels_z);
  for (int j = 0; j < p_.hall_panels_z; ++j)
    ceiling_panels(t, t + W, t + float(j) * pz, t + float(j + 1) * pz, Hh, std::max(px, 0.5f), panel_radiance(),
                   fmt::format("hall row {}", j));
  // Stage at the east end with spots on it
  Geo::box(mesh(desk_), {t + W - 4.0f, 0, t + 3.0f}, {t + W, 0.4f, t + D - 3.0f});
  Geo::box(mesh(desk_), {t + W - 2.5f, 0.4f, t + D / 2 - 0.4f}, {t + W - 2.0f, 1.5f, t + D / 2 + 0.4f});  // lectern
  Geo::box(mesh(paper_), {t + W - 0.05f, 1.0f, t + 4.0f}, {t + W, 3.6f, t + D - 4.0f});                 // screen
  for (int i = 0; i < p_.hall_spots; ++i) {
    SpotLight sp;
    const float z = t + 4.0f + (D - 8.0f) * (float(i) + 0.5f) / float(p_.hall_spots);
    sp.position = {t + W - 6.0f, Hh - 0.4f, z};
    sp.direction = normalize(Vec3f(t + W - 2.0f, 0.4f, z) - sp.position);
    sp.intensity = Vec3f(1.0f, 0.9f, 0.75f) * rng_.uniform(8.0f, 12.0f);
    sp.cos_outer = std::cos(30.0f * kPi / 180.0f);
    sp.cos_inner = std::cos(15.0f * kPi / 180.0f);
    b_.scene.lights.emplace_back(sp);
    Geo::prism(mesh(lamp_), sp.position + Vec3f(0, 0.05f, 0), {0, 0.35f, 0}, 0.08f, 12);
  }
  // Rows of tables facing the stage, a chair behind each seat
  for (float x = t + 3.0f; x < t + W - 7.0f; x += 2.2f)
    for (int side = 0; side < 2; ++side) {
      const float za = side == 0 ? t + 2.0f : t + D / 2 + 1.0f, zb = side == 0 ? t + D / 2 - 1.0f : t + D - 2.0f;
      Geo::box(mesh(desk_), {x, 0.72f, za}, {x + 0.6f, 0.75f, zb});
      Geo::box(mesh(metal_), {x + 0.05f, 0, za + 0.1f}, {x + 0.1f, 0.72f, za + 0.15f});
      Geo::box(mesh(metal_), {x + 0.05f, 0, zb - 0.15f}, {x + 0.1f, 0.72f, zb - 0.1f});
      for (float z = za + 0.4f; z < zb - 0.3f; z += 0.75f) {
        chair({x - 0.45f, 0, z}, -kPi / 2 + rng_.uniform(-0.3f, 0.3f));
        Geo::box_yaw(mesh(paper_), {x + 0.3f, 0.752f, z}, {0.105f, 0.001f, 0.148f}, rng_.uniform(-0.5f, 0.5f));
      }
    }
  camera("hall", {t + 1.0f, kEye + 0.3f, t + 1.0f}, {t + W - 2.0f, 1.0f, t + D / 2});
  camera("front", {t + W - 5.0f, kEye, t + D / 2}, {t + 2.0f, 1.2f, t + D / 2});
  path("walk", {Vec3f(t + 1.5f, kEye, t + D / 2), Vec3f(t + W - 5.5f, kEye, t + D / 2), Vec3f(t + W - 5.5f, kEye, t + D - 1.5f)});
}

}  // namespace candela::generator
