#include "plot/plot.h"

#include <cairo.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "core/error.h"

namespace candela {

namespace {

// Colours as 8-bit sRGB, the values cairo draws with and the PNG shows.
struct Srgb8 {
  int r = 0, g = 0, b = 0;
};

constexpr Srgb8 kTableau10[10] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},  {148, 103, 189},
                                  {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
constexpr Srgb8 kBlack{0, 0, 0}, kWhite{255, 255, 255}, kGrid{225, 225, 225};

Vec3f from_srgb8(Srgb8 c) {
  return {srgb_to_linear(float(c.r) / 255.0f), srgb_to_linear(float(c.g) / 255.0f), srgb_to_linear(float(c.b) / 255.0f)};
}

// cairo's colour channels are doubles in [0, 1]; c / 255 comes back as the byte c on an 8-bit surface
// (cairo scales by 65535 = 255 * 257 and keeps the high byte).
void set_colour(cairo_t* cr, Srgb8 c) { cairo_set_source_rgb(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0); }

// Printable ASCII, other bytes as '?': cairo_show_text wants valid UTF-8 and puts the context into an
// error state (drawing nothing more) on anything else.
std::string printable(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return out;
}

// Pixel rectangle [x0, x1) x [y0, y1); pixel (x, y) covers [x, x + 1] x [y, y + 1] in cairo's space.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

// A rectangle of whole pixels: with cairo's anti-aliasing its pixels are covered fully, so they get the
// source colour exactly.
void fill_rect(cairo_t* cr, const PixelRect& r, Srgb8 c) {
  if (r.x1 <= r.x0 || r.y1 <= r.y0) return;
  set_colour(cr, c);
  cairo_rectangle(cr, r.x0, r.y0, r.width(), r.height());
  cairo_fill(cr);
}

// A one-pixel outline on the border pixels of r.
void outline_rect(cairo_t* cr, const PixelRect& r, Srgb8 c) {
  set_colour(cr, c);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, r.x0 + 0.5, r.y0 + 0.5, r.width() - 1, r.height() - 1);
  cairo_stroke(cr);
}

// Text in the current font of cr, positioned by its baseline.
struct TextPen {
  cairo_t* cr = nullptr;
  double ascent = 0, descent = 0;  // of the font, in pixels
  double digit_mid = 0;            // middle of the digits' ink, relative to the baseline (negative: above)

  explicit TextPen(cairo_t* context) : cr(context) {
    cairo_font_extents_t f;
    cairo_font_extents(cr, &f);
    ascent = f.ascent;
    descent = f.descent;
    cairo_text_extents_t d;
    cairo_text_extents(cr, "0123456789", &d);
    digit_mid = d.y_bearing + d.height / 2;
  }
  int height() const { return int(std::ceil(ascent + descent)); }
  int width(const std::string& text) const {
    if (text.empty()) return 0;
    cairo_text_extents_t e;
    cairo_text_extents(cr, printable(text).c_str(), &e);
    return int(std::ceil(e.x_advance));
  }
  // The left end of the baseline at (x, baseline), both rounded to whole pixels for crisp hinted glyphs.
  void draw(double x, double baseline, const std::string& text, Srgb8 c) const {
    if (text.empty()) return;
    set_colour(cr, c);
    cairo_move_to(cr, std::round(x), std::round(baseline));
    cairo_show_text(cr, printable(text).c_str());
  }
  // Reading upwards (rotated 90 degrees counter-clockwise), the ink's box centred on y, its left edge at x.
  void draw_up(double x, double y_centre, const std::string& text, Srgb8 c) const {
    if (text.empty()) return;
    cairo_save(cr);
    cairo_translate(cr, std::round(x + ascent), std::round(y_centre + width(text) / 2.0));
    cairo_rotate(cr, -std::numbers::pi / 2);
    draw(0, 0, text, c);
    cairo_restore(cr);
  }
};

struct Point {
  double x = 0, y = 0;
  bool operator==(const Point&) const = default;
};

// Liang-Barsky: the part of segment a-b inside [xmin, xmax] x [ymin, ymax], if any. Clipping in double
// precision before cairo sees the path keeps far-away points from overflowing cairo's 24.8 fixed point,
// and a segment from a point far outside the axes costs no more than one inside.
std::optional<std::pair<Point, Point>> clip_segment(Point a, Point b, double xmin, double xmax, double ymin, double ymax) {
  double t0 = 0, t1 = 1;
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double p[4] = {-dx, dx, -dy, dy}, q[4] = {a.x - xmin, xmax - a.x, a.y - ymin, ymax - a.y};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return std::nullopt;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0) t0 = std::max(t0, t);
    else t1 = std::min(t1, t);
  }
  if (t0 > t1) return std::nullopt;
  const Point c = t0 > 0 ? Point{a.x + t0 * dx, a.y + t0 * dy} : a;
  const Point d = t1 < 1 ? Point{a.x + t1 * dx, a.y + t1 * dy} : b;
  return std::pair{c, d};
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

