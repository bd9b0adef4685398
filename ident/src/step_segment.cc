#include "omnitune/ident/step_segment.h"
#include "omnitune/common/statistics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;

namespace {

[[noreturn]] void BadSegmentOption(const std::string& field, double value, const std::string& constraint) {
  throw std::invalid_argument("SegmentOptions." + field + " = " + std::to_string(value) +
                              ": expected " + constraint);
}

double MedianOf(const std::vector<double>& u, std::size_t b, std::size_t e) {
  return Median(std::vector<double>(u.begin() + static_cast<std::ptrdiff_t>(b),
                                    u.begin() + static_cast<std::ptrdiff_t>(e)));
}

// Running median of width 2 h + 1 (windows shrink at the ends).
std::vector<double> RunningMedian(const std::vector<double>& u, std::size_t h) {
  if (h == 0) return u;
  std::vector<double> m(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) {
    const std::size_t b = i >= h ? i - h : 0;
    const std::size_t e = std::min(u.size(), i + h + 1);
    m[i] = MedianOf(u, b, e);
  }
  return m;
}

// Start of the shortest window holding `h` of the sorted values v[lo, lo + len).
std::size_t ShortestWindow(const std::vector<double>& v, std::size_t lo, std::size_t len,
                           std::size_t h) {
  std::size_t best = lo;
  double width = std::numeric_limits<double>::infinity();
  for (std::size_t i = lo; i + h <= lo + len; ++i) {
    const double w = v[i + h - 1] - v[i];
    if (w < width) {
      width = w;
      best = i;
    }
  }
  return best;
}

// Why samples [b, e) of t cannot be fitted as one response, or "" when they can: a time step
// longer than `factor` times the median step of the segment.
std::string GapReason(const std::vector<double>& t, std::size_t b, std::size_t e, double factor) {
  if (e - b < 3) return "";
  std::vector<double> steps(e - b - 1);
  double longest = 0.0;
  std::size_t at = b;
  for (std::size_t k = b; k + 1 < e; ++k) {
    steps[k - b] = t[k + 1] - t[k];
    if (steps[k - b] > longest) {
      longest = steps[k - b];
      at = k;
    }
  }
  const double median = Median(std::move(steps));
  if (!(median > 0.0) || longest <= factor * median) return "";
  char text[200];
  std::snprintf(text, sizeof(text), "a gap of %.4g s in the log at t = %.6g s, %.3g times the median sample period %.4g s",
                longest, t[at], longest / median, median);
  return text;
}

}  // namespace

void SegmentOptions::Validate() const {
  if (!(jump_fraction > 0.0 && jump_fraction < 1.0)) BadSegmentOption("jump_fraction", jump_fraction, "a value in (0, 1)");
  if (!(jump_min >= 0.0) || !std::isfinite(jump_min)) BadSegmentOption("jump_min", jump_min, ">= 0");
  if (ripple_samples < 0 || ripple_samples > 50) BadSegmentOption("ripple_samples", ripple_samples, "0 .. 50");
  if (!(zero_fraction >= 0.0 && zero_fraction < 1.0)) BadSegmentOption("zero_fraction", zero_fraction, "a value in [0, 1)");
  if (!(input_limit >= 0.0) || !std::isfinite(input_limit)) BadSegmentOption("input_limit", input_limit, ">= 0 (0: no limit)");
  if (min_samples < 5) BadSegmentOption("min_samples", static_cast<double>(min_samples), ">= 5");
  if (!(max_gap_factor == 0.0 || (max_gap_factor > 1.0 && std::isfinite(max_gap_factor)))) {
    BadSegmentOption("max_gap_factor", max_gap_factor, "> 1 (0: any gap)");
  }
}

double RobustLevel(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  std::size_t lo = 0;
  std::size_t len = values.size();
  // Shortest half, then the shortest half of that: the densest part of the sample.
  for (int pass = 0; pass < 2 && len >= 4; ++pass) {
    const std::size_t h = (len + 1) / 2;
    lo = ShortestWindow(values, lo, len, h);
    len = h;
  }
  const std::size_t mid = lo + len / 2;
  return len % 2 == 1 ? values[mid] : 0.5 * (values[mid - 1] + values[mid]);
}

double RobustScale(std::vector<double> values) {
  if (values.size() < 2) return 0.0;
  std::sort(values.begin(), values.end());
  const std::size_t h = (values.size() + 1) / 2;
  const std::size_t lo = ShortestWindow(values, 0, values.size(), h);
  return 0.5 * (values[lo + h - 1] - values[lo]) / 0.6745;
}

