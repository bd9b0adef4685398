// Plot of one dead-zone trial (omnitune deadzone --plots).
#include "omnitune/ident/deadzone_plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>

#include "omnitune/ident/plot.h"

namespace omnitune::ident {

namespace {

// A horizontal dashed line over the log's time span (time from the log's first sample).
PlotSeries Level(const TimeSeries& log, double y, const std::string& label, int color) {
  PlotSeries s{{0.0, log.time().back() - log.time().front()}, {y, y}, label, PlotStyle::kLine, color};
  s.dashed = true;
  return s;
}

// The channels to draw, as (label, first channel index): channels that carry the same samples
// (the three inputs of a w staircase, the wheels of a simulated one) are one line labelled with
// every name ("V1 = V2 = V3"), not lines drawn over each other.
std::vector<std::pair<std::string, std::size_t>> DistinctChannels(const TimeSeries& log,
                                                                  const std::vector<std::string>& names) {
  std::vector<std::pair<std::string, std::size_t>> out;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::vector<double>& v = log.Channel(names[c]);
    bool merged = false;
    for (auto& [label, first] : out) {
      const std::vector<double>& w = log.Channel(names[first]);
      bool same = v.size() == w.size();
      for (std::size_t i = 0; same && i < v.size(); ++i) same = std::abs(v[i] - w[i]) <= 1e-9 * (1.0 + std::abs(w[i]));
      if (same) {
        label += " = " + names[c];
        merged = true;
        break;
      }
    }
    if (!merged) out.emplace_back(names[c], c);
  }
  return out;
}

std::vector<double> FromZero(const std::vector<double>& t) {
  std::vector<double> out(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) out[i] = t[i] - t.front();
  return out;
}

}  // namespace

std::vector<Plot> DeadzonePlots(const std::string& title, const TimeSeries& log, const std::vector<std::string>& inputs,
                                const std::vector<std::string>& outputs, const DeadzoneTrialResult& r) {
  // Colours of the channels: blue, orange, purple, black (cycled).
  constexpr int kChannelColors[] = {2, 4, 5, 0};
  auto channel_color = [&](std::size_t c) { return kChannelColors[c % 4]; };
  const std::size_t decider = static_cast<std::size_t>(
      std::find(outputs.begin(), outputs.end(), r.channel) - outputs.begin());
  const bool ok = r.ok() && decider < outputs.size();

  Plot top;
  top.title = title;
  top.subtitle = ok ? fmt::format("dead zone {:.4f} V, breakaway {:.4f} V (read from {})", r.dead_zone,
                                  r.breakaway, r.channel)
                    : fmt::format("no dead zone: {}", ToString(r.status));
  top.x_label = "time from the start of the log [s]";
  top.y_label = "input [V]";
  const std::vector<double> t = FromZero(log.time());
  for (const auto& [label, c] : DistinctChannels(log, inputs)) {
    top.series.push_back({t, log.Channel(inputs[c]), label, PlotStyle::kLine, channel_color(c)});
  }
  if (ok) {
    // The deciding wheel's input sign, for vn-like trials where it is opposite to the first.
    double s = r.direction;
    for (const auto& h : r.holds) {
      if (!h.zero && h.direction == r.direction && h.level[decider] != 0.0) {
        s = h.level[decider] > 0 ? 1.0 : -1.0;
        break;
      }
    }
    // Both signs: the staircases of the other wheels (and of negative steps) cross the same band.
    top.series.push_back(Level(log, s * r.dead_zone, "+/- dead zone", 3));
    top.series.push_back(Level(log, -s * r.dead_zone, "", 3));
    top.series.push_back(Level(log, s * r.breakaway, "+/- breakaway", 1));
    top.series.push_back(Level(log, -s * r.breakaway, "", 1));
  }

  Plot bottom;
  bottom.x_label = "time from the start of the log [s]";
  bottom.y_label = "wheel speed [rad/s]";
  const std::size_t shown = decider < outputs.size() ? decider : 0;
  bottom.title = "wheel speeds; dots: median of each hold's settled part (" + outputs[shown] + ")";
  for (const auto& [label, c] : DistinctChannels(log, outputs)) {
    bottom.series.push_back({t, log.Channel(outputs[c]), label, PlotStyle::kLine, channel_color(c)});
  }
  if (shown < r.noise.size()) {
    const auto& n = r.noise[shown];
    bottom.series.push_back(Level(log, n.offset + n.band, "at-rest band of " + n.output, 6));
    bottom.series.push_back(Level(log, n.offset - n.band, "", 6));
  }
  PlotSeries rest{{}, {}, "hold at rest", PlotStyle::kMarkers, 3, 1.5};
  PlotSeries moving{{}, {}, "hold moving", PlotStyle::kMarkers, 1, 1.5};
  PlotSeries unused{{}, {}, "hold not used (not from rest)", PlotStyle::kMarkers, 6, 1.5};
  const double t0 = log.time().front();
  const std::vector<double>& y = log.Channel(outputs[shown]);
  const double offset = shown < r.noise.size() ? r.noise[shown].offset : 0.0;
  for (const auto& h : r.holds) {
    if (h.zero || shown >= h.response.size()) continue;
    auto& target = !h.used ? unused : h.moved ? moving : rest;
    // The response is the size of the settled output's median; its sign is that of the samples
    // in the hold's second half, so that each dot sits on its trace (a wheel turning backwards
    // in a vn trial is below zero, not mirrored above it).
    double sum = 0.0;
    const double mid = 0.5 * (h.t_start + h.t_end);
    for (std::size_t i = 0; i < y.size(); ++i) {
      const double ti = log.time()[i];
      if (ti >= mid && ti <= h.t_end) sum += y[i] - offset;
    }
    target.x.push_back(mid - t0);
    target.y.push_back(offset + (sum < 0.0 ? -h.response[shown] : h.response[shown]));
  }
  for (auto* s : {&rest, &moving, &unused}) {
    if (!s->x.empty()) bottom.series.push_back(*s);
  }
  // One legend width for both panels, so that their time axes line up.
  std::size_t chars = 0;
  for (const Plot* p : {&top, &bottom}) {
    for (const auto& ser : p->series) chars = std::max(chars, ser.label.size());
  }
  top.legend_chars = bottom.legend_chars = chars;
  return {top, bottom};
}

void WriteDeadzonePlot(const std::string& path, const std::string& title, const TimeSeries& log,
                       const std::vector<std::string>& inputs, const std::vector<std::string>& outputs,
                       const DeadzoneTrialResult& r) {
  PlotFileOptions size;
  size.width = 1200;
  size.height = 1000;
  WritePlotGrid(path, DeadzonePlots(title, log, inputs, outputs, r), 1, size);
}

}  // namespace omnitune::ident
