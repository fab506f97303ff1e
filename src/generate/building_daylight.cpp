// The building generator's daylight (generator.h; building.h's DaylightParams): windows in the office
// block's outer walls for the rooms along them, each recorded as a portal, and the checks of the sun's
// date and time. Nothing here draws from a stream, so a building with daylight is the building without
// it, with holes in its outer walls.
#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "generate/generator.h"

namespace candela {

namespace {
// The n digits of s from `from` as a number, or -1 when one of them is not a digit.
int digits(const std::string& s, size_t from, size_t n) {
  int v = 0;
  for (size_t i = from; i < from + n; ++i) {
    if (s[i] < '0' || s[i] > '9') return -1;
    v = 10 * v + (s[i] - '0');
  }
  return v;
}
}  // namespace

bool is_date(const std::string& s) {
  if (s.size() != 10 || s[4] != '-' || s[7] != '-') return false;
  const int y = digits(s, 0, 4), m = digits(s, 5, 2), d = digits(s, 8, 2);
  if (y < 1900 || y > 2100 || m < 1 || m > 12 || d < 1) return false;
  static constexpr int days[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  return d <= days[m - 1] + (m == 2 && leap ? 1 : 0);
}

bool is_clock_time(const std::string& s) {
  if (s.size() != 5 || s[2] != ':') return false;
  const int h = digits(s, 0, 2), m = digits(s, 3, 2);
  return h >= 0 && h <= 23 && m >= 0 && m <= 59;
}

namespace generator {

// Windows (metres): sill and head above the storey's floor, the share of the outer wall one may take, the
// least width worth a window and its clearance from a bookcase or a side wall.
constexpr float kSill = 0.9f, kHead = 2.1f, kWindowShare = 0.6f, kMinWindow = 0.6f, kClearance = 0.3f;
// A window above the bookcases (at most 2.2 m tall) for a back wall lined with them, 0.2 m under the ceiling.
constexpr float kHighSill = 2.3f, kHighHead = 2.9f, kHighMin = 0.3f;

void Generator::check_daylight_params() const {
  const DaylightParams& d = p_.daylight;
  if (!d.enabled) return;
  if (p_.hall) throw_user_error("building: daylight (outer windows) is for the office block, not the '{}' preset's hall", p_.preset);
  if (!(d.latitude >= -90 && d.latitude <= 90 && d.longitude >= -180 && d.longitude <= 180))
    throw_user_error("building: daylight latitude {} and longitude {} must be in [-90, 90] and [-180, 180] degrees",
                     d.latitude, d.longitude);
  if (!is_date(d.date)) throw_user_error("building: daylight date '{}' is not a date YYYY-MM-DD (years 1900 to 2100)", d.date);
  if (!is_clock_time(d.time)) throw_user_error("building: daylight time '{}' is not a clock time HH:MM (00:00 to 23:59)", d.time);
  if (!(d.utc_offset >= -12 && d.utc_offset <= 14)) throw_user_error("building: daylight UTC offset {} h is not in [-12, 14]", d.utc_offset);
  if (!(d.turbidity >= 1 && d.turbidity <= 10)) throw_user_error("building: daylight turbidity {} is not in [1, 10]", d.turbidity);
  if (!(d.sun_angle > 0 && d.sun_angle <= 10)) throw_user_error("building: daylight sun angle {} degrees is not in (0, 10]", d.sun_angle);
}

void Generator::plan_outer_windows(int w, int side, float y, const std::vector<RoomPlan>& plans) {
  // The back wall of wing 0's -z row is the north wall, of the last wing's +z row the south wall;
  // bookcases line it from u = 0 (the room's west end) to shelves_u.
  const bool north_wall = w == 0 && side == 0, south_wall = w + 1 == p_.wings && side == 1;
  if (north_wall || south_wall)
    for (const RoomPlan& rp : plans)
      outer_window(north_wall ? kNorthWall : kSouthWall, rp, y, rp.x0, rp.x1, rp.x0 + rp.shelves_u, rp.x1);
  // The east wall is the row's last room's side wall at u = rw (extra bookcases stand at u = 0)
  const RoomPlan& last = plans.back();
  outer_window(kEastWall, last, y, last.z0, last.z1, last.z0, last.z1);
}

void Generator::outer_window(OuterWall which, const RoomPlan& rp, float y, float s0, float s1, float f0, float f1) {
  // Size and place: centred on the part free of bookcases; when they leave too little, above them; when
  // the storey is too low for that, centred on the wall behind them (every room on an outer wall, the
  // `office` camera's among them, gets its window)
  const float share = kWindowShare * (s1 - s0);
  float ww = std::min(share, f1 - f0 - 2 * kClearance), c = (f0 + f1) / 2, ylo = y + kSill, yhi = y + kHead;
  if (ww < kMinWindow) {
    ww = share;
    c = (s0 + s1) / 2;
    if (y + Hc_ - 0.2f - (y + kHighSill) >= kHighMin) ylo = y + kHighSill, yhi = std::min(y + kHighHead, y + Hc_ - 0.2f);
  }
  if (ww < kMinWindow) return;  // the wall is too short
  const float a = c - ww / 2, b = c + ww / 2;
  outer_openings_[which].push_back({a, b, ylo, yhi});

  // The portal: the hole's outer face, counter-clockwise seen from inside ((c1 - c0) x (c2 - c0) inwards)
  BuildingPortal portal;
  portal.space = rp.space;
  switch (which) {
    case kNorthWall:  // z = 0, inwards +z = (+x) x (+y)
      portal.corners = {Vec3f(a, ylo, 0), Vec3f(b, ylo, 0), Vec3f(b, yhi, 0), Vec3f(a, yhi, 0)};
      break;
    case kSouthWall:  // z = Z_, inwards -z = (-x) x (+y)
      portal.corners = {Vec3f(b, ylo, Z_), Vec3f(a, ylo, Z_), Vec3f(a, yhi, Z_), Vec3f(b, yhi, Z_)};
      break;
    case kEastWall:  // x = X_, inwards -x = (+z) x (+y)
      portal.corners = {Vec3f(X_, ylo, a), Vec3f(X_, ylo, b), Vec3f(X_, yhi, b), Vec3f(X_, yhi, a)};
      break;
  }
  b_.portals.push_back(portal);
  b_.spaces[rp.space].outer_window = true;
}

void Generator::build_outer_walls(float y) {
  const float t = kWall;
  wall(false, 0, Z_, X_ - t, X_, y, y + Hc_, outer_openings_[kEastWall], wall_);
  wall(true, t, X_ - t, 0, t, y, y + Hc_, outer_openings_[kNorthWall], wall_);
  wall(true, t, X_ - t, Z_ - t, Z_, y, y + Hc_, outer_openings_[kSouthWall], wall_);
  for (std::vector<Opening>& o : outer_openings_) o.clear();
}

}  // namespace generator
}  // namespace candela
