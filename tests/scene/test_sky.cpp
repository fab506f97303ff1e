// Tests of lights/sky.h: the sun's position against reference values computed apart from Candela's
// code (the Astronomical Almanac's low-precision solar formulas, the USNO's equinox and solstice
// instants), the Preetham sky against the paper's zenith formulas and its symmetries, the sun's beam
// against published clear-sky irradiances, and the problem strings for bad inputs.
//
// All checks are deterministic; tolerances are stated with each.
#include "scene/sky.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace candela {
namespace {

constexpr double kPiD = 3.14159265358979323846;
double rad(double deg) { return deg * kPiD / 180; }
double deg(double r) { return r * 180 / kPiD; }

// Unit world direction (+X east, +Y up, -Z north) at this elevation and azimuth (from north through
// east), in degrees; computed in double, then rounded.
Vec3f direction(double elevation_deg, double azimuth_deg) {
  double e = rad(elevation_deg), a = rad(azimuth_deg);
  return {float(std::cos(e) * std::sin(a)), float(std::sin(e)), float(-std::cos(e) * std::cos(a))};
}

SunPlace place(double lat, double lon, int y, int m, int d, double hours, double utc_offset) {
  SunPlace p;
  p.latitude_deg = lat;
  p.longitude_deg = lon;
  p.year = y;
  p.month = m;
  p.day = d;
  p.local_hours = hours;
  p.utc_offset_hours = utc_offset;
  return p;
}

// Signed difference of two azimuths in degrees, in (-180, 180].
double azimuth_difference(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180) d -= 360;
  if (d <= -180) d += 360;
  return d;
}

// CIE XYZ of a linear Rec.709 colour (the inverse of the matrix the sky uses, D65 white).
void rec709_to_xyz(const Vec3f& c, double& X, double& Y, double& Z) {
  double r = double(c.x), g = double(c.y), b = double(c.z);
  X = 0.4124564 * r + 0.3575761 * g + 0.1804375 * b;
  Y = 0.2126729 * r + 0.7151522 * g + 0.0721750 * b;
  Z = 0.0193339 * r + 0.1191920 * g + 0.9503041 * b;
}

SkyModel sky_at(double sun_elevation_deg, double sun_azimuth_deg, float turbidity) {
  SkyModel s;
  s.sun_dir = direction(sun_elevation_deg, sun_azimuth_deg);
  s.turbidity = turbidity;
  return s;
}

// --- Solar position -------------------------------------------------------------------------------

// Berkeley (37.87 N, 122.26 W), PDT (UTC-7), at the 2026 June solstice: the noon elevation is
// 90 - 37.87 + 23.44 = 75.57 degrees, due south. Solar noon 13:10:56 PDT (13.1823 h) and 75.564 deg
// from the Astronomical Almanac's low-precision formulas (tolerance 0.05 deg: the Almanac's own
// accuracy is 0.01 deg).
TEST(SkySolarPosition, SolsticeNoonAtBerkeley) {
  SunAngles a = sun_angles(place(37.87, -122.26, 2026, 6, 21, 13.1823, -7));
  EXPECT_NEAR(a.elevation_deg, 90 - 37.87 + 23.44, 0.5);
  EXPECT_NEAR(a.elevation_deg, 75.564, 0.05);
  EXPECT_NEAR(a.azimuth_deg, 180.0, 0.5);
  // It is the day's highest point: ten minutes either side the sun is lower.
  EXPECT_LT(sun_angles(place(37.87, -122.26, 2026, 6, 21, 13.1823 - 1.0 / 6, -7)).elevation_deg, a.elevation_deg);
  EXPECT_LT(sun_angles(place(37.87, -122.26, 2026, 6, 21, 13.1823 + 1.0 / 6, -7)).elevation_deg, a.elevation_deg);
}

// The same place at solar noon (13:16:22 PDT) on the day of the March 2026 equinox (2026-03-20 14:46
// UTC, USNO), five and a half hours later: 90 - 37.87 = 52.13 plus the declination's +0.09 deg; 52.223
// from the Almanac's formulas.
TEST(SkySolarPosition, EquinoxNoonAtBerkeley) {
  SunAngles a = sun_angles(place(37.87, -122.26, 2026, 3, 20, 13.2728, -7));
  EXPECT_NEAR(a.elevation_deg, 52.0, 0.5);
  EXPECT_NEAR(a.elevation_deg, 52.223, 0.05);
  EXPECT_NEAR(a.azimuth_deg, 180.0, 0.5);
}

