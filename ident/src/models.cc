#include "omnitune/ident/models.h"
#include "omnitune/common/parallel.h"
#include "omnitune/common/statistics.h"

#include <Eigen/Dense>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <exception>
#include <cmath>
#include <stdexcept>

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;

namespace {

// A hold longer than this is fitted on its first kFitHorizon seconds: the transient and a long
// settled stretch, which fixes K as well as the rest would, at a cost that no longer grows with
// the hold (a 1 kHz log of four 30-minute holds fits in a few milliseconds per step instead of
// seconds). Far beyond any first-order wheel or body transient (tau well under 1 s).
constexpr double kFitHorizon = 20.0;  // [s]

StepSegment FitPart(const std::vector<double>& t, const StepSegment& s) {
  StepSegment part = s;
  if (s.end > s.begin && t[s.end - 1] - t[s.begin] > kFitHorizon) {
    const auto first = t.begin() + static_cast<std::ptrdiff_t>(s.begin);
    const auto last = t.begin() + static_cast<std::ptrdiff_t>(s.end);
    part.end = static_cast<std::size_t>(std::upper_bound(first, last, t[s.begin] + kFitHorizon) - t.begin());
  }
  return part;
}

const char* KindKey(ExperimentKind kind) { return kind == ExperimentKind::kWheelStep ? "wheel" : "body"; }

double Percentile95Abs(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  std::vector<double> a(v.size());
  std::transform(v.begin(), v.end(), a.begin(), [](double x) { return std::abs(x); });
  const auto k = static_cast<std::size_t>(0.95 * static_cast<double>(a.size() - 1));
  std::nth_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(k), a.end());
  return a[k];
}

ParameterStatistics Stats(const std::vector<const SegmentReport*>& segs) {
  std::vector<double> K, tau, L;
  for (const auto* s : segs) {
    K.push_back(s->fit.model.K);
    tau.push_back(s->fit.model.tau);
    L.push_back(s->fit.model.L);
  }
  return {Summarise(K), Summarise(tau), Summarise(L)};
}

using common::kZ95;

// Mean of the per-motion means (the paper's Table 1 rule) over the motions present; the pooled
// mean when no segment has a motion.
FirstOrderModel PaperRule(const std::map<std::string, ParameterStatistics>& t) {
  FirstOrderModel m{0.0, 0.0, 0.0};
  double count = 0.0;
  for (const char* motion : control::kAxisNames) {
    auto mt = t.find(motion);
    if (mt == t.end()) continue;
    m.K += mt->second.K.mean;
    m.tau += mt->second.tau.mean;
    m.L += mt->second.L.mean;
    count += 1.0;
  }
  if (count == 0.0) {
    const auto& a = t.at("all");
    return {a.K.mean, a.tau.mean, a.L.mean};
  }
  return {m.K / count, m.tau / count, m.L / count};
}

// The region of one parameter: values and the 95 % half-widths of their fits.
ParameterRegion Region(const std::vector<double>& v, const std::vector<double>& half95, double z, double floor) {
  ParameterRegion r;
  const SummaryStatistics st = Summarise(v);
  double se2 = 0.0;
  double cnt = 0.0;
  for (double h : half95) {
    if (!std::isfinite(h)) continue;
    se2 += (h / kZ95) * (h / kZ95);
    cnt += 1.0;
  }
  se2 = cnt > 0.0 ? se2 / cnt : 0.0;
  const double n = static_cast<double>(std::max<std::size_t>(st.n, 1));
  r.mean = st.mean;
  r.u = std::sqrt((st.std * st.std + se2) / n);
  r.lo = std::max(r.mean - z * r.u, floor);
  r.hi = std::max(r.mean + z * r.u, r.lo);
  return r;
}

UncertaintyGroup Group(const std::string& kind, const std::string& motion, const std::string& motor,
                       const std::vector<const SegmentReport*>& segs, double z) {
  UncertaintyGroup g;
  g.kind = kind;
  g.motion = motion;
  g.motor = motor;
  g.n = segs.size();
  std::vector<double> K, tau, L, hK, htau, hL;
  for (const auto* s : segs) {
    const auto& f = s->fit;
    K.push_back(f.model.K);
    tau.push_back(f.model.tau);
    L.push_back(f.model.L);
    hK.push_back(0.5 * (f.K_ci95[1] - f.K_ci95[0]));
    htau.push_back(0.5 * (f.tau_ci95[1] - f.tau_ci95[0]));
    // The L interval is clipped at 0 below: its upper half is the symmetric one.
    hL.push_back(f.L_ci95[1] - f.model.L);
  }
  // Covariance of the mean: (sample covariance + mean fit covariance) / n.
  const double n = static_cast<double>(segs.size());
  const std::array<double, 3> mean = {Summarise(K).mean, Summarise(tau).mean, Summarise(L).mean};
  g.covariance.fill(0.0);
  double fits = 0.0;
  for (const auto* s : segs) {
    const std::array<double, 3> x = {s->fit.model.K, s->fit.model.tau, s->fit.model.L};
    bool ok = true;
    for (double c : s->fit.covariance) ok = ok && std::isfinite(c);
    for (std::size_t i = 0; i < 3; ++i) {
      for (std::size_t j = 0; j < 3; ++j) {
        if (n > 1.0) g.covariance[3 * i + j] += (x[i] - mean[i]) * (x[j] - mean[j]) / (n - 1.0);
        if (ok) g.covariance[3 * i + j] += s->fit.covariance[3 * i + j];
      }
    }
    fits += ok ? 1.0 : 0.0;
  }
  // The fits' part is a mean over the fits that have one; then both parts over n.
  if (fits > 0.0) {
    double sample[9] = {};
    for (const auto* s : segs) {
      const std::array<double, 3> x = {s->fit.model.K, s->fit.model.tau, s->fit.model.L};
      for (std::size_t i = 0; i < 3; ++i) {
        for (std::size_t j = 0; j < 3; ++j) {
          if (n > 1.0) sample[3 * i + j] += (x[i] - mean[i]) * (x[j] - mean[j]) / (n - 1.0);
        }
      }
    }
    for (std::size_t k = 0; k < 9; ++k) g.covariance[k] = sample[k] + (g.covariance[k] - sample[k]) / fits;
  }
  for (double& c : g.covariance) c /= n;
  g.K = Region(K, hK, z, 1e-9 * std::abs(Summarise(K).mean));
  g.tau = Region(tau, htau, z, 1e-9 * Summarise(tau).mean);
  g.L = Region(L, hL, z, 0.0);
  return g;
}

