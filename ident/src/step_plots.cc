// Plots of the fitted step segments (omnitune ident --plots).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <filesystem>
#include <stdexcept>

#include "omnitune/ident/models.h"
#include "omnitune/common/parallel.h"
#include "omnitune/ident/plot.h"

namespace omnitune::ident {

namespace {

// The unit of a segment's output: wheel speeds in rad/s, body speeds in m/s (v, vn) or rad/s (w).
std::string OutputUnit(const SegmentReport& s) {
  if (s.kind == ExperimentKind::kWheelStep) return "rad/s";
  return s.output == "w" ? "rad/s" : "m/s";
}

// A sample the fit set aside is drawn as a glitch only when it is off both its neighbours: a
// sample between them is part of a fast edge the model lags, not a glitch of the encoder.
bool IsolatedOutlier(const std::vector<double>& y, std::size_t k) {
  if (k == 0 || k + 1 >= y.size()) return false;
  const double lo = std::min(y[k - 1], y[k + 1]);
  const double hi = std::max(y[k - 1], y[k + 1]);
  const double slack = 0.1 * (hi - lo);
  return y[k] < lo - slack || y[k] > hi + slack;
}

Plot SegmentPlot(const SegmentReport& s, std::size_t index, bool detailed, bool legend) {
  Plot p;
  const auto& d = s.data;
  const auto& f = s.fit;
  const double t0 = s.segment.t_step;
  PlotSeries kept{{}, {}, legend ? "logged output" : "", PlotStyle::kMarkers, 2};
  PlotSeries rejected{{}, {}, legend ? "glitch (left out)" : "", PlotStyle::kMarkers, 4};
  rejected.width = 1.4;
  for (std::size_t k = 0; k < d.t.size(); ++k) {
    const bool in = f.inlier.size() == d.t.size() ? f.inlier[k] != 0 : true;
    auto& target = in || !IsolatedOutlier(d.y, k) ? kept : rejected;
    target.x.push_back(d.t[k] - t0);
    target.y.push_back(d.y[k]);
  }
  p.series.push_back(kept);
  if (!rejected.x.empty()) p.series.push_back(rejected);
  const bool fitted = std::isfinite(f.model.K) && std::isfinite(f.model.tau) && std::isfinite(f.model.L);
  if (f.y_hat.size() == d.t.size()) {
    PlotSeries model{{}, f.y_hat, legend ? "first-order fit" : "", PlotStyle::kLine, 1};
    for (double t : d.t) model.x.push_back(t - t0);
    p.series.push_back(model);
  }
  // Zoom on the transient: a little of the level before, five time constants after.
  if (fitted && !d.t.empty() && f.model.tau > 0.0) {
    const double span = f.model.L + 5.0 * f.model.tau;
    p.x_min = std::max(d.t.front() - t0, -0.3 * span);
    p.x_max = std::min(d.t.back() - t0, span);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t k = 0; k < d.t.size(); ++k) {
      const double x = d.t[k] - t0;
      if (x < p.x_min || x > p.x_max) continue;
      const bool in = f.inlier.size() == d.t.size() ? f.inlier[k] != 0 : true;
      if (in || !IsolatedOutlier(d.y, k)) lo = std::min(lo, d.y[k]), hi = std::max(hi, d.y[k]);
      if (k < f.y_hat.size()) lo = std::min(lo, f.y_hat[k]), hi = std::max(hi, f.y_hat[k]);
    }
    if (hi > lo) {
      const double m = 0.08 * (hi - lo);
      p.y_min = lo - m;
      p.y_max = hi + m;
    }
  }
  const std::string state = s.valid ? "" : detailed ? " - not used: " + s.reason : " - not used";
  p.title = detailed ? fmt::format("segment {}: {} {}, {} -> {}, step at {:.2f} s{}", index, ToString(s.kind),
                                   s.has_motion ? control::AxisName(s.motion) : "no motion", s.input, s.output, t0, state)
                     : fmt::format("{}: {} at {:.1f} s{}", index, s.output, t0, s.valid ? "" : " (not used)");
  if (detailed && fitted) {
    p.subtitle = fmt::format("K = {:.4g}, tau = {:.4g} s, L = {:.4g} s, fit {:.1f} %", f.model.K, f.model.tau,
                           f.model.L, f.fit_percent);
  }
  p.x_label = "time after the step [s]";
  p.y_label = s.output + " [" + OutputUnit(s) + "]";
  return p;
}

}  // namespace

