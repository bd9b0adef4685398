#include "omnitune/ident/deadzone.h"
#include "omnitune/common/statistics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;

namespace {

// Robust standard deviation of a normal sample from its median absolute deviation.
constexpr double kMadToSigma = 1.4826;
// Values closer than this fraction of the channel's range are the same value (float fuzz when
// an encoder count is scaled to rad/s), and a response equal to the band within it is not
// above it.
constexpr double kRelativeFuzz = 1e-9;

// The staircase analysis treats an empty set as zero speed.
double Median(std::vector<double> v) { return v.empty() ? 0.0 : common::Median(std::move(v)); }

void Require(bool ok, const std::string& field, double value, const std::string& constraint) {
  if (!ok)
    throw std::invalid_argument(fmt::format("{} = {}: expected {}", field, value, constraint));
}

// Smallest step between the distinct values of a channel (0 for fewer than two values).
double Quantum(std::vector<double> y) {
  std::sort(y.begin(), y.end());
  const double range = y.empty() ? 0.0 : y.back() - y.front();
  const double fuzz = kRelativeFuzz * std::max(range, std::abs(y.empty() ? 0.0 : y.back()));
  double q = std::numeric_limits<double>::infinity();
  for (std::size_t k = 1; k < y.size(); ++k) {
    const double d = y[k] - y[k - 1];
    if (d > fuzz) q = std::min(q, d);
  }
  return std::isfinite(q) ? q : 0.0;
}

// A run of samples [begin, end) with a constant input vector.
struct Span {
  std::size_t begin = 0;
  std::size_t end = 0;
};

class Analyser {
 public:
  Analyser(const TimeSeries& log, const std::vector<std::string>& inputs,
           const std::vector<std::string>& outputs, const DeadzoneOptions& options)
      : log_(log), inputs_(inputs), outputs_(outputs), opt_(options), t_(log.time()) {
    for (const auto& name : inputs) u_.push_back(&log.Channel(name));
    for (const auto& name : outputs) y_.push_back(&log.Channel(name));
    period_ = log.MedianPeriod();
    for (const auto* u : u_) {
      double m = 0.0;
      for (double v : *u) m = std::max(m, std::abs(v));
      u_max_.push_back(m);
    }
  }

  DeadzoneTrialResult Analyse() {
    DeadzoneTrialResult r;
    const std::vector<Span> runs = FindHolds();
    for (const auto& run : runs) r.holds.push_back(MakeHold(run));
    holds_ = runs;
    const bool any_level =
        std::any_of(r.holds.begin(), r.holds.end(), [](const DeadzoneHold& h) { return !h.zero; });
    if (!any_level) {
      r.status = DeadzoneStatus::kNoStaircase;
      r.message =
          fmt::format("{}: no staircase: the inputs [{}] never hold a non-zero level for {} s",
                      log_.source(), fmt::join(inputs_, ", "), opt_.min_hold);
      return r;
    }
    const bool any_zero =
        std::any_of(r.holds.begin(), r.holds.end(), [](const DeadzoneHold& h) { return h.zero; });
    if (!any_zero) {
      r.status = DeadzoneStatus::kNoRestReference;
      r.message =
          fmt::format("{}: no zero-input hold of at least {} s to measure the at-rest noise on",
                      log_.source(), opt_.min_hold);
      return r;
    }
    MeasureNoise(r);
    Classify(r);
    for (int sign : {1, -1}) {
      const bool present =
          std::any_of(r.holds.begin(), r.holds.end(),
                      [sign](const DeadzoneHold& h) { return !h.zero && h.direction == sign; });
      if (present) r.directions.push_back(AnalyseDirection(r, sign));
    }
    Summarise(r);
    return r;
  }

 private:
  bool SameLevel(std::size_t a, std::size_t ref) const {
    for (std::size_t c = 0; c < u_.size(); ++c) {
      const double va = (*u_[c])[a];
      const double vr = (*u_[c])[ref];
      const double tol = opt_.level_tolerance * std::max(std::abs(vr), 0.05 * u_max_[c]);
      if (std::abs(va - vr) > tol) return false;
    }
    return true;
  }

  double Duration(const Span& run) const { return t_[run.end - 1] - t_[run.begin] + period_; }

  std::vector<Span> FindHolds() const {
    std::vector<Span> runs;
    const std::size_t n = t_.size();
    std::size_t start = 0;
    for (std::size_t k = 1; k <= n; ++k) {
      if (k == n || !SameLevel(k, start)) {
        runs.push_back({start, k});
        start = k;
      }
    }
    // Drop transitions, then join the pieces of a hold that a short glitch split.
    std::vector<Span> holds;
    for (const auto& run : runs) {
      if (Duration(run) + 1e-9 < opt_.min_hold) continue;
      if (!holds.empty() && SameLevel(run.begin, holds.back().begin) &&
          t_[run.begin] - t_[holds.back().end - 1] < opt_.min_hold) {
        holds.back().end = run.end;
      } else {
        holds.push_back(run);
      }
    }
    return holds;
  }