// The dead time is the loop's latency (sampling, speed averaging, the drive's update), one
// value for every motor and motion of a kind: a group's L is replaced by the pooled one, and
// K and tau are conditioned on it (Gaussian conditioning on the group's own covariance, so a
// fit whose tau traded against L moves with it), then the pooled L's uncertainty is carried.
void ShareDeadTime(UncertaintyGroup& g, const UncertaintyGroup& pooled, double z) {
  auto& S = g.covariance;
  const double sLL = S[8];
  const double vp = pooled.covariance[8];
  const double Lp = pooled.L.mean;
  const double b0 = sLL > 0.0 ? S[2] / sLL : 0.0;
  const double b1 = sLL > 0.0 ? S[5] / sLL : 0.0;
  const double dL = Lp - g.L.mean;
  double c00 = S[0] - b0 * S[2];
  double c01 = S[1] - b0 * S[5];
  double c11 = S[4] - b1 * S[5];
  c00 = std::max(c00, 0.0);
  c11 = std::max(c11, 0.0);
  g.K.mean += b0 * dL;
  g.tau.mean += b1 * dL;
  g.L.mean = Lp;
  S = {c00 + b0 * b0 * vp, c01 + b0 * b1 * vp, b0 * vp,
       c01 + b0 * b1 * vp, c11 + b1 * b1 * vp, b1 * vp,
       b0 * vp, b1 * vp, vp};
  const auto set = [z](ParameterRegion& r, double var, double floor) {
    r.u = std::sqrt(std::max(var, 0.0));
    r.lo = std::max(r.mean - z * r.u, floor);
    r.hi = std::max(r.mean + z * r.u, r.lo);
  };
  set(g.K, S[0], 1e-9 * std::abs(g.K.mean));
  set(g.tau, S[4], 1e-9 * g.tau.mean);
  set(g.L, S[8], 0.0);
}

FirstOrderModel Pick(const ParameterStatistics& s, bool median) {
  if (median) return {s.K.median, s.tau.median, s.L.median};
  return {s.K.mean, s.tau.mean, s.L.mean};
}

nlohmann::json Json(const SummaryStatistics& s) {
  return {{"n", s.n}, {"mean", s.mean}, {"std", s.std}, {"median", s.median}, {"min", s.min}, {"max", s.max}};
}

nlohmann::json Json(const FirstOrderModel& m) { return {{"K", m.K}, {"tau", m.tau}, {"L", m.L}}; }

// A finite number, or null.
nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json PerWheel(const std::vector<double>& v) {
  if (!v.empty() && std::all_of(v.begin(), v.end(), [&](double x) { return x == v.front(); })) return v.front();
  return v;
}

}  // namespace

const char* ToString(ModelRule rule) noexcept {
  switch (rule) {
    case ModelRule::kPaper: return "paper";
    case ModelRule::kMean: return "mean";
    case ModelRule::kMedian: return "median";
  }
  return "?";
}

std::optional<ModelRule> ParseModelRule(const std::string& text) noexcept {
  if (text == "paper") return ModelRule::kPaper;
  if (text == "mean") return ModelRule::kMean;
  if (text == "median") return ModelRule::kMedian;
  return std::nullopt;
}

void IdentOptions::Validate() const {
  segment.Validate();
  fit.Validate();
  if (threads < 0) throw std::invalid_argument("IdentOptions.threads = " + std::to_string(threads) + ": expected >= 0");
  if (!(region_sigmas > 0.0) || !std::isfinite(region_sigmas)) {
    throw std::invalid_argument("IdentOptions.region_sigmas = " + std::to_string(region_sigmas) + ": expected > 0");
  }
}

std::size_t IdentReport::valid_count() const {
  return static_cast<std::size_t>(
      std::count_if(segments.begin(), segments.end(), [](const SegmentReport& s) { return s.valid; }));
}

