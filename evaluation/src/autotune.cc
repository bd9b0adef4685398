#include "omnitune/evaluation/autotune.h"

#include <fmt/format.h>
#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "omnitune/tuning/bessel_pd.h"
#include "omnitune/tuning/feedforward.h"
#include "omnitune/tuning/margins.h"
#include "omnitune/common/parallel.h"

namespace omnitune::evaluation {

void AutotuneOptions::Validate() const {
  if (cases.empty()) throw std::invalid_argument("autotune: no validation cases");
  if (!(min_window > 0.0) || !(max_window > min_window)) {
    throw std::invalid_argument("autotune: window bounds must satisfy 0 < --min-window < --max-window");
  }
  // The controller's feedforward.time_window is in (0, 10] s; 1e300 s was searched.
  if (!(min_window >= 1e-3 && max_window <= 10.0)) {
    throw std::invalid_argument(fmt::format("autotune: --min-window {} s, --max-window {} s: expected time windows "
                                            "within [0.001, 10] s", min_window, max_window));
  }
  if (max_evaluations <= 0 || max_evaluations > 10000) {
    throw std::invalid_argument(fmt::format("autotune: --max-evaluations: found {}, expected 1 to 10000",
                                            max_evaluations));
  }
  if (!(xtol_rel > 0.0)) throw std::invalid_argument("autotune: xtol_rel must be > 0");
  if (!(max_lead > 0.0 && max_lead <= 1.0)) throw std::invalid_argument("autotune: --max-lead must be in (0, 1] s");
  // A start outside the search's bounds was clamped to them without a word.
  if (!(lead_start == -1.0 || (lead_start >= 0.0 && lead_start <= max_lead))) {
    throw std::invalid_argument(fmt::format("autotune: --lead-start: found {} s, expected a lead in [0, {}] s "
                                            "(--max-lead) or -1 (the default)", lead_start, max_lead));
  }
  if (!(max_ms == 0.0 || (max_ms > 1.0 && max_ms <= 100.0))) {
    throw std::invalid_argument(fmt::format("autotune: --max-ms: found {}, expected a bound in (1, 100] (or 0: the "
                                            "controller's margins.max_ms)", max_ms));
  }
  if (!(max_saturation > 0.0 && max_saturation <= 1.0)) {
    throw std::invalid_argument("autotune: --max-saturation must be in (0, 1]");
  }
  if (draws < 0 || draws > 64) {
    throw std::invalid_argument(fmt::format("autotune: --draws: found {}, expected 0 to 64", draws));
  }
  if (draws > 0) spread.Validate();
}

ControllerConfig Retune(const ControllerConfig& config, double settling_time, double time_window) {
  ControllerConfig out = config;
  BesselPdOptions pd;
  pd.settling_time = settling_time;
  pd.period = config.pose.period;
  const auto& names = control::kAxisNames;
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
  out.settings.feedforward_lead = lead;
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

// The plants of the objective: the nominal robot, then the drawn ones, each with its seed.
struct Plants {
  std::vector<plant::RobotDescription> robots;
  std::vector<std::uint64_t> seeds;
};

Plants MakePlants(const plant::RobotDescription& robot, const AutotuneOptions& options) {
  Plants p;
  p.robots.push_back(robot);
  p.seeds.push_back(options.validation.seed);
  for (int d = 0; d < options.draws; ++d) {
    const PlantDraw draw = DrawPlant(options.spread, options.draw_seed, static_cast<std::size_t>(d));
    p.robots.push_back(ApplyDraw(robot, draw));
    p.seeds.push_back(draw.seed);
  }
  return p;
}

// Run k of an evaluation: case k % cases on plant k / cases (the nominal runs come first).
ValidationResult RunOne(const ControllerConfig& config, const Plants& plants, const AutotuneOptions& options,
                        std::size_t k) {
  const std::size_t n = options.cases.size();
  ValidationCase c = options.cases[k % n];
  c.window = 0;  // from the configuration's time window
  ValidationOptions vo = options.validation;
  vo.seed = plants.seeds[k / n];
  return RunValidation(config, plants.robots[k / n], c, vo);
}

std::vector<ValidationResult> RunAll(const ControllerConfig& config, const Plants& plants,
                                     const AutotuneOptions& options) {
  // The slowest runs (the lowest speeds take longest) start first, so that the last worker to
  // finish is not left with a long run alone; each run writes its own slot, in case order.
  const std::size_t n = options.cases.size();
  std::vector<std::size_t> order(n * plants.robots.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return options.cases[a % n].speed < options.cases[b % n].speed;
  });
  std::vector<ValidationResult> runs(order.size());
  common::ParallelFor(order.size(), options.threads,
                      [&](std::size_t k) { runs[order[k]] = RunOne(config, plants, options, order[k]); });
  return runs;
}

struct Search {
  const ControllerConfig* start = nullptr;
  const Plants* plants = nullptr;
  const AutotuneOptions* options = nullptr;
  double max_ms = 2.0;
  int settling_index = -1, lead_index = -1;  // positions in x (-1: not searched)
  int evaluations = 0;
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_x;
  std::vector<ValidationResult> best_runs;  // the runs of best_x (no second simulation)
  // Runs already simulated, by what determines them: the settling time, the lead and the M of
  // every case (the time window acts only through the rounded M, so the windows of one
  // plateau give the same runs, which the local search would otherwise simulate again).
  std::map<std::tuple<double, double, std::vector<int>>, std::vector<ValidationResult>> cache;
  std::tuple<double, double, std::vector<int>> Key(const ControllerConfig& c) const {
    std::vector<int> m;
    for (const ValidationCase& vc : options->cases) m.push_back(WindowForSpeed(c, vc.speed));
    return {c.pose.settling_time, c.settings.feedforward_lead, m};
  }
  std::vector<AutotuneResult::Step> path;