SegmentationResult FindSteps(const std::vector<double>& t, const std::vector<double>& u,
                             const SegmentOptions& options) {
  options.Validate();
  if (t.size() != u.size()) {
    throw std::invalid_argument("FindSteps: time and input lengths differ (" + std::to_string(t.size()) +
                                " vs " + std::to_string(u.size()) + ")");
  }
  SegmentationResult result;
  const std::size_t n = u.size();
  if (n < 2) return result;
  const auto [mn, mx] = std::minmax_element(u.begin(), u.end());
  const double range = *mx - *mn;
  result.threshold = std::max(options.jump_min, options.jump_fraction * range);
  if (!(range > 0.0) || !(result.threshold > 0.0)) return result;
  const double thr = result.threshold;
  const auto h = static_cast<std::size_t>(options.ripple_samples);
  const std::vector<double> m = RunningMedian(u, h);

  struct Level {
    std::size_t start;   // first sample (the jump)
    std::size_t settle;  // first sample after the transition
  };
  std::vector<Level> levels{{0, 0}};
  double sum = m[0];
  double count = 1.0;
  double level = m[0];
  for (std::size_t i = 1; i < n; ++i) {
    if (std::abs(m[i] - level) <= thr) {
      sum += m[i];
      count += 1.0;
      level = sum / count;
      continue;
    }
    // The jump: the first raw sample (within the filter's reach) that left the old level.
    std::size_t start = i;
    const std::size_t floor_index = std::max(levels.back().start + 1, i >= h ? i - h : 0);
    for (std::size_t k = floor_index; k <= i; ++k) {
      if (std::abs(u[k] - level) > thr) {
        start = k;
        break;
      }
    }
    // The transition of an imperfect step lasts while the filtered input keeps moving.
    std::size_t j = i;
    while (j + 1 < n && std::abs(m[j + 1] - m[j]) > 0.5 * thr) ++j;
    levels.push_back({start, j});
    sum = m[j];
    count = 1.0;
    level = m[j];
    i = j;
  }
  result.levels = levels.size() > 1 ? levels.size() : 0;

  double max_abs = 0.0;
  for (double v : u) max_abs = std::max(max_abs, std::abs(v));
  const double zero_tol = options.zero_fraction * max_abs;
  for (std::size_t l = 1; l < levels.size(); ++l) {
    StepSegment s;
    s.begin = levels[l].start;
    s.end = l + 1 < levels.size() ? levels[l + 1].start : n;
    s.level_begin = levels[l - 1].start;
    s.t_step = t[s.begin];
    s.t_end = s.end < n ? t[s.end] : t[n - 1];
    const std::size_t settle_before = std::min(levels[l - 1].settle, s.begin - 1);
    s.u_before = MedianOf(u, settle_before, s.begin);
    s.u_after = MedianOf(u, std::min(levels[l].settle, s.end - 1), s.end);
    double peak = 0.0;
    for (std::size_t k = s.begin; k < s.end; ++k) peak = std::max(peak, std::abs(u[k]));
    const std::size_t samples = s.end - s.begin;
    if (std::abs(s.u_before) <= zero_tol) {
      s.reason = "step from zero";
    } else if (std::abs(s.u_after) <= zero_tol) {
      s.reason = "step to zero";
    } else if (options.input_limit > 0.0 && peak >= options.input_limit) {
      s.reason = "input saturated (|u| reaches the limit " + std::to_string(options.input_limit) + ")";
    } else if (samples < options.min_samples) {
      s.reason = "too short: " + std::to_string(samples) + " samples (fewer than " +
                 std::to_string(options.min_samples) + ")";
    } else if (options.max_gap_factor > 0.0) {
      s.reason = GapReason(t, s.begin, s.end, options.max_gap_factor);
    }
    s.valid = s.reason.empty();
    result.segments.push_back(s);
  }
  return result;
}

}  // namespace omnitune::ident

namespace omnitune::ident {

ClusterEstimate ClusterLevel(std::vector<double> values, double relative_width) {
  ClusterEstimate c;
  if (values.empty()) {
    c.level = std::numeric_limits<double>::quiet_NaN();
    return c;
  }
  std::sort(values.begin(), values.end());
  double max_abs = 0.0;
  for (double v : values) max_abs = std::max(max_abs, std::abs(v));
  const double floor_width = 0.01 * max_abs + 1e-12;
  const auto width = [&](double v) { return relative_width * std::abs(v) + floor_width; };
  const auto count = [&](double centre, double w) {
    return static_cast<std::size_t>(std::upper_bound(values.begin(), values.end(), centre + w) -
                                    std::lower_bound(values.begin(), values.end(), centre - w));
  };
  std::vector<std::size_t> density(values.size());
  std::size_t best = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    density[i] = count(values[i], width(values[i]));
    best = std::max(best, density[i]);
  }
  double centre = values[0];
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (10 * density[i] < 6 * best) continue;
    if (std::abs(values[i]) < nearest) {
      nearest = std::abs(values[i]);
      centre = values[i];
    }
  }
  // Refine: the median of the members, twice.
  std::vector<double> members;
  for (int pass = 0; pass < 2; ++pass) {
    const double w = width(centre);
    members.assign(std::lower_bound(values.begin(), values.end(), centre - w),
                   std::upper_bound(values.begin(), values.end(), centre + w));
    if (members.empty()) break;
    centre = members[members.size() / 2];
    if (members.size() % 2 == 0) centre = 0.5 * (members[members.size() / 2 - 1] + centre);
  }
  c.level = centre;
  c.members = members.size();
  std::vector<double> dev;
  for (double v : members) dev.push_back(v - centre);
  c.sigma = RobustScale(dev);
  return c;
}

}  // namespace omnitune::ident