// Throws UserError for a size or font size out of range, or a series whose x and y differ in length.
void check_plot_input(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  if (o.width < 64 || o.height < 48 || o.width > 16384 || o.height > 16384)
    throw_user_error("plot: {}x{} is not a valid plot size (64x48 to 16384x16384)", o.width, o.height);
  if (!(o.font_size >= 0) || o.font_size > 1000) throw_user_error("plot: font size {} is not in [0, 1000]", o.font_size);
  for (const PlotSeries& s : series)
    if (s.x.size() != s.y.size())
      throw_user_error("plot series '{}': {} x values but {} y values", s.name, s.x.size(), s.y.size());
}

// Sets cr's font; returns its size in pixels.
double set_font(cairo_t* cr, const PlotOptions& o) {
  // Font: grey-scale anti-aliasing (sub-pixel rendering would put coloured fringes on black text)
  const double font_size = o.font_size > 0 ? o.font_size : std::max(9.0, 14.0 * std::min(o.width / 800.0, o.height / 600.0));
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, font_size);
  std::unique_ptr<cairo_font_options_t, decltype(&cairo_font_options_destroy)> fo(cairo_font_options_create(),
                                                                                   &cairo_font_options_destroy);
  cairo_font_options_set_antialias(fo.get(), CAIRO_ANTIALIAS_GRAY);
  cairo_font_options_set_hint_metrics(fo.get(), CAIRO_HINT_METRICS_ON);
  cairo_set_font_options(cr, fo.get());
  return font_size;
}

// What the drawing steps share: the context and its font's sizes, the axes and the frame's layout.
struct Canvas {
  // Once cr's font is set (font_px pixels).
  Canvas(cairo_t* context, const PlotOptions& options, double font_px, const AxisMap& x, const AxisMap& y)
      : cr(context), o(options), font_size(font_px), text(context), text_h(text.height()),
        gap(std::max(2, int(std::lround(0.35 * font_size)))), tick_major(std::max(3, int(std::lround(0.4 * font_size)))),
        tick_minor(std::max(2, tick_major * 3 / 5)), lw(std::max(1, o.line_width)), xm(x), ym(y) {}

  cairo_t* cr;
  const PlotOptions& o;
  double font_size;
  TextPen text;
  int text_h, gap, tick_major, tick_minor, lw;
  AxisMap xm, ym;     // their pixel ends set by lay_out
  PixelRect area;     // inside the frame
  std::vector<Tick> xticks, yticks;

  int column(double t) const { return int(std::lround(xm.to_pixel(t))); }
  int row(double t) const { return int(std::lround(ym.to_pixel(t))); }
};

// The frame's place in the image (margins for the title, tick labels and axis titles), the axes' pixel
// ends, and the ticks.
void lay_out(Canvas& c) {
  const PlotOptions& o = c.o;
  const int gap = c.gap, text_h = c.text_h, tick_major = c.tick_major;
  // Layout: the y tick labels decide the left margin, so make the y ticks from a first guess of the
  // plot height, then the x ticks from the width that is left.
  const int top = o.title.empty() ? 2 * gap : gap + text_h + gap;
  const int bottom = tick_major + gap + text_h + (o.x.title.empty() ? gap : gap + text_h + gap);
  const int plot_h = std::max(1, o.height - top - bottom);
  c.yticks = make_ticks(c.ym, plot_h, 3 * text_h);
  int ylabel_w = 0;
  for (const Tick& t : c.yticks) ylabel_w = std::max(ylabel_w, c.text.width(t.label));
  const int left = gap + (o.y.title.empty() ? 0 : text_h + gap) + ylabel_w + gap + tick_major;
  const int right = std::max(2 * gap, c.text.width("0.0001") / 2 + gap);
  c.area = PixelRect{left, top, std::max(left + 1, o.width - right), top + plot_h};
  // Pixel indices: the range runs from the centre of the first pixel inside the frame to the last's.
  c.xm.p0 = c.area.x0;
  c.xm.p1 = c.area.x1 - 1;
  c.ym.p0 = c.area.y1 - 1;  // y grows upwards
  c.ym.p1 = c.area.y0;
  c.xticks = make_ticks(c.xm, c.area.width(), c.text.width("0.0001") + 4 * gap);
}

