// The building generator's private header (building.h is the public one), shared by its parts:
// building.cpp (materials, meshes, spaces, walls, lights), building_layout.cpp (the office block's storeys,
// corridors, rooms and stair tower; the conference hall), building_furnish.cpp (each room's door, panels,
// desks, chairs, lamps and bookcases), building_cameras.cpp (named cameras and walkthrough paths) and
// building_daylight.cpp (the outer walls' windows and their portals); the presets are in
// building_presets.cpp.
// Everything is axis-aligned boxes, prisms and quads appended to one mesh per (storey, material); all
// randomness comes from one splitmix64 stream per building (and one per room, for its furniture), so the
// output depends on the parameters and the seed only.
//
// Compass, as the JSON's "sun" key reads it (+x east, +y up, -z north): the office block spans
// [0, X_] x [0, Z_]; its lobby and stair tower are at the west end (x = 0 and below), its outer wall at
// z = 0 faces north, the one at z = Z_ faces south and the one at x = X_ east. South is +z. The layout's
// older names "south" and "north" for the two rows of rooms along a corridor (RoomPlan::north, the
// s/n of space and mesh names, the `office` camera's "south room 0") mean the corridor's -z and +z side
// and are kept as they are (they are in the files' mesh names): wing 0's "south" rooms look north.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/sampling.h"
#include "generate/building.h"

namespace candela::generator {

constexpr float kWall = 0.2f;      // wall thickness
constexpr float kSlab = 0.3f;      // floor slab thickness
constexpr float kDoorW = 0.9f, kDoorH = 2.1f;
constexpr float kEye = 1.6f;       // camera height above the floor
constexpr float kWalk = 1.2f;      // walkthrough speed, m/s
constexpr float kLobbyW = 2.4f;    // lobby (cross corridor) width
// Stair tower: landing, flight run and width of each of its two lanes.
constexpr float kLanding = 1.4f, kFlightRun = 2.8f, kLaneW = 1.2f, kDivider = 0.1f;
constexpr int kSteps = 10;  // per flight; two flights per storey

// splitmix64 with portable float conversion (std:: distributions differ between libraries).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(mix64(seed ^ 0x6a09e667f3bcc909ull)) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  float uniform() { return float(next() >> 40) * 0x1p-24f; }
  float uniform(float a, float b) { return a + (b - a) * uniform(); }
  int range(int lo, int hi) { return lo + int(next() % uint64_t(hi - lo + 1)); }  // inclusive
  bool chance(float p) { return uniform() < p; }

 private:
  uint64_t state_;
};

// Appends geometry to a mesh. Boxes share their 8 corners (flat shading from geometric normals).
struct Geo {
  static void quad(Mesh& m, const Vec3f& p0, const Vec3f& e1, const Vec3f& e2) {
    uint32_t b = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), {p0, p0 + e1, p0 + e1 + e2, p0 + e2});
    m.indices.insert(m.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
  }
  // Box with centre c, half extents h along the right-handed unit axes u, v, w; faces point outwards.
  static void box(Mesh& m, const Vec3f& c, const Vec3f& h, const Vec3f& u, const Vec3f& v, const Vec3f& w) {
    uint32_t b = uint32_t(m.positions.size());
    for (int i = 0; i < 8; ++i)
      m.positions.push_back(c + u * ((i & 1) ? h.x : -h.x) + v * ((i & 2) ? h.y : -h.y) + w * ((i & 4) ? h.z : -h.z));
    static constexpr uint32_t faces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                             {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
    for (const auto& f : faces) m.indices.insert(m.indices.end(), {b + f[0], b + f[1], b + f[2], b + f[0], b + f[2], b + f[3]});
  }
  static void box(Mesh& m, const Vec3f& lo, const Vec3f& hi) {
    if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z)) return;
    box(m, (lo + hi) * 0.5f, (hi - lo) * 0.5f, {1, 0, 0}, {0, 1, 0}, {0, 0, 1});
  }
  // Box turned by `yaw` radians about +y.
  static void box_yaw(Mesh& m, const Vec3f& c, const Vec3f& h, float yaw) {
    const float cs = std::cos(yaw), sn = std::sin(yaw);
    box(m, c, h, {cs, 0, -sn}, {0, 1, 0}, {sn, 0, cs});
  }
  // Closed prism of `sides` sides from `base` along `axis` (its length is the height); `tip` > 0 adds a
  // cone of that length at the top instead of the top cap.
  static void prism(Mesh& m, const Vec3f& base, const Vec3f& axis, float radius, int sides, float tip = 0) {
    const float len = length(axis);
    const Vec3f w = axis / len;
    const Frame f(w);
    const uint32_t b = uint32_t(m.positions.size());
    for (int i = 0; i < sides; ++i) {
      const float a = 2 * kPi * float(i) / float(sides);
      const Vec3f r = (f.s * std::cos(a) + f.t * std::sin(a)) * radius;
      m.positions.push_back(base + r);
      m.positions.push_back(base + axis + r);
    }
    const uint32_t n = uint32_t(sides);
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t j = (i + 1) % n;
      const uint32_t a0 = b + 2 * i, a1 = a0 + 1, b0 = b + 2 * j, b1 = b0 + 1;
      m.indices.insert(m.indices.end(), {a0, b0, b1, a0, b1, a1});
    }
    for (uint32_t i = 1; i + 1 < n; ++i) m.indices.insert(m.indices.end(), {b, b + 2 * (i + 1), b + 2 * i});  // bottom
    if (tip > 0) {
      const uint32_t apex = uint32_t(m.positions.size());
      m.positions.push_back(base + axis + w * tip);
      for (uint32_t i = 0; i < n; ++i) m.indices.insert(m.indices.end(), {b + 2 * i + 1, b + 2 * ((i + 1) % n) + 1, apex});
    } else {
      for (uint32_t i = 1; i + 1 < n; ++i) m.indices.insert(m.indices.end(), {b + 1, b + 2 * i + 1, b + 2 * (i + 1) + 1});
    }
  }
};

