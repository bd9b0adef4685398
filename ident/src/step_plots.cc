// Plots of the fitted step segments (omnitune ident --plots).
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "omnitune/ident/models.h"
#include "omnitune/ident/plot.h"

namespace omnitune::ident {

namespace {

Plot SegmentPlot(const SegmentReport& s, std::size_t index, bool detailed) {
  Plot p;
  const auto& d = s.data;
  const auto& f = s.fit;
  const double t0 = s.segment.t_step;
  PlotSeries kept{{}, {}, detailed ? "data" : "", PlotStyle::kMarkers, 2};
  PlotSeries rejected{{}, {}, detailed ? "off the model's band (glitches)" : "", PlotStyle::kMarkers, 6};
  for (std::size_t k = 0; k < d.t.size(); ++k) {
    const bool in = f.inlier.size() == d.t.size() ? f.inlier[k] != 0 : true;
    auto& target = in ? kept : rejected;
    target.x.push_back(d.t[k] - t0);
    target.y.push_back(d.y[k]);
  }
  p.series.push_back(kept);
  if (!rejected.x.empty()) p.series.push_back(rejected);
  if (f.y_hat.size() == d.t.size()) {
    PlotSeries model{{}, f.y_hat, detailed ? "first-order model" : "", PlotStyle::kLine, 1};
    for (double t : d.t) model.x.push_back(t - t0);
    p.series.push_back(model);
  }
  const bool fitted = std::isfinite(f.model.K);
  p.title = detailed ? fmt::format("#{} {} {} {}->{} t={:.2f}s{}", index, ToString(s.kind), ToString(s.motion),
                                   s.input, s.output, t0, s.valid ? "" : " (not valid)")
                     : fmt::format("#{} {} t={:.1f}{}", index, s.output, t0, s.valid ? "" : " (x)");
  if (detailed && fitted) {
    p.title += fmt::format(": K={:.4f} tau={:.4f}s L={:.4f}s fit {:.1f}%", f.model.K, f.model.tau, f.model.L,
                           f.fit_percent);
  }
  p.x_label = detailed ? "time after the step [s]" : "t - t_step [s]";
  p.y_label = s.output;
  return p;
}

}  // namespace

std::vector<std::string> PlotSegments(const IdentReport& report, const std::string& dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw std::invalid_argument("--plots: '" + dir + "' is not a folder");
  std::vector<std::string> files;
  std::vector<Plot> overview;
  for (std::size_t i = 0; i < report.segments.size(); ++i) {
    const auto& s = report.segments[i];
    const std::string path = (fs::path(dir) / fmt::format("segment_{:03d}.png", i)).string();
    WritePlot(path, SegmentPlot(s, i, true));
    files.push_back(path);
    overview.push_back(SegmentPlot(s, i, false));
  }
  if (!overview.empty()) {
    const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(overview.size()))));
    const int rows = (static_cast<int>(overview.size()) + columns - 1) / columns;
    const std::string path = (fs::path(dir) / "overview.png").string();
    WritePlotGrid(path, overview, columns, {std::min(10000, 420 * columns), std::min(10000, 300 * rows)});
    files.push_back(path);
  }
  return files;
}

}  // namespace omnitune::ident
