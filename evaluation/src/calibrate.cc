#include "omnitune/evaluation/calibrate.h"

#include <fmt/format.h>
#include "fit_support.h"
#include "short_number.h"

#include <nlopt.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "omnitune/common/statistics.h"
#include "omnitune/common/parallel.h"

namespace omnitune::evaluation {

namespace {

// A run that did not finish its trajectory in simulation (unstable loop) costs this much.
constexpr double kFailedRunCost = 100.0;
constexpr double kCostTolerance = 2e-3;
constexpr std::size_t kStallWindow = 8;
constexpr std::size_t kMinEvaluations = 12;
constexpr double kStallGain = 5e-4;

double& Field(plant::LoopParams& loop, LoopParameter p) {
  switch (p) {
    case LoopParameter::kCommandLatency: return loop.command_latency;
    case LoopParameter::kPoseLatency: return loop.pose_latency;
    case LoopParameter::kReferenceLag: return loop.reference_lag;
  }
  return loop.command_latency;
}

double LogRatio(double sim, double real) {
  constexpr double kFloor = 1e-6;  // metrics can be 0 (e.g. heading held exactly)
  return std::log((std::max(sim, 0.0) + kFloor) / (std::max(real, 0.0) + kFloor));
}

// The terms of a run's cost (see the header): the log ratios of the 7 measures, then of the
// closed-loop lag per axis (0 where either fit is unusable), and their weights.
constexpr std::size_t kTerms = 10;
constexpr std::array<double, kTerms> kTermWeights = {1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 2.0, 1.0, 1.0, 1.0};

std::array<double, kTerms> RunTerms(const ScoredRun& real, const ScoredRun& sim) {
  const TrackingMetrics& a = real.metrics;
  const TrackingMetrics& b = sim.metrics;
  std::array<double, kTerms> r = {LogRatio(b.e_d_avg, a.e_d_avg),
                                  LogRatio(b.e_d_max, a.e_d_max),
                                  LogRatio(b.e_t_point_avg, a.e_t_point_avg),
                                  LogRatio(b.e_t_point_max, a.e_t_point_max),
                                  LogRatio(b.e_theta_avg_deg, a.e_theta_avg_deg),
                                  LogRatio(b.e_theta_max_deg, a.e_theta_max_deg),
                                  LogRatio(b.e_h_paper, a.e_h_paper),
                                  0.0,
                                  0.0,
                                  0.0};
  if (real.closed_loop && sim.closed_loop) {
    for (std::size_t k = 0; k < 3; ++k) {
      const auto& fr = real.closed_loop->axes[k];
      const auto& fs = sim.closed_loop->axes[k];
      if (!UsableClosedLoopFit(fr) || !UsableClosedLoopFit(fs)) continue;
      r[7 + k] = LogRatio(fs.model.tau + fs.model.L, fr.model.tau + fr.model.L);
    }
  }
  return r;
}


}  // namespace

const char* ToString(LoopParameter p) noexcept {
  switch (p) {
    case LoopParameter::kCommandLatency: return "command_latency";
    case LoopParameter::kPoseLatency: return "pose_latency";
    case LoopParameter::kReferenceLag: return "reference_lag";
  }
  return "?";
}

std::optional<LoopParameter> ParseLoopParameter(const std::string& name) noexcept {
  if (name == "command_latency") return LoopParameter::kCommandLatency;
  if (name == "pose_latency") return LoopParameter::kPoseLatency;
  if (name == "reference_lag") return LoopParameter::kReferenceLag;
  return std::nullopt;
}

void CalibrationOptions::Validate() const {
  fit_support::RequireDistinct(parameters, "calibrate: no parameter to fit, expected at least one");
  if (!(max_latency > 0.0 && max_latency <= 1.0)) {
    throw std::invalid_argument("calibrate: max_latency = " + ShortNumber(max_latency) + " s, expected in (0, 1]");
  }
  if (!(max_reference_lag > 0.0 && max_reference_lag <= 2.0)) {
    throw std::invalid_argument("calibrate: max_reference_lag = " + ShortNumber(max_reference_lag) +
                                " s, expected in (0, 2]");
  }
  if (max_evaluations < 1 || max_evaluations > 100000) {
    throw std::invalid_argument("calibrate: max_evaluations = " + std::to_string(max_evaluations) +
                                ", expected in [1, 100000]");
  }
  if (!(period_tolerance > 0.0 && period_tolerance < 1.0)) {
    throw std::invalid_argument("calibrate: period_tolerance = " + ShortNumber(period_tolerance) + ", expected in (0, 1)");
  }
}

void CheckRunsMatchController(const std::vector<RecordedRun>& runs, const ControllerConfig& config,
                              double tolerance) {
  for (const RecordedRun& r : runs) {
    if (std::abs(r.period - config.pose.period) > tolerance * config.pose.period) {
      throw std::invalid_argument(r.where + ": " + r.path + ": the run is sampled every " + ShortNumber(r.period) +
                                  " s but the controller's pose.period is " + ShortNumber(config.pose.period) +
                                  " s: the controller does not match the runs (was it recorded with another "
                                  "controller?)");
    }
    if (r.window < control::kMinWindow || r.window > control::kMaxWindow) {
      throw std::invalid_argument(r.where + ": window: M = " + std::to_string(r.window) + " in " + r.path +
                                  ", expected " + std::to_string(control::kMinWindow) + " to " +
                                  std::to_string(control::kMaxWindow) + " for the runtime controller");
    }
  }
}

ValidationResult ReplayRun(const ControllerConfig& config, const plant::RobotDescription& robot, const RecordedRun& run,
                           control::FeedForwardMode mode, const ValidationOptions& options) {
  ValidationCase c;
  c.speed = run.speed;
  c.window = run.window;
  c.feedforward = mode;
  c.reference = run.trajectory_poses;
  ValidationOptions o = options;
  o.keep_trace = true;
  return RunValidation(config, robot, c, o);
}

RecordedRun AsRecordedRun(const RecordedRun& real, const ValidationResult& sim) {
  RecordedRun r;
  r.experiment = real.experiment;
  r.file = real.file;
  r.path = real.path;
  r.where = real.where;
  r.trajectory = real.trajectory;
  r.speed = real.speed;
  r.window = real.window;
  r.trajectory_poses = real.trajectory_poses;
  r.period = sim.trace.size() > 1 ? sim.trace[1].t - sim.trace[0].t : real.period;
  for (const TraceSample& s : sim.trace) {
    r.t.push_back(s.t);
    r.robot.push_back(s.robot);
    r.reference.push_back(s.reference);
    if (!real.command.empty()) {
      r.command.push_back(s.command);
      r.velocity.push_back(s.velocity);
    }
  }
  return r;
}

double RunCost(const ScoredRun& real, const ScoredRun& sim) {
  const std::array<double, kTerms> r = RunTerms(real, sim);
  double cost = 0.0;
  for (std::size_t i = 0; i < kTerms; ++i) cost += kTermWeights[i] * (r[i] * r[i]);
  return cost;
}

namespace {

// The terms of RunCost as residuals, sqrt(w) ln(sim / real); a run that did not finish: every
// slot 3.
std::vector<double> RunResiduals(const ScoredRun& real, const ScoredRun& sim, bool completed) {
  std::vector<double> out(kTerms, 3.0);
  if (!completed) return out;
  const std::array<double, kTerms> r = RunTerms(real, sim);
  for (std::size_t i = 0; i < kTerms; ++i) out[i] = std::sqrt(kTermWeights[i]) * r[i];
  return out;
}

struct Evaluation {
  double cost = 0.0;
  std::vector<ScoredRun> sim;
  std::vector<double> run_costs;
  std::vector<bool> completed;
};

Evaluation Evaluate(const std::vector<RecordedRun>& runs, const std::vector<ScoredRun>& real,
                    const ControllerConfig& config, const plant::RobotDescription& robot,
                    const CalibrationOptions& options, control::FeedForwardMode mode) {
  Evaluation e;
  e.sim.resize(runs.size());
  e.run_costs.resize(runs.size());
  e.completed.assign(runs.size(), false);
  std::vector<char> done(runs.size(), 0);
  ValidationOptions vo;
  vo.plant = options.plant;
  vo.seed = options.seed;
  common::ParallelFor(runs.size(), options.threads, [&](std::size_t i) {
    const ValidationResult r = ReplayRun(config, robot, runs[i], mode, vo);
    e.sim[i] = ScoreRun(AsRecordedRun(runs[i], r));
    done[i] = r.completed ? 1 : 0;
    e.run_costs[i] = r.completed ? RunCost(real[i], e.sim[i]) : kFailedRunCost;
  });
  double sum = 0.0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    e.completed[i] = done[i] != 0;
    sum += e.run_costs[i];
  }
  e.cost = sum / static_cast<double>(runs.size());
  return e;
}

control::FeedForwardMode ModeOf(const ControllerConfig& config, const CalibrationOptions& options) {
  return options.feedforward ? *options.feedforward : config.feedforward.mode;
}

}  // namespace