std::vector<Plot> SegmentOverviewTiles(const IdentReport& report) {
  std::vector<Plot> tiles;
  for (std::size_t i = 0; i < report.segments.size(); ++i) tiles.push_back(SegmentPlot(report.segments[i], i, false, false));
  return tiles;
}

std::vector<std::string> PlotSegments(const IdentReport& report, const std::string& dir,
                                      const SegmentPlotOptions& options) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw std::invalid_argument("--plots: '" + dir + "' is not a folder");
  // Every file to draw, as (path, tiles, columns, size): the overview pages, then (on request)
  // one page per segment. Each is drawn on its own, so they can be drawn in parallel.
  struct Page {
    std::string path;
    std::vector<Plot> tiles;
    int columns = 1;
    PlotFileOptions size;
  };
  std::vector<Page> pages;
  // The overview, paged: a key tile and 11 segments per page (4 x 3), at a size where every
  // tile reads.
  constexpr std::size_t kColumns = 4, kPerPage = kOverviewTilesPerPage;
  Plot key;
  key.legend_only = true;
  key.title = "overview of the step segments";
  key.subtitle = "tile title: segment, output, step time; \"not used\": see the ident table";
  key.series = {{{0.0}, {0.0}, "logged output", PlotStyle::kMarkers, 2},
                {{0.0}, {0.0}, "glitch left out of the fit", PlotStyle::kMarkers, 4, 1.4},
                {{0.0}, {0.0}, "first-order fit", PlotStyle::kLine, 1}};
  const std::vector<Plot> overview = SegmentOverviewTiles(report);
  const std::size_t page_count = (overview.size() + kPerPage - 1) / kPerPage;
  for (std::size_t first = 0, page = 1; first < overview.size(); first += kPerPage, ++page) {
    std::vector<Plot> tiles = {key};
    tiles.insert(tiles.end(), overview.begin() + static_cast<std::ptrdiff_t>(first),
                 overview.begin() + static_cast<std::ptrdiff_t>(std::min(overview.size(), first + kPerPage)));
    if (page_count > 1) tiles.front().title += fmt::format(", page {} of {}", page, page_count);
    const std::string path =
        (fs::path(dir) / (page_count == 1 ? std::string("overview.png") : fmt::format("overview_{}.png", page))).string();
    pages.push_back({path, std::move(tiles), static_cast<int>(kColumns), {1800, 1100}});
  }
  if (options.segments) {
    for (std::size_t i = 0; i < report.segments.size(); ++i) {
      pages.push_back({(fs::path(dir) / fmt::format("segment_{:03d}.png", i)).string(),
                       {SegmentPlot(report.segments[i], i, true, true)}, 1, {}});
    }
  }
  std::size_t written = 0;
  common::ProcessParallelFor(
      pages.size(), options.processes,
      [&](std::size_t k) {
        const Page& p = pages[k];
        if (p.tiles.size() == 1) {
          WritePlot(p.path, p.tiles.front(), p.size);
        } else {
          WritePlotGrid(p.path, p.tiles, p.columns, p.size);
        }
      },
      [&](std::size_t) {
        ++written;
        if (options.progress) options.progress(written, pages.size());
      });
  std::vector<std::string> files;
  for (const Page& p : pages) files.push_back(p.path);
  return files;
}

}  // namespace omnitune::ident