// At the north pole the sun's elevation is its declination: 0 at the 2026 March equinox
// (2026-03-20 14:46 UTC) and the obliquity, 23.436 deg, at the June solstice (2026-06-21 08:24 UTC),
// instants from the USNO's "Earth's Seasons and Apsides" table; the solstice is the year's maximum.
TEST(SkySolarPosition, DeclinationAtEquinoxAndSolstice) {
  EXPECT_NEAR(sun_angles(place(90, 0, 2026, 3, 20, 14 + 46.0 / 60, 0)).elevation_deg, 0.0, 0.02);
  double solstice = sun_angles(place(90, 0, 2026, 6, 21, 8.4, 0)).elevation_deg;
  EXPECT_NEAR(solstice, 23.436, 0.01);
  EXPECT_LT(sun_angles(place(90, 0, 2026, 6, 19, 8.4, 0)).elevation_deg, solstice);
  EXPECT_LT(sun_angles(place(90, 0, 2026, 6, 23, 8.4, 0)).elevation_deg, solstice);
}

// Reference positions from the Astronomical Almanac's low-precision formulas for the sun (apparent
// longitude and obliquity to right ascension and declination, hour angle from Greenwich mean sidereal
// time: a route independent of the NOAA spreadsheet's equation of time), evaluated by hand in double
// precision. Tolerance 0.05 deg in elevation and 0.05 deg / cos(elevation) in azimuth.
TEST(SkySolarPosition, MatchesAlmanacReferencePositions) {
  struct Case {
    const char* what;
    SunPlace p;
    double elevation, azimuth;
  };
  const std::vector<Case> cases = {
      {"Berkeley 2026-06-21 09:00 PDT", place(37.87, -122.26, 2026, 6, 21, 9.0, -7), 35.173, 86.082},
      {"Berkeley 2026-06-21 17:30 PDT", place(37.87, -122.26, 2026, 6, 21, 17.5, -7), 33.575, 275.076},
      {"Sydney 2026-06-21 12:00 AEST", place(-33.87, 151.21, 2026, 6, 21, 12.0, 10), 32.690, 359.154},
      {"Berkeley 2026-12-21 16:30 PST (UTC the next day)", place(37.87, -122.26, 2026, 12, 21, 16.5, -8), 3.117,
       236.845},
      {"Quito 2026-03-20 12:00", place(-0.18, -78.47, 2026, 3, 20, 12.0, -5), 84.675, 87.649},
      {"Tromso 2026-01-10 12:00 (polar night)", place(69.65, 18.96, 2026, 1, 10, 12.0, 1), -1.577, 181.934},
      {"Longyearbyen 2026-06-21 00:30 (midnight sun)", place(78.22, 15.65, 2026, 6, 21, 0.5, 2), 11.743, 353.184},
      {"Berkeley 2025-12-31 20:00 PST (UTC in 2026)", place(37.87, -122.26, 2025, 12, 31, 20.0, -8), -34.645,
       266.312},
      {"Sydney 2026-01-01 05:00 AEDT (UTC in 2025)", place(-33.87, 151.21, 2026, 1, 1, 5.0, 11), -9.165, 125.848},
  };
  for (const Case& c : cases) {
    SunAngles a = sun_angles(c.p);
    EXPECT_NEAR(a.elevation_deg, c.elevation, 0.05) << c.what;
    EXPECT_NEAR(azimuth_difference(a.azimuth_deg, c.azimuth), 0.0, 0.05 / std::cos(rad(c.elevation))) << c.what;
  }
}

// Geometric sunrise (elevation 0) at Berkeley on 2026-06-21 is at 05:52:05 PDT (5.8680 h), azimuth
// 59.748 deg (Almanac formulas, as above): east of the north-south line, north of east in June.
TEST(SkySolarPosition, SunriseIsInTheEast) {
  double lo = 3, hi = 9;  // elevation < 0 at lo, > 0 at hi
  for (int i = 0; i < 60; ++i) {
    double mid = (lo + hi) / 2;
    (sun_angles(place(37.87, -122.26, 2026, 6, 21, mid, -7)).elevation_deg < 0 ? lo : hi) = mid;
  }
  SunPlace rise = place(37.87, -122.26, 2026, 6, 21, lo, -7);
  SunAngles a = sun_angles(rise);
  EXPECT_NEAR(lo, 5.8680, 0.005);
  EXPECT_GT(a.azimuth_deg, 0.0);
  EXPECT_LT(a.azimuth_deg, 90.0);
  EXPECT_NEAR(a.azimuth_deg, 59.748, 0.1);
  EXPECT_GT(sun_direction(rise).x, 0.8f);  // east is +X
}

