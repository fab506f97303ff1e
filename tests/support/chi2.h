// Statistical helpers for the sampling tests (header-only): Pearson's chi-square goodness-of-fit test
// with pooling of sparse cells, numerical integration of a density over the cells of a 2D grid, and
// grids over the sphere, after Mitsuba's chi2.py, pbrt's bsdfs_test.cpp and Nori's chi2test.
//
// Procedure (Mitsuba's): draw N independent samples, histogram them on a grid over [0,1]^2 mapped onto
// the sample domain, integrate the density over every cell to get the expected counts, pool cells with
// expected count < 5, and reject when the chi-square p-value is below a per-test significance level
// that has been corrected for the number of tests run (Sidak). A sample in a cell of expected count
// zero fails outright: the sampler produced something its density says is impossible.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <numbers>
#include <numeric>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

namespace candela::test {

inline constexpr double kPiD = std::numbers::pi;

// ---- Random numbers for statistical tests: independent, seeded, exactly representable floats ----

// Uniform float in [0, 1) from the top 24 bits of a 64-bit Mersenne Twister draw (never 1).
inline float uniform_float(std::mt19937_64& rng) { return float(rng() >> 40) * 0x1p-24f; }

// ---- Chi-square distribution ----

// Regularised upper incomplete gamma function Q(a, x) = Gamma(a, x) / Gamma(a) (Numerical Recipes
// sec. 6.2: series for x < a + 1, Lentz's continued fraction otherwise).
inline double gamma_q(double a, double x) {
  if (x <= 0) return 1.0;
  const double log_prefix = -x + a * std::log(x) - std::lgamma(a);
  if (x < a + 1) {
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 100000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-15) break;
    }
    return std::max(0.0, 1.0 - sum * std::exp(log_prefix));
  }
  const double tiny = 1e-300;
  double b = x + 1 - a, c = 1 / tiny, d = 1 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1 / d;
    double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < 1e-15) break;
  }
  return std::exp(log_prefix) * h;
}

// P(X >= statistic) for X chi-square distributed with `dof` degrees of freedom.
inline double chi2_p_value(double statistic, int dof) { return gamma_q(0.5 * dof, 0.5 * statistic); }

// Per-test significance level giving a family-wise false-positive rate `family_alpha` over `tests`
// independent tests (Sidak correction).
inline double sidak_alpha(double family_alpha, int tests) {
  return -std::expm1(std::log1p(-family_alpha) / double(tests));
}

