// Line plots drawn into an Image, for error-over-time curves (`candela converge --plot`) and benchmarks.
//
// Drawn with cairo: log or linear axes, ticks with labels, axis titles, a title, several series with
// distinct colours and a legend. Lines and text are anti-aliased; text is set in DejaVu Sans (cairo's
// toy font API through fontconfig, which falls back to another sans-serif font when DejaVu is missing).
// The axes' frame, grid lines, ticks, markers and legend swatches cover whole pixels, so those pixels
// hold their colour exactly (a marker or swatch its series' palette colour); the edges of lines and
// text are blends with what lies under them.
// Write the result with write_image(path.png, image) at exposure 0.
#pragma once

#include <string>
#include <vector>

#include "film/image.h"

namespace candela {

struct PlotSeries {
  std::string name;       // shown in the legend (printable ASCII; other bytes are drawn as '?')
  std::vector<double> x;  // data points, same length as y; joined by lines in the order given
  std::vector<double> y;
};

struct PlotAxis {
  std::string title;  // e.g. "seconds" (printable ASCII, as for series names)
  bool log = true;    // log10 scale with decade ticks; points with a value <= 0 are left out
  // Range shown; when both are 0 it is fitted to the data (with a margin of 5% of the range each side).
  double min = 0, max = 0;
};

struct PlotOptions {
  int width = 800, height = 600;  // image size in pixels (64 x 48 to 16384 x 16384)
  std::string title;
  PlotAxis x{"seconds", true}, y{"RMSE", true};
  int line_width = 2;      // pixels
  bool markers = true;     // a filled square of 2 * line_width + 1 pixels at every data point
  double font_size = 0;    // cairo font size (em) in pixels; 0 picks it from the image size (14 at 800 x 600)
  bool legend = true;      // a box listing the series, top right inside the axes
};

// Colour of series i (a palette of ten, repeating), as stored in the image: linear RGB, so that a PNG
// written at exposure 0 shows the palette's sRGB values (the Tableau 10 colours used by matplotlib).
Vec3f plot_series_colour(size_t i);

// Draws the series into a new width x height image: white background, black axes and text, light grey
// (sRGB 225) grid lines at the major ticks. Data map to pixel centres: an axis' range runs from the
// centre of the first pixel column (row) inside the frame to the centre of the last. Non-finite points
// are skipped and break the line there, as do points outside a log axis' domain; lines and markers are
// clipped to the inside of the frame. Series with no drawable point still appear in the legend.
// Throws UserError for a size outside 64 x 48 to 16384 x 16384, series whose x and y differ in length,
// or an explicit axis range that is empty, not finite, or not positive on a log axis; std::runtime_error
// if cairo fails (out of memory).
Image plot_lines(const std::vector<PlotSeries>& series, const PlotOptions& options);

}  // namespace candela
