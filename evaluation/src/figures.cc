#include "omnitune/evaluation/figures.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <stdexcept>

#include "omnitune/ident/plot.h"
#include "omnitune/tuning/margins.h"
#include "omnitune/trajectory/reference.h"
#include "omnitune/control/axis.h"

namespace omnitune::evaluation {

namespace {

namespace fs = std::filesystem;
using ident::Plot;
using ident::PlotSeries;
using ident::PlotStyle;

using control::kPi;

double WrappedDegrees(double rad) {
  double d = std::remainder(rad, 2.0 * kPi);
  if (d <= -kPi) d += 2.0 * kPi;
  return d * 180.0 / kPi;
}

void RequireFolder(const std::string& dir) {
  if (!fs::is_directory(dir)) throw std::invalid_argument("--plots: '" + dir + "' is not a folder");
}

// The colour of the k-th speed of a panel: blue, red, green, orange, purple.
int SpeedColor(std::size_t k) {
  constexpr int kColors[] = {2, 1, 3, 4, 5};
  return kColors[k % 5];
}

}  // namespace

RunTrace TraceOf(const ValidationResult& run) {
  RunTrace t;
  t.title = fmt::format("{} at {:.2f} m/s, M = {} (simulated)", ToString(run.run.shape), run.run.speed, run.window);
  for (const auto& s : run.trace) {
    t.t.push_back(s.t);
    t.robot.push_back(s.robot);
    t.reference.push_back(s.reference);
  }
  return t;
}

RunTrace TraceOf(const RecordedRun& run) {
  RunTrace t;
  t.title = fmt::format("{} at {:.2f} m/s, M = {} (recorded)", run.trajectory, run.speed, run.window);
  t.source = run.file;
  const double t0 = run.t.empty() ? 0.0 : run.t.front();
  for (double x : run.t) t.t.push_back(x - t0);  // time from the first active row
  t.robot = run.robot;
  t.reference = run.reference;
  return t;
}

std::vector<FigureFile> WriteRunFigures(const std::string& dir, const std::string& stem,
                                        const std::vector<RunTrace>& runs) {
  RequireFolder(dir);
  std::vector<FigureFile> files;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunTrace& r = runs[i];
    const std::size_t n = std::min({r.t.size(), r.robot.size(), r.reference.size()});
    Plot path, distance, heading;
    // No legend on the path (it would shrink it): the subtitle says which line is which.
    PlotSeries ref{{}, {}, "", PlotStyle::kLine, 0};
    ref.dashed = true;
    PlotSeries robot{{}, {}, "", PlotStyle::kLine, 2};
    PlotSeries ed{{}, {}, "", PlotStyle::kLine, 1};
    PlotSeries eth{{}, {}, "", PlotStyle::kLine, 5};
    double e_max = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      ref.x.push_back(r.reference[k].x);
      ref.y.push_back(r.reference[k].y);
      robot.x.push_back(r.robot[k].x);
      robot.y.push_back(r.robot[k].y);
      const double e = std::hypot(r.robot[k].x - r.reference[k].x, r.robot[k].y - r.reference[k].y);
      e_max = std::max(e_max, e);
      ed.x.push_back(r.t[k]);
      ed.y.push_back(1e3 * e);  // mm: short tick labels
      eth.x.push_back(r.t[k]);
      eth.y.push_back(WrappedDegrees(r.robot[k].theta - r.reference[k].theta));
    }
    path.series = {ref, robot};
    path.equal_aspect = true;
    path.title = r.title;
    path.subtitle = (r.source.empty() ? "" : r.source + "; ") + "robot: blue, reference: black dashed";
    path.x_label = "x [m]";
    path.y_label = "y [m]";
    distance.series = {ed};
    distance.title = "distance to the reference";
    distance.x_label = "t [s]";
    distance.y_label = "e_d [mm]";
    distance.y_min = 0.0;
    heading.series = {eth};
    heading.title = "heading error";
    heading.x_label = "t [s]";
    heading.y_label = "theta - theta_ref [deg]";
    const std::string file = (fs::path(dir) / fmt::format("{}_{:02d}.png", stem, i)).string();
    ident::WritePlotGrid(file, {path, distance, heading}, 3, {1800, 640});
    files.push_back({file,
                     fmt::format("Run {}: {}. Left, the path (robot solid, reference dashed); middle, the "
                                 "distance to the reference over time (largest {:.1f} mm); right, the heading "
                                 "error.",
                                 i, r.title, 1e3 * e_max),
                     {path, distance, heading}});
  }
  return files;
}

