// Daylight as pure functions: the analytic clear sky of Preetham, Shirley & Smits 1999, "A Practical
// Analytic Model for Daylight" (the Perez formula for Y, x, y with the paper's turbidity tables), the
// sun's direct beam after the atmosphere (the paper's appendix A.2 transmittances), and the sun's
// position for a place and clock time (the formulas of NOAA's Solar Calculator spreadsheet, after Meeus,
// "Astronomical Algorithms").
//
// World frame: +Y up, +X east, -Z north (so +Z south). Directions are unit vectors.
//
// Units: the RGB values are linear Rec.709. Two conventions meet here, and each function says which:
// - photometric/683: a quantity measured in photometric units (cd/m^2, lux) divided by 683 lm/W, so
//   that its Rec.709 luminance times 683 is the photometric value (the sky);
// - radiometric: W/m^2 (or W/(m^2 sr)) of broadband solar power, each channel attenuated as at one
//   representative wavelength (the sun's beam from preetham_sun_irradiance).
// The two differ by the luminous efficacy of daylight (about 100 lm/W, not 683), so a sky in one and a
// sun in the other make the sun about 7 times too bright against the sky. preetham_sun_irradiance_sky_units
// gives the sun in the sky's photometric/683 convention for scenes that use both.
#pragma once

#include <string>

#include "core/math.h"

namespace candela {

// The sky's parameters. Turbidity is the paper's T: 2 very clear, 3 clear, 6 hazy, 10 close to overcast;
// the model is fitted for [1.7, 10] (sky_problem rejects values outside).
struct SkyModel {
  Vec3f sun_dir;  // unit, towards the sun, world frame Y up
  float turbidity = 3.0f;
};

// "" when the sky can be evaluated, otherwise one short reason for the loader to report: turbidity
// outside [1.7, 10] or not finite, or a sun direction that is not a finite non-zero vector.
std::string sky_problem(const SkyModel& sky);

// Linear Rec.709 RGB radiance of the clear sky (without the sun's disc) arriving from unit direction
// `dir` (pointing away from the viewer into the sky), photometric/683: Preetham's luminance in cd/m^2
// divided by 683 lm/W, its chromaticity xy -> XYZ -> linear Rec.709, negative channels clamped to 0.
// Zero below the horizon (dir.y <= 0).
// Sun below the horizon (Preetham is not defined there; an approximation, not a twilight model): the
// sky is evaluated with the sun's elevation clamped to 0 at the same azimuth and scaled by
// sky_twilight_fade, so it falls linearly to zero as the sun goes from 0 to -6 degrees (civil twilight).
// Inputs sky_problem rejects still give finite values: turbidity is clamped into [1.7, 10] (NaN to 1.7),
// and a sun_dir that is not a finite non-zero vector gives zero. sun_dir need not be unit length.
Vec3f preetham_sky_radiance(const SkyModel& sky, const Vec3f& dir);

// Preetham's zenith luminance Y_z in cd/m^2 (sec. 3.2 / appendix A.2, given there in kcd/m^2) for
// turbidity T and the sun's zenith angle theta_s in radians, in [0, pi/2].
float preetham_zenith_luminance(float turbidity, float sun_theta);

// Factor in [0, 1] by which the sky is scaled for a sun at this elevation in degrees: 1 at or above the
// horizon, linear down to exactly 0 at -6 degrees and below.
float sky_twilight_fade(float sun_elevation_deg);

// Irradiance of the sun's direct beam at the ground on a plane facing the sun, radiometric, in W/m^2 per
// RGB unit, for this turbidity and the sun's elevation: the extraterrestrial 1361 W/m^2 (Kopp & Lean
// 2011), taken as white (equal RGB) outside the atmosphere, times Preetham's appendix A.2 transmittances
// with lambda in um and the air mass m of Kasten & Young 1989: Rayleigh exp(-0.008735 lambda^-4.08 m),
// aerosol exp(-beta lambda^-1.3 m) with the Angstrom beta = 0.04608 T - 0.04586, and ozone
// exp(-k_o 0.35cm m) with k_o from the appendix's table (after Iqbal 1983), interpolated to 615 nm.
// Simplified spectrum: one wavelength per channel, 615 nm for R, 550 nm for G, 465 nm for B, applied to
// the whole broadband 1361 W/m^2; the appendix's water-vapour and mixed-gas absorption act only above
// 690 nm and are left out. Zero when the sun is at or below the horizon; turbidity and sun_dir are
// treated as by preetham_sky_radiance.
Vec3f preetham_sun_irradiance(const SkyModel& sky);

// The same beam in the sky's photometric/683 convention: illuminance in lux divided by 683 lm/W, per
// RGB unit. An approximation: preetham_sun_irradiance times kSunLuminousEfficacy / 683, i.e. the
// attenuated beam given the extraterrestrial sun's luminous efficacy (the atmosphere's change of the
// spectrum within the visible is kept only through the three channels).
Vec3f preetham_sun_irradiance_sky_units(const SkyModel& sky);

// Luminous efficacy of sunlight outside the atmosphere, lm/W: the luminous solar constant 133.8 klx
// (Darula, Kittler & Gueymard 2005) over 1361 W/m^2.
inline constexpr float kSunLuminousEfficacy = 133800.0f / 1361.0f;

// A place on Earth and a clock time there.
struct SunPlace {
  double latitude_deg = 37.87;     // north positive
  double longitude_deg = -122.26;  // east positive
  int year = 2026, month = 6, day = 21;  // Gregorian calendar, local date
  double local_hours = 12.0;       // clock time in [0, 24] in the zone below
  double utc_offset_hours = -7.0;  // the zone: local clock time minus UTC, in [-14, 14]
};

// "" when the place and time are valid, otherwise one reason: a non-finite number, latitude outside
// [-90, 90], longitude outside [-180, 180], a year outside [1583, 3000] (the Gregorian calendar, and
// centuries where Meeus's series for the sun hold), a bad date (month 13, Feb 30, Feb 29 outside leap
// years), hours outside [0, 24] or a UTC offset outside [-14, 14].
std::string sun_place_problem(const SunPlace& place);

// The sun's elevation above the horizon in degrees (negative below) and its azimuth in degrees in
// [0, 360), from north through east. The NOAA Solar Calculator spreadsheet's equations (Meeus,
// "Astronomical Algorithms" ch. 25: apparent longitude, corrected obliquity, declination, equation of
// time; then the hour angle from true solar time), with an exact Gregorian Julian day in place of the
// spreadsheet's 1901-2099 one. Within about 0.01 degrees of the Astronomical Almanac's solar formulas
// over 1990-2060. Geometric position: no atmospheric refraction (which lifts the sun by about 0.5
// degrees at the horizon, and which the spreadsheet adds). Both angles are NaN when
// sun_place_problem(place) is not "".
struct SunAngles {
  double elevation_deg, azimuth_deg;
};
SunAngles sun_angles(const SunPlace& place);

// Unit direction towards the sun in Candela's world frame (+Y up, +X east, -Z north), from the same
// angles as sun_angles. Points below the horizon at night; (0, 0, 0) when sun_place_problem(place) is
// not "" (which sky_problem then reports).
Vec3f sun_direction(const SunPlace& place);

}  // namespace candela
