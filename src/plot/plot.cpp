#include "plot/plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

#include "core/error.h"

namespace candela {

namespace {

// A 5x7 pixel font for printable ASCII (32 ' ' to 126 '~'), drawn for Candela and dedicated to the
// public domain. Seven rows per glyph, top to bottom; in each row bit 4 is the leftmost pixel.
constexpr int kGlyphW = 5, kGlyphH = 7, kAdvance = kGlyphW + 1;
constexpr uint8_t kFont5x7[95][kGlyphH] = {
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00},  // space
    {0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x04},  // !
    {0x0A, 0x0A, 0x0A, 0x00, 0x00, 0x00, 0x00},  // "
    {0x0A, 0x0A, 0x1F, 0x0A, 0x1F, 0x0A, 0x0A},  // #
    {0x04, 0x0F, 0x14, 0x0E, 0x05, 0x1E, 0x04},  // $
    {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03},  // %
    {0x0C, 0x12, 0x14, 0x08, 0x15, 0x12, 0x0D},  // &
    {0x04, 0x04, 0x04, 0x00, 0x00, 0x00, 0x00},  // '
    {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02},  // (
    {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08},  // )
    {0x00, 0x04, 0x15, 0x0E, 0x15, 0x04, 0x00},  // *
    {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00},  // +
    {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08},  // ,
    {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00},  // -
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C},  // .
    {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00},  // /
    {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E},  // 0
    {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},  // 1
    {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F},  // 2
    {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},  // 3
    {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02},  // 4
    {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},  // 5
    {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E},  // 6
    {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},  // 7
    {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E},  // 8
    {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C},  // 9
    {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00},  // :
    {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x04, 0x08},  // ;
    {0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02},  // <
    {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00},  // =
    {0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08},  // >
    {0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04},  // ?
    {0x0E, 0x11, 0x01, 0x0D, 0x15, 0x15, 0x0E},  // @
    {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11},  // A
    {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E},  // B
    {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E},  // C
    {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C},  // D
    {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F},  // E
    {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10},  // F
    {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F},  // G
    {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11},  // H
    {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E},  // I
    {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C},  // J
    {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11},  // K
    {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F},  // L
    {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11},  // M
    {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11},  // N
    {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E},  // O
    {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10},  // P
    {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D},  // Q
    {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11},  // R
    {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E},  // S
    {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},  // T
    {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E},  // U
    {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04},  // V
    {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A},  // W
    {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11},  // X
    {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04},  // Y
    {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F},  // Z
    {0x0E, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0E},  // [
    {0x00, 0x10, 0x08, 0x04, 0x02, 0x01, 0x00},  // backslash
    {0x0E, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0E},  // ]
    {0x04, 0x0A, 0x11, 0x00, 0x00, 0x00, 0x00},  // ^
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F},  // _
    {0x08, 0x04, 0x02, 0x00, 0x00, 0x00, 0x00},  // `
    {0x00, 0x00, 0x0E, 0x01, 0x0F, 0x11, 0x0F},  // a
    {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1E},  // b
    {0x00, 0x00, 0x0E, 0x10, 0x10, 0x11, 0x0E},  // c
    {0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F},  // d
    {0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E},  // e
    {0x06, 0x09, 0x08, 0x1C, 0x08, 0x08, 0x08},  // f
    {0x00, 0x0F, 0x11, 0x11, 0x0F, 0x01, 0x0E},  // g
    {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11},  // h
    {0x04, 0x00, 0x0C, 0x04, 0x04, 0x04, 0x0E},  // i
    {0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0C},  // j
    {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12},  // k
    {0x0C, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E},  // l
    {0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11},  // m
    {0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11},  // n
    {0x00, 0x00, 0x0E, 0x11, 0x11, 0x11, 0x0E},  // o
    {0x00, 0x00, 0x1E, 0x11, 0x1E, 0x10, 0x10},  // p
    {0x00, 0x00, 0x0D, 0x13, 0x0F, 0x01, 0x01},  // q
    {0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10},  // r
    {0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E},  // s
    {0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06},  // t
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0D},  // u
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x0A, 0x04},  // v
    {0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0A},  // w
    {0x00, 0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11},  // x
    {0x00, 0x00, 0x11, 0x11, 0x0F, 0x01, 0x0E},  // y
    {0x00, 0x00, 0x1F, 0x02, 0x04, 0x08, 0x1F},  // z
    {0x02, 0x04, 0x04, 0x08, 0x04, 0x04, 0x02},  // {
    {0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},  // |
    {0x08, 0x04, 0x04, 0x02, 0x04, 0x04, 0x08},  // }
    {0x00, 0x00, 0x08, 0x15, 0x02, 0x00, 0x00},  // ~
};

