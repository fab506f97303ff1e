// The sun and the sky of a scene as functions of the time of day: the sky baked into an environment
// map for a sun position (Preetham et al. 1999, scene/sky.h), and the sun and sky of a scene whose sun
// is placed by date and time (Scene::daylight) moved to another clock time, as the JSON loader would
// have made them at that time (`walk --edits` and the viewer's time-of-day keys use it).
#pragma once

#include <optional>
#include <string>

#include "core/math.h"
#include "scene/scene.h"
#include "scene/sky.h"

namespace candela {

// The sky over width x width / 2 texels, each texel's radiance at its centre direction; below the
// horizon (the lower half of the rows) a Lambertian ground far away of albedo `ground`, lit by this sky
// and the sun (irradiance sun_e along sky.sun_dir): albedo / pi x the horizontal irradiance. Leaves the
// environment's distribution to build_environment_distribution.
void bake_sky(Environment& env, const SkyModel& sky, int width, float ground, const Vec3f& sun_e);

// The texel choice of sample_li: luminance x sin(theta) at each texel's row centre (finalize_scene
// calls it for every environment).
void build_environment_distribution(Environment& env);

// The sun's direction and irradiance (when it comes from the sky model) for the scene's place and
// date at clock time `local_hours` (in [0, 24]), and the baked sky rebuilt for it: what loading the
// scene's JSON with that "time" gives. "" when done, else the reason (the scene's sun is not placed by
// date and time; hours outside [0, 24]) and the scene is unchanged.
std::string set_time_of_day(Scene& scene, double local_hours);

// "HH:MM" of a clock time in hours (rounded to the minute), and the hours of "HH:MM" or "HH:MM:SS"
// (empty when the text is not a time of day in [00:00, 24:00]).
std::string clock_text(double local_hours);
std::optional<double> parse_clock(const std::string& text);

}  // namespace candela