// Grid lines at the major ticks
void draw_grid(const Canvas& c) {
  const PixelRect& area = c.area;
  for (const Tick& t : c.xticks)
    if (t.major) fill_rect(c.cr, {std::max(c.column(t.t), area.x0), area.y0, std::min(c.column(t.t) + 1, area.x1), area.y1}, kGrid);
  for (const Tick& t : c.yticks)
    if (t.major) fill_rect(c.cr, {area.x0, std::max(c.row(t.t), area.y0), area.x1, std::min(c.row(t.t) + 1, area.y1)}, kGrid);
}

// Series i's line through its drawable points (then stroked in its colour) and its markers.
void draw_one_series(const Canvas& c, const PlotSeries& ser, size_t i) {
  cairo_t* cr = c.cr;
  const AxisMap &xm = c.xm, &ym = c.ym;
  const PixelRect& area = c.area;
  const int lw = c.lw;
  const double pad = lw + 2;  // segments are cut a little outside the frame, so their ends stay hidden
  // The pixel position of point j, when it can be drawn.
  auto position = [&](size_t j) -> std::optional<Point> {
    auto tx = xm.transform(ser.x[j]), ty = ym.transform(ser.y[j]);
    if (!tx || !ty) return std::nullopt;
    const Point p{xm.to_pixel(*tx), ym.to_pixel(*ty)};
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return std::nullopt;
    return p;
  };
  std::optional<Point> prev;  // the last drawable point, while the line is unbroken
  bool continues = false;     // whether the path's current point is `pen`, so the next segment joins it
  Point pen;
  for (size_t j = 0; j < ser.x.size(); ++j) {
    const std::optional<Point> p = position(j);
    if (!p) {
      prev.reset();  // the line breaks at a point that cannot be shown
      continues = false;
      continue;
    }
    // From the previous point; a lone point is a segment of length 0, drawn as a dot by the round cap.
    const Point a{(prev ? *prev : *p).x + 0.5, (prev ? *prev : *p).y + 0.5}, b{p->x + 0.5, p->y + 0.5};
    prev = p;
    auto seg = clip_segment(a, b, area.x0 - pad, area.x1 + pad, area.y0 - pad, area.y1 + pad);
    if (!seg) {
      continues = false;
      continue;
    }
    if (!continues || !(seg->first == pen)) cairo_move_to(cr, seg->first.x, seg->first.y);
    cairo_line_to(cr, seg->second.x, seg->second.y);
    continues = true;
    pen = seg->second;
  }
  set_colour(cr, kTableau10[i % 10]);
  cairo_stroke(cr);
  if (!c.o.markers) return;
  for (size_t j = 0; j < ser.x.size(); ++j) {
    const std::optional<Point> p = position(j);
    if (!p || std::abs(p->x) > 1e6 || std::abs(p->y) > 1e6) continue;
    const double cx = std::round(p->x), cy = std::round(p->y);  // whole pixels: an exact-colour square
    cairo_rectangle(cr, cx - lw, cy - lw, 2 * lw + 1, 2 * lw + 1);
  }
  cairo_fill(cr);
}

// Series, clipped to the inside of the frame: lines between consecutive drawable points, then markers
void draw_series(const Canvas& c, const std::vector<PlotSeries>& series) {
  cairo_t* cr = c.cr;
  cairo_save(cr);
  cairo_rectangle(cr, c.area.x0, c.area.y0, c.area.width(), c.area.height());
  cairo_clip(cr);
  cairo_set_line_width(cr, c.lw);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (size_t i = 0; i < series.size(); ++i) draw_one_series(c, series[i], i);
  cairo_restore(cr);
}

// Frame, ticks and tick labels (ticks point outwards, so they never hide data)
void draw_axes(const Canvas& c) {
  cairo_t* cr = c.cr;
  const PixelRect& area = c.area;
  const TextPen& text = c.text;
  const int gap = c.gap, text_h = c.text_h, tick_major = c.tick_major, tick_minor = c.tick_minor;
  outline_rect(cr, {area.x0 - 1, area.y0 - 1, area.x1 + 1, area.y1 + 1}, kBlack);
  LabelSpacer xspace{2 * gap, {}}, yspace{std::max(1, gap / 2), {}};
  for (const Tick& t : c.xticks) {
    const int px = c.column(t.t);
    fill_rect(cr, {px, area.y1, px + 1, area.y1 + (t.major ? tick_major : tick_minor)}, kBlack);
    const int w = text.width(t.label), x0 = int(std::lround(px + 0.5 - w / 2.0));
    if (!t.label.empty() && xspace.admit(x0, x0 + w))
      text.draw(x0, area.y1 + tick_major + gap + text.ascent, t.label, kBlack);
  }
  for (const Tick& t : c.yticks) {  // upwards: from the bottom of the axis
    const int py = c.row(t.t);
    fill_rect(cr, {area.x0 - (t.major ? tick_major : tick_minor), py, area.x0, py + 1}, kBlack);
    const int y0 = py - text_h / 2;
    if (!t.label.empty() && yspace.admit(-(y0 + text_h), -y0))
      text.draw(area.x0 - tick_major - gap - text.width(t.label), py + 0.5 - text.digit_mid, t.label, kBlack);
  }
}

