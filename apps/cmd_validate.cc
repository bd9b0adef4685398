// omnitune validate / sweep / autotune: the tuned controller on simulated trajectory runs.
#include <fmt/format.h>

#include <iostream>

#include "common.h"
#include "omnitune/plant/robot.h"
#include "omnitune/tuning/autotune.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/validation.h"

namespace omnitune::app {

namespace {

// Options shared by validate, sweep and autotune.
struct RunOptions {
  std::string controller, robot, output, plant = "bullet", feedforward;
  std::vector<std::string> trajectories = {"square", "square-th", "eight"};
  std::vector<double> speeds = {0.5, 0.75, 1.0};
  std::uint64_t seed = 1;
};

void AddRunOptions(CLI::App* sub, RunOptions& o) {
  sub->add_option("--controller", o.controller, "Controller configuration (omnitune-controller/1 YAML)")->required();
  sub->add_option("--robot", o.robot, "Robot description (omnitune-robot/1 YAML; default: the built-in 5DPO robot)");
  sub->add_option("--trajectory", o.trajectories, "Reference trajectories: square, square-th, eight")
      ->delimiter(',')->capture_default_str();
  sub->add_option("--speeds", o.speeds, "Nominal speeds [m/s]")->delimiter(',')->capture_default_str();
  sub->add_option("--plant", o.plant, "Simulated plant")->check(CLI::IsMember({"bullet", "ideal"}))->capture_default_str();
  sub->add_option("--feedforward", o.feedforward, "Feed-forward mode (default: the configuration's)")
      ->check(CLI::IsMember({"full", "velocity", "none", "paper"}));
  sub->add_option("--seed", o.seed, "Seed of the plant's random draws")->capture_default_str();
}

struct Loaded {
  tuning::ControllerConfig config;
  plant::RobotDescription robot;
  std::vector<tuning::ValidationCase> cases;
  tuning::ValidationOptions options;
};

Loaded Load(const RunOptions& o) {
  RequireFile(o.controller, "--controller");
  Loaded l;
  l.config = tuning::ReadControllerConfig(o.controller);
  if (!o.robot.empty()) RequireFile(o.robot, "--robot");
  l.robot = o.robot.empty() ? plant::Default5dpoRobot() : plant::LoadRobot(o.robot);
  control::FeedForwardMode mode = control::FeedForwardMode::kFull;
  const std::string mode_name = o.feedforward.empty() ? l.config.feedforward.mode : o.feedforward;
  if (!control::ParseFeedForwardMode(mode_name.c_str(), &mode)) {
    throw std::invalid_argument("feedforward.mode: unknown mode '" + mode_name + "'");
  }
  for (const auto& name : o.trajectories) {
    for (double speed : o.speeds) {
      if (!(speed > 0.0)) throw std::invalid_argument("--speeds: " + std::to_string(speed) + " m/s, expected > 0");
      tuning::ValidationCase c;
      c.shape = tuning::ParseReferenceShape(name);
      c.speed = speed;
      c.feedforward = mode;
      l.cases.push_back(c);
    }
  }
  l.options.bullet = o.plant == "bullet";
  l.options.seed = o.seed;
  return l;
}

nlohmann::json RunJson(const tuning::ValidationResult& r, const std::string& plant) {
  const auto& m = r.metrics;
  return {{"trajectory", tuning::ToString(r.run.shape)},
          {"speed", r.run.speed},
          {"M", r.window},
          {"feedforward", control::ToString(r.run.feedforward)},
          {"plant", plant},
          {"completed", r.completed},
          {"duration", r.duration},
          {"saturated_fraction", r.saturated_fraction},
          {"metrics",
           {{"e_d_avg", m.e_d_avg}, {"e_d_max", m.e_d_max}, {"e_t_avg", m.e_t_avg}, {"e_t_max", m.e_t_max},
            {"e_t_point_avg", m.e_t_point_avg}, {"e_t_point_max", m.e_t_point_max},
            {"e_theta_avg_deg", m.e_theta_avg_deg}, {"e_theta_max_deg", m.e_theta_max_deg},
            {"e_h", m.e_h}, {"e_h_paper", m.e_h_paper}, {"samples", m.samples}}}};
}

void PrintRuns(const std::vector<tuning::ValidationResult>& runs) {
  std::cout << fmt::format("{:<10} {:>5} {:>3} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}\n", "trajectory",
                           "speed", "M", "e_d_avg", "e_d_max", "e_t_avg", "e_t_max", "th_avg", "th_max", "e_h",
                           "e_h_pap");
  for (const auto& r : runs) {
    const auto& m = r.metrics;
    std::cout << fmt::format("{:<10} {:>5.2f} {:>3} {:>8.4f} {:>8.4f} {:>8.4f} {:>8.4f} {:>8.2f} {:>8.2f} {:>8.3f} {:>8.3f}{}\n",
                             tuning::ToString(r.run.shape), r.run.speed, r.window, m.e_d_avg, m.e_d_max, m.e_t_avg,
                             m.e_t_max, m.e_theta_avg_deg, m.e_theta_max_deg, m.e_h, m.e_h_paper,
                             r.completed ? "" : "  (did not finish)");
  }
}

void Emit(const GlobalOptions& g, const nlohmann::json& doc, const std::string& output) {
  if (!output.empty()) WriteFileAtomic(output, doc.dump(2) + "\n");
  if (g.json) PrintJson(doc);
}

}  // namespace

void RegisterValidate(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("validate", "Tracking metrics of the tuned controller on simulated trajectory runs");
  struct Opts : RunOptions {
    double max_distance = 0.25;
    double max_e_h = 0.0;
  };
  auto o = std::make_shared<Opts>();
  AddRunOptions(sub, *o);
  sub->add_option("-o,--output", o->output, "Validation report (omnitune-validation/1 JSON)");
  sub->add_option("--max-distance-error", o->max_distance, "Acceptance: largest e_d,max [m] of any run")
      ->capture_default_str();
  sub->add_option("--max-e-h", o->max_e_h, "Acceptance: largest e_h of any run (0: not checked)");
  reg.Add(sub, [o, &reg]() -> int {
    const Loaded l = Load(*o);
    nlohmann::json doc = {{"format", "omnitune-validation/1"}, {"controller", o->controller},
                          {"robot", l.robot.name}, {"runs", nlohmann::json::array()}};
    std::vector<tuning::ValidationResult> runs;
    std::vector<std::string> failures;
    for (const auto& c : l.cases) {
      Note(reg.global, fmt::format("validate: {} at {} m/s", tuning::ToString(c.shape), c.speed));
      runs.push_back(tuning::RunValidation(l.config, l.robot, c, l.options));
      const auto& r = runs.back();
      doc["runs"].push_back(RunJson(r, o->plant));
      const std::string label = fmt::format("{} at {} m/s", tuning::ToString(c.shape), c.speed);
      if (!r.completed) failures.push_back(label + ": did not finish");
      if (r.metrics.e_d_max > o->max_distance) {
        failures.push_back(fmt::format("{}: e_d,max = {:.3f} m > {:.3f} m", label, r.metrics.e_d_max, o->max_distance));
      }
      if (o->max_e_h > 0.0 && r.metrics.e_h > o->max_e_h) {
        failures.push_back(fmt::format("{}: e_h = {:.2f} > {:.2f}", label, r.metrics.e_h, o->max_e_h));
      }
    }
    doc["accepted"] = failures.empty();
    doc["failures"] = failures;
    Emit(reg.global, doc, o->output);
    if (!reg.global.json) PrintRuns(runs);
    for (const auto& f : failures) Warn(f);
    return failures.empty() ? kExitOk : kExitRejected;
  });
}

void RegisterSweep(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("sweep", "Tracking metrics over window sizes M and speeds (the paper's Fig. 11)");
  struct Opts : RunOptions {
    int m_min = 3, m_max = 22;
  };
  auto o = std::make_shared<Opts>();
  AddRunOptions(sub, *o);
  sub->add_option("-o,--output", o->output, "Sweep report (omnitune-sweep/1 JSON)");
  sub->add_option("--m-min", o->m_min, "Smallest window size M")->capture_default_str();
  sub->add_option("--m-max", o->m_max, "Largest window size M")->capture_default_str();
  reg.Add(sub, [o, &reg]() -> int {
    const Loaded l = Load(*o);
    if (o->m_min < control::kMinWindow || o->m_max > control::kMaxWindow || o->m_max < o->m_min) {
      throw std::invalid_argument(fmt::format("--m-min/--m-max: [{}, {}], expected {} <= m-min <= m-max <= {}",
                                              o->m_min, o->m_max, control::kMinWindow, control::kMaxWindow));
    }
    nlohmann::json doc = {{"format", "omnitune-sweep/1"}, {"controller", o->controller},
                          {"runs", nlohmann::json::array()}, {"best", nlohmann::json::array()}};
    std::vector<tuning::ValidationResult> best_runs;
    for (auto c : l.cases) {
      tuning::ValidationResult best;
      best.metrics.e_h = std::numeric_limits<double>::infinity();
      for (int m = o->m_min; m <= o->m_max; ++m) {
        c.window = m;
        const auto r = tuning::RunValidation(l.config, l.robot, c, l.options);
        doc["runs"].push_back(RunJson(r, o->plant));
        if (r.completed && r.metrics.e_h < best.metrics.e_h) best = r;
      }
      Note(reg.global, fmt::format("sweep: {} at {} m/s: best M = {}", tuning::ToString(c.shape), c.speed, best.window));
      doc["best"].push_back({{"trajectory", tuning::ToString(c.shape)}, {"speed", c.speed}, {"M", best.window},
                             {"time_window", best.window * l.config.feedforward.point_spacing / c.speed},
                             {"e_h", best.metrics.e_h}});
      best_runs.push_back(best);
    }
    Emit(reg.global, doc, o->output);
    if (!reg.global.json) {
      std::cout << "best window per trajectory and speed:\n";
      PrintRuns(best_runs);
    }
    return kExitOk;
  });
}

void RegisterAutotune(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("autotune", "Search the settling time and feed-forward window (NLopt) for better tracking");
  struct Opts : RunOptions {
    int max_evaluations = 30;
    double min_window = 0.1, max_window = 1.0;
    bool window_only = false;
  };
  auto o = std::make_shared<Opts>();
  AddRunOptions(sub, *o);
  sub->add_option("-o,--output", o->output, "Improved controller configuration (YAML)");
  sub->add_option("--max-evaluations", o->max_evaluations, "Largest number of objective evaluations")->capture_default_str();
  sub->add_option("--min-window", o->min_window, "Smallest time window [s]")->capture_default_str();
  sub->add_option("--max-window", o->max_window, "Largest time window [s]")->capture_default_str();
  sub->add_flag("--window-only", o->window_only, "Keep the settling time; search the time window only");
  reg.Add(sub, [o, &reg]() -> int {
    const Loaded l = Load(*o);
    tuning::AutotuneOptions opts;
    opts.cases = l.cases;
    opts.validation = l.options;
    opts.max_evaluations = o->max_evaluations;
    opts.min_window = o->min_window;
    opts.max_window = o->max_window;
    opts.search_settling_time = !o->window_only;
    const tuning::AutotuneResult r = tuning::Autotune(l.config, l.robot, opts);
    Note(reg.global, fmt::format("autotune: {} evaluations, mean e_h {:.3f} -> {:.3f}", r.evaluations,
                                 r.initial_objective, r.objective));
    if (!o->output.empty()) WriteFileAtomic(o->output, tuning::WriteControllerYaml(r.config));
    if (reg.global.json) {
      std::cout << tuning::WriteControllerJson(r.config);
    } else {
      std::cout << fmt::format("settling time {:.3f} s, time window {:.3f} s: mean e_h {:.3f} (was {:.3f})\n",
                               r.settling_time, r.time_window, r.objective, r.initial_objective);
      PrintRuns(r.runs);
      if (!r.message.empty()) std::cout << r.message << "\n";
    }
    return kExitOk;
  });
}

}  // namespace omnitune::app