// South of the tropics the noon sun stands to the north: Sydney at 12:00 AEST in June.
TEST(SkySolarPosition, SouthernHemisphereNoonSunIsNorth) {
  SunPlace p = place(-33.87, 151.21, 2026, 6, 21, 12.0, 10);
  SunAngles a = sun_angles(p);
  EXPECT_LT(std::abs(azimuth_difference(a.azimuth_deg, 0.0)), 5.0);
  EXPECT_NEAR(a.elevation_deg, 90 - 33.87 - 23.44, 0.5);
  Vec3f d = sun_direction(p);
  EXPECT_LT(d.z, -0.8f);  // north is -Z
  EXPECT_GT(d.y, 0.5f);
}

// sun_direction is the unit vector of sun_angles' elevation and azimuth in the world frame (+X east,
// +Y up, -Z north), over places, seasons and hours, night included.
TEST(SkySolarPosition, DirectionAgreesWithAngles) {
  for (double lat : {-89.0, -60.0, -33.87, 0.0, 37.87, 51.48, 70.0, 90.0})
    for (int month = 1; month <= 12; month += 2)
      for (double hours = 0; hours <= 24; hours += 1.25) {
        SunPlace p = place(lat, 15.0 * std::floor(lat / 30), 2026, month, 15, hours, std::floor(lat / 30));
        SunAngles a = sun_angles(p);
        Vec3f d = sun_direction(p);
        ASSERT_NEAR(length(d), 1.0f, 1e-6f);
        ASSERT_NEAR(deg(std::asin(double(d.y))), a.elevation_deg, 1e-3) << lat << " " << month << " " << hours;
        if (a.elevation_deg < 89) {
          ASSERT_NEAR(azimuth_difference(deg(std::atan2(double(d.x), -double(d.z))), a.azimuth_deg), 0.0,
                      1e-3 / std::cos(rad(a.elevation_deg)));
        }
        ASSERT_GE(a.azimuth_deg, 0.0);
        ASSERT_LT(a.azimuth_deg, 360.0);
      }
  // Morning sun east (+X), evening sun west, noon sun south (+Z) at Berkeley.
  EXPECT_GT(sun_direction(place(37.87, -122.26, 2026, 6, 21, 9.0, -7)).x, 0.5f);
  EXPECT_LT(sun_direction(place(37.87, -122.26, 2026, 6, 21, 17.5, -7)).x, -0.5f);
  Vec3f noon = sun_direction(place(37.87, -122.26, 2026, 6, 21, 13.1823, -7));
  EXPECT_GT(noon.z, 0.2f);
  EXPECT_NEAR(noon.x, 0.0f, 0.01f);
}

