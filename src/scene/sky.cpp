#include "scene/sky.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace candela {

namespace {

constexpr float kLumensPerWatt = 683.0f;
constexpr float kMinTurbidity = 1.7f, kMaxTurbidity = 10.0f;
constexpr float kDegrees = 180.0f / kPi;

// The unit vector along d, scaled first by its largest component so that neither tiny nor huge finite
// vectors overflow; false when d is not a finite non-zero vector.
bool unit_direction(const Vec3f& d, Vec3f& out) {
  float m = max_component(vabs(d));
  if (!std::isfinite(m) || !(m > 0)) return false;
  out = normalize(d / m);
  return true;
}

// Turbidity clamped into the model's range [1.7, 10] (NaN to 1.7), so that every sky stays finite.
float model_turbidity(float t) { return std::fmin(std::fmax(t, kMinTurbidity), kMaxTurbidity); }

// The five coefficients of the Perez et al. 1993 sky distribution function.
struct PerezCoefficients {
  float A, B, C, D, E;
};

// Preetham et al. 1999, appendix A.2: the coefficients for luminance Y and chromaticities x, y, each
// linear in turbidity T.
PerezCoefficients perez_Y(float T) {
  return {0.1787f * T - 1.4630f, -0.3554f * T + 0.4275f, -0.0227f * T + 5.3251f, 0.1206f * T - 2.5771f,
          -0.0670f * T + 0.3703f};
}
PerezCoefficients perez_x(float T) {
  return {-0.0193f * T - 0.2592f, -0.0665f * T + 0.0008f, -0.0004f * T + 0.2125f, -0.0641f * T - 0.8989f,
          -0.0033f * T + 0.0452f};
}
PerezCoefficients perez_y(float T) {
  return {-0.0167f * T - 0.2608f, -0.0950f * T + 0.0092f, -0.0079f * T + 0.2102f, -0.0441f * T - 1.6537f,
          -0.0109f * T + 0.0529f};
}

// Perez's F(theta, gamma) = (1 + A e^(B / cos theta)) (1 + C e^(D gamma) + E cos^2 gamma), theta the view
// direction's zenith angle and gamma its angle to the sun. cos_theta > 0; B < 0 for T >= 1.7, so the
// exponential goes to 0 (not infinity) at the horizon.
float perez(const PerezCoefficients& p, float cos_theta, float gamma, float cos_gamma) {
  return (1 + p.A * std::exp(p.B / cos_theta)) * (1 + p.C * std::exp(p.D * gamma) + p.E * cos_gamma * cos_gamma);
}

// Preetham et al. 1999, appendix A.2: zenith chromaticities x_z, y_z as [T^2 T 1] M [theta^3 theta^2
// theta 1]^T, theta the sun's zenith angle in radians.
float zenith_x(float T, float th) {
  float th2 = th * th, th3 = th2 * th;
  return (0.00166f * th3 - 0.00375f * th2 + 0.00209f * th) * T * T +
         (-0.02903f * th3 + 0.06377f * th2 - 0.03202f * th + 0.00394f) * T +
         (0.11693f * th3 - 0.21196f * th2 + 0.06052f * th + 0.25886f);
}
float zenith_y(float T, float th) {
  float th2 = th * th, th3 = th2 * th;
  return (0.00275f * th3 - 0.00610f * th2 + 0.00317f * th) * T * T +
         (-0.04214f * th3 + 0.08970f * th2 - 0.04153f * th + 0.00516f) * T +
         (0.15346f * th3 - 0.26756f * th2 + 0.06670f * th + 0.26688f);
}

// CIE XYZ to linear Rec.709 (sRGB primaries, D65 white), negative channels clamped to 0.
Vec3f xyz_to_rec709(float X, float Y, float Z) {
  Vec3f rgb(3.2404542f * X - 1.5371385f * Y - 0.4985314f * Z, -0.9692660f * X + 1.8760108f * Y + 0.0415560f * Z,
            0.0556434f * X - 0.2040259f * Y + 1.0572252f * Z);
  return vmax(rgb, Vec3f(0.0f));
}

// Relative optical air mass for a sun at zenith angle z in degrees (Kasten & Young 1989).
float air_mass(float zenith_deg) {
  return 1.0f / (std::cos(zenith_deg / kDegrees) + 0.50572f * std::pow(96.07995f - zenith_deg, -1.6364f));
}

}  // namespace

std::string sky_problem(const SkyModel& sky) {
  if (!std::isfinite(sky.turbidity)) return "turbidity not finite";
  if (sky.turbidity < kMinTurbidity || sky.turbidity > kMaxTurbidity)
    return fmt::format("turbidity {} outside [1.7, 10]", sky.turbidity);
  Vec3f s;
  if (!unit_direction(sky.sun_dir, s)) return "sun direction not a finite non-zero vector";
  return "";
}