const uint8_t* glyph(char c) {
  unsigned char u = static_cast<unsigned char>(c);
  if (u < 32 || u > 126) u = '?';
  return kFont5x7[u - 32];
}

Vec3f from_srgb8(int r, int g, int b) {
  return {srgb_to_linear(float(r) / 255.0f), srgb_to_linear(float(g) / 255.0f), srgb_to_linear(float(b) / 255.0f)};
}

const Vec3f kBlack{0.0f};
const Vec3f kWhite{1.0f};

// Pixel rectangle [x0, x1) x [y0, y1).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

void fill_rect(Image& img, PixelRect r, Vec3f c) {
  r.x0 = std::max(r.x0, 0);
  r.y0 = std::max(r.y0, 0);
  r.x1 = std::min(r.x1, img.width);
  r.y1 = std::min(r.y1, img.height);
  for (int y = r.y0; y < r.y1; ++y)
    for (int x = r.x0; x < r.x1; ++x) img.at(x, y) = c;
}

void outline_rect(Image& img, const PixelRect& r, Vec3f c) {
  fill_rect(img, {r.x0, r.y0, r.x1, r.y0 + 1}, c);
  fill_rect(img, {r.x0, r.y1 - 1, r.x1, r.y1}, c);
  fill_rect(img, {r.x0, r.y0, r.x0 + 1, r.y1}, c);
  fill_rect(img, {r.x1 - 1, r.y0, r.x1, r.y1}, c);
}

// Text reading upwards (rotated 90 degrees counter-clockwise), its bounding box's top-left at (x, y):
// the box is 7 * scale wide and text_width(text, scale) tall.
void draw_text_up(Image& img, int x, int y, const std::string& text, Vec3f colour, int scale) {
  const int tw = text_width(text, scale);
  for (size_t i = 0; i < text.size(); ++i) {
    const uint8_t* g = glyph(text[i]);
    for (int row = 0; row < kGlyphH; ++row)
      for (int col = 0; col < kGlyphW; ++col) {
        if (!(g[row] & (0x10 >> col))) continue;
        const int u0 = (int(i) * kAdvance + col) * scale, v0 = row * scale;  // in unrotated text space
        fill_rect(img, {x + v0, y + tw - u0 - scale, x + v0 + scale, y + tw - u0}, colour);
      }
  }
}

// Line from (ax, ay) to (bx, by) in pixel coordinates, `width` pixels wide, drawing only inside `clip`.
// Liang-Barsky clipping first, so a segment from a point far outside the axes costs no more than one
// inside.
void draw_line(Image& img, double ax, double ay, double bx, double by, int width, Vec3f c, const PixelRect& clip) {
  const double pad = width;
  const double xmin = clip.x0 - pad, xmax = clip.x1 + pad, ymin = clip.y0 - pad, ymax = clip.y1 + pad;
  double t0 = 0, t1 = 1;
  const double dx = bx - ax, dy = by - ay;
  const double p[4] = {-dx, dx, -dy, dy}, q[4] = {ax - xmin, xmax - ax, ay - ymin, ymax - ay};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0) t0 = std::max(t0, t);
    else t1 = std::min(t1, t);
  }
  if (t0 > t1) return;
  const double x0 = ax + t0 * dx, y0 = ay + t0 * dy, x1 = ax + t1 * dx, y1 = ay + t1 * dy;
  const int steps = std::max(1, int(std::ceil(std::max(std::abs(x1 - x0), std::abs(y1 - y0)))));
  const int lo = -(width - 1) / 2, hi = width / 2;
  for (int s = 0; s <= steps; ++s) {
    const double t = double(s) / double(steps);
    const int px = int(std::lround(x0 + t * (x1 - x0))), py = int(std::lround(y0 + t * (y1 - y0)));
    for (int oy = lo; oy <= hi; ++oy)
      for (int ox = lo; ox <= hi; ++ox)
        if (clip.contains(px + ox, py + oy)) img.at(px + ox, py + oy) = c;
  }
}