// An opening in a wall: [a, b) along the wall, [ylo, yhi) in height.
struct Opening {
  float a, b, ylo, yhi;
};

class Generator {
 public:
  Generator(const BuildingParams& p, uint64_t seed);
  Building run();

 private:
  const BuildingParams& p_;
  uint64_t seed_;
  Rng rng_;  // the layout's stream; each room is furnished from a stream of its own (see furnish)
  Building b_;
  std::map<std::pair<int, uint32_t>, size_t> meshes_;  // (group, material) -> mesh index
  int group_ = 0;                                      // storey, or -1 for the stair tower
  // Materials
  uint32_t wall_, floor_, ceiling_, door_, desk_, chair_, metal_, screen_, paper_, pencil_, shelf_, housing_,
      panel_off_, stairs_, lamp_;
  std::vector<uint32_t> books_;

  // Layout (set by build_offices)
  float Hc_ = 0, x0_ = 0, X_ = 0, Z_ = 0, pitch_ = 0, lobby_x_ = 0;
  float tower_z_ = 0;  // south edge of the stair tower's interior
  float tower_len_ = 0;
  float row_len_ = 0;  // a row of rooms along a corridor, end to end

  // ---- Materials and meshes (building.cpp) ----
  uint32_t material(const std::string& name, Vec3f color, MaterialType type = MaterialType::Diffuse, float roughness = 0.5f,
                    Vec3f emission = Vec3f(0.0f));
  void make_materials();
  // The mesh of the current group (storey or stair tower) with material `mat`, created on first use.
  Mesh& mesh(uint32_t mat);
  uint32_t add_space(Space s);
  void join(uint32_t a, uint32_t b);

  // ---- Walls (building.cpp) ----
  // A wall along x (z in [z0, z1]) or along z (x in [z0, z1]) from `a` to `b`, heights [y0, y1], with
  // openings (coordinates along the wall, absolute heights).
  void wall(bool along_x, float a, float b, float z0, float z1, float y0, float y1, std::vector<Opening> openings,
            uint32_t mat);

  // ---- Lights (building.cpp) ----
  // A point light under a small housing at (p.x, p.z), 0.3 m below the ceiling at `ceiling_y`.
  void point_light(const Vec3f& p, float ceiling_y, float intensity);
  // Ceiling panels over [x0, x1] x [z0, z1] at ceiling height `c`: one emissive quad each (a separate
  // light), in a housing; `radiance` zero draws them switched off.
  void ceiling_panels(float x0, float x1, float z0, float z1, float c, float spacing, Vec3f radiance, const std::string& name);
  // A panel tint times a brightness, from the stream (two numbers).
  Vec3f panel_radiance();

  // ---- Furniture (building_furnish.cpp; positions in a room frame: u along x, d away from the door wall) ----
  struct RoomFrame {
    float x0, z_door, dir, y;  // world x at u = 0, world z of the door wall, +1/-1 direction of d, floor height
    Vec3f at(float u, float h, float d) const { return {x0 + u, y + h, z_door + dir * d}; }
    // A world box from room-frame extents.
    std::pair<Vec3f, Vec3f> box(float u0, float u1, float h0, float h1, float d0, float d1) const {
      Vec3f a = at(u0, h0, d0), b = at(u1, h1, d1);
      return {vmin(a, b), vmax(a, b)};
    }
  };