  double Settling(const std::vector<double>& x) const {
    return settling_index >= 0 ? x[static_cast<std::size_t>(settling_index)] : start->pose.settling_time;
  }
  double Lead(const std::vector<double>& x) const {
    return lead_index >= 0 ? x[static_cast<std::size_t>(lead_index)] : start->settings.feedforward_lead;
  }
};

// The configuration of a point, or the reason it is rejected before any simulation.
struct Candidate {
  ControllerConfig config;
  std::string note;  // non-empty: rejected (value 1e6)
};

Candidate MakeCandidate(const Search& s, const std::vector<double>& x) {
  Candidate c;
  try {
    c.config = Retune(*s.start, s.Settling(x), x[0], s.Lead(x));
    const double ms = WorstPoseMs(c.config);
    if (!(ms <= s.max_ms)) c.note = "pose-loop Ms " + std::to_string(ms) + " above the bound";
  } catch (const std::invalid_argument& e) {
    c.note = e.what();  // an infeasible point inside the box: worst value, the search moves on
  }
  return c;
}

// Books one evaluated point: its value from its runs (empty: rejected with `note`), the path
// and the best so far.
double Record(Search& s, const std::vector<double>& x, std::vector<ValidationResult> runs, std::string note,
              bool simulated) {
  ++s.evaluations;
  double value = 1e6;
  if (!runs.empty()) {
    const double saturation = MeanSaturation(runs);
    value = MeanHeuristic(runs);
    if (saturation > s.options->max_saturation) {
      // Above the cap: rejected, with a slope towards feasibility.
      value = 1e3 * (1.0 + saturation);
      note = "saturation " + std::to_string(saturation) + " above the cap";
    }
  }
  s.path.push_back({x[0], s.Settling(x), s.Lead(x), value, note, simulated});
  if (s.options->progress) s.options->progress(static_cast<int>(s.path.size()), value);
  if (value < s.best) {
    s.best = value;
    s.best_x = x;
    s.best_runs = std::move(runs);
  }
  return value;
}

double Objective(const std::vector<double>& x, std::vector<double>& /*grad*/, void* data) {
  auto* s = static_cast<Search*>(data);
  Candidate c = MakeCandidate(*s, x);
  std::vector<ValidationResult> runs;
  bool simulated = false;
  if (c.note.empty()) {
    const auto key = s->Key(c.config);
    if (auto it = s->cache.find(key); it != s->cache.end()) {
      runs = it->second;
    } else {
      try {
        runs = RunAll(c.config, *s->plants, *s->options);
        simulated = true;
        s->cache.emplace(key, runs);
      } catch (const std::invalid_argument& e) {
        c.note = e.what();
      }
    }
  }
  return Record(*s, x, std::move(runs), c.note, simulated);
}

// Evaluates several points at once: every (point, case) run in one parallel loop, the slowest
// runs first, so that all cores stay busy (one point alone has only as many runs as cases).
// Booked in the order of `points`, so the result does not depend on the thread count.
void EvaluateBatch(Search& s, const std::vector<std::vector<double>>& points) {
  std::vector<Candidate> candidates;
  for (const auto& x : points) candidates.push_back(MakeCandidate(s, x));
  const std::vector<ValidationCase>& cases = s.options->cases;
  // A point whose runs are known (cached, or an earlier point of the batch) is not simulated.
  std::vector<std::size_t> same_as(points.size(), points.size());
  for (std::size_t p = 0; p < points.size(); ++p) {
    if (!candidates[p].note.empty()) continue;
    const auto key = s.Key(candidates[p].config);
    for (std::size_t q = 0; q < p; ++q) {
      if (candidates[q].note.empty() && same_as[q] == points.size() && s.Key(candidates[q].config) == key) {
        same_as[p] = q;
        break;
      }
    }
  }
  const std::size_t per_point = cases.size() * s.plants->robots.size();
  std::vector<std::pair<std::size_t, std::size_t>> jobs;  // (point, run: case on a plant)
  for (std::size_t p = 0; p < points.size(); ++p) {
    if (!candidates[p].note.empty() || same_as[p] < points.size() || s.cache.count(s.Key(candidates[p].config))) {
      continue;
    }
    for (std::size_t c = 0; c < per_point; ++c) jobs.emplace_back(p, c);
  }
  std::stable_sort(jobs.begin(), jobs.end(), [&](const auto& a, const auto& b) {
    return cases[a.second % cases.size()].speed < cases[b.second % cases.size()].speed;
  });
  std::vector<std::vector<ValidationResult>> runs(points.size());
  std::vector<bool> simulated(points.size(), false);
  for (const auto& job : jobs) {
    if (!simulated[job.first]) runs[job.first].resize(per_point);
    simulated[job.first] = true;
  }
  std::vector<std::vector<std::string>> failure(points.size(), std::vector<std::string>(per_point));
  common::ParallelFor(jobs.size(), s.options->threads, [&](std::size_t k) {
    const auto [p, c] = jobs[k];
    try {
      runs[p][c] = RunOne(candidates[p].config, *s.plants, *s.options, c);
    } catch (const std::invalid_argument& e) {
      failure[p][c] = e.what();  // each job writes its own slot
    }
  });
  for (std::size_t p = 0; p < points.size(); ++p) {
    std::string note = candidates[p].note;
    for (const std::string& f : failure[p]) {
      if (f.empty()) continue;
      note = f;  // the first failing case, in case order
      runs[p].clear();
      simulated[p] = false;
      break;
    }
    if (note.empty()) {
      const auto key = s.Key(candidates[p].config);
      if (simulated[p]) {
        s.cache.emplace(key, runs[p]);
      } else if (same_as[p] < points.size() && note.empty() && !runs[same_as[p]].empty()) {
        runs[p] = runs[same_as[p]];
      } else if (auto it = s.cache.find(key); it != s.cache.end()) {
        runs[p] = it->second;
      }
    }
    Record(s, points[p], std::move(runs[p]), note, simulated[p]);
  }
}

}  // namespace

