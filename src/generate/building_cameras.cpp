// The building generator's cameras and walkthroughs (generator.h): named views and camera paths at
// walking speed through the office block.
#include <algorithm>
#include <cmath>

#include "generate/generator.h"

namespace candela::generator {

void Generator::camera(const std::string& name, const Vec3f& eye, const Vec3f& target) {
  CameraDesc c;
  c.name = name;
  c.eye = eye;
  c.target = target;
  c.vfov_degrees = 60.0f;
  b_.scene.cameras.push_back(c);
}

// A path through the waypoints at walking speed, looking where it goes.
void Generator::path(const std::string& name, const std::vector<Vec3f>& points) {
  CameraPath cp;
  cp.name = name;
  cp.vfov_degrees = 60.0f;
  float time = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (i > 0) time += std::max(length(points[i] - points[i - 1]) / kWalk, 0.1f);
    // Look along the path; at a corner, halfway between the way in and the way out.
    auto heading = [&](size_t from, size_t to) {
      const Vec3f d = points[to] - points[from];
      return normalize(Vec3f(d.x, 0.4f * d.y, d.z));
    };
    Vec3f dir = i + 1 < points.size() ? heading(i, i + 1) : heading(i - 1, i);
    if (i > 0 && i + 1 < points.size()) {
      const Vec3f mid = heading(i - 1, i) + heading(i, i + 1);
      if (length(mid) > 0.3f) dir = normalize(mid);
    }
    cp.keys.push_back({time, points[i], points[i] + dir * 2.0f});
  }
  b_.scene.camera_paths.push_back(std::move(cp));
}

void Generator::add_office_cameras(const std::vector<RoomPlan>& south_rooms, bool tower) {
  const float H = p_.storey_height, t = kWall, Dr = p_.room_depth, Wc = p_.corridor_width;
  const float zc = t + Dr + t + Wc / 2;  // wing 0's corridor centre line
  const RoomPlan& office = south_rooms.at(0);
  const RoomPlan& closed = south_rooms.at(std::min<size_t>(1, south_rooms.size() - 1));
  auto inside = [&](const RoomPlan& r, float u, float d) {  // south room: d from the corridor wall, -z
    return eye_at(r.x0 + u, 0, r.z1 - d);
  };
  camera("office", inside(office, office.door_u + kDoorW / 2, 1.0f),
         Vec3f(office.x1 - 0.3f, 1.0f, office.z0 + 0.5f));
  camera("closed-office", inside(closed, closed.door_u + kDoorW / 2, 0.8f), Vec3f(closed.x0 + 0.3f, 1.0f, closed.z0 + 0.5f));
  camera("corridor", eye_at(x0_ + 0.3f, 0, zc), eye_at(X_, 0, zc) - Vec3f(0, 0.1f, 0));
  camera("lobby", eye_at(lobby_x_, 0, t + 0.5f), eye_at(lobby_x_, 0, Z_) - Vec3f(0, 0.1f, 0));
  const float lane0 = tower_z_ + kLaneW / 2;
  if (tower) {
    camera("stairs", eye_at(-0.5f, 0, lane0), eye_at(-tower_len_ + kLanding, H / 2, lane0));
    const float top = float(p_.storeys - 1) * H;
    camera("top-corridor", eye_at(X_ - t - 0.5f, top, zc), eye_at(x0_, top, zc) - Vec3f(0, 0.1f, 0));
  }
}

void Generator::add_office_paths(const std::vector<RoomPlan>& south_rooms, bool tower) {
  const float H = p_.storey_height, t = kWall, Dr = p_.room_depth, Wc = p_.corridor_width;
  const float zc = t + Dr + t + Wc / 2;  // wing 0's corridor centre line
  const RoomPlan& office = south_rooms.at(0);
  const float door_x = office.x0 + office.door_u + kDoorW / 2;
  const float lane0 = tower_z_ + kLaneW / 2, lane1 = tower_z_ + 1.5f * kLaneW + kDivider;
  const float sdoor = tower_z_ + 0.15f + kDoorW / 2;
  // Walkthrough: out of the office, along the corridor to the lobby, up the stairs (when there are
  // any) and along the next storey's corridor.
  std::vector<Vec3f> pts;
  const float ozw = office.z1;  // the office's corridor-side face
  pts.push_back(eye_at(door_x, 0, ozw - 1.2f));
  pts.push_back(eye_at(door_x, 0, ozw - 0.4f));
  pts.push_back(eye_at(door_x, 0, zc));
  pts.push_back(eye_at(x0_ + 0.3f, 0, zc));
  pts.push_back(eye_at(lobby_x_, 0, zc));
  float y = 0;
  if (tower) {
    pts.push_back(eye_at(lobby_x_, 0, sdoor));
    const float xw = -tower_len_;
    pts.push_back(eye_at(-0.7f, 0, lane0));
    pts.push_back(eye_at(-kLanding, 0, lane0));
    pts.push_back(eye_at(xw + kLanding, H / 2, lane0));
    pts.push_back(eye_at(xw + kLanding / 2, H / 2, lane0));
    pts.push_back(eye_at(xw + kLanding / 2, H / 2, lane1));
    pts.push_back(eye_at(xw + kLanding, H / 2, lane1));
    pts.push_back(eye_at(-kLanding, H, lane1));
    pts.push_back(eye_at(-0.7f, H, lane1));
    pts.push_back(eye_at(-0.7f, H, sdoor));
    pts.push_back(eye_at(lobby_x_, H, sdoor));
    pts.push_back(eye_at(lobby_x_, H, zc));
    y = H;
  }
  pts.push_back(eye_at(x0_ + 0.3f, y, zc));
  pts.push_back(eye_at(X_ - t - 0.6f, y, zc));
  path("tour", pts);
  path("corridor-walk", {eye_at(x0_ + 0.3f, 0, zc), eye_at(X_ - t - 0.6f, 0, zc)});
  // Into rooms: along the corridor, through the door of each of the next three open, lit rooms past
  // the two cameras' rooms, 1.5 m in, a look across the room, and out again (the latency of a room's
  // lights as one enters it)
  std::vector<Vec3f> rooms{eye_at(x0_ + 0.3f, 0, zc)};
  int entered = 0;
  for (size_t i = 2; i < south_rooms.size() && entered < 3; ++i) {
    const RoomPlan& r = south_rooms[i];
    if (r.closed || r.off) continue;
    const float dx = r.x0 + r.door_u + kDoorW / 2;
    rooms.push_back(eye_at(dx - 0.6f, 0, zc));
    rooms.push_back(eye_at(dx, 0, r.z1 + 0.2f));
    rooms.push_back(eye_at(dx, 0, r.z1 - 1.5f));
    rooms.push_back(eye_at(dx + 0.4f * (r.x1 - dx), 0, r.z1 - 1.9f));
    rooms.push_back(eye_at(dx, 0, r.z1 - 0.6f));
    rooms.push_back(eye_at(dx + 0.6f, 0, zc));
    ++entered;
  }
  if (entered > 0) path("rooms", rooms);
}

}  // namespace candela::generator
