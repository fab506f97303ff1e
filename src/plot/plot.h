// Line plots drawn into an Image, for error-over-time curves (`candela converge --plot`) and benchmarks.
//
// A small, dependency-free plot renderer: log or linear axes, ticks with labels, axis titles, a title,
// several series with distinct colours and a legend. Text uses a built-in 5x7 pixel ASCII font. No
// anti-aliasing: every pixel is one of the plot's colours exactly, so tests (and scripts) can find a
// series by its colour. Write the result with write_image(path.png, image) at exposure 0.
#pragma once

#include <string>
#include <vector>

#include "film/image.h"

namespace candela {

struct PlotSeries {
  std::string name;       // shown in the legend (printable ASCII; other characters are drawn as '?')
  std::vector<double> x;  // data points, same length as y; joined by lines in the order given
  std::vector<double> y;
};

struct PlotAxis {
  std::string title;  // e.g. "seconds"
  bool log = true;    // log10 scale with decade ticks; points with a value <= 0 are left out
  // Range shown; when both are 0 it is fitted to the data (with a small margin).
  double min = 0, max = 0;
};

struct PlotOptions {
  int width = 800, height = 600;  // image size in pixels (at least 64 x 48)
  std::string title;
  PlotAxis x{"seconds", true}, y{"RMSE", true};
  int line_width = 2;      // pixels
  bool markers = true;     // a small square at every data point
  int text_scale = 0;      // font pixel size: 1 gives 5x7 glyphs; 0 picks it from the image size
  bool legend = true;      // a box listing the series, top right inside the axes
};

// Colour of series i (a palette of ten, repeating), as stored in the image: linear RGB, so that a PNG
// written at exposure 0 shows the palette's sRGB values (the Tableau 10 colours used by matplotlib).
Vec3f plot_series_colour(size_t i);

// Draws the series into a new width x height image: white background, black axes and text, light grey
// grid lines at the major ticks. Non-finite points are skipped (the line is broken there), as are
// points outside a log axis' domain; lines are clipped to the axes. Series with no drawable point still
// appear in the legend. Throws UserError for a size under 64 x 48, series whose x and y differ in
// length, or an explicit axis range that is empty or not positive on a log axis.
Image plot_lines(const std::vector<PlotSeries>& series, const PlotOptions& options);

// The text helpers the plot uses, for labelling other images. text_width is the width in pixels of
// `text` at `scale` (each glyph is 5 x 7 font pixels with one pixel of spacing). draw_text draws with
// the top-left corner of the first glyph at (x, y); pixels outside the image are skipped.
int text_width(const std::string& text, int scale);
void draw_text(Image& img, int x, int y, const std::string& text, Vec3f colour, int scale);

}  // namespace candela