std::vector<ScoreCurve> CurvesOf(const std::vector<ValidationResult>& runs) {
  std::vector<CurveSample> samples;
  for (const auto& r : runs) {
    if (!r.completed) continue;
    samples.push_back({ToString(r.run.shape), r.run.speed, r.window, r.metrics.e_h, r.metrics.e_h_paper});
  }
  return BuildCurves(samples);
}

FigureFile WriteCurveFigure(const std::string& path, const std::vector<ScoreCurve>& curves, const std::string& what,
                            bool paper_metric) {
  std::vector<std::string> trajectories;
  for (const auto& c : curves) {
    if (std::find(trajectories.begin(), trajectories.end(), c.trajectory) == trajectories.end()) {
      trajectories.push_back(c.trajectory);
    }
  }
  const std::string metric = paper_metric ? "e_h,paper" : "e_h";
  std::vector<Plot> panels;
  std::string best;
  for (const auto& name : trajectories) {
    Plot p;
    p.title = name;
    p.x_label = "window size M [points]";
    p.y_label = metric + " [-]";
    std::size_t k = 0;
    for (const auto& c : curves) {
      if (c.trajectory != name) continue;
      PlotSeries line{{}, {}, fmt::format("{:.2f} m/s", c.speed), PlotStyle::kLine, SpeedColor(k)};
      PlotSeries mark{{}, {}, "", PlotStyle::kMarkers, SpeedColor(k), 1.2};
      const int best_m = paper_metric ? c.optimal_M_paper : c.optimal_M;
      for (const auto& pt : c.points) {
        line.x.push_back(pt.M);
        line.y.push_back(paper_metric ? pt.e_h_paper : pt.e_h);
        if (pt.M == best_m) {
          mark.x.push_back(pt.M);
          mark.y.push_back(paper_metric ? pt.e_h_paper : pt.e_h);
        }
      }
      if (c.points.size() == 1) line.style = PlotStyle::kMarkers;
      p.series.push_back(line);
      p.series.push_back(mark);
      best += fmt::format("{}{} at {:.2f} m/s: M = {}", best.empty() ? "" : "; ", name, c.speed, best_m);
      ++k;
    }
    p.y_min = 0.0;
    panels.push_back(p);
  }
  if (panels.empty()) {
    Plot p;
    p.title = "no completed run";
    p.x_label = "window size M [points]";
    p.y_label = metric + " [-]";
    panels.push_back(p);
  }
  const int columns = static_cast<int>(std::min<std::size_t>(3, panels.size()));
  const int rows = (static_cast<int>(panels.size()) + columns - 1) / columns;
  ident::WritePlotGrid(path, panels, columns, {std::max(900, 600 * columns), 520 * rows});
  return {path,
          fmt::format("{}(M) of the {}, one panel per trajectory, one curve per speed; the dot marks the "
                      "best M ({}).",
                      metric, what, best.empty() ? "none" : best),
          panels};
}

