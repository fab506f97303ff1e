// The building generator (building.h). Everything is axis-aligned boxes, prisms and quads appended to
// one mesh per (storey, material); all randomness comes from one splitmix64 stream per building, so the
// output depends on the parameters and the seed only.
#include "generate/building.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.h"
#include "core/sampling.h"

namespace candela {

std::vector<std::string> building_presets() { return {"small", "erw10", "ellipse", "conference", "soda"}; }

BuildingParams building_preset(const std::string& name) {
  BuildingParams p;
  p.preset = name;
  if (name == "small") {
    // Two storeys of six rooms: the tests' building and the README's default scene.
    p.storeys = 2;
    p.wings = 1;
    p.rooms_per_side = 3;
    p.bookcases_max = 1;
    p.lights_off_share = 0.15f;
  } else if (name == "erw10") {
    // Ten heavily furnished rooms on one corridor, about 100 lights.
    p.storeys = 1;
    p.rooms_per_side = 5;
    p.desks_min = 4, p.desks_max = 4;
    p.bookcases_min = 3, p.bookcases_max = 5;
    p.pencils_per_desk = 6;
    p.panel_spacing = 2.0f;
    p.lamp_share = 0.8f;
    p.lights_off_share = 0.0f;
    p.corridor_light_spacing = 4.5f;
  } else if (name == "ellipse") {
    // Few triangles, many small lights: 24 sparsely furnished rooms under dense downlight grids.
    p.storeys = 1;
    p.wings = 2;
    p.rooms_per_side = 6;
    p.desks_min = 1, p.desks_max = 2;
    p.bookcases_min = 0, p.bookcases_max = 0;
    p.pencils_per_desk = 0;
    p.panel_spacing = 0.72f;
    p.panel_housings = false;
    p.lamp_share = 0.0f;
    p.lights_off_share = 0.0f;
  } else if (name == "conference") {
    // One large open hall: the unoccluded control.
    p.storeys = 1;
    p.hall = true;
    p.lights_off_share = 0.0f;
  } else if (name == "soda") {
    // Seven storeys of six wings: at least the paper's 2.5M triangles and 23,256 lights.
    p.storeys = 7;
    p.wings = 6;
    p.rooms_per_side = 14;
    p.bookcases_min = 0, p.bookcases_max = 2;
    p.panel_spacing = 1.1f;
    p.lights_off_share = 0.08f;
  } else {
    throw_user_error("unknown building preset '{}' (presets: {})", name, fmt::join(building_presets(), ", "));
  }
  return p;
}

const char* space_kind_name(SpaceKind kind) {
  switch (kind) {
    case SpaceKind::Room: return "room";
    case SpaceKind::Corridor: return "corridor";
    case SpaceKind::Lobby: return "lobby";
    case SpaceKind::Stairs: return "stairs";
    case SpaceKind::Hall: return "hall";
  }
  return "?";
}

int space_containing(const std::vector<Space>& spaces, const Vec3f& p, float slack) {
  for (size_t i = 0; i < spaces.size(); ++i) {
    const Bounds3f& b = spaces[i].bounds;
    if (p.x >= b.lo.x - slack && p.y >= b.lo.y - slack && p.z >= b.lo.z - slack && p.x <= b.hi.x + slack &&
        p.y <= b.hi.y + slack && p.z <= b.hi.z + slack)
      return int(i);
  }
  return -1;
}

namespace {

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
  Generator(const BuildingParams& p, uint64_t seed) : p_(p), seed_(seed), rng_(seed) {
    b_.params = p;
    b_.seed = seed;
    b_.scene.source = fmt::format("building:{}", p.preset);
  }

  Building run() {
    make_materials();
    if (p_.hall) build_hall();
    else build_offices();
    return std::move(b_);
  }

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