namespace {

// Fits every segment long enough to fit, spread over `options.threads` threads (0: every core);
// each fit writes its own report, so the result does not depend on the thread count.
void FitSegments(std::vector<SegmentReport>& segments, const IdentOptions& options) {
  // L = 0 within the same model and solver as the fit with L free (the dead time bounded to a
  // microsecond), so that the two differ only in the dead time.
  StepFitOptions zero_l = options.fit;
  zero_l.dead_time_max = 1e-6;
  common::ParallelFor(segments.size(), options.threads, [&](std::size_t i) {
    SegmentReport& r = segments[i];
    if (r.segment.end - r.segment.begin < 5) return;
    r.fit = FitStep(r.data, options.fit);
    // The same segment without a dead time, for the model choice (DeadTimeChoice).
    if (options.fit.fit_dead_time && r.fit.valid) {
      const StepFitResult z = FitStep(r.data, zero_l);
      const std::size_t n = r.data.y.size();
      if (z.y_hat.size() != n || r.fit.y_hat.size() != n) return;
      // Residuals in units of the holds' noise floor, each scored ln(1 + z^2): z^2 (the Gaussian
      // -2 log-likelihood) for residuals of the noise's size, growing slowly for encoder spikes,
      // which would otherwise decide the comparison.
      const double scale = std::max({r.fit.hold_sigma, 0.1 * r.fit.noise_sigma,
                                     1e-9 * std::abs(r.fit.model.K * (r.data.u_after - r.data.u_before))});
      if (!(scale > 0.0) || !std::isfinite(scale)) return;
      double free = 0.0, zero = 0.0;
      std::size_t both = 0;
      for (std::size_t k = 0; k < n; ++k) {
        if (!std::isfinite(r.data.y[k])) continue;
        const double e1 = (r.data.y[k] - r.fit.y_hat[k]) / scale, e0 = (r.data.y[k] - z.y_hat[k]) / scale;
        free += std::log1p(e1 * e1);
        zero += std::log1p(e0 * e0);
        ++both;
      }
      r.score_free_l = free;
      r.score_zero_l = zero;
      r.compared = both;
    }
  });
  for (SegmentReport& r : segments) {
    if (!r.segment.valid) {
      r.reason = r.segment.reason;
    } else if (!r.fit.valid) {
      r.reason = r.fit.reason.empty() ? std::string("not fitted") : r.fit.reason;
    }
    r.valid = r.reason.empty();
  }
}

}  // namespace

namespace {

// The kinematic residual of every wheel-step segment of an over-actuated robot (see
// SegmentReport::kinematic_residual): the wheel speeds' robust levels over the second half of
// the segment's new level, against the body motion that explains them best.
void KinematicResiduals(const Dataset& dataset, const std::vector<TimeSeries>& logs, std::vector<SegmentReport>& segments) {
  if (!dataset.robot || dataset.robot->kinematics == control::kMotorsOnly || dataset.robot->size() <= 3) return;
  const control::OmniKinematics kin(dataset.robot->KinematicsParams());
  const auto& J = kin.jacobian();
  const Eigen::MatrixXd projector =
      Eigen::MatrixXd::Identity(J.rows(), J.rows()) - J * (J.transpose() * J).inverse() * J.transpose();
  for (SegmentReport& r : segments) {
    const ExperimentSpec& x = dataset.experiments[r.experiment];
    if (r.kind != ExperimentKind::kWheelStep || !x.has_motion || x.output.size() != dataset.robot->size()) continue;
    const TimeSeries& log = logs[r.experiment];
    const std::size_t from = r.segment.begin + (r.segment.end - r.segment.begin) / 2, to = r.segment.end;
    if (to <= from + 2) continue;
    Eigen::VectorXd w(static_cast<Eigen::Index>(x.output.size()));
    for (std::size_t k = 0; k < x.output.size(); ++k) {
      const std::vector<double>& y = log.Channel(x.output[k]);
      w[static_cast<Eigen::Index>(k)] = RobustLevel(std::vector<double>(y.begin() + static_cast<std::ptrdiff_t>(from),
                                                                        y.begin() + static_cast<std::ptrdiff_t>(to)));
    }
    if (!w.allFinite() || !(w.norm() > 0.0)) continue;
    r.kinematic_residual = (projector * w).norm() / w.norm();
  }
}

bool IsZeroStep(const SegmentReport& s) {
  return s.kind == ExperimentKind::kWheelStep && (s.segment.reason == "step from zero" || s.segment.reason == "step to zero");
}

// Standard uncertainty of the mean gain of a group of fits: sqrt((s^2 + se^2) / n), as Region.
double GainUncertainty(const std::vector<const SegmentReport*>& segs) {
  std::vector<double> K, half;
  for (const auto* s : segs) {
    K.push_back(s->fit.model.K);
    half.push_back(0.5 * (s->fit.K_ci95[1] - s->fit.K_ci95[0]));
  }
  return Region(K, half, kZ95, 0.0).u;
}

// The steps from and to zero of the wheel-step experiments against their motors' gains: the
// same motor and motion, else the motor, else the pooled wheel gain (the gain differs by motion
// by up to 12 % on the 5DPO logs, which would move V_dz by as much of the step's level).
StepDeadZoneReport StepDeadZone(const IdentReport& report) {
  std::map<std::string, std::vector<const SegmentReport*>> by_motor, by_motor_motion;
  std::vector<const SegmentReport*> valid;
  const auto key = [](const SegmentReport& s) { return s.output + "\n" + (s.has_motion ? control::AxisName(s.motion) : ""); };
  for (const auto& s : report.segments) {
    if (!s.valid || s.kind != ExperimentKind::kWheelStep) continue;
    by_motor[s.output].push_back(&s);
    by_motor_motion[key(s)].push_back(&s);
    valid.push_back(&s);
  }
  const auto mean_K = [](const std::vector<const SegmentReport*>& segs) {
    double sum = 0.0;
    for (const auto* s : segs) sum += s->fit.model.K;
    return sum / static_cast<double>(segs.size());
  };
  std::vector<ZeroStep> steps;
  std::size_t inside = 0;
  for (std::size_t i = 0; i < report.segments.size(); ++i) {
    const SegmentReport& s = report.segments[i];
    if (!IsZeroStep(s)) continue;
    if (s.fit.status == StepFitStatus::kNoResponse) ++inside;
    if (s.fit.status != StepFitStatus::kOk || !s.fit.valid) continue;
    ZeroStep z;
    if (const auto g = by_motor_motion.find(key(s)); g != by_motor_motion.end() && s.has_motion) {
      z.gain = {mean_K(g->second), GainUncertainty(g->second), "motor+motion"};
    } else if (const auto m = report.motors.find(s.output); m != report.motors.end() && by_motor.count(s.output) > 0) {
      z.gain = {m->second.model.K, GainUncertainty(by_motor.at(s.output)), "motor"};
    } else if (report.wheel_model && !valid.empty()) {
      z.gain = {report.wheel_model->K, GainUncertainty(valid), "pooled"};
    } else {
      continue;
    }
    // V_dz = |A| (1 - K_a / K) needs a positive reference gain: a motor whose fitted gain is
    // negative (input and output of opposite signs, e.g. a swapped column) gives no estimate.
    if (!(z.gain.K > 0.0) || !std::isfinite(z.gain.K) || !(z.gain.u >= 0.0) || !std::isfinite(z.gain.u)) continue;
    z.segment = i;
    z.motor = s.output;
    z.motion = s.has_motion ? control::AxisName(s.motion) : "";
    z.from_zero = s.segment.reason == "step from zero";
    z.level = z.from_zero ? s.segment.u_after : s.segment.u_before;
    z.K_apparent = s.fit.model.K;
    z.K_apparent_se = 0.5 * (s.fit.K_ci95[1] - s.fit.K_ci95[0]) / kZ95;
    steps.push_back(z);
  }
  StepDeadZoneReport r = EstimateStepDeadZone(steps);
  r.inside = inside;
  return r;
}

}  // namespace

