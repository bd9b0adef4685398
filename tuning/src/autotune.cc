#include "omnitune/tuning/autotune.h"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "omnitune/tuning/bessel_pd.h"
#include "omnitune/tuning/feedforward.h"
#include "omnitune/tuning/margins.h"
#include "omnitune/tuning/parallel.h"

namespace omnitune::tuning {

void AutotuneOptions::Validate() const {
  if (cases.empty()) throw std::invalid_argument("autotune: no validation cases");
  if (!(min_window > 0.0) || !(max_window > min_window)) {
    throw std::invalid_argument("autotune: window bounds must satisfy 0 < --min-window < --max-window");
  }
  if (max_evaluations <= 0) throw std::invalid_argument("autotune: --max-evaluations must be > 0");
  if (!(xtol_rel > 0.0)) throw std::invalid_argument("autotune: xtol_rel must be > 0");
  if (!(max_lead > 0.0 && max_lead <= 1.0)) throw std::invalid_argument("autotune: --max-lead must be in (0, 1] s");
  if (!(max_ms == 0.0 || max_ms > 1.0)) throw std::invalid_argument("autotune: --max-ms must be > 1 (or 0)");
  if (!(max_saturation > 0.0 && max_saturation <= 1.0)) {
    throw std::invalid_argument("autotune: --max-saturation must be in (0, 1]");
  }
}

ControllerConfig Retune(const ControllerConfig& config, double settling_time, double time_window) {
  ControllerConfig out = config;
  BesselPdOptions pd;
  pd.settling_time = settling_time;
  pd.period = config.pose.period;
  const char* names[3] = {"v", "vn", "w"};
  for (std::size_t i = 0; i < 3; ++i) {
    PoseAxisConfig& axis = out.pose.axes[i];
    const BesselPdResult r = TuneBesselPd({axis.K, axis.tau, 0.0}, pd);
    if (r.status != BesselPdResult::Status::kOk) {
      throw std::invalid_argument(std::string("autotune: settling time infeasible for axis ") + names[i] +
                                  ": " + r.message);
    }
    axis.Kc = r.Kc;
    axis.Td = r.Td;
  }
  out.pose.settling_time = settling_time;
  out.feedforward.time_window = time_window;
  for (WindowSize& w : out.feedforward.window_sizes) {
    w.M = FutureWindowSize(time_window, w.speed, out.feedforward.point_spacing);
  }
  out.margins.reset();  // the margins of the old gains no longer apply
  return out;
}

ControllerConfig Retune(const ControllerConfig& config, double settling_time, double time_window, double lead) {
  ControllerConfig out = Retune(config, settling_time, time_window);
  out.runtime.feedforward_lead = lead;
  return out;
}

double WorstPoseMs(const ControllerConfig& config) {
  double worst = 0.0;
  for (const PoseAxisConfig& a : config.pose.axes) {
    const LoopMargins m = ComputeMargins(PosePdLoop({a.K, a.tau, a.L}, a.Kc, a.Td, config.pose.period));
    if (!m.stable) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, m.peak_sensitivity);
  }
  return worst;
}

namespace {

double MeanSaturation(const std::vector<ValidationResult>& runs) {
  double sum = 0.0;
  for (const auto& r : runs) sum += r.saturated_fraction;
  return runs.empty() ? 0.0 : sum / static_cast<double>(runs.size());
}

double MeanHeuristic(const std::vector<ValidationResult>& runs) {
  double sum = 0.0;
  for (const auto& r : runs) sum += r.completed ? r.metrics.e_h : 1e6;
  return sum / static_cast<double>(runs.size());
}

std::vector<ValidationResult> RunAll(const ControllerConfig& config, const plant::RobotDescription& robot,
                                     const AutotuneOptions& options) {
  std::vector<ValidationResult> runs(options.cases.size());
  ParallelFor(options.cases.size(), options.threads, [&](std::size_t i) {
    ValidationCase c = options.cases[i];
    c.window = 0;  // from the configuration's time window
    runs[i] = RunValidation(config, robot, c, options.validation);
  });
  return runs;
}

struct Search {
  const ControllerConfig* start = nullptr;
  const plant::RobotDescription* robot = nullptr;
  const AutotuneOptions* options = nullptr;
  double max_ms = 2.0;
  int settling_index = -1, lead_index = -1;  // positions in x (-1: not searched)
  int evaluations = 0;
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_x;
  std::vector<AutotuneResult::Step> path;

