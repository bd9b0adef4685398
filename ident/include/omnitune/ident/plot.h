#pragma once
/// Small plotting helper over PLplot (cairo driver): lines and markers with a title, axis
/// labels and a legend, written to a PNG or SVG file chosen by the file's extension. One plot
/// per file, or a grid of plots in one file. Not thread-safe (PLplot keeps global state).
///
/// Layout rules, so that every figure reads the same way: the legend sits outside the plot box
/// on its right (it never covers data), titles too long for the box are drawn smaller until they
/// fit, markers are filled dots large enough to see at the size written, and axis ranges come
/// from the data unless a plot fixes them.

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace omnitune::ident {

enum class PlotStyle { kLine, kMarkers };

/// One curve. Non-finite points are skipped.
struct PlotSeries {
  std::vector<double> x;
  std::vector<double> y;
  std::string label;  ///< legend text ("" for no legend entry)
  PlotStyle style = PlotStyle::kLine;
  /// Colour index: 0 black, 1 red, 2 blue, 3 green, 4 orange, 5 purple, 6 grey (cycled).
  int color = 0;
  /// Line width (kLine) or marker size (kMarkers), relative to the default (1).
  double width = 1.0;
  /// Dashed line (kLine only): for references, bounds and levels.
  bool dashed = false;
};

struct Plot {
  std::string title;
  std::string subtitle;  ///< a second, smaller title line ("" for none)
  std::string x_label;
  std::string y_label;
  std::vector<PlotSeries> series;
  /// Fixed axis ranges; NaN takes the range from the data (with a 5 % margin on y).
  double x_min = std::numeric_limits<double>::quiet_NaN();
  double x_max = std::numeric_limits<double>::quiet_NaN();
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
  /// Same scale on both axes (paths in the plane, Nyquist plots).
  bool equal_aspect = false;
  /// Only the title and the legend of `series` (a key tile for a grid of plots without legends).
  bool legend_only = false;
  /// Room for legend entries of at least this many characters: plots stacked in one column with
  /// the same value have boxes of the same width, so their x axes line up.
  std::size_t legend_chars = 0;
};

struct PlotFileOptions {
  int width = 1000;   ///< image width [px] (per file), 100 .. 10000
  int height = 650;   ///< image height [px] (per file), 100 .. 10000
};

/// Writes `plot` to `path` (*.png or *.svg). Throws std::invalid_argument for an unknown
/// extension, a folder that does not exist, or bad sizes.
void WritePlot(const std::string& path, const Plot& plot, const PlotFileOptions& options = {});

/// Writes `plots` as a grid with `columns` columns (rows as needed) into one file.
void WritePlotGrid(const std::string& path, const std::vector<Plot>& plots, int columns,
                   const PlotFileOptions& options = {});

}  // namespace omnitune::ident