  // First sample of the settled part of a hold.
  std::size_t SettledBegin(const Span& run) const {
    const double skip = std::min(opt_.settle_time, 0.5 * Duration(run));
    std::size_t k = run.begin;
    while (k + 1 < run.end && t_[k] < t_[run.begin] + skip - 1e-9) ++k;
    return k;
  }

  DeadzoneHold MakeHold(const Span& run) const {
    DeadzoneHold h;
    h.t_start = t_[run.begin];
    h.t_end = t_[run.end - 1];
    h.zero = true;
    for (std::size_t c = 0; c < u_.size(); ++c) {
      const double level =
          Median(std::vector<double>(u_[c]->begin() + static_cast<std::ptrdiff_t>(run.begin),
                                     u_[c]->begin() + static_cast<std::ptrdiff_t>(run.end)));
      h.level.push_back(level);
      if (Driven(level, c)) {
        if (h.zero) h.direction = level > 0 ? 1 : -1;
        h.zero = false;
        h.drive = std::max(h.drive, std::abs(level));
      }
    }
    return h;
  }

  bool Driven(double level, std::size_t c) const {
    return std::abs(level) > opt_.level_tolerance * 0.05 * u_max_[c] && u_max_[c] > 0.0;
  }

  void MeasureNoise(DeadzoneTrialResult& r) {
    for (std::size_t c = 0; c < y_.size(); ++c) {
      std::vector<double> rest;
      for (std::size_t i = 0; i < holds_.size(); ++i) {
        if (!r.holds[i].zero) continue;
        for (std::size_t k = SettledBegin(holds_[i]); k < holds_[i].end; ++k)
          rest.push_back((*y_[c])[k]);
      }
      DeadzoneNoise noise;
      noise.input = inputs_[c];
      noise.output = outputs_[c];
      noise.samples = rest.size();
      noise.offset = Median(rest);
      std::vector<double> dev;
      dev.reserve(rest.size());
      for (double v : rest) dev.push_back(std::abs(v - noise.offset));
      noise.sigma = kMadToSigma * Median(dev);
      noise.quantum = Quantum(*y_[c]);
      noise.band = std::max(noise.quantum, opt_.noise_sigmas * noise.sigma);
      r.noise.push_back(noise);
    }
  }

  bool Above(double response, const DeadzoneNoise& noise) const {
    return response > noise.band * (1.0 + kRelativeFuzz);
  }

  double Response(std::size_t c, std::size_t begin, std::size_t end,
                  const DeadzoneNoise& noise) const {
    std::vector<double> v;
    v.reserve(end - begin);
    for (std::size_t k = begin; k < end; ++k) v.push_back((*y_[c])[k] - noise.offset);
    return std::abs(Median(std::move(v)));
  }

  void Classify(DeadzoneTrialResult& r) const {
    for (std::size_t i = 0; i < holds_.size(); ++i) {
      DeadzoneHold& h = r.holds[i];
      const auto& run = holds_[i];
      const std::size_t settled = SettledBegin(run);
      // The window just before the hold tells whether it started from rest.
      std::size_t pre = run.begin;
      while (pre > 0 && t_[pre - 1] >= t_[run.begin] - opt_.settle_time - 1e-9) --pre;
      h.from_rest = true;
      for (std::size_t c = 0; c < y_.size(); ++c) {
        const DeadzoneNoise& noise = r.noise[c];
        h.response.push_back(Response(c, settled, run.end, noise));
        const bool driven = Driven(h.level[c], c);
        h.moving.push_back(driven && Above(h.response.back(), noise));
        if (h.moving.back()) h.moved = true;
        if (pre < run.begin && Above(Response(c, pre, run.begin, noise), noise))
          h.from_rest = false;
      }
      h.used = !h.zero && h.from_rest;
    }
  }

