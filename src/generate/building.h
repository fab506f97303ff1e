// Procedural office buildings at any size (docs/BUILDINGS.md): storeys of furnished rooms along
// corridors, a lobby joining the corridors, a stair tower joining the storeys, doors (some closed),
// windows between rooms and corridors, ceiling panels, desk lamps and corridor lights, named cameras and
// walkthrough paths; opt-in daylight (outer windows, recorded as portals, and the sun and sky of the JSON
// scene). Deterministic: the same parameters and seed always give the same building, and the same files
// byte for byte.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/math.h"
#include "scene/scene.h"

namespace candela {

// Daylight (docs/BUILDINGS.md, "Daylight"): with `enabled`, every room on the block's outer walls gets a
// window (a hole, no glass) in each of its outer walls, each recorded as a BuildingPortal, and write_building adds
// the "sun", "environment" and "portals" keys. The windows draw nothing from any stream: the rest of the
// building (rooms, furniture, lights, cameras, paths) is the one generated without daylight. The other
// fields only go to the JSON (where and when the sun is); they do not change the geometry.
// Compass of the "sun" key: +x east, +y up, -z north (generator.h: which outer wall faces where).
struct DaylightParams {
  bool enabled = false;
  double latitude = 37.87;     // degrees, north positive, [-90, 90]
  double longitude = -122.26;  // degrees, east positive, [-180, 180]
  std::string date = "2026-06-21";  // local date, YYYY-MM-DD (is_date)
  std::string time = "10:00";       // local clock time, HH:MM (is_clock_time)
  double utc_offset = -7;      // hours, local clock time minus UTC, [-12, 14]
  double turbidity = 3;        // sky haze, [1, 10] (1 very clear, 3 clear, 10 hazy)
  double sun_angle = 0.53;     // the sun's apparent diameter, degrees
};

// "YYYY-MM-DD" naming a real day of the years 1900 to 2100 (2026-02-30 is not one).
bool is_date(const std::string& s);
// "HH:MM" from 00:00 to 23:59.
bool is_clock_time(const std::string& s);

struct BuildingParams {
  std::string preset = "custom";
  // Layout of the office block (metres). A storey has `wings` parallel corridors along x, each with
  // `rooms_per_side` rooms on both sides; a lobby along z at the west end joins them, and a stair tower
  // west of the lobby joins the storeys (when there is more than one).
  int storeys = 2;
  int wings = 1;
  int rooms_per_side = 3;
  float room_width = 4.5f;  // mean; widths vary by +-30% along a corridor
  float room_depth = 6.0f;
  float corridor_width = 2.4f;
  float storey_height = 3.5f;  // floor to floor; rooms are 0.3 m lower (the slab)
  // Furniture per room: desks (each with a chair, monitor, keyboard, pencil cup and pencils, papers, and a
  // lamp), bookcases with shelves of books.
  int desks_min = 2, desks_max = 4;
  int bookcases_min = 0, bookcases_max = 2;
  int pencils_per_desk = 4;
  // Lights
  float panel_spacing = 1.5f;   // ceiling panels on a grid of about this pitch (emissive quads)
  bool panel_housings = true;   // a box around each panel (12 triangles)
  float lamp_share = 0.7f;      // share of desks whose lamp (a spot light) is on
  float corridor_light_spacing = 4.0f;  // corridor and lobby point lights
  float lights_off_share = 0.1f;        // rooms with every light off
  float closed_share = 0.3f;            // rooms whose door is shut
  float window_share = 0.35f;           // rooms with an open window onto their corridor
  // The conference preset: one hall instead of the office block.
  bool hall = false;
  int hall_panels_x = 14, hall_panels_z = 14, hall_spots = 6;
  // Outer windows and the sun (office block only; off by default).
  DaylightParams daylight;
};

// Names of the presets: small, erw10, ellipse, conference, soda.
std::vector<std::string> building_presets();
// The preset's parameters; throws UserError listing the presets for an unknown name.
BuildingParams building_preset(const std::string& name);

enum class SpaceKind : uint8_t { Room, Corridor, Lobby, Stairs, Hall };
const char* space_kind_name(SpaceKind kind);

// An interior volume (its air, walls excluded) and which others it opens onto.
struct Space {
  std::string name;
  SpaceKind kind = SpaceKind::Room;
  int storey = 0;  // -1 for the stair tower, which spans all storeys
  Bounds3f bounds;
  bool door_closed = false;
  bool window = false;
  bool lights_off = false;
  bool outer_window = false;      // daylight: a window in an outer wall (onto the outside, which is no space)
  std::vector<uint32_t> open_to;  // spaces joined to this one by a doorway, window or open junction
};

// A daylight window as the renderer samples the sky through it: the rectangle of its outer face (the
// plane of the outer wall's outside), world space, corners counter-clockwise seen from inside, so that
// (c1 - c0) x (c2 - c0) points into the building.
struct BuildingPortal {
  std::array<Vec3f, 4> corners;
  uint32_t space = 0;  // the room the window belongs to (index into Building::spaces)
};

struct Building {
  BuildingParams params;
  uint64_t seed = 0;
  // The scene, not yet finalized: meshes grouped by storey and material (each lit room's ceiling panels
  // one emissive mesh of separate quads: one light per panel), point and spot lights, cameras, paths.
  Scene scene;
  std::vector<Space> spaces;
  std::vector<BuildingPortal> portals;  // one per outer window (daylight only)
  size_t panel_lights = 0;  // area lights once loaded with one light per connected emissive surface
  size_t light_count() const { return panel_lights + scene.lights.size(); }
  size_t triangle_count() const { return scene.triangle_count(); }
};

// Builds the building; throws UserError for parameters out of range.
Building generate_building(const BuildingParams& params, uint64_t seed);

// Writes `json_path` (Candela's scene file: the include, camera paths and render settings) and the
// geometry, lights and cameras as a .glb beside it with the same stem. Both written atomically. With
// daylight, the JSON also holds "sun", "environment" and "portals" (docs/BUILDINGS.md).
// Returns the .glb's path.
std::filesystem::path write_building(const Building& building, const std::filesystem::path& json_path);

// Index of the space whose bounds contain `p` (within `slack` metres), or -1.
int space_containing(const std::vector<Space>& spaces, const Vec3f& p, float slack = 0.0f);

}  // namespace candela