CalibrationResult Calibrate(const std::vector<RecordedRun>& runs, const ControllerConfig& config,
                            const plant::RobotDescription& base, const CalibrationOptions& options) {
  options.Validate();
  if (runs.empty()) throw std::invalid_argument("calibrate: no trajectory runs to calibrate on");
  ValidateControllerConfig(config);
  base.Validate();
  CheckRunsMatchController(runs, config, options.period_tolerance);
  const control::FeedForwardMode mode = ModeOf(config, options);

  std::vector<ScoredRun> real(runs.size());
  common::ParallelFor(runs.size(), options.threads, [&](std::size_t i) { real[i] = ScoreRun(runs[i]); });

  CalibrationResult result;
  result.before = base.loop;
  const std::size_t n = options.parameters.size();
  std::vector<double> lower(n, 0.0), upper(n), x(n);
  plant::LoopParams start = base.loop;  // Field needs a mutable one
  for (std::size_t k = 0; k < n; ++k) {
    const LoopParameter p = options.parameters[k];
    upper[k] = p == LoopParameter::kReferenceLag ? options.max_reference_lag : options.max_latency;
    x[k] = std::clamp(Field(start, p), lower[k], upper[k]);
  }

  plant::RobotDescription robot = base;
  auto loop_at = [&](const std::vector<double>& v) {
    plant::LoopParams loop = base.loop;
    for (std::size_t k = 0; k < n; ++k) Field(loop, options.parameters[k]) = v[k];
    return loop;
  };
  const Evaluation first = Evaluate(runs, real, config, base, options, mode);
  Evaluation best = first;
  result.cost_before = first.cost;
  double best_cost = first.cost;
  std::vector<double> best_x = x;
  int evaluations = 1;
  result.path.push_back({1, base.loop, first.cost});
  if (options.progress) options.progress(1, base.loop, first.cost);

  // A start from the data for a lag or latency the base robot does not have: the real closed
  // loop's first-order fit per axis (command to measured velocity) against the base replay's. A
  // lag in the wheel references shows in tau, a command latency in the dead time L: their
  // differences (medians over the axis fits) start the search near the valley along which the two
  // trade, with smaller steps, instead of wandering down it from the origin.
  bool seeded = false;
  for (std::size_t k = 0; k < n; ++k) {
    const LoopParameter p = options.parameters[k];
    if ((p != LoopParameter::kReferenceLag && p != LoopParameter::kCommandLatency) || x[k] != 0.0) continue;
    std::vector<double> gaps;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      if (!real[i].closed_loop || !first.sim[i].closed_loop) continue;
      for (std::size_t a = 0; a < 3; ++a) {
        const auto& fr = real[i].closed_loop->axes[a];
        const auto& fs = first.sim[i].closed_loop->axes[a];
        if (!UsableClosedLoopFit(fr) || !UsableClosedLoopFit(fs)) continue;
        gaps.push_back(p == LoopParameter::kReferenceLag ? fr.model.tau - fs.model.tau : fr.model.L - fs.model.L);
      }
    }
    if (gaps.size() < 3) continue;
    x[k] = std::clamp(common::Median(gaps), lower[k], upper[k]);
    if (x[k] <= 0.0) continue;
    seeded = true;
    result.start += fmt::format("{}started from {} {:.4f} s (the real closed loop's {} minus the base replay's, median "
                                "over {} axis fits)",
                                result.start.empty() ? "" : "; ", ToString(p), x[k],
                                p == LoopParameter::kReferenceLag ? "tau" : "dead time", gaps.size());
  }

  struct Context {
    std::function<double(const std::vector<double>&)> f;
  } ctx;
  std::vector<double> best_so_far = {first.cost};
  ctx.f = [&](const std::vector<double>& v) {
    robot.loop = loop_at(v);
    const Evaluation e = Evaluate(runs, real, config, robot, options, mode);
    ++evaluations;
    result.path.push_back({evaluations, robot.loop, e.cost});
    if (options.progress) options.progress(evaluations, robot.loop, e.cost);
    const double cost = e.cost;
    if (cost < best_cost) {
      best_cost = cost;
      best_x = v;
      best = e;
    }
    best_so_far.push_back(best_cost);
    // Settled: the last kStallWindow evaluations lowered the best cost by less than kStallGain of
    // the starting cost (the replays' noise is about that size; the simplex would go on probing).
    const std::size_t m = best_so_far.size();
    if (m >= kMinEvaluations && best_so_far[m - 1 - kStallWindow] - best_cost < kStallGain * result.cost_before) {
      throw nlopt::forced_stop();
    }
    return cost;
  };
  if (options.max_evaluations > 1) {
    // Subplex: derivative-free and tolerant of the small discontinuities that a physics
    // simulation's contact events put into the cost.
    nlopt::opt opt(nlopt::LN_SBPLX, static_cast<unsigned>(n));
    opt.set_lower_bounds(lower);
    opt.set_upper_bounds(upper);
    std::vector<double> step(n);
    for (std::size_t k = 0; k < n; ++k) step[k] = (seeded ? 0.1 : 0.25) * (upper[k] - lower[k]);
    opt.set_initial_step(step);
    opt.set_maxeval(options.max_evaluations - 1);
    opt.set_xtol_abs(0.002);  // 2 ms: a fifth of a wheel period
    // Or the cost settled: its relative change below 0.2 % (the replays' contact events put noise
    // of that order into it, so a finer stop only spends evaluations).
    opt.set_ftol_rel(kCostTolerance);
    opt.set_min_objective(
        [](const std::vector<double>& v, std::vector<double>& /*grad*/, void* data) {
          return static_cast<Context*>(data)->f(v);
        },
        &ctx);
    double value = 0.0;
    std::vector<double> xs = x;
    try {
      const nlopt::result r = opt.optimize(xs, value);
      if (r == nlopt::MAXEVAL_REACHED) {
        // Whether the limit cut a search that was still going: the best cost at three quarters
        // of the evaluations against the final best.
        const std::size_t at = result.path.size() * 3 / 4;
        double earlier = result.path.front().cost;
        for (std::size_t i = 0; i < at && i < result.path.size(); ++i) earlier = std::min(earlier, result.path[i].cost);
        // As a share of the starting cost (the best cost itself may be near zero).
        const double gain = result.cost_before > 0.0 ? (earlier - best_cost) / result.cost_before : 0.0;
        const std::size_t last = result.path.size() - at;
        result.message = gain <= 1e-3
                             ? fmt::format("stopped at the evaluation limit ({}), settled: the last {} evaluation{} "
                                           "lowered the cost by {:.2g} % of its starting value (parameters not yet within 2 ms)",
                                           evaluations, last, last == 1 ? "" : "s", 100.0 * gain)
                             : fmt::format("stopped at the evaluation limit ({}) while still improving: the last {} "
                                           "evaluation{} lowered the cost by {:.2g} % of its starting value; raise --max-evaluations",
                                           evaluations, last, last == 1 ? "" : "s", 100.0 * gain);
      } else {
        result.message = r == nlopt::XTOL_REACHED   ? "converged (parameters within 2 ms)"
                         : r == nlopt::FTOL_REACHED ? "converged (the cost changed by less than 0.2 %)"
                                                    : "converged";
      }
    } catch (const std::invalid_argument&) {
      throw;
    } catch (const nlopt::forced_stop&) {
      result.message = fmt::format("converged (settled: the last {} evaluations lowered the cost by less than {:.2g} % "
                                   "of its starting value)",
                                   kStallWindow, 100.0 * kStallGain);
    } catch (const std::exception& e) {
      result.message = std::string("the search stopped early: ") + e.what();
    }
  } else {
    result.message = "no search (max_evaluations = 1)";
  }
  result.evaluations = evaluations;
  result.after = loop_at(best_x);
  result.robot = base;
  result.robot.loop = result.after;
  result.cost_after = best_cost;

  // What the runs determine at the solution: one more replay of every run per parameter, a step of
  // 10 ms inward from a bound.
  if (options.max_evaluations > 1) {
    auto residuals = [&](const Evaluation& e) {
      std::vector<double> r;
      for (std::size_t i = 0; i < runs.size(); ++i) {
        const std::vector<double> ri = RunResiduals(real[i], e.sim[i], e.completed[i]);
        r.insert(r.end(), ri.begin(), ri.end());
      }
      return r;
    };
    const std::vector<double> r0 = residuals(best);
    const std::size_t m = r0.size();
    std::vector<std::vector<double>> J(n, std::vector<double>(m));
    std::vector<double> h(n);
    for (std::size_t k = 0; k < n; ++k) {
      constexpr double kStep = 0.01;
      h[k] = best_x[k] + kStep <= upper[k] ? kStep : -kStep;
      std::vector<double> xk = best_x;
      xk[k] += h[k];
      robot.loop = loop_at(xk);
      const std::vector<double> rk = residuals(Evaluate(runs, real, config, robot, options, mode));
      for (std::size_t j = 0; j < m; ++j) J[k][j] = (rk[j] - r0[j]) / h[k];
    }
    double ssr = 0.0;
    for (double v : r0) ssr += v * v;
    const double s2 = ssr / std::max<double>(1.0, static_cast<double>(m) - static_cast<double>(n));
    Eigen::MatrixXd jac(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(n));
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t j = 0; j < m; ++j) jac(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(k)) = J[k][j];
    }
    const Eigen::MatrixXd cov = fit_support::Covariance(jac, 1.0);  // times s2 below
    for (std::size_t k = 0; k < n; ++k) {
      const auto ik = static_cast<Eigen::Index>(k);
      LoopParameterFit f;
      f.parameter = options.parameters[k];
      f.value = best_x[k];
      f.sigma = cov(ik, ik) >= fit_support::kUndetermined ? std::numeric_limits<double>::infinity()
                                                          : std::sqrt(std::max(0.0, s2 * cov(ik, ik)));
      f.lo = std::max(lower[k], f.value - common::kZ95 * f.sigma);
      f.hi = std::min(upper[k], f.value + common::kZ95 * f.sigma);
      f.at_lower = f.value <= lower[k] + 1e-6;
      f.at_upper = f.value >= upper[k] - 1e-6;
      f.determined = f.sigma <= 0.25 * (upper[k] - lower[k]);
      result.fits.push_back(f);
    }
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t b = a + 1; b < n; ++b) {
        const auto ia = static_cast<Eigen::Index>(a), ib = static_cast<Eigen::Index>(b);
        if (!std::isfinite(result.fits[a].sigma) || !std::isfinite(result.fits[b].sigma)) continue;
        const double c = cov(ia, ib) / std::sqrt(cov(ia, ia) * cov(ib, ib));
        if (std::isfinite(c) && std::abs(c) > 0.9) {
          result.confounded.push_back(fmt::format("{} and {} (correlation {:+.2f}: the runs determine a "
                                                  "combination of the two better than either)",
                                                  ToString(options.parameters[a]), ToString(options.parameters[b]), c));
        }
      }
    }
    evaluations += static_cast<int>(n);
    result.evaluations = evaluations;
  }

  const Evaluation& last = best;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    CalibrationRun c;
    c.experiment = runs[i].experiment;
    c.file = runs[i].file;
    c.trajectory = runs[i].trajectory;
    c.speed = runs[i].speed;
    c.window = runs[i].window;
    c.real = real[i].metrics;
    c.before = first.sim[i].metrics;
    c.after = last.sim[i].metrics;
    c.cost_before = first.run_costs[i];
    c.cost_after = last.run_costs[i];
    result.runs.push_back(c);
  }
  return result;
}