IdentReport Identify(const Dataset& dataset, const std::vector<TimeSeries>& logs, const IdentOptions& options) {
  options.Validate();
  if (logs.size() != dataset.experiments.size()) {
    throw std::invalid_argument("Identify: " + std::to_string(logs.size()) + " logs for " +
                                std::to_string(dataset.experiments.size()) + " experiments");
  }
  IdentReport report;
  report.options = options;
  // The supply voltage, from the first supply channel the wheel-step logs carry.
  for (const char* name : kSupplyChannelNames) {
    std::vector<double> values;
    for (std::size_t e = 0; e < logs.size(); ++e) {
      if (dataset.experiments[e].kind != ExperimentKind::kWheelStep) continue;
      // The channel of that name, or a column headed by it ("vbatt (V)").
      std::string found = logs[e].HasChannel(name) ? name : "";
      for (const std::string& c : logs[e].channel_names()) {
        if (found.empty() && LeadingIdentifier(c) == name) found = c;
      }
      if (found.empty()) continue;
      for (double v : logs[e].Channel(found)) {
        if (std::isfinite(v) && v > 0.0) values.push_back(v);
      }
    }
    if (values.empty()) continue;
    report.supply_channel = name;
    report.supply_voltage = common::Median(values);
    break;
  }
  for (std::size_t e = 0; e < logs.size(); ++e) {
    const ExperimentSpec& x = dataset.experiments[e];
    if (x.kind == ExperimentKind::kDeadzone) {
      report.notes.push_back("experiment " + std::to_string(e) + " (" + x.file +
                             "): a dead-zone staircase, not a step experiment; skipped");
      continue;
    }
    if (x.kind == ExperimentKind::kTrajectoryRun) {
      report.notes.push_back("experiment " + std::to_string(e) + " (" + x.file +
                             "): a trajectory run (for score and calibrate), not a step experiment; skipped");
      continue;
    }
    const TimeSeries& log = logs[e];
    for (std::size_t c = 0; c < x.output.size(); ++c) {
      const std::string& in = x.input.size() == 1 ? x.input[0] : x.input[c];
      const std::string& out = x.output[c];
      const std::vector<double>& u = log.Channel(in);
      const std::vector<double>& y = log.Channel(out);
      const SegmentationResult seg = FindSteps(log.time(), u, options.segment);
      const double scale = Percentile95Abs(y);
      for (const StepSegment& s : seg.segments) {
        SegmentReport r;
        r.experiment = e;
        r.file = x.file;
        r.kind = x.kind;
        r.motion = x.motion;
        r.has_motion = x.has_motion;
        r.input = in;
        r.output = out;
        r.segment = s;
        r.data = MakeStepFitData(log.time(), u, y, FitPart(log.time(), s), options.fit.pre_window);
        r.data.output_scale = scale;
        report.segments.push_back(std::move(r));  // fitted below, in parallel
      }
    }
  }
  KinematicResiduals(dataset, logs, report.segments);
  FitSegments(report.segments, options);

  // Statistics over the valid segments, per kind and motion.
  for (ExperimentKind kind : {ExperimentKind::kWheelStep, ExperimentKind::kBodyStep}) {
    std::vector<const SegmentReport*> pooled;
    std::map<std::string, std::vector<const SegmentReport*>> by_motion;
    std::map<std::string, std::vector<const SegmentReport*>> by_motor;
    std::map<std::pair<std::string, std::string>, std::vector<const SegmentReport*>> by_motor_motion;
    for (const auto& s : report.segments) {
      if (!s.valid || s.kind != kind) continue;
      pooled.push_back(&s);
      const std::string motion = s.has_motion ? control::AxisName(s.motion) : "";
      if (s.has_motion) by_motion[motion].push_back(&s);
      if (kind == ExperimentKind::kWheelStep) {
        by_motor[s.output].push_back(&s);
        by_motor_motion[{s.output, motion}].push_back(&s);
      }
    }
    if (pooled.empty()) continue;
    auto& table = report.statistics[KindKey(kind)];
    for (const auto& [motion, segs] : by_motion) table[motion] = Stats(segs);
    table["all"] = Stats(pooled);
    for (const auto& [key, segs] : by_motor_motion) {
      MotorReport& m = report.motors[key.first];
      if (!key.second.empty()) m.statistics[key.second] = Stats(segs);
      report.uncertainty.push_back(Group(KindKey(kind), key.second, key.first, segs, options.region_sigmas));
    }
    for (const auto& [motor, segs] : by_motor) {
      MotorReport& m = report.motors[motor];
      m.statistics["all"] = Stats(segs);
      m.model = options.wheel_rule == ModelRule::kPaper
                    ? PaperRule(m.statistics)
                    : Pick(m.statistics.at("all"), options.wheel_rule == ModelRule::kMedian);
    }
    if (kind == ExperimentKind::kBodyStep) {
      for (const auto& [motion, segs] : by_motion) {
        report.uncertainty.push_back(Group(KindKey(kind), motion, "", segs, options.region_sigmas));
      }
    }
    if (options.fit.fit_dead_time) {
      const auto choose = [&](const std::string& motion, const std::string& motor,
                              const std::vector<const SegmentReport*>& segs) {
        DeadTimeChoice c{KindKey(kind), motion, motor, 0, 0.0, ""};
        for (const SegmentReport* s : segs) {
          if (!std::isfinite(s->score_free_l) || !std::isfinite(s->score_zero_l) || s->compared == 0) continue;
          c.delta_aic += s->score_zero_l - s->score_free_l - 2.0;
          ++c.segments;
        }
        if (c.segments == 0) return;
        c.verdict = c.delta_aic >= kDeadTimeSupported      ? "supported"
                    : c.delta_aic < kDeadTimeNotSupported ? "not supported"
                                                          : "weak";
        report.dead_time.push_back(c);
      };
      if (kind == ExperimentKind::kWheelStep) {
        for (const auto& [key, segs] : by_motor_motion) choose(key.second, key.first, segs);
      } else {
        for (const auto& [motion, segs] : by_motion) choose(motion, "", segs);
      }
    }
    if (options.fit.fit_dead_time) {
      const UncertaintyGroup all = Group(KindKey(kind), "", "", pooled, options.region_sigmas);
      for (auto& g : report.uncertainty) {
        if (g.kind == KindKey(kind)) ShareDeadTime(g, all, options.region_sigmas);
      }
    }
  }

  if (auto it = report.statistics.find("wheel"); it != report.statistics.end()) {
    const auto& t = it->second;
    if (options.wheel_rule == ModelRule::kPaper) {
      report.wheel_model = PaperRule(t);
    } else {
      report.wheel_model = Pick(t.at("all"), options.wheel_rule == ModelRule::kMedian);
    }
  }
  if (auto it = report.statistics.find("body"); it != report.statistics.end()) {
    for (const char* motion : control::kAxisNames) {
      auto mt = it->second.find(motion);
      if (mt == it->second.end()) continue;
      report.body_model[motion] = Pick(mt->second, options.body_rule != ModelRule::kMean);
    }
  }
  report.step_dead_zone = StepDeadZone(report);
  return report;
}