  // ---- Materials and meshes ----
  uint32_t material(const std::string& name, Vec3f color, MaterialType type = MaterialType::Diffuse, float roughness = 0.5f,
                    Vec3f emission = Vec3f(0.0f)) {
    Material m;
    m.name = name;
    m.type = type;
    m.base_color = color;
    m.roughness = roughness;
    m.emission = emission;
    b_.scene.materials.push_back(m);
    return uint32_t(b_.scene.materials.size() - 1);
  }

  void make_materials() {
    wall_ = material("wall", {0.72f, 0.70f, 0.66f});
    floor_ = material("carpet", {0.30f, 0.28f, 0.26f});
    ceiling_ = material("ceiling", {0.80f, 0.80f, 0.78f});
    door_ = material("door", {0.45f, 0.30f, 0.18f});
    desk_ = material("desk", {0.55f, 0.42f, 0.28f});
    chair_ = material("chair", {0.12f, 0.16f, 0.30f});
    // Diffuse only, like the shared scenes: glossy metal under a desk lamp's spot makes caustics that
    // path tracing finds by chance, and they, not light selection, then decide the error of a view.
    metal_ = material("metal", {0.55f, 0.55f, 0.56f});
    screen_ = material("screen", {0.04f, 0.04f, 0.05f});
    paper_ = material("paper", {0.85f, 0.85f, 0.82f});
    pencil_ = material("pencil", {0.80f, 0.58f, 0.10f});
    shelf_ = material("shelf", {0.48f, 0.34f, 0.22f});
    housing_ = material("panel housing", {0.85f, 0.85f, 0.85f});
    panel_off_ = material("panel (off)", {0.80f, 0.80f, 0.80f});
    stairs_ = material("concrete", {0.50f, 0.49f, 0.47f});
    lamp_ = material("lamp", {0.15f, 0.15f, 0.15f});
    const Vec3f book_colors[] = {{0.50f, 0.08f, 0.07f}, {0.08f, 0.18f, 0.45f}, {0.10f, 0.35f, 0.15f},
                                 {0.65f, 0.55f, 0.30f}, {0.20f, 0.20f, 0.22f}, {0.70f, 0.68f, 0.62f}};
    for (size_t i = 0; i < std::size(book_colors); ++i) books_.push_back(material(fmt::format("book{}", i), book_colors[i]));
  }

  Mesh& mesh(uint32_t mat) {
    auto key = std::make_pair(group_, mat);
    auto it = meshes_.find(key);
    if (it == meshes_.end()) {
      b_.scene.meshes.emplace_back();
      Mesh& m = b_.scene.meshes.back();
      m.name = fmt::format("{} {}", group_ < 0 ? std::string("stairs") : fmt::format("storey{}", group_),
                           b_.scene.materials[mat].name);
      m.material = mat;
      it = meshes_.emplace(key, b_.scene.meshes.size() - 1).first;
    }
    return b_.scene.meshes[it->second];
  }

  uint32_t add_space(Space s) {
    b_.spaces.push_back(std::move(s));
    return uint32_t(b_.spaces.size() - 1);
  }
  void join(uint32_t a, uint32_t b) {
    b_.spaces[a].open_to.push_back(b);
    b_.spaces[b].open_to.push_back(a);
  }

  // ---- Walls ----
  // A wall along x (z in [z0, z1]) or along z (x in [z0, z1]) from `a` to `b`, heights [y0, y1], with
  // openings (coordinates along the wall, absolute heights).
  void wall(bool along_x, float a, float b, float z0, float z1, float y0, float y1, std::vector<Opening> openings,
            uint32_t mat) {
    std::sort(openings.begin(), openings.end(), [](const Opening& l, const Opening& r) { return l.a < r.a; });
    Mesh& m = mesh(mat);
    auto put = [&](float s0, float s1, float h0, float h1) {
      if (s1 <= s0 || h1 <= h0) return;
      if (along_x) Geo::box(m, {s0, h0, z0}, {s1, h1, z1});
      else Geo::box(m, {z0, h0, s0}, {z1, h1, s1});
    };
    float cursor = a;
    for (const Opening& o : openings) {
      put(cursor, o.a, y0, y1);
      put(o.a, o.b, y0, o.ylo);
      put(o.a, o.b, o.yhi, y1);
      cursor = o.b;
    }
    put(cursor, b, y0, y1);
  }