std::vector<CurvePrediction> CompareCurves(const std::vector<RecordedRun>& runs,
                                           const std::vector<TrackingMetrics>& real,
                                           const std::vector<TrackingMetrics>& sim) {
  std::vector<CurveSample> real_samples, sim_samples;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    real_samples.push_back({runs[i].trajectory, runs[i].speed, runs[i].window, real[i].e_h, real[i].e_h_paper});
    sim_samples.push_back({runs[i].trajectory, runs[i].speed, runs[i].window, sim[i].e_h, sim[i].e_h_paper});
  }
  const std::vector<ScoreCurve> rc = BuildCurves(real_samples);
  const std::vector<ScoreCurve> sc = BuildCurves(sim_samples);
  std::vector<CurvePrediction> out;
  for (std::size_t c = 0; c < rc.size(); ++c) {
    CurvePrediction p;
    p.trajectory = rc[c].trajectory;
    p.speed = rc[c].speed;
    p.real = rc[c].points;
    p.sim = sc[c].points;  // the same grouping: the same runs in the same order
    p.real_optimal_M = rc[c].optimal_M_paper;
    p.sim_optimal_M = sc[c].optimal_M_paper;
    std::vector<double> errors;
    for (std::size_t k = 0; k < p.real.size(); ++k) {
      const double e = std::abs(p.sim[k].e_h_paper - p.real[k].e_h_paper) / p.real[k].e_h_paper;
      errors.push_back(e);
      if (p.real[k].M == p.real_optimal_M) {
        p.real_at_optimum = p.real[k].e_h_paper;
        p.sim_at_optimum = p.sim[k].e_h_paper;
        p.optimum_error = e;
      }
    }
    p.median_curve_error = common::Median(errors);
    out.push_back(std::move(p));
  }
  return out;
}

PredictionResult PredictRuns(const std::vector<RecordedRun>& runs, const ControllerConfig& config,
                             const plant::RobotDescription& robot, const CalibrationOptions& options) {
  if (runs.empty()) throw std::invalid_argument("predict: no trajectory runs");
  ValidateControllerConfig(config);
  robot.Validate();
  CheckRunsMatchController(runs, config, options.period_tolerance);
  const control::FeedForwardMode mode = ModeOf(config, options);
  PredictionResult out;
  out.real.resize(runs.size());
  common::ParallelFor(runs.size(), options.threads, [&](std::size_t i) { out.real[i] = ScoreRun(runs[i]); });
  out.sim = Evaluate(runs, out.real, config, robot, options, mode).sim;
  std::vector<TrackingMetrics> a, b;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    a.push_back(out.real[i].metrics);
    b.push_back(out.sim[i].metrics);
  }
  out.curves = CompareCurves(runs, a, b);
  return out;
}

}  // namespace omnitune::evaluation