// Titles
void draw_titles(const Canvas& c) {
  const PlotOptions& o = c.o;
  const PixelRect& area = c.area;
  const TextPen& text = c.text;
  const int gap = c.gap;
  if (!o.title.empty()) text.draw((o.width - text.width(o.title)) / 2.0, gap + text.ascent, o.title, kBlack);
  if (!o.x.title.empty())
    text.draw((area.x0 + area.x1 - text.width(o.x.title)) / 2.0, o.height - gap - text.descent, o.x.title, kBlack);
  if (!o.y.title.empty()) text.draw_up(gap, (area.y0 + area.y1) / 2.0, o.y.title, kBlack);
}

// Legend: top right inside the axes, a swatch and the name per series
void draw_legend(const Canvas& c, const std::vector<PlotSeries>& series) {
  cairo_t* cr = c.cr;
  const PixelRect& area = c.area;
  const TextPen& text = c.text;
  const int gap = c.gap, text_h = c.text_h, lw = c.lw;
  const int swatch = int(std::lround(2 * c.font_size)) * std::max(1, lw / 2), row_h = text_h + gap / 2;
  int name_w = 0;
  for (const PlotSeries& ser : series) name_w = std::max(name_w, text.width(ser.name));
  const int box_w = gap + swatch + gap + name_w + gap, box_h = gap + int(series.size()) * row_h - (row_h - text_h) + gap;
  const PixelRect box{area.x1 - gap - box_w, area.y0 + gap, area.x1 - gap, area.y0 + gap + box_h};
  fill_rect(cr, box, kWhite);
  outline_rect(cr, box, kBlack);
  for (size_t i = 0; i < series.size(); ++i) {
    const int y = box.y0 + gap + int(i) * row_h;
    const double baseline = std::round(y + text.ascent);
    const int ly = int(std::lround(baseline + text.digit_mid)) - (lw - 1) / 2;  // level with the digits' middle
    fill_rect(cr, {box.x0 + gap, ly, box.x0 + gap + swatch, ly + lw}, kTableau10[i % 10]);
    text.draw(box.x0 + gap + swatch + gap, baseline, series[i].name, kBlack);
  }
}

// To the Image: 8-bit sRGB to linear, through the same conversion as plot_series_colour, so a pixel
// drawn fully in a palette colour equals that colour exactly. std::runtime_error if cairo failed.
Image to_image(cairo_t* cr, cairo_surface_t* surface, int width, int height) {
  if (cairo_status(cr) != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(fmt::format("plot: cairo: {}", cairo_status_to_string(cairo_status(cr))));
  cairo_surface_flush(surface);
  float to_linear[256];
  for (int v = 0; v < 256; ++v) to_linear[v] = srgb_to_linear(float(v) / 255.0f);
  const unsigned char* data = cairo_image_surface_get_data(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  Image img(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      uint32_t v;
      std::memcpy(&v, data + std::size_t(y) * std::size_t(stride) + 4 * std::size_t(x), 4);
      img.at(x, y) = {to_linear[(v >> 16) & 0xFF], to_linear[(v >> 8) & 0xFF], to_linear[v & 0xFF]};
    }
  return img;
}

}  // namespace

Vec3f plot_series_colour(size_t i) { return from_srgb8(kTableau10[i % 10]); }

Image plot_lines(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  check_plot_input(series, o);

  // The axes' ranges
  AxisMap xm, ym;
  xm.log = o.x.log;
  ym.log = o.y.log;
  fit_range(xm, o.x, series, true);
  fit_range(ym, o.y, series, false);

  // An RGB24 surface: 32 bits a pixel, 0x00RRGGBB in native byte order.
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, o.width, o.height), &cairo_surface_destroy);
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> context(cairo_create(surface.get()), &cairo_destroy);
  cairo_t* cr = context.get();

  // Font and layout
  const double font_size = set_font(cr, o);
  Canvas canvas(cr, o, font_size, xm, ym);
  lay_out(canvas);

  // Background, grid, series, axes, titles, legend
  fill_rect(cr, {0, 0, o.width, o.height}, kWhite);
  draw_grid(canvas);
  draw_series(canvas, series);
  draw_axes(canvas);
  draw_titles(canvas);
  if (o.legend && !series.empty()) draw_legend(canvas, series);

  return to_image(cr, surface.get(), o.width, o.height);
}

}  // namespace candela