TEST(SkySolarPosition, PlaceProblems) {
  SunPlace ok;
  EXPECT_EQ(sun_place_problem(ok), "");
  auto problem = [](auto change) {
    SunPlace p;
    change(p);
    return sun_place_problem(p);
  };
  EXPECT_EQ(problem([](SunPlace& p) { p.latitude_deg = 95; }), "latitude 95 outside [-90, 90]");
  EXPECT_EQ(problem([](SunPlace& p) { p.latitude_deg = -90.5; }), "latitude -90.5 outside [-90, 90]");
  EXPECT_EQ(problem([](SunPlace& p) { p.longitude_deg = 200; }), "longitude 200 outside [-180, 180]");
  EXPECT_EQ(problem([](SunPlace& p) { p.month = 13; }), "bad date 2026-13-21");
  EXPECT_EQ(problem([](SunPlace& p) { p.month = 0; }), "bad date 2026-00-21");
  EXPECT_EQ(problem([](SunPlace& p) { p.month = 2, p.day = 30; }), "bad date 2026-02-30");
  EXPECT_EQ(problem([](SunPlace& p) { p.month = 2, p.day = 29; }), "bad date 2026-02-29");
  EXPECT_EQ(problem([](SunPlace& p) { p.year = 2024, p.month = 2, p.day = 29; }), "");
  EXPECT_EQ(problem([](SunPlace& p) { p.year = 2100, p.month = 2, p.day = 29; }), "bad date 2100-02-29");
  EXPECT_EQ(problem([](SunPlace& p) { p.month = 4, p.day = 31; }), "bad date 2026-04-31");
  EXPECT_EQ(problem([](SunPlace& p) { p.day = 0; }), "bad date 2026-06-00");
  EXPECT_EQ(problem([](SunPlace& p) { p.year = 1500; }), "year 1500 outside [1583, 3000]");
  EXPECT_EQ(problem([](SunPlace& p) { p.local_hours = 25; }), "hours 25 outside [0, 24]");
  EXPECT_EQ(problem([](SunPlace& p) { p.local_hours = -0.5; }), "hours -0.5 outside [0, 24]");
  EXPECT_EQ(problem([](SunPlace& p) { p.local_hours = 24; }), "");
  EXPECT_EQ(problem([](SunPlace& p) { p.utc_offset_hours = 15; }), "UTC offset 15 outside [-14, 14]");
  EXPECT_EQ(problem([](SunPlace& p) { p.utc_offset_hours = 14; }), "");
  EXPECT_EQ(problem([](SunPlace& p) { p.latitude_deg = std::nan(""); }), "latitude not finite");
  EXPECT_EQ(problem([](SunPlace& p) { p.local_hours = std::numeric_limits<double>::infinity(); }),
            "hours not finite");
  // A bad place gives NaN angles and a zero direction (which sky_problem reports).
  SunPlace bad;
  bad.month = 13;
  EXPECT_TRUE(std::isnan(sun_angles(bad).elevation_deg));
  EXPECT_EQ(sun_direction(bad), Vec3f(0.0f));
  SkyModel sky;
  sky.sun_dir = sun_direction(bad);
  EXPECT_EQ(sky_problem(sky), "sun direction not a finite non-zero vector");
}

// --- The sky --------------------------------------------------------------------------------------

// At the zenith the sky is Preetham's zenith luminance Y_z = (4.0453 T - 4.9710) tan(chi) - 0.2155 T +
// 2.4192 kcd/m^2, chi = (4/9 - T/120)(pi - 2 theta_s), divided by 683, with the zenith chromaticity of
// appendix A.2 ([T^2 T 1] M [theta_s^3 theta_s^2 theta_s 1]^T), both written out here again. Tolerance:
// float evaluation, 2e-4 relative in Y and 2e-5 absolute in x, y.
TEST(Sky, ZenithLuminanceFollowsPreetham) {
  const double Mx[3][4] = {{0.00166, -0.00375, 0.00209, 0},
                           {-0.02903, 0.06377, -0.03202, 0.00394},
                           {0.11693, -0.21196, 0.06052, 0.25886}};
  const double My[3][4] = {{0.00275, -0.00610, 0.00317, 0},
                           {-0.04214, 0.08970, -0.04153, 0.00516},
                           {0.15346, -0.26756, 0.06670, 0.26688}};
  for (double T : {1.7, 2.0, 2.5, 3.0, 5.0, 7.5, 10.0})
    for (double elevation : {0.5, 5.0, 20.0, 45.0, 70.0, 89.9, 90.0}) {
      double ts = rad(90 - elevation);
      double chi = (4.0 / 9 - T / 120) * (kPiD - 2 * ts);
      double Yz = 1000 * ((4.0453 * T - 4.9710) * std::tan(chi) - 0.2155 * T + 2.4192);
      double tv[3] = {T * T, T, 1}, sv[4] = {ts * ts * ts, ts * ts, ts, 1};
      double xz = 0, yz = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 4; ++j) {
          xz += tv[i] * Mx[i][j] * sv[j];
          yz += tv[i] * My[i][j] * sv[j];
        }

      Vec3f L = preetham_sky_radiance(sky_at(elevation, 150, float(T)), Vec3f(0, 1, 0));
      ASSERT_GT(L.x, 0.0f);  // no channel clamped, so XYZ can be recovered
      ASSERT_GT(L.z, 0.0f);
      double X, Y, Z;
      rec709_to_xyz(L, X, Y, Z);
      EXPECT_NEAR(Y * 683, Yz, 2e-4 * Yz) << "T " << T << " elevation " << elevation;
      EXPECT_NEAR(X / (X + Y + Z), xz, 2e-5) << "T " << T << " elevation " << elevation;
      EXPECT_NEAR(Y / (X + Y + Z), yz, 2e-5) << "T " << T << " elevation " << elevation;
      EXPECT_NEAR(double(preetham_zenith_luminance(float(T), float(ts))), Yz, 2e-4 * Yz);
    }
}