// Two-sided standard-normal quantile z with P(|Z| > z) = alpha (bisection on erfc; for tolerances).
inline double normal_two_sided_quantile(double alpha) {
  double lo = 0, hi = 40;
  for (int i = 0; i < 200; ++i) {
    double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// ---- Pearson's chi-square test on a table of counts ----

struct Chi2Result {
  bool passed = false;
  double statistic = 0;
  int dof = 0;
  double p_value = 0;
  std::string message;  // why it failed, with the tables; empty when passed
};

namespace detail {

// Sums a rows x cols table into at most max_rows x max_cols blocks and prints it.
inline void print_table(std::ostringstream& out, const char* title, std::span<const double> t, int rows, int cols,
                        int max_rows = 16, int max_cols = 32) {
  int fr = (rows + max_rows - 1) / max_rows, fc = (cols + max_cols - 1) / max_cols;
  int br = (rows + fr - 1) / fr, bc = (cols + fc - 1) / fc;
  out << title << " (" << rows << " x " << cols << " cells";
  if (fr > 1 || fc > 1) out << ", summed in blocks of " << fr << " x " << fc;
  out << "):\n";
  for (int i = 0; i < br; ++i) {
    for (int j = 0; j < bc; ++j) {
      double s = 0;
      for (int r = i * fr; r < std::min(rows, (i + 1) * fr); ++r)
        for (int c = j * fc; c < std::min(cols, (j + 1) * fc); ++c) s += t[size_t(r) * size_t(cols) + size_t(c)];
      char buf[32];
      std::snprintf(buf, sizeof buf, "%8.0f", s);
      out << buf;
    }
    out << "\n";
  }
}

}  // namespace detail

// observed and expected are counts over a rows x cols table (row-major); `extra_observed` and
// `extra_expected` are one more cell outside the table (e.g. "the sampler returned nothing"), ignored
// when both are zero. Cells with expected count below min_expected are pooled (in increasing order of
// expected count, until the pool reaches min_expected). Passes when the p-value is at least alpha.
inline Chi2Result chi2_test(std::span<const double> observed, std::span<const double> expected, int rows, int cols,
                            double alpha, double extra_observed = 0, double extra_expected = 0,
                            double min_expected = 5) {
  Chi2Result r;
  std::vector<double> obs(observed.begin(), observed.end()), exp(expected.begin(), expected.end());
  if (extra_observed > 0 || extra_expected > 0) {
    obs.push_back(extra_observed);
    exp.push_back(extra_expected);
  }
  std::ostringstream why;
  auto cell_name = [&](size_t i) {
    char buf[64];
    if (i >= size_t(rows) * size_t(cols)) std::snprintf(buf, sizeof buf, "[no sample]");
    else std::snprintf(buf, sizeof buf, "(%zu, %zu)", i / size_t(cols), i % size_t(cols));
    return std::string(buf);
  };
  std::vector<size_t> order(obs.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return exp[a] < exp[b]; });

  bool impossible = false;
  double pooled_obs = 0, pooled_exp = 0, stat = 0;
  int pooled_cells = 0, dof = 0;
  for (size_t i : order) {
    if (!(exp[i] > 0) && obs[i] > 0) {
      if (!impossible) why << "samples where the density is zero:";
      why << " cell " << cell_name(i) << ": " << obs[i] << " samples;";
      impossible = true;
    } else if (exp[i] < min_expected || (pooled_exp > 0 && pooled_exp < min_expected)) {
      pooled_obs += obs[i];
      pooled_exp += exp[i];
      ++pooled_cells;
    } else {
      stat += (obs[i] - exp[i]) * (obs[i] - exp[i]) / exp[i];
      ++dof;
    }
  }
  if (pooled_exp > 0) {
    stat += (pooled_obs - pooled_exp) * (pooled_obs - pooled_exp) / pooled_exp;
    ++dof;
  }
  dof -= 1;
  r.statistic = stat;
  r.dof = dof;
  r.p_value = dof > 0 ? chi2_p_value(stat, dof) : 0.0;
  r.passed = !impossible && dof > 0 && r.p_value >= alpha;
  if (r.passed) return r;

  if (dof <= 0) why << "too few cells with expected count >= " << min_expected << " (dof " << dof << ");";
  why << "\nchi2 = " << stat << ", dof = " << dof << ", p = " << r.p_value << ", alpha = " << alpha << " ("
      << pooled_cells << " cells pooled: observed " << pooled_obs << ", expected " << pooled_exp << ")\n";
  // The cells that contribute most.
  std::vector<size_t> worst(obs.size());
  std::iota(worst.begin(), worst.end(), size_t(0));
  auto contribution = [&](size_t i) { return exp[i] > 0 ? (obs[i] - exp[i]) * (obs[i] - exp[i]) / exp[i] : obs[i] * 1e30; };
  std::stable_sort(worst.begin(), worst.end(), [&](size_t a, size_t b) { return contribution(a) > contribution(b); });
  why << "largest contributions (cell: observed / expected):";
  for (size_t k = 0; k < std::min<size_t>(10, worst.size()); ++k)
    why << " " << cell_name(worst[k]) << ": " << obs[worst[k]] << " / " << exp[worst[k]] << ";";
  why << "\n";
  if (obs.size() > observed.size())
    why << "no sample: observed " << obs.back() << ", expected " << exp.back() << "\n";
  detail::print_table(why, "observed", observed, rows, cols);
  detail::print_table(why, "expected", expected, rows, cols);
  r.message = why.str();
  return r;
}

// ---- Integration over the cells of a grid on [0,1]^2 ----

namespace detail {

inline constexpr double kGaussNodes[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                          0.9061798459386640};
inline constexpr double kGaussWeights[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                            0.4786286704993665, 0.2369268850561891};

struct GridPoint {
  double x = 0, y = 0;
};

template <typename F>
double integrate_rect(const F& density, double x0, double x1, double y0, double y1, int depth,
                      std::span<const GridPoint> corners) {
  // A corner of the support (a vertex of a light's outline) inside the cell: its tip can slip between
  // all the probes below, so refine around it regardless.
  bool has_corner = false;
  for (const GridPoint& c : corners) has_corner = has_corner || (c.x >= x0 && c.x <= x1 && c.y >= y0 && c.y <= y1);
  double sum = 0;
  int zeros = 0, nonzeros = 0;
  const double hx = 0.5 * (x1 - x0), hy = 0.5 * (y1 - y0);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      double v = density(x0 + hx * (1 + kGaussNodes[i]), y0 + hy * (1 + kGaussNodes[j]));
      (v > 0 ? nonzeros : zeros) += 1;
      sum += kGaussWeights[i] * kGaussWeights[j] * v;
    }
  // Does the density's support end inside this cell (a horizon, the edge of a light)? The Gauss nodes
  // alone miss a boundary that only clips a corner, so look along the cell's edges too.
  if (depth > 0 && (zeros == 0 || nonzeros == 0)) {
    constexpr int kEdge = 4;
    for (int k = 0; k < kEdge && (zeros == 0 || nonzeros == 0); ++k) {
      const double f = double(k) / kEdge;
      const double pts[4][2] = {{x0 + f * (x1 - x0), y0}, {x1, y0 + f * (y1 - y0)}, {x1 - f * (x1 - x0), y1},
                                {x0, y1 - f * (y1 - y0)}};
      for (const auto& p : pts) (density(p[0], p[1]) > 0 ? nonzeros : zeros) += 1;
    }
  }
  if (((zeros > 0 && nonzeros > 0) || has_corner) && depth > 0) {
    const double xm = 0.5 * (x0 + x1), ym = 0.5 * (y0 + y1);
    return integrate_rect(density, x0, xm, y0, ym, depth - 1, corners) +
           integrate_rect(density, xm, x1, y0, ym, depth - 1, corners) +
           integrate_rect(density, x0, xm, ym, y1, depth - 1, corners) +
           integrate_rect(density, xm, x1, ym, y1, depth - 1, corners);
  }
  return sum * hx * hy;
}

}  // namespace detail

