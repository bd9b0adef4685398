#include "omnitune/tuning/autotune.h"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "omnitune/tuning/bessel_pd.h"
#include "omnitune/tuning/feedforward.h"
#include "omnitune/tuning/parallel.h"

namespace omnitune::tuning {

void AutotuneOptions::Validate() const {
  if (cases.empty()) throw std::invalid_argument("autotune: no validation cases");
  if (!(min_window > 0.0) || !(max_window > min_window)) {
    throw std::invalid_argument("autotune: window bounds must satisfy 0 < --min-window < --max-window");
  }
  if (max_evaluations <= 0) throw std::invalid_argument("autotune: --max-evaluations must be > 0");
  if (!(xtol_rel > 0.0)) throw std::invalid_argument("autotune: xtol_rel must be > 0");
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

namespace {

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
  int evaluations = 0;
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_x;
};

double Objective(const std::vector<double>& x, std::vector<double>& /*grad*/, void* data) {
  auto* s = static_cast<Search*>(data);
  ++s->evaluations;
  const double settling = s->options->search_settling_time ? x[1] : s->start->pose.settling_time;
  double value = 1e6;
  try {
    const ControllerConfig c = Retune(*s->start, settling, x[0]);
    value = MeanHeuristic(RunAll(c, *s->robot, *s->options));
  } catch (const std::invalid_argument&) {
    value = 1e6;  // an infeasible point inside the box: worst value, the search moves on
  }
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
  if (search_settling) {
    x.push_back(std::clamp(config.pose.settling_time, lo + margin, hi - margin));
    lb.push_back(lo + margin);
    ub.push_back(hi - margin);
  }
  AutotuneOptions opts = options;
  opts.search_settling_time = search_settling;
  Search search;
  search.start = &config;
  search.robot = &robot;
  search.options = &opts;
  search.best = result.initial_objective;
  search.best_x.clear();

  nlopt::opt opt(nlopt::LN_SBPLX, static_cast<unsigned>(x.size()));
  opt.set_lower_bounds(lb);
  opt.set_upper_bounds(ub);
  opt.set_min_objective(Objective, &search);
  opt.set_maxeval(options.max_evaluations);
  opt.set_xtol_rel(options.xtol_rel);
  std::vector<double> step = {0.1};
  if (search_settling) step.push_back(0.1 * (hi - lo));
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
  if (!search.best_x.empty() && search.best < result.initial_objective) {
    const double settling = search_settling ? search.best_x[1] : config.pose.settling_time;
    result.config = Retune(config, settling, search.best_x[0]);
    result.status = AutotuneResult::Status::kImproved;
    result.settling_time = settling;
    result.time_window = search.best_x[0];
    result.objective = search.best;
  } else {
    result.config = config;
    result.settling_time = config.pose.settling_time;
    result.time_window = config.feedforward.time_window;
    result.objective = result.initial_objective;
    if (result.message.empty()) result.message = "no better configuration found near the starting one";
  }
  result.runs = RunAll(result.config, robot, options);
  return result;
}

}  // namespace omnitune::tuning