  void put(uint32_t mat, const std::pair<Vec3f, Vec3f>& bx) { Geo::box(mesh(mat), bx.first, bx.second); }
  // A bookcase of five shelves of books, [u0, u0 + width] along the wall, its back at `depth_d`.
  void bookcase(const RoomFrame& f, float u0, float width, float depth_d);
  // A desk at (u, d) in the room frame (its centre), facing the door wall, with its monitor, keyboard,
  // papers, pencils, lamp (a spot light when `lit` and the lamp is on) and chair.
  void desk(const RoomFrame& f, float u, float d, bool lit);
  // An office chair at floor point p; its back is on the side of `yaw`'s +z.
  void chair(const Vec3f& p, float yaw);

  // ---- The office block (building_layout.cpp) ----
  struct RoomPlan {
    float x0, x1, z0, z1;
    bool north;  // north side of the corridor: door wall at z0
    float door_u;
    bool closed, window, off;
    float window_a = 0, window_b = 0;
    uint32_t space = 0;
    float shelves_u = 0;  // the bookcases along the back wall take u in [0, shelves_u] (set by furnish)
  };

  // The office block: storeys of lobby and wings, the stair tower, the cameras.
  void build_offices();
  // Throws UserError for office parameters out of range.
  void check_office_params() const;
  // Sets the block's dimensions (Hc_, x0_, X_, pitch_, Z_, lobby_x_, the tower's).
  void set_office_layout();
  // The stair tower's space (it spans all storeys); returns its index.
  uint32_t add_tower_space();
  // Storey k's slabs, lobby, outer walls and lobby lights, and the lobby's east wall open onto the
  // corridors; returns the lobby's space.
  uint32_t build_storey_shell(int k, float y, bool tower, uint32_t tower_space);
  // Storey k's wing w: its corridor, corridor lights, back wall and both rows of rooms. The rooms of the
  // ground floor's first corridor, south side, are appended to `first_storey_rooms` (the cameras' rooms).
  void build_wing(int k, int w, float y, uint32_t lobby_space, std::vector<std::vector<RoomPlan>>& first_storey_rooms);
  // One row of rooms (side 0 south of the corridor, 1 north): plans, partitions, the corridor wall with
  // their doors and windows, then each room furnished from its own stream. Returns the plans.
  std::vector<RoomPlan> build_room_row(int k, int w, int side, float y, uint32_t corr_space);
  // Room r's plan in a row starting at x = px, pw wide: door, door state, window, lights (from the stream).
  RoomPlan plan_room(int k, int w, bool north, int r, float px, float pw, float rz0, float rz1);
  // Door, panels, desks, bookcases of one room (building_furnish.cpp). `wz0` is the corridor wall's low z.
  // Returns how far along the back wall (u from 0) its bookcases reach (RoomPlan::shelves_u).
  float furnish(const RoomPlan& rp, float y, float wz0);
  // The stair tower: two flights per storey (lane 0 up to the half landing, lane 1 up to the next storey's
  // landing), a divider between the lanes, a light over every landing.
  void build_tower();

  // ---- Daylight (building_daylight.cpp) ----
  // The three outer walls that get windows (the west one holds the lobby and the stair door only).
  enum OuterWall { kNorthWall, kSouthWall, kEastWall };  // z = 0, z = Z_, x = X_
  std::vector<Opening> outer_openings_[3];  // the current storey's windows, per OuterWall
  // Throws UserError for daylight parameters out of range (or daylight asked of the hall).
  void check_daylight_params() const;
  // The windows of a row of rooms in the outer walls it touches (wing 0's -z row the north wall, the
  // last wing's +z row the south wall, each row's last room the east wall): openings, portals, and the
  // rooms' outer_window. Draws nothing from any stream.
  void plan_outer_windows(int w, int side, float y, const std::vector<RoomPlan>& plans);
  // One window in outer wall `which` for the room `rp`, centred on [s0, s1] (along the wall) where
  // [f0, f1] of it is free of bookcases; none when the wall is too short.
  void outer_window(OuterWall which, const RoomPlan& rp, float y, float s0, float s1, float f0, float f1);
  // The storey's north, south and east outer walls with the windows planned for it (daylight only:
  // without it build_storey_shell draws them whole).
  void build_outer_walls(float y);

  // ---- Cameras and walkthroughs (building_cameras.cpp) ----
  static Vec3f eye_at(float x, float floor_y, float z) { return {x, floor_y + kEye, z}; }
  void camera(const std::string& name, const Vec3f& eye, const Vec3f& target);
  // A path through the waypoints at walking speed, looking where it goes.
  void path(const std::string& name, const std::vector<Vec3f>& points);
  // The office block's named cameras (office, closed-office, corridor, lobby; stairs and top-corridor
  // with a tower), from the ground floor's first corridor's south rooms.
  void add_office_cameras(const std::vector<RoomPlan>& south_rooms, bool tower);
  // Its walkthroughs: tour, corridor-walk and (when three rooms are open and lit) rooms.
  void add_office_paths(const std::vector<RoomPlan>& south_rooms, bool tower);

  // ---- The conference hall (building_layout.cpp) ----
  void build_hall();
};

}  // namespace candela::generator
