// WritePlot and WritePlotGrid through the plotting module (libomnitune_plot.so, ident/src/plot.cc):
// PLplot and its fonts, image and geometry libraries are mapped only by programs that plot
// (omnitune/common/module.h).
#include <string>
#include <vector>

#include "omnitune/common/module.h"
#include "omnitune/ident/plot.h"

namespace omnitune::ident {

namespace {

template <typename Function>
Function Entry(const char* symbol) {
  return reinterpret_cast<Function>(common::ModuleSymbol("omnitune_plot", symbol));
}

}  // namespace

void WritePlot(const std::string& path, const Plot& plot, const PlotFileOptions& options) {
  using Function = void (*)(const std::string*, const Plot*, const PlotFileOptions*);
  static const auto write = Entry<Function>("omnitune_write_plot");
  write(&path, &plot, &options);
}

void WritePlotGrid(const std::string& path, const std::vector<Plot>& plots, int columns,
                   const PlotFileOptions& options) {
  using Function = void (*)(const std::string*, const std::vector<Plot>*, int, const PlotFileOptions*);
  static const auto write = Entry<Function>("omnitune_write_plot_grid");
  write(&path, &plots, columns, &options);
}

}  // namespace omnitune::ident