  DeadzoneDirection AnalyseDirection(DeadzoneTrialResult& r, int sign) const {
    DeadzoneDirection d;
    d.sign = sign;
    const std::string dir = sign > 0 ? "positive" : "negative";
    std::vector<std::size_t> used;
    for (std::size_t i = 0; i < r.holds.size(); ++i) {
      if (r.holds[i].used && r.holds[i].direction == sign) used.push_back(i);
    }
    d.used = used.size();
    auto lowest = [&](bool moved) {
      double s = std::numeric_limits<double>::infinity();
      for (std::size_t i : used) {
        if (r.holds[i].moved == moved) s = std::min(s, r.holds[i].drive);
      }
      return s;
    };
    auto highest = [&](bool moved) {
      double s = 0.0;
      for (std::size_t i : used) {
        if (r.holds[i].moved == moved) s = std::max(s, r.holds[i].drive);
      }
      return s;
    };
    const std::size_t n_moved = static_cast<std::size_t>(
        std::count_if(used.begin(), used.end(), [&](std::size_t i) { return r.holds[i].moved; }));
    if (used.empty()) {
      d.status = DeadzoneStatus::kNeverRested;
      d.message =
          fmt::format("{}: no {} hold started with every wheel at rest", log_.source(), dir);
      return d;
    }
    if (n_moved == 0) {
      d.status = DeadzoneStatus::kNeverMoved;
      d.message = fmt::format(
          "{}: the wheels never moved in the {} direction (highest level {:.4f} V): the dead zone "
          "is above the staircase",
          log_.source(), dir, highest(false));
      return d;
    }
    if (n_moved == used.size()) {
      d.status = DeadzoneStatus::kNeverRested;
      d.message = fmt::format(
          "{}: the wheels moved at every {} level (lowest {:.4f} V): the dead zone is below the "
          "staircase",
          log_.source(), dir, lowest(true));
      return d;
    }
    // Candidate thresholds lie between consecutive distinct drives; keep those with a rest hold
    // below and a moving hold above, and take the one with the fewest disagreeing holds.
    std::vector<double> drives;
    for (std::size_t i : used) drives.push_back(r.holds[i].drive);
    std::sort(drives.begin(), drives.end());
    bool found = false;
    double best_threshold = 0.0;
    std::size_t best_errors = 0;
    for (std::size_t k = 0; k + 1 < drives.size(); ++k) {
      if (!(drives[k + 1] > drives[k])) continue;
      const double threshold = 0.5 * (drives[k] + drives[k + 1]);
      bool rest_below = false;
      bool moving_above = false;
      std::size_t errors = 0;
      for (std::size_t i : used) {
        const auto& h = r.holds[i];
        const bool below = h.drive < threshold;
        if (below && !h.moved) rest_below = true;
        if (!below && h.moved) moving_above = true;
        if (below == h.moved) ++errors;
      }
      if (!rest_below || !moving_above) continue;
      if (!found || errors < best_errors) {
        found = true;
        best_threshold = threshold;
        best_errors = errors;
      }
    }
    if (!found) {
      d.status = DeadzoneStatus::kNoThreshold;
      d.message = fmt::format(
          "{}: in the {} direction every at-rest level ({:.4f} V and up) lies above every moving "
          "one: no dead zone fits",
          log_.source(), dir, lowest(false));
      return d;
    }
    d.errors = best_errors;
    bool have_dz = false;
    bool have_ba = false;
    for (std::size_t i : used) {
      auto& h = r.holds[i];
      const bool below = h.drive < best_threshold;
      h.disagrees = below == h.moved;
      if (below && !h.moved && (!have_dz || h.drive > r.holds[d.dead_zone_hold].drive)) {
        d.dead_zone_hold = i;
        have_dz = true;
      }
      if (!below && h.moved && (!have_ba || h.drive < r.holds[d.breakaway_hold].drive)) {
        d.breakaway_hold = i;
        have_ba = true;
      }
    }
    // The deciding wheel: of those moving at the breakaway hold, the largest |V|, then the first.
    const DeadzoneHold& ba = r.holds[d.breakaway_hold];
    bool have_channel = false;
    for (std::size_t c = 0; c < ba.level.size(); ++c) {
      if (!ba.moving[c]) continue;
      const double tol = opt_.level_tolerance * std::abs(ba.level[c]);
      if (!have_channel || std::abs(ba.level[c]) > std::abs(ba.level[d.channel]) + tol) {
        d.channel = c;
        have_channel = true;
      }
    }
    const DeadzoneHold& dz = r.holds[d.dead_zone_hold];
    d.dead_zone = Driven(dz.level[d.channel], d.channel) ? std::abs(dz.level[d.channel]) : dz.drive;
    d.breakaway = std::abs(ba.level[d.channel]);
    d.status = DeadzoneStatus::kOk;
    if (d.errors > 0) {
      d.message = fmt::format(
          "{} of {} {} holds disagree with the rest/motion threshold (at rest above it or moving "
          "below it)",
          d.errors, d.used, dir);
    }
    return d;
  }

  void Summarise(DeadzoneTrialResult& r) const {
    const DeadzoneDirection* best = nullptr;
    for (const auto& d : r.directions) {
      if (d.status != DeadzoneStatus::kOk) {
        r.status = d.status;
        r.message = d.message;
        return;
      }
      if (best == nullptr || d.dead_zone < best->dead_zone) best = &d;
    }
    r.status = DeadzoneStatus::kOk;
    r.dead_zone = best->dead_zone;
    r.breakaway = best->breakaway;
    r.direction = best->sign;
    r.channel = outputs_[best->channel];
    r.input = inputs_[best->channel];
    r.errors = best->errors;
    r.message = best->message;
  }