// Integral of density(x, y) over each cell of a rows x cols grid on [0,1]^2 (row index along x),
// row-major. 5x5 Gauss-Legendre per cell, cells where the density vanishes at some nodes (or points
// on the cell's edges) but not at others subdivided up to `max_depth` times, so that the edge of the
// support costs little accuracy: for the BSDF lobes of test_bsdf.cpp the error of depth 4 against depth
// 9 adds under 0.05 to a chi-square statistic of 10^6 samples.
// `corners`: points of [0,1]^2 where the support's boundary has a corner; cells holding one are refined
// to max_depth.
template <typename F>
std::vector<double> integrate_grid(const F& density, int rows, int cols, int max_depth = 4,
                                   std::span<const detail::GridPoint> corners = {}) {
  std::vector<double> out(size_t(rows) * size_t(cols));
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      out[size_t(i) * size_t(cols) + size_t(j)] =
          detail::integrate_rect(density, double(i) / rows, double(i + 1) / rows, double(j) / cols,
                                 double(j + 1) / cols, max_depth, corners);
  return out;
}

// ---- Grids over the unit sphere ----

struct Dir {
  double x = 0, y = 0, z = 0;
};
inline double ddot(const Dir& a, const Dir& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Dir dnormalize(Dir a) {
  double l = std::sqrt(ddot(a, a));
  return {a.x / l, a.y / l, a.z / l};
}

// Spherical coordinates (theta, phi) about `axis`, mapped to [0,1]^2 as (x, y) with y = phi / (2 pi) and
// either
//   - kCosine: x = (1 - cos theta) / 2 (cells of equal solid angle; theta = 90 deg at x = 1/2 exactly,
//     so a grid with an even number of rows has the horizon on a cell boundary), or
//   - kZoom: tan(theta / 2) = scale * x / (1 - x) (cells crowd near the axis: the half x < 1/2 covers
//     theta < 2 atan(scale); for narrow lobes centred on the axis).
struct SphereGrid {
  enum Kind { kCosine, kZoom };
  Kind kind = kCosine;
  double scale = 1;
  Dir axis{0, 0, 1}, s{1, 0, 0}, t{0, 1, 0};

  SphereGrid(Kind k, Dir a, double zoom_scale = 1) : kind(k), scale(zoom_scale), axis(dnormalize(a)) {
    // Duff et al. 2017 orthonormal basis.
    double sign = std::copysign(1.0, axis.z), aa = -1.0 / (sign + axis.z), b = axis.x * axis.y * aa;
    s = {1 + sign * axis.x * axis.x * aa, sign * b, -sign * axis.x};
    t = {b, sign + axis.y * axis.y * aa, -axis.y};
  }

  double theta_of(double x) const {
    return kind == kCosine ? std::acos(std::clamp(1 - 2 * x, -1.0, 1.0))
                           : 2 * std::atan2(scale * x, 1 - x);
  }
  // Direction at grid coordinates (x, y).
  Dir dir(double x, double y) const {
    double theta = theta_of(x), phi = 2 * kPiD * y;
    double st = std::sin(theta), ct = std::cos(theta), cp = std::cos(phi), sp = std::sin(phi);
    return {st * cp * s.x + st * sp * t.x + ct * axis.x, st * cp * s.y + st * sp * t.y + ct * axis.y,
            st * cp * s.z + st * sp * t.z + ct * axis.z};
  }
  // Solid angle per unit area of grid coordinates: d omega = jacobian(x) dx dy.
  double jacobian(double x) const {
    if (kind == kCosine) return 4 * kPiD;
    double theta = theta_of(x);
    double dtheta = 2 * scale / ((1 - x) * (1 - x) + scale * scale * x * x);
    return std::sin(theta) * dtheta * 2 * kPiD;
  }
  // Grid coordinates of a direction (need not be exactly unit).
  void coords(Dir w, double& x, double& y) const {
    w = dnormalize(w);
    double c = std::clamp(ddot(w, axis), -1.0, 1.0);
    if (kind == kCosine) {
      x = 0.5 * (1 - c);
    } else {
      double tan_half = std::sqrt(std::max(0.0, 1 - c) / std::max(1e-300, 1 + c));
      x = std::isfinite(tan_half) ? tan_half / (scale + tan_half) : 1.0;
    }
    double phi = std::atan2(ddot(w, t), ddot(w, s));
    if (phi < 0) phi += 2 * kPiD;
    y = phi / (2 * kPiD);
  }
  // Row-major cell index of a direction on a rows x cols grid.
  size_t cell(Dir w, int rows, int cols) const {
    double x, y;
    coords(w, x, y);
    int i = std::clamp(int(x * rows), 0, rows - 1), j = std::clamp(int(y * cols), 0, cols - 1);
    return size_t(i) * size_t(cols) + size_t(j);
  }
  // Expected counts of `samples` draws from the solid-angle density pdf(Dir) on a rows x cols grid;
  // `corners` are directions where the support's outline has a corner (see integrate_grid).
  template <typename Pdf>
  std::vector<double> expected_counts(const Pdf& pdf, int rows, int cols, double samples,
                                      std::span<const Dir> corners = {}) const {
    auto density = [&](double x, double y) { return pdf(dir(x, y)) * jacobian(x); };
    std::vector<detail::GridPoint> pts;
    for (const Dir& c : corners) {
      detail::GridPoint g;
      coords(c, g.x, g.y);
      pts.push_back(g);
    }
    std::vector<double> e = integrate_grid(density, rows, cols, 4, pts);
    for (double& v : e) v *= samples;
    return e;
  }
};

// Sum of a table (for the "no sample" cell: samples - sum of expected counts).
inline double table_sum(std::span<const double> t) { return std::accumulate(t.begin(), t.end(), 0.0); }

}  // namespace candela::test