float preetham_zenith_luminance(float turbidity, float sun_theta) {
  float chi = (4.0f / 9.0f - turbidity / 120.0f) * (kPi - 2 * sun_theta);
  float kcd = (4.0453f * turbidity - 4.9710f) * std::tan(chi) - 0.2155f * turbidity + 2.4192f;
  return 1000.0f * kcd;
}

float sky_twilight_fade(float sun_elevation_deg) {
  if (sun_elevation_deg >= 0) return 1.0f;
  if (!(sun_elevation_deg > -6.0f)) return 0.0f;  // also NaN
  return 1.0f + sun_elevation_deg / 6.0f;
}

Vec3f preetham_sky_radiance(const SkyModel& sky, const Vec3f& dir) {
  Vec3f w, sun;
  if (!(dir.y > 0) || !unit_direction(dir, w) || !unit_direction(sky.sun_dir, sun)) return Vec3f(0.0f);

  // Sun below the horizon: fade, and evaluate as if it stood on the horizon at its azimuth
  float fade = sky_twilight_fade(std::asin(clamp(sun.y, -1.0f, 1.0f)) * kDegrees);
  if (fade == 0) return Vec3f(0.0f);
  if (sun.y < 0) sun = normalize(Vec3f(sun.x, 0.0f, sun.z));  // |sun.y| < sin 6 deg: x, z not both 0
  float T = model_turbidity(sky.turbidity);
  float theta_s = std::acos(clamp(sun.y, 0.0f, 1.0f));

  // Perez distributions, each normalised by its value at the zenith (theta 0, gamma theta_s)
  float cos_gamma = clamp(dot(w, sun), -1.0f, 1.0f);
  float gamma = std::acos(cos_gamma);
  float cos_theta = std::fmin(w.y, 1.0f);
  float cos_theta_s = std::cos(theta_s);
  auto relative = [&](const PerezCoefficients& p) {
    return perez(p, cos_theta, gamma, cos_gamma) / perez(p, 1.0f, theta_s, cos_theta_s);
  };
  float Y = preetham_zenith_luminance(T, theta_s) * relative(perez_Y(T));  // cd/m^2
  float x = zenith_x(T, theta_s) * relative(perez_x(T));
  float y = zenith_y(T, theta_s) * relative(perez_y(T));
  if (!(y > 0) || !(Y > 0)) return Vec3f(0.0f);

  // xyY -> XYZ in photometric/683 -> linear Rec.709
  float Yw = fade * Y / kLumensPerWatt;
  return xyz_to_rec709(x / y * Yw, Yw, (1 - x - y) / y * Yw);
}

Vec3f preetham_sun_irradiance(const SkyModel& sky) {
  Vec3f sun;
  if (!unit_direction(sky.sun_dir, sun) || !(sun.y > 0)) return Vec3f(0.0f);
  float T = model_turbidity(sky.turbidity);
  float m = air_mass(std::acos(std::fmin(sun.y, 1.0f)) * kDegrees);

  // Preetham appendix A.2 at one wavelength per channel (um): Rayleigh, aerosol (Angstrom alpha 1.3),
  // ozone (0.35 cm, k_o in 1/cm from Iqbal 1983 p.127, interpolated to 615 nm)
  constexpr float kLambda[3] = {0.615f, 0.550f, 0.465f};
  constexpr float kOzone[3] = {0.1125f, 0.085f, 0.008f};
  constexpr float kOzoneThickness = 0.35f;
  float beta = 0.04608f * T - 0.04586f;
  Vec3f E;
  for (int c = 0; c < 3; ++c) {
    float tau_rayleigh = 0.008735f * std::pow(kLambda[c], -4.08f);
    float tau_aerosol = beta * std::pow(kLambda[c], -1.3f);
    float tau_ozone = kOzone[c] * kOzoneThickness;
    E[c] = 1361.0f * std::exp(-m * (tau_rayleigh + tau_aerosol + tau_ozone));
  }
  return E;
}

Vec3f preetham_sun_irradiance_sky_units(const SkyModel& sky) {
  return preetham_sun_irradiance(sky) * (kSunLuminousEfficacy / kLumensPerWatt);
}

namespace {

bool leap_year(int y) { return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0; }
int days_in_month(int y, int m) {
  constexpr int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return m == 2 && leap_year(y) ? 29 : kDays[m - 1];
}

// Julian day number of a Gregorian date (the day starting at noon UTC of that date).
long julian_day_number(int y, int m, int d) {
  long a = (14 - m) / 12, yy = y + 4800 - a, mm = m + 12 * a - 3;
  return d + (153 * mm + 2) / 5 + 365 * yy + yy / 4 - yy / 100 + yy / 400 - 32045;
}

// One of the range checks of sun_place_problem: "" or "<name> <v> outside [lo, hi]".
std::string range_problem(const char* name, double v, double lo, double hi) {
  if (!std::isfinite(v)) return fmt::format("{} not finite", name);
  if (v < lo || v > hi) return fmt::format("{} {} outside [{}, {}]", name, v, lo, hi);
  return "";
}

double radians(double deg) { return deg * kPiD / 180; }
double degrees(double rad) { return rad * 180 / kPiD; }
double sqr_d(double x) { return x * x; }

}  // namespace