// Away from the zenith: Y, x and y are each the zenith value times F(theta, gamma) / F(0, theta_s), with
// Perez's F = (1 + A e^(B / cos theta)) (1 + C e^(D gamma) + E cos^2 gamma) and the A..E of appendix A.2
// (written out here again, and compared with the tables of several public implementations). Directions
// where a channel clamps at 0 are skipped (none in this grid). Tolerance: float evaluation, 1e-4
// relative in Y and 2e-5 absolute in x, y.
TEST(Sky, OffZenithFollowsPerezDistribution) {
  struct Coeff {
    double a0, a1;  // value = a0 * T + a1
  };
  const Coeff tables[3][5] = {
      {{0.1787, -1.4630}, {-0.3554, 0.4275}, {-0.0227, 5.3251}, {0.1206, -2.5771}, {-0.0670, 0.3703}},
      {{-0.0193, -0.2592}, {-0.0665, 0.0008}, {-0.0004, 0.2125}, {-0.0641, -0.8989}, {-0.0033, 0.0452}},
      {{-0.0167, -0.2608}, {-0.0950, 0.0092}, {-0.0079, 0.2102}, {-0.0441, -1.6537}, {-0.0109, 0.0529}}};
  auto F = [&](int k, double T, double theta, double gamma) {
    double c[5];
    for (int i = 0; i < 5; ++i) c[i] = tables[k][i].a0 * T + tables[k][i].a1;
    return (1 + c[0] * std::exp(c[1] / std::cos(theta))) *
           (1 + c[2] * std::exp(c[3] * gamma) + c[4] * std::cos(gamma) * std::cos(gamma));
  };
  int checked = 0;
  for (double T : {1.7, 3.0, 6.0, 10.0})
    for (double sun_el : {3.0, 25.0, 60.0})
      for (double el : {2.0, 15.0, 40.0, 70.0})
        for (double az : {0.0, 60.0, 170.0, 300.0}) {
          const double sun_az = 60;
          SkyModel sky = sky_at(sun_el, sun_az, float(T));
          Vec3f L = preetham_sky_radiance(sky, direction(el, az));
          Vec3f Lz = preetham_sky_radiance(sky, Vec3f(0, 1, 0));
          if (std::min({L.x, L.y, L.z}) <= 0) continue;
          double X, Y, Z, Xz, Yz, Zz;
          rec709_to_xyz(L, X, Y, Z);
          rec709_to_xyz(Lz, Xz, Yz, Zz);
          double theta = rad(90 - el), ts = rad(90 - sun_el);
          double cos_gamma = std::sin(rad(el)) * std::sin(rad(sun_el)) +
                             std::cos(rad(el)) * std::cos(rad(sun_el)) * std::cos(rad(az - sun_az));
          double gamma = std::acos(std::clamp(cos_gamma, -1.0, 1.0));
          double rY = F(0, T, theta, gamma) / F(0, T, 0, ts);
          double rx = F(1, T, theta, gamma) / F(1, T, 0, ts);
          double ry = F(2, T, theta, gamma) / F(2, T, 0, ts);
          std::string at = "T " + std::to_string(T) + " sun " + std::to_string(sun_el) + " el " +
                           std::to_string(el) + " az " + std::to_string(az);
          EXPECT_NEAR(Y, Yz * rY, 1e-4 * Yz * rY) << at;
          EXPECT_NEAR(X / (X + Y + Z), Xz / (Xz + Yz + Zz) * rx, 2e-5) << at;
          EXPECT_NEAR(Y / (X + Y + Z), Yz / (Xz + Yz + Zz) * ry, 2e-5) << at;
          ++checked;
        }
  EXPECT_GT(checked, 180);
}