// One axis: data values to pixels through log10 or the identity.
struct AxisMap {
  bool log = true;
  double lo = 0, hi = 1;  // range in transformed units (log10 of the value on a log axis)
  double p0 = 0, p1 = 1;  // pixel positions of lo and hi
  std::optional<double> transform(double v) const {
    if (!std::isfinite(v) || (log && v <= 0)) return std::nullopt;
    return log ? std::log10(v) : v;
  }
  double to_pixel(double t) const { return p0 + (t - lo) / (hi - lo) * (p1 - p0); }
};

// Fits the range of one axis to the data, or takes the explicit one.
void fit_range(AxisMap& m, const PlotAxis& axis, const std::vector<PlotSeries>& series, bool is_x) {
  if (axis.min != 0 || axis.max != 0) {
    if (!(axis.min < axis.max) || !std::isfinite(axis.min) || !std::isfinite(axis.max))
      throw_user_error("plot axis '{}': range [{}, {}] is empty", axis.title, axis.min, axis.max);
    if (axis.log && axis.min <= 0)
      throw_user_error("plot axis '{}': range [{}, {}] is not positive on a log axis", axis.title, axis.min, axis.max);
    m.lo = *m.transform(axis.min);
    m.hi = *m.transform(axis.max);
    return;
  }
  double lo = INFINITY, hi = -INFINITY;
  for (const PlotSeries& s : series)
    for (double v : is_x ? s.x : s.y)
      if (auto t = m.transform(v)) {
        lo = std::min(lo, *t);
        hi = std::max(hi, *t);
      }
  if (lo > hi) {  // nothing to show: one decade, or [0, 1]
    lo = 0;
    hi = 1;
  } else if (hi - lo < 1e-12 * std::max(1.0, std::abs(lo))) {
    const double half = m.log ? 0.5 : std::max(0.1 * std::abs(lo), 0.5);
    lo -= half;
    hi += half;
  }
  const double pad = 0.05 * (hi - lo);
  m.lo = lo - pad;
  m.hi = hi + pad;
}

struct Tick {
  double t;      // position in transformed units
  bool major;    // long tick and a grid line
  std::string label;  // empty: unlabelled
};

std::string log_label(int mantissa, int exponent) {
  if (exponent >= -3 && exponent <= 4) return fmt::format("{:g}", double(mantissa) * std::pow(10.0, exponent));
  return fmt::format("{}e{}", mantissa, exponent);
}