  // ---- Lights ----
  void point_light(const Vec3f& p, float ceiling_y, float intensity) {
    Geo::box(mesh(housing_), {p.x - 0.15f, ceiling_y - 0.05f, p.z - 0.15f}, {p.x + 0.15f, ceiling_y + 0.01f, p.z + 0.15f});
    const Vec3f tint = Vec3f(1.0f, 0.92f, 0.8f);
    b_.scene.lights.emplace_back(PointLight{{p.x, ceiling_y - 0.3f, p.z}, tint * intensity});
  }

  // Ceiling panels over [x0, x1] x [z0, z1] at ceiling height `c`: one emissive quad each (a separate
  // light), in a housing; `radiance` zero draws them switched off.
  void ceiling_panels(float x0, float x1, float z0, float z1, float c, float spacing, Vec3f radiance, const std::string& name) {
    const int nx = std::max(1, int(std::lround((x1 - x0) / spacing)));
    const int nz = std::max(1, int(std::lround((z1 - z0) / spacing)));
    const float px = (x1 - x0) / float(nx), pz = (z1 - z0) / float(nz);
    const float s = std::min(0.6f, 0.5f * std::min(px, pz));
    const bool lit = !is_black(radiance);
    size_t emit_index = 0;  // an index, not a reference: mesh() below may grow the vector
    if (lit) {
      Mesh m;
      m.name = fmt::format("panels {}", name);
      m.material = material(m.name, Vec3f(0.8f), MaterialType::Diffuse, 0.5f, radiance);
      b_.scene.meshes.push_back(std::move(m));
      emit_index = b_.scene.meshes.size() - 1;
    }
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < nz; ++j) {
        const float cx = x0 + (float(i) + 0.5f) * px, cz = z0 + (float(j) + 0.5f) * pz;
        if (p_.panel_housings)
          Geo::box(mesh(housing_), {cx - s / 2 - 0.03f, c - 0.03f, cz - s / 2 - 0.03f}, {cx + s / 2 + 0.03f, c + 0.01f, cz + s / 2 + 0.03f});
        const Vec3f corner{cx - s / 2, c - 0.031f, cz - s / 2};
        if (lit) {
          Geo::quad(b_.scene.meshes[emit_index], corner, {s, 0, 0}, {0, 0, s});  // faces down
          ++b_.panel_lights;
        } else {
          Geo::quad(mesh(panel_off_), corner, {s, 0, 0}, {0, 0, s});
        }
      }
  }

  Vec3f panel_radiance() {
    static const Vec3f tints[] = {{1.0f, 0.86f, 0.70f}, {1.0f, 0.95f, 0.88f}, {0.90f, 0.95f, 1.0f}};
    return tints[rng_.range(0, 2)] * rng_.uniform(6.0f, 14.0f);
  }

  // ---- Furniture (positions in a room frame: u along x, d away from the door wall) ----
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

  void bookcase(const RoomFrame& f, float u0, float width, float depth_d) {
    const float height = rng_.uniform(1.8f, 2.2f), t = 0.02f, dd = 0.34f;
    const float d1 = depth_d, d0 = depth_d - dd;
    put(shelf_, f.box(u0, u0 + t, 0, height, d0, d1));
    put(shelf_, f.box(u0 + width - t, u0 + width, 0, height, d0, d1));
    put(shelf_, f.box(u0, u0 + width, height - t, height, d0, d1));
    put(shelf_, f.box(u0 + t, u0 + width - t, 0, 0.08f, d0, d1));
    put(shelf_, f.box(u0 + t, u0 + width - t, 0, height, d1 - 0.01f, d1));
    const int shelves = 5;
    const float pitch = (height - 0.08f - t) / float(shelves);
    for (int s = 0; s < shelves; ++s) {
      const float base = 0.08f + float(s) * pitch;
      if (s > 0) put(shelf_, f.box(u0 + t, u0 + width - t, base - t, base, d0, d1 - 0.01f));
      float u = u0 + t + 0.01f;
      while (true) {
        const float bw = rng_.uniform(0.02f, 0.05f);
        if (u + bw > u0 + width - t - 0.01f) break;
        if (rng_.chance(0.06f)) {  // a gap
          u += rng_.uniform(0.03f, 0.12f);
          continue;
        }
        const float bh = std::min(rng_.uniform(0.17f, 0.30f), pitch - t - 0.02f), bd = rng_.uniform(0.15f, 0.26f);
        put(books_[size_t(rng_.range(0, int(books_.size()) - 1))], f.box(u, u + bw, base, base + bh, d1 - 0.01f - bd, d1 - 0.01f));
        u += bw + 0.002f;
      }
    }
  }