  const TimeSeries& log_;
  const std::vector<std::string>& inputs_;
  const std::vector<std::string>& outputs_;
  const DeadzoneOptions& opt_;
  const std::vector<double>& t_;
  std::vector<const std::vector<double>*> u_;
  std::vector<const std::vector<double>*> y_;
  std::vector<double> u_max_;
  std::vector<Span> holds_;
  double period_ = 0.0;
};

}  // namespace

const char* ToString(DeadzoneStatus status) noexcept {
  switch (status) {
    case DeadzoneStatus::kOk:
      return "ok";
    case DeadzoneStatus::kNoStaircase:
      return "no_staircase";
    case DeadzoneStatus::kNoRestReference:
      return "no_rest_reference";
    case DeadzoneStatus::kNeverMoved:
      return "never_moved";
    case DeadzoneStatus::kNeverRested:
      return "never_rested";
    case DeadzoneStatus::kNoThreshold:
      return "no_threshold";
  }
  return "unknown";
}

void DeadzoneOptions::Validate() const {
  Require(std::isfinite(settle_time) && settle_time > 0.0, "settle_time", settle_time, "> 0 s");
  Require(std::isfinite(min_hold) && min_hold > 0.0, "min_hold", min_hold, "> 0 s");
  Require(std::isfinite(level_tolerance) && level_tolerance > 0.0 && level_tolerance < 0.5,
          "level_tolerance", level_tolerance, "in (0, 0.5)");
  Require(std::isfinite(noise_sigmas) && noise_sigmas > 0.0, "noise_sigmas", noise_sigmas, "> 0");
}

void CompensationOptions::Validate() const {
  Require(std::isfinite(v0_ratio) && v0_ratio > 0.0 && v0_ratio <= 1.0, "v0_ratio", v0_ratio,
          "in (0, 1]");
  Require(std::isfinite(reduction) && reduction >= 0.0 && reduction < 1.0, "reduction", reduction,
          "in [0, 1)");
}

DeadzoneTrialResult AnalyseDeadzone(const TimeSeries& log, const std::vector<std::string>& inputs,
                                    const std::vector<std::string>& outputs,
                                    const DeadzoneOptions& options) {
  options.Validate();
  if (inputs.empty() || inputs.size() != outputs.size()) {
    throw std::invalid_argument(
        fmt::format("{}: dead-zone analysis needs one output per input, got {} inputs and {} "
                    "outputs",
                    log.source(), inputs.size(), outputs.size()));
  }
  if (log.size() < 2)
    throw std::invalid_argument(log.source() + ": too few samples for a dead-zone analysis");
  Analyser analyser(log, inputs, outputs, options);
  return analyser.Analyse();
}

std::string DeadzoneGroup(bool has_motion, control::Axis motion) {
  return has_motion ? control::AxisName(motion) : kMotorsGroup;
}

std::map<std::string, SummaryStatistics> SummariseDeadzones(const std::vector<std::pair<std::string, double>>& dead_zones) {
  std::map<std::string, std::vector<double>> by_motion;
  for (const auto& [motion, v] : dead_zones) by_motion[motion].push_back(v);
  std::map<std::string, SummaryStatistics> out;
  for (auto& [motion, values] : by_motion) out[motion] = Summarise(std::move(values));
  return out;
}

CompensationResult ComputeCompensation(const std::map<std::string, SummaryStatistics>& statistics,
                                       const CompensationOptions& options) {
  options.Validate();
  CompensationResult r;
  bool any = false;
  for (const auto& [motion, s] : statistics) {
    if (s.n == 0) continue;
    if (!any || s.median < r.median) {
      r.median = s.median;
      r.from_motion = motion;
    }
    if (!any || s.min < r.min_dead_zone) {
      r.min_dead_zone = s.min;
      r.min_motion = motion;
    }
    any = true;
  }
  if (!any) {
    r.status = CompensationStatus::kNoTrials;
    r.message = "no dead-zone trial to compute V0 and Vd from";
    return r;
  }
  r.V0 = options.v0_ratio * r.median;
  r.Vd = r.V0 * (1.0 - options.reduction);
  if (r.V0 < r.min_dead_zone) {
    r.status = CompensationStatus::kOk;
  } else {
    r.status = CompensationStatus::kV0NotBelowAll;
    r.message = fmt::format(
        "V0 = {:.4f} V is not below every trial's dead zone (smallest: {:.4f} V, motion {}): the "
        "robot may not be able to stop there; lower --v0-ratio",
        r.V0, r.min_dead_zone, r.min_motion);
  }
  return r;
}

}  // namespace omnitune::ident