std::string sun_place_problem(const SunPlace& p) {
  for (const std::string& r : {range_problem("latitude", p.latitude_deg, -90, 90),
                               range_problem("longitude", p.longitude_deg, -180, 180),
                               range_problem("hours", p.local_hours, 0, 24),
                               range_problem("UTC offset", p.utc_offset_hours, -14, 14)})
    if (!r.empty()) return r;
  if (p.year < 1583 || p.year > 3000) return fmt::format("year {} outside [1583, 3000]", p.year);
  if (p.month < 1 || p.month > 12 || p.day < 1 || p.day > days_in_month(p.year, p.month))
    return fmt::format("bad date {:04}-{:02}-{:02}", p.year, p.month, p.day);
  return "";
}

SunAngles sun_angles(const SunPlace& p) {
  if (!sun_place_problem(p).empty()) {
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    return {kNaN, kNaN};
  }

  // Julian centuries since J2000.0 at the UTC instant (the UTC date may be a day off the local one)
  double utc_hours = p.local_hours - p.utc_offset_hours;
  double jd = double(julian_day_number(p.year, p.month, p.day)) - 0.5 + utc_hours / 24;
  double T = (jd - 2451545.0) / 36525;

  // NOAA Solar Calculator spreadsheet (after Meeus, "Astronomical Algorithms", ch. 25): the sun's
  // apparent longitude, the corrected obliquity, the declination and the equation of time, in degrees
  // and minutes as there
  double L0 = std::fmod(280.46646 + T * (36000.76983 + T * 0.0003032), 360.0);
  double M = 357.52911 + T * (35999.05029 - 0.0001537 * T);
  double e = 0.016708634 - T * (0.000042037 + 0.0000001267 * T);
  double C = std::sin(radians(M)) * (1.914602 - T * (0.004817 + 0.000014 * T)) +
             std::sin(radians(2 * M)) * (0.019993 - 0.000101 * T) + std::sin(radians(3 * M)) * 0.000289;
  double omega = radians(125.04 - 1934.136 * T);
  double app_long = L0 + C - 0.00569 - 0.00478 * std::sin(omega);
  double obliq = 23 + (26 + (21.448 - T * (46.815 + T * (0.00059 - T * 0.001813))) / 60) / 60 +
                 0.00256 * std::cos(omega);
  double decl = std::asin(std::sin(radians(obliq)) * std::sin(radians(app_long)));
  double y = sqr_d(std::tan(radians(obliq / 2)));
  double l0 = radians(L0), m = radians(M);
  double eqtime = 4 * degrees(y * std::sin(2 * l0) - 2 * e * std::sin(m) + 4 * e * y * std::sin(m) * std::cos(2 * l0) -
                              0.5 * y * y * std::sin(4 * l0) - 1.25 * e * e * std::sin(2 * m));

  // Hour angle from true solar time in minutes: ha = tst / 4 - 180 degrees, positive in the afternoon
  double tst = utc_hours * 60 + eqtime + 4 * p.longitude_deg;
  double ha = radians(tst / 4 - 180);
  double lat = radians(p.latitude_deg);

  // The sun's direction in east-north-up coordinates (the spreadsheet's zenith and azimuth, written as a
  // vector so that the azimuth needs no quadrant cases and the poles no special case)
  double east = -std::cos(decl) * std::sin(ha);
  double north = std::sin(decl) * std::cos(lat) - std::cos(decl) * std::sin(lat) * std::cos(ha);
  double up = std::sin(decl) * std::sin(lat) + std::cos(decl) * std::cos(lat) * std::cos(ha);
  double elevation = degrees(std::atan2(up, std::hypot(east, north)));
  double azimuth = degrees(std::atan2(east, north));
  if (azimuth < 0) azimuth += 360;
  if (azimuth >= 360) azimuth -= 360;
  return {elevation, azimuth};
}

Vec3f sun_direction(const SunPlace& place) {
  SunAngles a = sun_angles(place);
  if (!std::isfinite(a.elevation_deg)) return Vec3f(0.0f);
  double el = radians(a.elevation_deg), az = radians(a.azimuth_deg);
  // +X east, +Y up, -Z north
  return normalize(Vec3f(float(std::cos(el) * std::sin(az)), float(std::sin(el)), float(-std::cos(el) * std::cos(az))));
}

}  // namespace candela