// The Perez distribution depends on the view direction only through its zenith angle and its angle to
// the sun, so the sky is mirror-symmetric about the sun's vertical plane.
TEST(Sky, SymmetricAboutTheSunsVerticalPlane) {
  for (float T : {1.7f, 3.0f, 8.0f})
    for (double sun_el : {-3.0, 2.0, 30.0, 75.0}) {
      const double sun_az = 135;
      SkyModel sky = sky_at(sun_el, sun_az, T);
      for (double el : {1.0, 10.0, 35.0, 60.0, 85.0})
        for (double off : {5.0, 30.0, 90.0, 150.0, 179.0}) {
          Vec3f a = preetham_sky_radiance(sky, direction(el, sun_az + off));
          Vec3f b = preetham_sky_radiance(sky, direction(el, sun_az - off));
          for (int c = 0; c < 3; ++c)
            ASSERT_NEAR(a[c], b[c], 1e-4f * std::max(a[c], 1e-3f))
                << "T " << T << " sun " << sun_el << " el " << el << " off " << off << " channel " << c;
        }
    }
}

// Forward scattering: at the same elevation the sky is brighter towards the sun than away from it.
TEST(Sky, BrighterTowardsTheSun) {
  for (float T : {1.7f, 2.5f, 4.0f, 10.0f})
    for (double sun_el : {5.0, 30.0, 60.0})
      for (double el : {5.0, 20.0, 45.0}) {
        SkyModel sky = sky_at(sun_el, 200, T);
        float toward = luminance(preetham_sky_radiance(sky, direction(el, 200)));
        float away = luminance(preetham_sky_radiance(sky, direction(el, 20)));
        EXPECT_GT(toward, 1.2f * away) << "T " << T << " sun " << sun_el << " el " << el;
      }
}

// Finite and non-negative over a dense grid of view directions (down to grazing), sun elevations from
// -10 to 90 degrees and turbidities over [1.7, 10]; zero below the horizon.
TEST(Sky, FiniteAndNonNegativeEverywhere) {
  std::vector<double> elevations = {1e-6, 1e-3, 0.01, 0.1};
  for (double e = 0.5; e <= 90; e += 2.5) elevations.push_back(e);
  elevations.push_back(90);
  long positive = 0, total = 0;
  for (float T : {1.7f, 2.0f, 2.5f, 3.0f, 4.0f, 5.0f, 6.5f, 8.0f, 10.0f})
    for (double sun_el = -10; sun_el <= 90; sun_el += 2.5)
      for (double sun_az : {0.0, 97.0}) {
        SkyModel sky = sky_at(sun_el, sun_az, T);
        for (double el : elevations)
          for (double az = 0; az < 360; az += 10) {
            Vec3f L = preetham_sky_radiance(sky, direction(el, az));
            ASSERT_TRUE(is_finite(L)) << "T " << T << " sun " << sun_el << " el " << el << " az " << az;
            ASSERT_GE(std::min({L.x, L.y, L.z}), 0.0f);
            positive += luminance(L) > 0;
            ++total;
            Vec3f below = preetham_sky_radiance(sky, direction(-el, az));
            ASSERT_EQ(below, Vec3f(0.0f));
          }
        ASSERT_EQ(preetham_sky_radiance(sky, Vec3f(1, 0, 0)), Vec3f(0.0f));
        ASSERT_EQ(preetham_sky_radiance(sky, Vec3f(0, -1, 0)), Vec3f(0.0f));
      }
  // Every sky with the sun above -6 degrees is lit: about 80% of the sun elevations tried.
  EXPECT_GT(positive, total * 3 / 4);
}

// Sun below the horizon: the sky of a sun on the horizon at the same azimuth, faded linearly to exactly
// zero at -6 degrees (civil twilight).
TEST(Sky, FadesToZeroThroughCivilTwilight) {
  EXPECT_EQ(sky_twilight_fade(10.0f), 1.0f);
  EXPECT_EQ(sky_twilight_fade(0.0f), 1.0f);
  EXPECT_EQ(sky_twilight_fade(-3.0f), 0.5f);
  EXPECT_EQ(sky_twilight_fade(-6.0f), 0.0f);
  EXPECT_EQ(sky_twilight_fade(-10.0f), 0.0f);
  EXPECT_EQ(sky_twilight_fade(std::nanf("")), 0.0f);
  for (float T : {2.0f, 6.0f})
    for (double el : {2.0, 30.0, 89.0})
      for (double az : {0.0, 100.0, 280.0}) {
        Vec3f dir = direction(el, az);
        Vec3f L0 = preetham_sky_radiance(sky_at(0, 280, T), dir);
        Vec3f L3 = preetham_sky_radiance(sky_at(-3, 280, T), dir);
        Vec3f L6 = preetham_sky_radiance(sky_at(-6, 280, T), dir);
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(L3[c], 0.5f * L0[c], 1e-5f * L0[c] + 1e-30f);
          // Exactly -6 degrees as far as a float direction can say: zero up to the direction's rounding.
          EXPECT_LE(L6[c], 1e-5f * L0[c]);
        }
        EXPECT_GT(luminance(L0), 0.0f);
        EXPECT_EQ(preetham_sky_radiance(sky_at(-6.001, 280, T), dir), Vec3f(0.0f));
        EXPECT_EQ(preetham_sky_radiance(sky_at(-10, 280, T), dir), Vec3f(0.0f));
        EXPECT_EQ(preetham_sky_radiance(sky_at(-90, 0, T), dir), Vec3f(0.0f));
      }
}