// Decade ticks 10^k, with minor ticks at 2..9 x 10^k. When fewer than two decades fall inside the
// range, 2 x and 5 x 10^k are labelled too (and then every minor tick if that is still not enough), so
// a short axis is never unlabelled. max_labels thins the labelled decades on a long axis.
std::vector<Tick> log_ticks(double lo, double hi, int max_labels) {
  const double eps = 1e-9 * std::max(1.0, hi - lo);
  std::vector<Tick> ticks;
  const int k0 = int(std::floor(lo)) - 1, k1 = int(std::ceil(hi)) + 1;
  const bool minor = (hi - lo) <= 12;
  int decades = 0;
  for (int k = k0; k <= k1; ++k) decades += (k >= lo - eps && k <= hi + eps);
  const int every = std::max(1, (decades + max_labels - 1) / std::max(1, max_labels));
  auto labelled_with = [&](std::initializer_list<int> mantissas) {
    int n = 0;
    for (int k = k0; k <= k1; ++k)
      for (int m : mantissas) {
        const double t = double(k) + std::log10(double(m));
        n += (t >= lo - eps && t <= hi + eps);
      }
    return n;
  };
  int label_set = 1;  // 1: decades only, 2: 1-2-5, 3: all
  if (decades < 2) label_set = labelled_with({1, 2, 5}) >= 2 ? 2 : 3;
  for (int k = k0; k <= k1; ++k)
    for (int m = 1; m <= 9; ++m) {
      if (m > 1 && !minor) break;
      const double t = double(k) + std::log10(double(m));
      if (t < lo - eps || t > hi + eps) continue;
      bool labelled = false;
      if (m == 1) labelled = label_set > 1 || ((k % every) + every) % every == 0;
      else if (label_set == 2) labelled = m == 2 || m == 5;
      else if (label_set == 3) labelled = true;
      ticks.push_back({t, m == 1 || labelled, labelled ? log_label(m, k) : std::string()});
    }
  return ticks;
}

// Steps of 1, 2 or 5 x 10^k giving about `target` intervals, every tick labelled.
std::vector<Tick> linear_ticks(double lo, double hi, int target) {
  const double raw = (hi - lo) / std::max(1, target);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = p;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) {
      step = m * p;
      break;
    }
  const int decimals = std::max(0, -int(std::floor(std::log10(step) + 1e-9)));
  const bool plain = std::max(std::abs(lo), std::abs(hi)) < 1e6 && step >= 1e-4;
  std::vector<Tick> ticks;
  for (double i = std::ceil(lo / step - 1e-9); i * step <= hi + 1e-9 * step; i += 1) {
    double v = i * step;
    if (std::abs(v) < 1e-9 * step) v = 0;  // no "-0"
    ticks.push_back({v, true, plain ? fmt::format("{:.{}f}", v, decimals) : fmt::format("{:.3g}", v)});
  }
  return ticks;
}

std::vector<Tick> make_ticks(const AxisMap& m, double pixels, int label_px) {
  const int max_labels = std::max(2, int(pixels / std::max(1, label_px)));
  if (!m.log) return linear_ticks(m.lo, m.hi, std::clamp(max_labels, 2, 8));
  std::vector<Tick> ticks = log_ticks(m.lo, m.hi, max_labels);
  const auto labels = std::count_if(ticks.begin(), ticks.end(), [](const Tick& t) { return !t.label.empty(); });
  if (labels >= 2) return ticks;
  // A range narrower than the gaps between 1..9 x 10^k: linear ticks in value, placed on the log axis.
  std::vector<Tick> fine = linear_ticks(std::pow(10.0, m.lo), std::pow(10.0, m.hi), std::clamp(max_labels, 2, 5));
  for (Tick& t : fine) t.t = std::log10(t.t);
  return fine;
}

// Labels are drawn in tick order, each only if it keeps `gap` pixels from the last one drawn, so a
// crowded axis thins its labels instead of overprinting them.
struct LabelSpacer {
  int gap;
  std::optional<int> last_end;
  bool admit(int begin, int end) {
    if (last_end && begin < *last_end + gap) return false;
    last_end = end;
    return true;
  }
};

}  // namespace

Vec3f plot_series_colour(size_t i) {
  static const int kTableau10[10][3] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},
                                        {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {127, 127, 127},
                                        {188, 189, 34}, {23, 190, 207}};
  const int* c = kTableau10[i % 10];
  return from_srgb8(c[0], c[1], c[2]);
}

int text_width(const std::string& text, int scale) {
  if (text.empty()) return 0;
  return (int(text.size()) * kAdvance - 1) * scale;
}