  // A desk at (u, d) in the room frame (its centre), facing the door wall; returns the lamp head.
  void desk(const RoomFrame& f, float u, float d, bool lit) {
    const float w = 1.4f, dp = 0.7f, h = 0.74f;
    const float u0 = u - w / 2, u1 = u + w / 2, d0 = d - dp / 2, d1 = d + dp / 2;
    put(desk_, f.box(u0, u1, h - 0.03f, h, d0, d1));
    put(desk_, f.box(u0, u0 + 0.03f, 0, h - 0.03f, d0, d1));
    put(desk_, f.box(u1 - 0.03f, u1, 0, h - 0.03f, d0, d1));
    put(desk_, f.box(u0 + 0.03f, u1 - 0.03f, 0.3f, h - 0.03f, d1 - 0.03f, d1));
    // Monitor: foot, neck, screen (towards the back of the desk, facing the chair on the door side)
    const float mu = u + rng_.uniform(-0.25f, 0.25f);
    put(metal_, f.box(mu - 0.12f, mu + 0.12f, h, h + 0.015f, d + 0.05f, d + 0.22f));
    put(metal_, f.box(mu - 0.02f, mu + 0.02f, h + 0.015f, h + 0.2f, d + 0.15f, d + 0.18f));
    put(screen_, f.box(mu - 0.28f, mu + 0.28f, h + 0.12f, h + 0.46f, d + 0.11f, d + 0.15f));
    // Keyboard, mouse, papers
    put(lamp_, f.box(mu - 0.22f, mu + 0.22f, h, h + 0.02f, d - 0.25f, d - 0.1f));
    put(lamp_, f.box(mu + 0.3f, mu + 0.36f, h, h + 0.025f, d - 0.22f, d - 0.12f));
    const int papers = rng_.range(0, 3);
    for (int i = 0; i < papers; ++i) {
      const Vec3f c = f.at(u0 + rng_.uniform(0.2f, 0.35f), h + 0.001f + 0.002f * float(i), d + rng_.uniform(-0.15f, 0.15f));
      Geo::box_yaw(mesh(paper_), c + Vec3f(0, 0.001f, 0), {0.105f, 0.001f, 0.148f}, rng_.uniform(-0.4f, 0.4f));
    }
    // Pencil cup with pencils
    if (p_.pencils_per_desk > 0) {
      const Vec3f cup = f.at(u1 - 0.15f, h, d + 0.15f);
      Geo::prism(mesh(metal_), cup, {0, 0.1f, 0}, 0.035f, 12);
      for (int i = 0; i < p_.pencils_per_desk; ++i) {
        const float a = 2 * kPi * float(i) / float(p_.pencils_per_desk) + rng_.uniform(0, 0.5f);
        const Vec3f tilt = normalize(Vec3f(0.25f * std::cos(a), 1.0f, 0.25f * std::sin(a)));
        Geo::prism(mesh(pencil_), cup + Vec3f(0.012f * std::cos(a), 0.01f, 0.012f * std::sin(a)), tilt * rng_.uniform(0.15f, 0.18f),
                   0.0035f, 6, 0.015f);
      }
    }
    // Lamp: foot, post, arm, head; the spot shines from under the head onto the desk.
    const float lu = u0 + 0.15f, ld = d + 0.2f;
    Geo::prism(mesh(lamp_), f.at(lu, h, ld), {0, 0.02f, 0}, 0.07f, 12);
    put(lamp_, f.box(lu - 0.01f, lu + 0.01f, h + 0.02f, h + 0.45f, ld - 0.01f, ld + 0.01f));
    put(lamp_, f.box(lu - 0.01f, lu + 0.3f, h + 0.43f, h + 0.45f, ld - 0.01f, ld + 0.01f));
    put(lamp_, f.box(lu + 0.22f, lu + 0.36f, h + 0.38f, h + 0.45f, ld - 0.06f, ld + 0.06f));
    // Drawn even when the room is dark, so that dark and lit rooms get the same furniture.
    const bool lamp_on = rng_.chance(p_.lamp_share);
    const float lamp_intensity = rng_.uniform(1.5f, 3.5f);
    if (lit && lamp_on) {
      SpotLight s;
      s.position = f.at(lu + 0.29f, h + 0.37f, ld);
      s.direction = normalize(f.at(lu + 0.4f, h, ld - 0.15f) - s.position);
      s.intensity = Vec3f(1.0f, 0.85f, 0.65f) * lamp_intensity;
      s.cos_outer = std::cos(50.0f * kPi / 180.0f);
      s.cos_inner = std::cos(25.0f * kPi / 180.0f);
      b_.scene.lights.emplace_back(s);
    }
    // Chair on the door side of the desk, turned a little
    chair(f.at(u + rng_.uniform(-0.2f, 0.2f), 0, d0 - 0.4f), (f.dir > 0 ? 0.0f : kPi) + rng_.uniform(-0.5f, 0.5f));
  }