// Units: the sky's illuminance on the ground, 683 * integral of Y cos(theta) over the hemisphere, for a
// sun at 60 degrees and T = 2.5 (Preetham gives about 27 klx). Measured clear skies give roughly 10-25
// klx of diffuse illuminance at this elevation, and Preetham's skies are known to run bright (Zotti,
// Wilkie & Purgathofer 2007); the bounds [5, 40] klx are a magnitude check that a wrong kilo (x1000) or
// a missing 683 fails by far. The direct beam in the sky's units gives 683 * E = direct normal
// illuminance, about 80-110 klx for clear skies at this elevation (90-100 klx typical).
TEST(Sky, GroundIlluminanceHasDaylightMagnitude) {
  SkyModel sky = sky_at(60, 180, 2.5f);
  const int n_theta = 180, n_phi = 360;
  double E = 0;
  for (int i = 0; i < n_theta; ++i)
    for (int j = 0; j < n_phi; ++j) {
      double theta = (i + 0.5) * kPiD / 2 / n_theta, phi = (j + 0.5) * 2 * kPiD / n_phi;
      Vec3f dir(float(std::sin(theta) * std::cos(phi)), float(std::cos(theta)), float(std::sin(theta) * std::sin(phi)));
      E += double(luminance(preetham_sky_radiance(sky, dir))) * std::cos(theta) * std::sin(theta);
    }
  E *= (kPiD / 2 / n_theta) * (2 * kPiD / n_phi) * 683;
  EXPECT_GT(E, 5e3);
  EXPECT_LT(E, 40e3);
  double direct = 683 * double(luminance(preetham_sun_irradiance_sky_units(sky)));
  EXPECT_GT(direct, 75e3);
  EXPECT_LT(direct, 115e3);
  std::printf("sky illuminance %.0f lx, sun direct normal %.0f lx (sun 60 deg, T 2.5)\n", E, direct);
}

// --- The sun's beam -------------------------------------------------------------------------------

// Direct normal irradiance for a sun at 60 degrees (air mass 1.154) and T = 2.5: Meinel & Meinel 1976's
// clear-sky fit 1.353 kW/m^2 * 0.7^(AM^0.678) gives 0.92 kW/m^2 for average clear air, and T = 2.5 is
// clearer; 900-1100 W/m^2 (luminance-weighted). Each channel also equals the appendix A.2 product
// written out here again (tolerance 1e-4 relative).
TEST(Sky, SunIrradianceIsAboutOneKilowattAtSixtyDegrees) {
  SkyModel sky = sky_at(60, 180, 2.5f);
  Vec3f E = preetham_sun_irradiance(sky);
  EXPECT_GT(luminance(E), 900.0f);
  EXPECT_LT(luminance(E), 1100.0f);
  double z = 30, m = 1 / (std::cos(rad(z)) + 0.50572 * std::pow(96.07995 - z, -1.6364));
  double beta = 0.04608 * 2.5 - 0.04586;
  const double lambda[3] = {0.615, 0.550, 0.465}, k_o[3] = {0.1125, 0.085, 0.008};
  for (int c = 0; c < 3; ++c) {
    double tau = 0.008735 * std::pow(lambda[c], -4.08) + beta * std::pow(lambda[c], -1.3) + k_o[c] * 0.35;
    EXPECT_NEAR(double(E[c]), 1361 * std::exp(-m * tau), 1e-4 * 1361) << "channel " << c;
  }
}

