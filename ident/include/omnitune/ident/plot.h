#pragma once
/// Small plotting helper over PLplot (cairo driver): lines and markers with a title, axis
/// labels and a legend, written to a PNG or SVG file chosen by the file's extension. One plot
/// per file, or a grid of plots in one file. Not thread-safe (PLplot keeps global state).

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
};

struct Plot {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<PlotSeries> series;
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
