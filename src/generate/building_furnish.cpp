// The building generator's furniture (generator.h): each room's door leaf, ceiling panels, bookcases and
// desks (with chair, monitor, keyboard, papers, pencils and lamp), all from the room's own stream.
#include <algorithm>
#include <cmath>

#include "generate/generator.h"

namespace candela::generator {

// Door, panels, desks, bookcases of one room. `wz0` is the corridor wall's low z. Returns how far along
// the back wall its bookcases reach.
float Generator::furnish(const RoomPlan& rp, float y, float wz0) {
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
  return placed > 0 ? bu - 0.05f : 0.0f;
}

void Generator::bookcase(const RoomFrame& f, float u0, float width, float depth_d) {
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

// A desk at (u, d) in the room frame (its centre), facing the door wall, with its lamp and chair.
void Generator::desk(const RoomFrame& f, float u, float d, bool lit) {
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
    const float dd = rng_.uniform(-0.15f, 0.15f);  // named draws in GCC's argument order (right to left), as always
    const float du = rng_.uniform(0.2f, 0.35f);
    const Vec3f c = f.at(u0 + du, h + 0.001f + 0.002f * float(i), d + dd);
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
  const float turn = rng_.uniform(-0.5f, 0.5f);  // named draws in GCC's argument order (right to left), as always
  const float du = rng_.uniform(-0.2f, 0.2f);
  chair(f.at(u + du, 0, d0 - 0.4f), (f.dir > 0 ? 0.0f : kPi) + turn);
}

// An office chair at floor point p; its back is on the side of `yaw`'s +z.
void Generator::chair(const Vec3f& p, float yaw) {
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

}  // namespace candela::generator