std::string ModelsJson(const IdentReport& report, const Dataset& dataset) {
  nlohmann::json doc;
  doc["format"] = "omnitune-models/1";
  if (dataset.robot) {
    const control::WheelLayout& r = *dataset.robot;
    nlohmann::json robot = {{"kinematics", r.kinematics},
                            {"wheel_diameter", PerWheel(r.wheel_diameter)},
                            {"wheel_signs", r.wheel_signs}};
    if (r.IsMecanum()) {
      robot["half_length"] = r.half_length;
      robot["half_width"] = r.half_width;
      robot["roller_angles"] = r.roller_angles_deg;
    } else {
      robot["wheel_distance"] = PerWheel(r.wheel_distance);
      if (r.kinematics != "omni3") robot["wheel_angles"] = r.wheel_angles_deg;
    }
    doc["robot"] = robot;
  }
  doc["segments"] = nlohmann::json::array();
  for (const auto& s : report.segments) {
    const auto& f = s.fit;
    doc["segments"].push_back({{"experiment", s.experiment},
                               {"file", s.file},
                               {"kind", ToString(s.kind)},
                               {"motion", s.has_motion ? nlohmann::json(control::AxisName(s.motion)) : nlohmann::json(nullptr)},
                               {"input", s.input},
                               {"output", s.output},
                               {"t_step", s.segment.t_step},
                               {"t_end", s.segment.t_end},
                               {"u_before", s.segment.u_before},
                               {"u_after", s.segment.u_after},
                               {"y_before", Num(std::isfinite(f.model.K) ? f.y0 : std::nan(""))},
                               {"K", Num(f.model.K)},
                               {"tau", Num(f.model.tau)},
                               {"L", Num(f.model.L)},
                               {"K_ci95", {Num(f.K_ci95[0]), Num(f.K_ci95[1])}},
                               {"tau_ci95", {Num(f.tau_ci95[0]), Num(f.tau_ci95[1])}},
                               {"L_ci95", {Num(f.L_ci95[0]), Num(f.L_ci95[1])}},
                               {"ci_method", f.profile_intervals ? "profile" : "covariance"},
                               {"fit_percent", Num(std::isfinite(f.model.K) ? f.fit_percent : std::nan(""))},
                               {"mae_percent", Num(std::isfinite(f.model.K) ? f.mae_percent : std::nan(""))},
                               {"mae_ss_percent", Num(std::isfinite(f.model.K) ? f.mae_ss_percent : std::nan(""))},
                               {"samples", f.samples},
                               {"outliers", f.outliers},
                               {"merged_pairs", f.merged},
                               {"glitches", ToString(f.glitches)},
                               {"excess", Num(f.excess)},
                               {"hold_sigma", Num(std::isfinite(f.model.K) ? f.hold_sigma : std::nan(""))},
                               {"residual_ratio", Num(std::isfinite(f.model.K) ? f.residual_ratio : std::nan(""))},
                               {"step_snr", Num(std::isfinite(f.model.K) ? f.step_snr : std::nan(""))},
                               {"valid", s.valid},
                               {"reason", s.reason}});
    if (std::isfinite(s.kinematic_residual)) {
      doc["segments"].back()["kinematic_residual"] = s.kinematic_residual;
    }
  }
  nlohmann::json stats = nlohmann::json::object();
  for (const auto& [kind, table] : report.statistics) {
    for (const auto& [motion, p] : table) {
      stats[kind][motion] = {{"K", Json(p.K)}, {"tau", Json(p.tau)}, {"L", Json(p.L)}};
    }
  }
  doc["statistics"] = stats;
  nlohmann::json model = nlohmann::json::object();
  if (report.wheel_model) {
    model["wheel"] = Json(*report.wheel_model);
    // The wheel loop runs at the rate its data were logged at (tune's default period).
    std::vector<double> T;
    for (const auto& s : report.segments) {
      if (s.valid && s.kind == ExperimentKind::kWheelStep) T.push_back(s.fit.sample_period);
    }
    if (!T.empty()) model["wheel"]["sample_period"] = std::round(Median(T) * 1e9) / 1e9;  // no jitter digits
  }
  if (!report.body_model.empty()) {
    model["body"] = nlohmann::json::object();
    for (const auto& [motion, m] : report.body_model) model["body"][motion] = Json(m);
  }
  doc["model"] = model;
  // Per-motor wheel results, beside the pooled model.
  nlohmann::json motors = nlohmann::json::object();
  for (const auto& [motor, m] : report.motors) {
    nlohmann::json st = nlohmann::json::object();
    for (const auto& [motion, p] : m.statistics) st[motion] = {{"K", Json(p.K)}, {"tau", Json(p.tau)}, {"L", Json(p.L)}};
    motors[motor] = {{"model", Json(m.model)}, {"statistics", st}};
  }
  doc["motors"] = motors;
  if (!report.supply_channel.empty()) {
    doc["supply_voltage"] = {{"channel", report.supply_channel}, {"value", report.supply_voltage}};
  }
  nlohmann::json unc = {{"sigmas", report.options.region_sigmas},
                        {"wheel", nlohmann::json::array()},
                        {"body", nlohmann::json::array()}};
  const auto region = [](const ParameterRegion& r) {
    return nlohmann::json{{"mean", r.mean}, {"u", r.u}, {"lo", r.lo}, {"hi", r.hi}};
  };
  for (const auto& g : report.uncertainty) {
    unc[g.kind].push_back({{"motion", g.motion.empty() ? nlohmann::json(nullptr) : nlohmann::json(g.motion)},
                           {"motor", g.motor.empty() ? nlohmann::json(nullptr) : nlohmann::json(g.motor)},
                           {"n", g.n},
                           {"covariance", g.covariance},
                           {"K", region(g.K)},
                           {"tau", region(g.tau)},
                           {"L", region(g.L)}});
  }
  doc["uncertainty"] = unc;
  if (!report.dead_time.empty()) {
    nlohmann::json choice = {{"criterion", "dAIC = AIC(L = 0) - AIC(L free), summed over the group's segments"},
                             {"supported_at", kDeadTimeSupported},
                             {"not_supported_below", kDeadTimeNotSupported},
                             {"groups", nlohmann::json::array()}};
    for (const DeadTimeChoice& g : report.dead_time) {
      choice["groups"].push_back({{"kind", g.kind},
                                  {"motion", g.motion.empty() ? nlohmann::json(nullptr) : nlohmann::json(g.motion)},
                                  {"motor", g.motor.empty() ? nlohmann::json(nullptr) : nlohmann::json(g.motor)},
                                  {"segments", g.segments},
                                  {"delta_aic", g.delta_aic},
                                  {"verdict", g.verdict}});
    }
    doc["dead_time_choice"] = choice;
  }
  {
    const StepDeadZoneReport& dz = report.step_dead_zone;
    const auto summary = [](const DeadZoneSummary& d) {
      return nlohmann::json{{"n", d.n},           {"from_zero", d.from_zero}, {"to_zero", d.to_zero},
                            {"mean", Num(d.mean)}, {"median", Num(d.median)}, {"std", Num(d.std)},
                            {"min", Num(d.min)},   {"max", Num(d.max)},
                            {"mean_ci95", {Num(d.mean_ci95[0]), Num(d.mean_ci95[1])}}};
    };
    nlohmann::json motors_dz = nlohmann::json::object();
    for (const auto& [motor, d] : dz.motors) {
      motors_dz[motor] = summary(d);
    }
    nlohmann::json list = nlohmann::json::array();
    for (const auto& z : dz.steps) {
      list.push_back({{"segment", z.step.segment},
                      {"motor", z.step.motor},
                      {"motion", z.step.motion.empty() ? nlohmann::json(nullptr) : nlohmann::json(z.step.motion)},
                      {"from_zero", z.step.from_zero},
                      {"level", z.step.level},
                      {"K_apparent", z.step.K_apparent},
                      {"K", z.step.gain.K},
                      {"K_u", z.step.gain.u},
                      {"K_source", z.step.gain.source},
                      {"V_dz", z.V_dz},
                      {"V_dz_ci95", {Num(z.V_dz_ci95[0]), Num(z.V_dz_ci95[1])}}});
    }
    nlohmann::json motions_dz = nlohmann::json::object();
    for (const auto& [motion, d] : dz.motions) motions_dz[motion] = summary(d);
    doc["dead_zone_from_steps"] = {{"motors", motors_dz},
                                   {"motions", motions_dz},
                                   {"all", summary(dz.all)},
                                   {"steps", list},
                                   {"not_moving", dz.inside}};
  }
  doc["options"] = {{"dead_time", report.options.fit.fit_dead_time ? "fit" : "zero"},
                    {"glitches", ToString(report.options.fit.glitches)},
                    {"wheel_rule", ToString(report.options.wheel_rule)},
                    {"body_rule", ToString(report.options.body_rule)}};
  return doc.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::string ModelsTable(const IdentReport& report) {
  std::string out;
  // "seg" numbers the rows as the plots of --plots are numbered (segment_<seg>.png).
  out += fmt::format("{:>3} {:>3} {:<5} {:<3} {:<10} {:>9} {:>8} {:>8} {:>8} {:>7} {:>7} {:>6} {:>5} {:>4}  {}\n", "seg",
                     "exp", "kind", "mot", "in->out", "t_step", "u_bef", "u_aft", "K", "tau", "L", "fit", "mae",
                     "out", "valid / reason");
  out += fmt::format("{:>3} {:>3} {:<5} {:<3} {:<10} {:>9} {:>8} {:>8} {:>8} {:>7} {:>7} {:>6} {:>5} {:>4}\n", "", "",
                     "", "", "", "[s]", "[in]", "[in]", "[out/in]", "[s]", "[s]", "[%]", "[%]", "[n]");
  for (std::size_t i = 0; i < report.segments.size(); ++i) {
    const auto& s = report.segments[i];
    const auto& f = s.fit;
    const bool fitted = std::isfinite(f.model.K);
    out += fmt::format("{:>3} {:>3} {:<5} {:<3} {:<10} {:>9.2f} {:>8.3f} {:>8.3f} {:>8} {:>7} {:>7} {:>6} {:>5} {:>4}  {}\n",
                       i, s.experiment, KindKey(s.kind), s.has_motion ? control::AxisName(s.motion) : "-", s.input + "->" + s.output,
                       s.segment.t_step, s.segment.u_before, s.segment.u_after,
                       fitted ? fmt::format("{:.4f}", f.model.K) : "-",
                       fitted ? fmt::format("{:.4f}", f.model.tau) : "-",
                       fitted ? fmt::format("{:.4f}", f.model.L) : "-",
                       fitted ? fmt::format("{:.1f}", f.fit_percent) : "-",
                       fitted ? fmt::format("{:.2f}", f.mae_percent) : "-", f.outliers,
                       s.valid ? std::string("yes") : "no: " + s.reason);
  }
  for (const char* kind : {"wheel", "body"}) {
    const auto found = report.statistics.find(kind);
    if (found == report.statistics.end()) continue;
    const auto& table = found->second;
    out += fmt::format("\nstatistics ({}, valid segments)\n", kind);
    out += fmt::format("  {:<4} {:<4} {:>3} {:>9} {:>9} {:>9} {:>9} {:>9}   (K [out/in], tau and L [s])\n", "mot",
                       "par", "n", "mean", "std", "median", "min", "max");
    for (const auto& [motion, p] : table) {
      const std::pair<const char*, const SummaryStatistics*> rows[] = {{"K", &p.K}, {"tau", &p.tau}, {"L", &p.L}};
      for (const auto& [name, st] : rows) {
        out += fmt::format("  {:<4} {:<4} {:>3} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f}\n", motion, name, st->n,
                           st->mean, st->std, st->median, st->min, st->max);
      }
    }
  }
  if (!report.motors.empty()) {
    out += "\nper motor (wheel steps, valid segments; model by the wheel rule)\n";
    out += fmt::format("  {:<8} {:<4} {:>3} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}\n", "motor", "mot", "n", "K", "K std",
                       "tau [s]", "tau std", "L [s]", "L std");
    for (const auto& [motor, m] : report.motors) {
      for (const auto& [motion, p] : m.statistics) {
        out += fmt::format("  {:<8} {:<4} {:>3} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f}\n", motor, motion,
                           p.K.n, p.K.mean, p.K.std, p.tau.mean, p.tau.std, p.L.mean, p.L.std);
      }
      out += fmt::format("  {:<8} {:<4} {:>3} {:>9.4f} {:>9} {:>9.4f} {:>9} {:>9.4f}\n", motor, "model", "", m.model.K,
                         "", m.model.tau, "", m.model.L);
    }
  }
  if (!report.uncertainty.empty()) {
    out += fmt::format("\nuncertainty regions (group mean +/- {:g} standard uncertainties; tune checks the margins on each)\n",
                       report.options.region_sigmas);
    if (report.options.fit.fit_dead_time) {
      // Said, because a group's K and tau then differ from its own means in the per-motor table.
      out += "  with L fitted, every group shares the pooled dead time of its kind: its K and tau are its fits "
             "conditioned on that L (they trade against it), so they can sit away from the group's own means above\n";
    }
    out += fmt::format("  {:<5} {:<8} {:<4} {:>3} {:>19} {:>19} {:>19}\n", "kind", "motor", "mot", "n", "K",
                       "tau [s]", "L [s]");
    for (const auto& g : report.uncertainty) {
      out += fmt::format("  {:<5} {:<8} {:<4} {:>3} {:>19} {:>19} {:>19}\n", g.kind, g.motor.empty() ? "-" : g.motor,
                         g.motion.empty() ? "-" : g.motion, g.n, fmt::format("{:.4f}..{:.4f}", g.K.lo, g.K.hi),
                         fmt::format("{:.4f}..{:.4f}", g.tau.lo, g.tau.hi), fmt::format("{:.4f}..{:.4f}", g.L.lo, g.L.hi));
    }
  }
  if (!report.step_dead_zone.steps.empty()) {
    const StepDeadZoneReport& dz = report.step_dead_zone;
    out += "\ndead zone from the wheel steps from and to zero (V_dz = |A| (1 - K_a / K) [input unit], K of "
           "the same motor and motion; the moving motor's friction offset, the staircase gives the breakaway)\n";
    out += fmt::format("  {:<9} {:>3} {:>4} {:>4} {:>9} {:>9} {:>9} {:>9} {:>9} {:>19}\n", "group", "n", "from",
                       "to", "mean", "median", "std", "min", "max", "95 % CI of mean");
    const auto row = [&out](const std::string& name, const DeadZoneSummary& d) {
      out += fmt::format("  {:<9} {:>3} {:>4} {:>4} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>19}\n", name,
                         d.n, d.from_zero, d.to_zero, d.mean, d.median, d.std, d.min, d.max,
                         std::isfinite(d.mean_ci95[0]) ? fmt::format("{:.4f}..{:.4f}", d.mean_ci95[0], d.mean_ci95[1])
                                                       : std::string("(n < 3)"));
    };
    for (const auto& [motor, d] : dz.motors) row(motor, d);
    for (const auto& [motion, d] : dz.motions) row("motion " + motion, d);
    row("all", dz.all);
    const auto pooled = std::count_if(dz.steps.begin(), dz.steps.end(),
                                      [](const ZeroStepDeadZone& z) { return z.step.gain.source == "pooled"; });
    if (pooled > 0) {
      out += fmt::format("  ({} step(s) against the pooled wheel gain: no valid step between non-zero levels of "
                         "their motor)\n", pooled);
    }
    if (dz.inside > 0) out += fmt::format("  {} step(s) from or to zero did not move the output (|A| <= V_dz)\n", dz.inside);
  }
  out += "\nmodel\n";
  if (report.wheel_model) {
    out += fmt::format("  wheel ({}):  K = {:.4f}  tau = {:.4f} s  L = {:.4f} s\n", ToString(report.options.wheel_rule),
                       report.wheel_model->K, report.wheel_model->tau, report.wheel_model->L);
  }
  for (const auto& [motion, m] : report.body_model) {
    out += fmt::format("  body {:<3} ({}): K = {:.4f}  tau = {:.4f} s  L = {:.4f} s\n", motion,
                       ToString(report.options.body_rule), m.K, m.tau, m.L);
  }
  // Whether the data support a dead time: its pooled region against 0 and one sample period.
  if (report.options.fit.fit_dead_time) {
    for (const char* kind : {"wheel", "body"}) {
      const auto g = std::find_if(report.uncertainty.begin(), report.uncertainty.end(),
                                  [&](const UncertaintyGroup& u) { return u.kind == kind; });
      if (g == report.uncertainty.end()) continue;
      std::vector<double> periods;
      for (const SegmentReport& seg : report.segments) {
        if (seg.valid && (seg.kind == ExperimentKind::kWheelStep) == (std::string(kind) == "wheel")) {
          periods.push_back(seg.fit.sample_period);
        }
      }
      const double T = periods.empty() ? 0.0 : common::Median(periods);
      const ParameterRegion& L = g->L;
      if (L.lo <= 0.0) {
        out += fmt::format("  dead time ({}): L = {:.4f} s, its region {:.4f}..{:.4f} s reaches 0: these data do not "
                           "determine it; --dead-time zero fits K and tau alone\n",
                           kind, L.mean, L.lo, L.hi);
      } else if (L.mean < T) {
        out += fmt::format("  dead time ({}): L = {:.4f} s is above 0 but below one sample period ({:.4g} s): the "
                           "sampling barely separates it from tau; compare with --dead-time zero\n",
                           kind, L.mean, T);
      } else {
        out += fmt::format("  dead time ({}): L = {:.4f} s (region {:.4f}..{:.4f} s) is above 0 and above one sample "
                           "period ({:.4g} s): the data support it (--dead-time zero would fold it into tau)\n",
                           kind, L.mean, L.lo, L.hi, T);
      }
    }
  }
  if (!report.dead_time.empty()) {
    out += fmt::format("\ndead time by group (each segment fitted with L free and with L = 0; dAIC = AIC(L = 0) - "
                       "AIC(L free) over the group: >= {:g} supported, < {:g} not supported, L = 0 fits as well)\n",
                       kDeadTimeSupported, kDeadTimeNotSupported);
    out += "  kind  motor    mot  seg        dAIC  verdict\n";
    std::size_t supported = 0;
    for (const DeadTimeChoice& c : report.dead_time) {
      out += fmt::format("  {:<5} {:<8} {:<4} {:>3} {:>11.1f}  {}\n", c.kind, c.motor.empty() ? "-" : c.motor,
                         c.motion.empty() ? "-" : c.motion, c.segments, c.delta_aic, c.verdict);
      supported += c.verdict == "supported" ? 1u : 0u;
    }
    // The pooled regions say whether the dead time is consistent across segments; the criterion
    // whether the fits improve with it. Both are stated: they can differ when the L = 0 fits take
    // the delay into tau.
    const bool consistent = std::any_of(report.uncertainty.begin(), report.uncertainty.end(),
                                        [](const UncertaintyGroup& u) { return u.L.lo > 0.0; });
    if (supported == report.dead_time.size()) {
      out += "  every group's fits improve with the dead time: keep it fitted\n";
    } else if (supported == 0 && consistent) {
      out += "  no group's fits improve markedly with a dead time, though its estimate is consistent across segments "
             "(its region above 0): the L = 0 fits take it into tau; either model serves (--dead-time zero is the "
             "simpler, fitted L keeps the delay the loops see)\n";
    } else if (supported == 0) {
      out += "  no group's data support a dead time: --dead-time zero gives the simpler model\n";
    } else {
      out += fmt::format("  {} of {} groups support a dead time; the others fit as well without one\n", supported,
                         report.dead_time.size());
    }
  }
  return out;
}

}  // namespace omnitune::ident