  double Settling(const std::vector<double>& x) const {
    return settling_index >= 0 ? x[static_cast<std::size_t>(settling_index)] : start->pose.settling_time;
  }
  double Lead(const std::vector<double>& x) const {
    return lead_index >= 0 ? x[static_cast<std::size_t>(lead_index)] : start->runtime.feedforward_lead;
  }
};

double Objective(const std::vector<double>& x, std::vector<double>& /*grad*/, void* data) {
  auto* s = static_cast<Search*>(data);
  ++s->evaluations;
  const double settling = s->Settling(x), lead = s->Lead(x);
  double value = 1e6;
  std::string note;
  try {
    const ControllerConfig c = Retune(*s->start, settling, x[0], lead);
    const double ms = WorstPoseMs(c);
    if (!(ms <= s->max_ms)) {
      note = "pose-loop Ms " + std::to_string(ms) + " above the bound";
    } else {
      const std::vector<ValidationResult> runs = RunAll(c, *s->robot, *s->options);
      const double saturation = MeanSaturation(runs);
      value = MeanHeuristic(runs);
      if (saturation > s->options->max_saturation) {
        // Above the cap: rejected, with a slope towards feasibility.
        value = 1e3 * (1.0 + saturation);
        note = "saturation " + std::to_string(saturation) + " above the cap";
      }
    }
  } catch (const std::invalid_argument& e) {
    value = 1e6;  // an infeasible point inside the box: worst value, the search moves on
    note = e.what();
  }
  s->path.push_back({x[0], settling, lead, value, note});
  if (s->options->progress) s->options->progress(static_cast<int>(s->path.size()), value);
  if (value < s->best) {
    s->best = value;
    s->best_x = x;
  }
  return value;
}

}  // namespace

AutotuneResult Autotune(const ControllerConfig& config, const plant::RobotDescription& robot,
                        const AutotuneOptions& options) {
  options.Validate();
  AutotuneResult result;
  const std::vector<ValidationResult> initial_runs = RunAll(config, robot, options);
  result.initial_objective = MeanHeuristic(initial_runs);

  // Settling times every axis can meet.
  double lo = 0.0, hi = std::numeric_limits<double>::infinity();
  BesselPdOptions pd;
  pd.settling_time = config.pose.settling_time;
  pd.period = config.pose.period;
  for (const PoseAxisConfig& a : config.pose.axes) {
    const BesselPdResult r = TuneBesselPd({a.K, a.tau, 0.0}, pd);
    lo = std::max(lo, r.min_settling_time);
    hi = std::min(hi, r.max_settling_time);
  }
  const bool search_settling = options.search_settling_time && hi > lo * 1.02;
  const double margin = 0.01 * (hi - lo);
  std::vector<double> x = {std::clamp(config.feedforward.time_window, options.min_window, options.max_window)};
  std::vector<double> lb = {options.min_window}, ub = {options.max_window};
  std::vector<double> step = {0.1};
  Search search;
  if (search_settling) {
    search.settling_index = static_cast<int>(x.size());
    x.push_back(std::clamp(config.pose.settling_time, lo + margin, hi - margin));
    lb.push_back(lo + margin);
    ub.push_back(hi - margin);
    step.push_back(0.1 * (hi - lo));
  }
  if (options.search_lead) {
    search.lead_index = static_cast<int>(x.size());
    const double known = robot.loop.command_latency + robot.loop.pose_latency + robot.loop.reference_lag;
    const double start = options.lead_start >= 0.0 ? options.lead_start
                         : config.runtime.feedforward_lead > 0.0 ? config.runtime.feedforward_lead
                                                                  : known;
    x.push_back(std::clamp(start, 0.0, options.max_lead));
    lb.push_back(0.0);
    ub.push_back(options.max_lead);
    step.push_back(0.25 * options.max_lead);
  }
  AutotuneOptions opts = options;
  opts.search_settling_time = search_settling;
  search.start = &config;
  search.robot = &robot;
  search.options = &opts;
  search.max_ms = options.max_ms > 0.0 ? options.max_ms : (config.margins ? config.margins->max_ms : 2.0);
  search.best = result.initial_objective;
  search.best_x.clear();

  nlopt::opt opt(nlopt::LN_SBPLX, static_cast<unsigned>(x.size()));
  opt.set_lower_bounds(lb);
  opt.set_upper_bounds(ub);
  opt.set_min_objective(Objective, &search);
  opt.set_maxeval(options.max_evaluations);
  opt.set_xtol_rel(options.xtol_rel);
  opt.set_initial_step(step);
  double minf = 0.0;
  try {
    (void)opt.optimize(x, minf);
  } catch (const nlopt::roundoff_limited&) {
    // the best point so far stands
  } catch (const std::runtime_error& e) {
    result.message = std::string("NLopt stopped: ") + e.what();
  }
  result.evaluations = search.evaluations;
  result.path = search.path;
  if (!search.best_x.empty() && search.best < result.initial_objective) {
    const double settling = search.Settling(search.best_x);
    result.lead = search.Lead(search.best_x);
    result.config = Retune(config, settling, search.best_x[0], result.lead);
    result.status = AutotuneResult::Status::kImproved;
    result.settling_time = settling;
    result.time_window = search.best_x[0];
    result.objective = search.best;
  } else {
    result.config = config;
    result.settling_time = config.pose.settling_time;
    result.time_window = config.feedforward.time_window;
    result.lead = config.runtime.feedforward_lead;
    result.objective = result.initial_objective;
    if (result.message.empty()) result.message = "no better configuration found near the starting one";
  }
  result.runs = RunAll(result.config, robot, options);
  result.saturation = MeanSaturation(result.runs);
  result.worst_pose_ms = WorstPoseMs(result.config);
  result.simulations = static_cast<int>(options.cases.size()) * (result.evaluations + 2);
  return result;
}

}  // namespace omnitune::tuning