AutotuneResult Autotune(const ControllerConfig& config, const plant::RobotDescription& robot,
                        const AutotuneOptions& options) {
  options.Validate();
  AutotuneResult result;
  const Plants plants = MakePlants(robot, options);
  const std::vector<ValidationResult> initial_runs = RunAll(config, plants, options);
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
                         : config.settings.feedforward_lead > 0.0 ? config.settings.feedforward_lead
                                                                  : known;
    x.push_back(std::clamp(start, 0.0, options.max_lead));
    lb.push_back(0.0);
    ub.push_back(options.max_lead);
    step.push_back(0.25 * options.max_lead);
  }
  AutotuneOptions opts = options;
  opts.search_settling_time = search_settling;
  search.start = &config;
  search.plants = &plants;
  search.options = &opts;
  search.max_ms = options.max_ms > 0.0 ? options.max_ms : (config.margins ? config.margins->max_ms : 2.0);
  search.best = result.initial_objective;
  search.best_x.clear();

  // Stage 1: the time window on a grid (at the starting settling time and lead), all points in
  // one parallel batch. The objective is flat between the windows at which some M changes
  // (M is rounded), which strands a local search on a plateau; the grid sees the whole range.
  int local_budget = options.max_evaluations;
  const int grid = std::min(options.grid_points, options.max_evaluations / 2);
  if (grid >= 2) {
    std::vector<std::vector<double>> points;
    for (int k = 0; k < grid; ++k) {
      std::vector<double> p = x;
      p[0] = options.min_window + (options.max_window - options.min_window) * k / (grid - 1);
      points.push_back(p);
    }
    EvaluateBatch(search, points);
    local_budget -= grid;
    if (!search.best_x.empty()) x[0] = search.best_x[0];
    step[0] = 0.5 * (options.max_window - options.min_window) / (grid - 1);
  }

  // Stage 2: Subplex from the best point, over every searched variable.
  nlopt::opt opt(nlopt::LN_SBPLX, static_cast<unsigned>(x.size()));
  opt.set_lower_bounds(lb);
  opt.set_upper_bounds(ub);
  opt.set_min_objective(Objective, &search);
  opt.set_maxeval(std::max(local_budget, 1));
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
    result.lead = config.settings.feedforward_lead;
    result.objective = result.initial_objective;
    if (result.message.empty()) result.message = "no better configuration found near the starting one";
  }
  // The runs of the result are those of its evaluation (or of the starting point): the
  // simulation is deterministic, so running them again would give the same numbers.
  const bool improved = result.status == AutotuneResult::Status::kImproved;
  std::vector<ValidationResult> all = improved ? std::move(search.best_runs) : initial_runs;
  result.saturation = MeanSaturation(all);
  const std::size_t n = options.cases.size();
  if (options.draws > 0 && all.size() > n) {
    const std::vector<ValidationResult> drawn(all.begin() + static_cast<std::ptrdiff_t>(n), all.end());
    result.drawn_objective = MeanHeuristic(drawn);
  }
  all.resize(n);  // the nominal runs are the first
  result.runs = std::move(all);
  result.nominal_objective = MeanHeuristic(result.runs);
  result.worst_pose_ms = WorstPoseMs(result.config);
  const int per_point = static_cast<int>(n * plants.robots.size());
  int simulated = per_point;  // the starting point
  for (const auto& visited : search.path) {
    if (visited.simulated) simulated += per_point;
  }
  result.simulations = simulated;
  return result;
}

}  // namespace omnitune::evaluation