// Haze and a longer path through the air both dim the beam; nothing arrives from a sun at or below the
// horizon, or from a bad sun direction.
TEST(Sky, SunIrradianceDecreasesWithTurbidityAndTowardsTheHorizon) {
  for (double el : {5.0, 30.0, 80.0}) {
    Vec3f prev(kInfinity);
    for (float T = 1.7f; T <= 10.0f; T += 0.5f) {
      Vec3f E = preetham_sun_irradiance(sky_at(el, 90, T));
      for (int c = 0; c < 3; ++c) EXPECT_LT(E[c], prev[c]) << "el " << el << " T " << T;
      prev = E;
    }
  }
  for (float T : {1.7f, 3.0f, 10.0f}) {
    Vec3f prev(kInfinity);
    for (double el = 90; el > 0.2; el -= 2.5) {
      Vec3f E = preetham_sun_irradiance(sky_at(el, 90, T));
      for (int c = 0; c < 3; ++c) EXPECT_LT(E[c], prev[c]) << "el " << el << " T " << T;
      EXPECT_LT(max_component(E), 1361.0f);
      prev = E;
    }
    EXPECT_EQ(preetham_sun_irradiance(sky_at(0, 90, T)), Vec3f(0.0f));
    EXPECT_EQ(preetham_sun_irradiance(sky_at(-3, 90, T)), Vec3f(0.0f));
  }
  SkyModel bad;
  bad.sun_dir = Vec3f(0.0f);
  EXPECT_EQ(preetham_sun_irradiance(bad), Vec3f(0.0f));
}

// Rayleigh and aerosol extinction grow towards short wavelengths, so the low sun is red: R/B grows
// steadily as the sun sinks, and is several times its noon value a few degrees above the horizon.
TEST(Sky, SunReddensNearTheHorizon) {
  for (float T : {2.0f, 5.0f}) {
    double prev = 0;
    for (double el = 90; el > 0.2; el -= 2.5) {
      Vec3f E = preetham_sun_irradiance(sky_at(el, 90, T));
      double rb = double(E.x) / double(E.z);
      EXPECT_GT(rb, prev) << "el " << el << " T " << T;
      prev = rb;
    }
    Vec3f high = preetham_sun_irradiance(sky_at(60, 90, T)), low = preetham_sun_irradiance(sky_at(3, 90, T));
    EXPECT_GT(low.x / low.z, 2.0f * (high.x / high.z)) << "T " << T;
  }
}

TEST(Sky, Problems) {
  SkyModel sky;
  sky.sun_dir = Vec3f(0, 1, 0);
  EXPECT_EQ(sky_problem(sky), "");
  sky.turbidity = 1.7f;
  EXPECT_EQ(sky_problem(sky), "");
  sky.turbidity = 10.0f;
  EXPECT_EQ(sky_problem(sky), "");
  sky.turbidity = 12.0f;
  EXPECT_EQ(sky_problem(sky), "turbidity 12 outside [1.7, 10]");
  sky.turbidity = 1.5f;
  EXPECT_EQ(sky_problem(sky), "turbidity 1.5 outside [1.7, 10]");
  sky.turbidity = std::nanf("");
  EXPECT_EQ(sky_problem(sky), "turbidity not finite");
  // Out-of-range turbidity is clamped when evaluated anyway: finite, non-negative results.
  for (float T : {0.5f, 1.0f, 30.0f, std::nanf("")}) {
    sky.turbidity = T;
    Vec3f L = preetham_sky_radiance(sky, direction(0.01, 0));
    EXPECT_TRUE(is_finite(L) && std::min({L.x, L.y, L.z}) >= 0) << T;
    EXPECT_TRUE(is_finite(preetham_sun_irradiance(sky))) << T;
  }
  sky.turbidity = 3.0f;
  for (Vec3f d : {Vec3f(0.0f), Vec3f(std::nanf(""), 1, 0), Vec3f(kInfinity, 0, 0)}) {
    sky.sun_dir = d;
    EXPECT_EQ(sky_problem(sky), "sun direction not a finite non-zero vector");
    EXPECT_EQ(preetham_sky_radiance(sky, Vec3f(0, 1, 0)), Vec3f(0.0f));
  }
  sky.sun_dir = Vec3f(0, 1e-30f, 1e-30f);  // tiny but fine: normalised
  EXPECT_EQ(sky_problem(sky), "");
  sky.sun_dir = Vec3f(0, 3e30f, 0);  // huge but fine
  EXPECT_EQ(sky_problem(sky), "");
}

}  // namespace
}  // namespace candela