FigureFile WriteMarginFigure(const std::string& path, const ControllerConfig& config) {
  struct Loop {
    std::string name;
    DiscreteSystem system;
  };
  std::vector<Loop> loops;
  const auto& wp = config.wheel_pi;
  loops.push_back({"wheel PI", WheelPiLoop({wp.K, wp.tau, wp.L}, wp.Kc, wp.Ti, wp.period)});
  const auto& axes = control::kAxisNames;
  // A wheel-only controller (motor logs alone) has no pose loops to draw.
  for (std::size_t a = 0; a < (config.has_pose ? 3u : 0u); ++a) {
    const auto& ax = config.pose.axes[a];
    loops.push_back({std::string("pose ") + axes[a],
                     PosePdLoop({ax.K, ax.tau, ax.L}, ax.Kc, ax.Td, config.pose.period)});
  }
  const double max_ms = config.margins ? config.margins->max_ms : 2.0;
  std::vector<Plot> panels;
  std::string summary;
  for (const auto& loop : loops) {
    const LoopMargins m = ComputeMargins(loop.system);
    Plot p;
    p.x_label = "Re L(jw) [-]";
    p.y_label = "Im L(jw) [-]";
    p.equal_aspect = true;
    p.x_min = -2.5;
    p.x_max = 1.5;
    p.y_min = -2.0;
    p.y_max = 2.0;
    const std::string gm = std::isfinite(m.gain_margin)
                               ? fmt::format("GM {:.2f} ({:.1f} dB)", m.gain_margin, m.gain_margin_db)
                               : std::string("GM infinite");
    const std::string pm = std::isfinite(m.phase_margin_deg) ? fmt::format("PM {:.1f} deg", m.phase_margin_deg)
                                                             : std::string("PM infinite");
    p.title = fmt::format("{}: Ms {:.2f}, {}, {}{}", loop.name, m.peak_sensitivity, gm, pm,
                          m.stable ? "" : " - UNSTABLE");
    summary += fmt::format("{}{}: Ms {:.2f}", summary.empty() ? "" : "; ", loop.name, m.peak_sensitivity);
    // L(jw) on a log grid from far below crossover to the Nyquist frequency, mirrored for w < 0.
    PlotSeries pos{{}, {}, "L(jw), w > 0", PlotStyle::kLine, 2};
    PlotSeries neg{{}, {}, "L(jw), w < 0", PlotStyle::kLine, 2};
    neg.dashed = true;
    neg.width = 0.6;
    const double h = loop.system.period;
    const double w_hi = kPi / h, w_lo = w_hi * 1e-4;
    constexpr int kPoints = 1500;
    for (int k = 0; k <= kPoints; ++k) {
      const double w = w_lo * std::pow(w_hi / w_lo, static_cast<double>(k) / kPoints);
      const std::complex<double> l = FrequencyResponse(loop.system, w);
      // Points far outside the window are clipped by the plot; keep them bounded and finite.
      const double re = std::clamp(l.real(), -1e3, 1e3), im = std::clamp(l.imag(), -1e3, 1e3);
      pos.x.push_back(re);
      pos.y.push_back(im);
      neg.x.push_back(re);
      neg.y.push_back(-im);
    }
    PlotSeries unit{{}, {}, "|L| = 1", PlotStyle::kLine, 6};
    unit.dashed = true;
    unit.width = 0.6;
    PlotSeries bound{{}, {}, fmt::format("Ms = {:g} bound", max_ms), PlotStyle::kLine, 1};
    bound.dashed = true;
    for (int k = 0; k <= 200; ++k) {
      const double a = 2.0 * kPi * k / 200.0;
      unit.x.push_back(std::cos(a));
      unit.y.push_back(std::sin(a));
      bound.x.push_back(-1.0 + std::cos(a) / max_ms);
      bound.y.push_back(std::sin(a) / max_ms);
    }
    PlotSeries critical{{-1.0}, {0.0}, "-1", PlotStyle::kMarkers, 1, 1.6};
    p.series = {unit, bound, neg, pos, critical};
    panels.push_back(p);
  }
  ident::WritePlotGrid(path, panels, 2, {1500, 1200});
  return {path, fmt::format("Nyquist plots of the four loops (wheel PI at {:g} s, pose PD at {:g} s, discrete with "
                            "ZOH and the models' dead time). A loop meets the Ms bound of {:g} when its curve stays "
                            "outside the red dashed circle around -1 ({}).",
                            wp.period, config.pose.period, max_ms, summary),
          panels};
}

}  // namespace omnitune::evaluation