  // An office chair at floor point p; its back is on the side of `yaw`'s +z.
  void chair(const Vec3f& p, float yaw) {
    const float cs = std::cos(yaw), sn = std::sin(yaw);
    auto rot = [&](float x, float z) { return Vec3f(cs * x + sn * z, 0, -sn * x + cs * z); };
    Mesh& c = mesh(chair_);
    Geo::box_yaw(c, p + Vec3f(0, 0.47f, 0), {0.23f, 0.03f, 0.23f}, yaw);
    Geo::box_yaw(c, p + rot(0, -0.22f) + Vec3f(0, 0.8f, 0), {0.22f, 0.25f, 0.03f}, yaw);
    Mesh& m = mesh(metal_);
    Geo::prism(m, p + Vec3f(0, 0.06f, 0), {0, 0.38f, 0}, 0.025f, 8);
    Geo::box_yaw(m, p + rot(0, -0.2f) + Vec3f(0, 0.56f, 0), {0.02f, 0.1f, 0.015f}, yaw);
    for (int k = 0; k < 5; ++k) {
      const float a = yaw + 2 * kPi * float(k) / 5;
      Geo::box_yaw(m, p + Vec3f(0.15f * std::sin(a), 0.05f, 0.15f * std::cos(a)), {0.02f, 0.02f, 0.15f}, a);
      Geo::prism(m, p + Vec3f(0.28f * std::sin(a), 0, 0.28f * std::cos(a)), {0, 0.04f, 0}, 0.02f, 6);
    }
  }

  // ---- The office block ----
  struct RoomPlan {
    float x0, x1, z0, z1;
    bool north;  // north side of the corridor: door wall at z0
    float door_u;
    bool closed, window, off;
    float window_a = 0, window_b = 0;
    uint32_t space = 0;
  };