void draw_text(Image& img, int x, int y, const std::string& text, Vec3f colour, int scale) {
  for (size_t i = 0; i < text.size(); ++i) {
    const uint8_t* g = glyph(text[i]);
    const int gx = x + int(i) * kAdvance * scale;
    for (int row = 0; row < kGlyphH; ++row)
      for (int col = 0; col < kGlyphW; ++col)
        if (g[row] & (0x10 >> col))
          fill_rect(img, {gx + col * scale, y + row * scale, gx + (col + 1) * scale, y + (row + 1) * scale}, colour);
  }
}

Image plot_lines(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  if (o.width < 64 || o.height < 48 || o.width > 16384 || o.height > 16384)
    throw_user_error("plot: {}x{} is not a valid plot size (64x48 to 16384x16384)", o.width, o.height);
  for (const PlotSeries& s : series)
    if (s.x.size() != s.y.size())
      throw_user_error("plot series '{}': {} x values but {} y values", s.name, s.x.size(), s.y.size());

  const int s = o.text_scale > 0 ? o.text_scale : std::max(1, std::min(o.width / 400, o.height / 300));
  const int lw = std::max(1, o.line_width);
  const int text_h = kGlyphH * s, gap = 3 * s, tick_major = 5 * s, tick_minor = 3 * s;
  const Vec3f grid = from_srgb8(225, 225, 225);

  AxisMap xm, ym;
  xm.log = o.x.log;
  ym.log = o.y.log;
  fit_range(xm, o.x, series, true);
  fit_range(ym, o.y, series, false);

  // Layout: the y tick labels decide the left margin, so make the y ticks from a first guess of the
  // plot height, then the x ticks from the width that is left.
  const int top = o.title.empty() ? 2 * gap : gap + text_h + gap;
  const int bottom = tick_major + gap + text_h + (o.x.title.empty() ? gap : gap + text_h + gap);
  const int plot_h = std::max(1, o.height - top - bottom);
  std::vector<Tick> yticks = make_ticks(ym, plot_h, 3 * text_h);
  int ylabel_w = 0;
  for (const Tick& t : yticks) ylabel_w = std::max(ylabel_w, text_width(t.label, s));
  const int left = gap + (o.y.title.empty() ? 0 : text_h + gap) + ylabel_w + gap + tick_major;
  const int right = std::max(2 * gap, text_width("0.0001", s) / 2 + gap);
  const PixelRect area{left, top, std::max(left + 1, o.width - right), top + plot_h};
  xm.p0 = area.x0;
  xm.p1 = area.x1 - 1;
  ym.p0 = area.y1 - 1;  // y grows upwards
  ym.p1 = area.y0;
  std::vector<Tick> xticks = make_ticks(xm, area.x1 - area.x0, text_width("0.0001", s) + 4 * gap);

  Image img(o.width, o.height, kWhite);

  // Grid lines at the major ticks
  for (const Tick& t : xticks)
    if (t.major) fill_rect(img, {int(std::lround(xm.to_pixel(t.t))), area.y0, int(std::lround(xm.to_pixel(t.t))) + 1, area.y1}, grid);
  for (const Tick& t : yticks)
    if (t.major) fill_rect(img, {area.x0, int(std::lround(ym.to_pixel(t.t))), area.x1, int(std::lround(ym.to_pixel(t.t))) + 1}, grid);

  // Series: lines between consecutive drawable points, then markers
  for (size_t i = 0; i < series.size(); ++i) {
    const Vec3f c = plot_series_colour(i);
    const PlotSeries& ser = series[i];
    bool have_prev = false;
    double prev_x = 0, prev_y = 0;
    for (size_t j = 0; j < ser.x.size(); ++j) {
      auto tx = xm.transform(ser.x[j]), ty = ym.transform(ser.y[j]);
      if (!tx || !ty) {
        have_prev = false;  // the line breaks at a point that cannot be shown
        continue;
      }
      const double px = xm.to_pixel(*tx), py = ym.to_pixel(*ty);
      // From the previous point; a lone point is a segment of length 0, so it still shows.
      draw_line(img, have_prev ? prev_x : px, have_prev ? prev_y : py, px, py, lw, c, area);
      have_prev = true;
      prev_x = px;
      prev_y = py;
    }
    if (!o.markers) continue;
    const int r = lw;
    for (size_t j = 0; j < ser.x.size(); ++j) {
      auto tx = xm.transform(ser.x[j]), ty = ym.transform(ser.y[j]);
      if (!tx || !ty) continue;
      const double px = xm.to_pixel(*tx), py = ym.to_pixel(*ty);
      if (std::abs(px) > 1e6 || std::abs(py) > 1e6) continue;
      const int cx = int(std::lround(px)), cy = int(std::lround(py));
      for (int y = cy - r; y <= cy + r; ++y)
        for (int x = cx - r; x <= cx + r; ++x)
          if (area.contains(x, y)) img.at(x, y) = c;
    }
  }

  // Frame, ticks and tick labels (ticks point outwards, so they never hide data)
  outline_rect(img, {area.x0 - 1, area.y0 - 1, area.x1 + 1, area.y1 + 1}, kBlack);
  LabelSpacer xspace{2 * gap, {}}, yspace{s, {}};
  for (const Tick& t : xticks) {
    const int px = int(std::lround(xm.to_pixel(t.t)));
    fill_rect(img, {px, area.y1, px + 1, area.y1 + (t.major ? tick_major : tick_minor)}, kBlack);
    const int x0 = px - text_width(t.label, s) / 2;
    if (!t.label.empty() && xspace.admit(x0, x0 + text_width(t.label, s)))
      draw_text(img, x0, area.y1 + tick_major + gap, t.label, kBlack, s);
  }
  for (const Tick& t : yticks) {  // upwards: from the bottom of the axis
    const int py = int(std::lround(ym.to_pixel(t.t)));
    fill_rect(img, {area.x0 - (t.major ? tick_major : tick_minor), py, area.x0, py + 1}, kBlack);
    const int y0 = py - text_h / 2;
    if (!t.label.empty() && yspace.admit(-(y0 + text_h), -y0))
      draw_text(img, area.x0 - tick_major - gap - text_width(t.label, s), y0, t.label, kBlack, s);
  }

  // Titles
  if (!o.title.empty()) draw_text(img, (o.width - text_width(o.title, s)) / 2, gap, o.title, kBlack, s);
  if (!o.x.title.empty())
    draw_text(img, (area.x0 + area.x1 - text_width(o.x.title, s)) / 2, o.height - gap - text_h, o.x.title, kBlack, s);
  if (!o.y.title.empty())
    draw_text_up(img, gap, (area.y0 + area.y1 - text_width(o.y.title, s)) / 2, o.y.title, kBlack, s);

  // Legend: top right inside the axes, a swatch and the name per series
  if (o.legend && !series.empty()) {
    const int swatch = 8 * s * std::max(1, lw / 2), row_h = text_h + 2 * s;
    int name_w = 0;
    for (const PlotSeries& ser : series) name_w = std::max(name_w, text_width(ser.name, s));
    const int box_w = gap + swatch + gap + name_w + gap, box_h = gap + int(series.size()) * row_h - 2 * s + gap;
    const PixelRect box{area.x1 - gap - box_w, area.y0 + gap, area.x1 - gap, area.y0 + gap + box_h};
    fill_rect(img, box, kWhite);
    outline_rect(img, box, kBlack);
    for (size_t i = 0; i < series.size(); ++i) {
      const int y = box.y0 + gap + int(i) * row_h;
      const int ly = y + text_h / 2 - (lw - 1) / 2;
      fill_rect(img, {box.x0 + gap, ly, box.x0 + gap + swatch, ly + lw}, plot_series_colour(i));
      draw_text(img, box.x0 + gap + swatch + gap, y, series[i].name, kBlack, s);
    }
  }
  return img;
}

}  // namespace candela