  void build_offices() {
    const BuildingParams& p = p_;
    if (p.storeys < 1 || p.storeys > 100 || p.wings < 1 || p.wings > 100 || p.rooms_per_side < 1 || p.rooms_per_side > 1000)
      throw_user_error("building: storeys, wings and rooms per side must be at least 1 (and at most 100, 100, 1000)");
    if (!(p.room_width >= 2.5f && p.room_depth >= 4.0f && p.corridor_width >= 1.5f && p.storey_height >= 2.8f))
      throw_user_error("building: rooms must be at least 2.5 m wide and 4 m deep, corridors 1.5 m, storeys 2.8 m");
    const float H = p.storey_height, t = kWall, Dr = p.room_depth, Wc = p.corridor_width;
    Hc_ = H - kSlab;
    x0_ = 2 * t + kLobbyW;
    const float L = float(p.rooms_per_side) * p.room_width;
    X_ = x0_ + L + t;
    pitch_ = 2 * Dr + 3 * t + Wc;
    Z_ = t + float(p.wings) * pitch_;
    lobby_x_ = t + kLobbyW / 2;
    const bool tower = p.storeys > 1;
    tower_len_ = 2 * kLanding + kFlightRun;
    // The tower stands west of the lobby, level with wing 0's corridor.
    tower_z_ = t + Dr + t + Wc / 2 - (kLaneW + kDivider / 2);

    uint32_t tower_space = 0;
    if (tower) {
      Space s;
      s.name = "stairs";
      s.kind = SpaceKind::Stairs;
      s.storey = -1;
      s.bounds.lo = {-tower_len_, 0, tower_z_};
      s.bounds.hi = {0, float(p.storeys) * H - kSlab, tower_z_ + 2 * kLaneW + kDivider};
      tower_space = add_space(s);
    }

    std::vector<std::vector<RoomPlan>> first_storey_rooms;
    for (int k = 0; k < p.storeys; ++k) {
      group_ = k;
      const float y = float(k) * H;
      // Slabs: the floor (ground only; upper floors are the slab above the storey below) and ceiling.
      if (k == 0) Geo::box(mesh(stairs_), {0, -kSlab, 0}, {X_, 0, Z_});
      Geo::box(mesh(ceiling_), {0, y + Hc_, 0}, {X_, y + H, Z_});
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
      // Outer walls: west (with the stair door), east, south, north
      std::vector<Opening> west;
      if (tower) west.push_back({tower_z_ + 0.15f, tower_z_ + 0.15f + kDoorW, y, y + kDoorH});
      wall(false, 0, Z_, 0, t, y, y + Hc_, west, wall_);
      wall(false, 0, Z_, X_ - t, X_, y, y + Hc_, {}, wall_);
      wall(true, t, X_ - t, 0, t, y, y + Hc_, {}, wall_);
      wall(true, t, X_ - t, Z_ - t, Z_, y, y + Hc_, {}, wall_);
      for (float z = t + 2.0f; z < Z_ - t - 1.0f; z += p.corridor_light_spacing)
        point_light({lobby_x_, 0, z}, y + Hc_, rng_.uniform(1.0f, 2.0f));
      // The lobby's east wall, open where the corridors meet it
      std::vector<Opening> junctions;
      for (int w = 0; w < p.wings; ++w) {
        const float zc0 = t + float(w) * pitch_ + Dr + t;
        junctions.push_back({zc0, zc0 + Wc, y, y + Hc_});
      }
      wall(false, t, Z_ - t, t + kLobbyW, x0_, y, y + Hc_, junctions, wall_);

      for (int w = 0; w < p.wings; ++w) {
        const float zb = t + float(w) * pitch_;
        const float zc0 = zb + Dr + t, zc1 = zc0 + Wc;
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
        for (int side = 0; side < 2; ++side) {
          const bool north = side == 1;
          const float rz0 = north ? zc1 + t : zb, rz1 = rz0 + Dr;
          // Room widths: jittered, summing to the corridor's length
          std::vector<float> widths(size_t(p.rooms_per_side));
          float sum = 0;
          for (float& wd : widths) sum += (wd = rng_.uniform(0.7f, 1.3f));
          std::vector<RoomPlan> plans;
          float px = x0_;
          std::vector<Opening> corridor_wall;
          for (int r = 0; r < p.rooms_per_side; ++r) {
            const float pw = widths[size_t(r)] / sum * L;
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
          const float wz0 = north ? zc1 : zc0 - t;
          wall(true, x0_ - t, X_ - t, wz0, wz0 + t, y, y + Hc_, corridor_wall, wall_);
          for (size_t r = 0; r < plans.size(); ++r) {
            // Each room's own stream: switching its lights off (or any other room's) changes no furniture.
            const Rng layout = rng_;
            rng_ = Rng(hash_values(seed_, uint64_t(k), uint64_t(w), uint64_t(side), uint64_t(r)));
            furnish(plans[r], y, wz0);
            rng_ = layout;
          }
          if (k == 0 && w == 0 && !north) first_storey_rooms.push_back(plans);
        }
      }
    }
    if (tower) build_tower();
    group_ = 0;
    add_office_cameras(first_storey_rooms.at(0), tower);
  }

  // Door, panels, desks, bookcases of one room. `wz0` is the corridor wall's low z.
  void furnish(const RoomPlan& rp, float y, float wz0) {
    const float t = kWall;
    RoomFrame f;
    f.x0 = rp.x0;
    f.y = y;
    f.dir = rp.north ? 1.0f : -1.0f;
    f.z_door = rp.north ? wz0 + t : wz0;
    const float rw = rp.x1 - rp.x0, D = rp.z1 - rp.z0;
    // Door leaf: shut in the opening (overlapping the jambs so that no crack lets light through), or
    // open against the room side of the wall.
    const float da = rp.door_u;
    if (rp.closed) {
      const float zm = wz0 + t / 2;
      Geo::box(mesh(door_), {rp.x0 + da - 0.03f, y, zm - 0.02f}, {rp.x0 + da + kDoorW + 0.03f, y + kDoorH + 0.03f, zm + 0.02f});
    } else {
      put(door_, f.box(da, da + 0.04f, 0, kDoorH - 0.01f, 0.01f, kDoorW));
    }
    const bool lit = !rp.off;
    const Vec3f radiance = panel_radiance();
    ceiling_panels(rp.x0, rp.x1, rp.z0, rp.z1, y + Hc_, p_.panel_spacing, lit ? radiance : Vec3f(0.0f),
                   b_.spaces[rp.space].name);
    // Bookcases along the back wall, desks in a grid in front of them (the strip by the door stays free).
    const int nb = rng_.range(p_.bookcases_min, std::max(p_.bookcases_min, p_.bookcases_max));
    float bu = 0.1f;
    int placed = 0;
    for (int i = 0; i < nb; ++i) {
      const float width = rng_.uniform(0.8f, 1.2f);
      if (bu + width > rw - 0.1f) break;
      bookcase(f, bu, width, D - 0.01f);
      bu += width + 0.05f;
      ++placed;
    }
    // Extra bookcases on the side walls when the back wall is full
    for (int i = placed; i < nb; ++i) {
      const float width = rng_.uniform(0.8f, 1.1f);
      const float d_start = 2.0f + float(i - placed) * 1.2f;
      if (d_start + width > D - 0.5f) break;
      // Against the side wall at u = 0
      const float t0 = d_start, t1 = d_start + width;
      put(shelf_, f.box(0.01f, 0.35f, 0, 2.0f, t0, t0 + 0.02f));
      put(shelf_, f.box(0.01f, 0.35f, 0, 2.0f, t1 - 0.02f, t1));
      for (int s = 0; s < 5; ++s) {
        const float base = 0.05f + float(s) * 0.39f;
        put(shelf_, f.box(0.01f, 0.35f, base - 0.02f, base, t0, t1));
        for (float dd = t0 + 0.03f; dd < t1 - 0.06f;) {
          const float bw = rng_.uniform(0.02f, 0.05f);
          const float bh = rng_.uniform(0.17f, 0.3f), bd = rng_.uniform(0.15f, 0.26f);
          put(books_[size_t(rng_.range(0, int(books_.size()) - 1))], f.box(0.02f, 0.02f + bd, base, base + bh, dd, dd + bw));
          dd += bw + 0.002f;
        }
      }
    }
    // Desk row r reaches d = 3.0 + 1.9 r (its chair starts at 1.6 + 1.9 r).
    const float back = D - (placed > 0 ? 0.4f : 0.05f);
    const float d_lo = 2.1f;
    const int cols = std::max(0, int((rw - 0.4f) / 1.7f));
    const int rows = back >= 3.0f ? int((back - 3.0f) / 1.9f) + 1 : 0;
    const int want = std::min(rng_.range(p_.desks_min, std::max(p_.desks_min, p_.desks_max)), cols * rows);
    for (int i = 0; i < want; ++i) {
      const int c = i % cols, r = i / cols;
      const float cu = (float(c) + 0.5f) * rw / float(cols), cd = d_lo + 0.35f + float(r) * 1.9f + 0.2f;
      desk(f, cu, cd, lit);
    }
  }

  // The stair tower: two flights per storey (lane 0 up to the half landing, lane 1 up to the next storey's
  // landing), a divider between the lanes, a light over every landing.
  void build_tower() {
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

  // ---- Cameras and walkthroughs ----
  static Vec3f eye_at(float x, float floor_y, float z) { return {x, floor_y + kEye, z}; }

  void camera(const std::string& name, const Vec3f& eye, const Vec3f& target) {
    CameraDesc c;
    c.name = name;
    c.eye = eye;
    c.target = target;
    c.vfov_degrees = 60.0f;
    b_.scene.cameras.push_back(c);
  }

  // A path through the waypoints at walking speed, looking where it goes.
  void path(const std::string& name, const std::vector<Vec3f>& points) {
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

  void add_office_cameras(const std::vector<RoomPlan>& south_rooms, bool tower) {
    const float H = p_.storey_height, t = kWall, Dr = p_.room_depth, Wc = p_.corridor_width;
    const float zc = t + Dr + t + Wc / 2;  // wing 0's corridor centre line
    const RoomPlan& office = south_rooms.at(0);
    const RoomPlan& closed = south_rooms.at(std::min<size_t>(1, south_rooms.size() - 1));
    auto inside = [&](const RoomPlan& r, float u, float d) {  // south room: d from the corridor wall, -z
      return eye_at(r.x0 + u, 0, r.z1 - d);
    };
    const float door_x = office.x0 + office.door_u + kDoorW / 2;
    camera("office", inside(office, office.door_u + kDoorW / 2, 1.0f),
           Vec3f(office.x1 - 0.3f, 1.0f, office.z0 + 0.5f));
    camera("closed-office", inside(closed, closed.door_u + kDoorW / 2, 0.8f), Vec3f(closed.x0 + 0.3f, 1.0f, closed.z0 + 0.5f));
    camera("corridor", eye_at(x0_ + 0.3f, 0, zc), eye_at(X_, 0, zc) - Vec3f(0, 0.1f, 0));
    camera("lobby", eye_at(lobby_x_, 0, t + 0.5f), eye_at(lobby_x_, 0, Z_) - Vec3f(0, 0.1f, 0));
    const float lane0 = tower_z_ + kLaneW / 2, lane1 = tower_z_ + 1.5f * kLaneW + kDivider;
    const float sdoor = tower_z_ + 0.15f + kDoorW / 2;
    if (tower) {
      camera("stairs", eye_at(-0.5f, 0, lane0), eye_at(-tower_len_ + kLanding, H / 2, lane0));
      const float top = float(p_.storeys - 1) * H;
      camera("top-corridor", eye_at(X_ - t - 0.5f, top, zc), eye_at(x0_, top, zc) - Vec3f(0, 0.1f, 0));
    }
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

  // ---- The conference hall ----
  void build_hall() {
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
};

}  // namespace

Building generate_building(const BuildingParams& params, uint64_t seed) { return Generator(params, seed).run(); }

}  // namespace candela
