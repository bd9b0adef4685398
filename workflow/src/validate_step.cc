// omnitune validate / sweep / autotune: the tuned controller on simulated trajectory runs.
#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <string>

#include "option_values.h"
#include "omnitune/workflow/context.h"
#include "json_io.h"
#include "omnitune/workflow/commands.h"
#include "omnitune/workflow/montecarlo.h"
#include "omnitune/workflow/steps.h"
#include "omnitune/plant/robot.h"
#include "omnitune/evaluation/autotune.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/evaluation/parallel.h"
#include "omnitune/evaluation/validation.h"

namespace omnitune::workflow {


namespace {

// The table of runs, with units under the names (errors in m, heading in deg, e_h without unit).
void PrintRunsHeader() {
  std::cout << fmt::format("{:<10} {:>5} {:>3} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}\n", "trajectory",
                           "speed", "M", "e_d,avg", "e_d,max", "e_t,avg", "e_t,max", "th,avg", "th,max", "e_h",
                           "e_h,pap");
  std::cout << fmt::format("{:<10} {:>5} {:>3} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}\n", "", "[m/s]", "[pt]",
                           "[m]", "[m]", "[m]", "[m]", "[deg]", "[deg]", "[-]", "[-]");
}


nlohmann::json RunJson(const evaluation::ValidationResult& r, const std::string& plant) {
  const auto& m = r.metrics;
  return {{"trajectory", trajectory::ToString(r.run.shape)},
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

void PrintRuns(const std::vector<evaluation::ValidationResult>& runs) {
  PrintRunsHeader();
  for (const auto& r : runs) {
    const auto& m = r.metrics;
    std::cout << fmt::format("{:<10} {:>5.2f} {:>3} {:>8.4f} {:>8.4f} {:>8.4f} {:>8.4f} {:>8.2f} {:>8.2f} {:>8.3f} {:>8.3f}{}\n",
                             trajectory::ToString(r.run.shape), r.run.speed, r.window, m.e_d_avg, m.e_d_max, m.e_t_avg,
                             m.e_t_max, m.e_theta_avg_deg, m.e_theta_max_deg, m.e_h, m.e_h_paper,
                             r.completed ? "" : "  (did not finish)");
  }
}

// Writes every run's trace as a trajectory_run log (CSV) and a manifest that lists them, so
// that `score`, `predict` and `calibrate` read simulated runs like recorded ones.
// The text of the manifests RecordRuns writes, by which a later --record knows its own folder.
constexpr const char* kRecordedName = "name: runs recorded by omnitune validate";

void RecordRuns(const std::string& dir, const std::vector<evaluation::ValidationResult>& runs, const GlobalOptions& g) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw std::invalid_argument("--record: cannot create folder '" + dir + "'");
  std::string manifest = std::string("format: omnitune-dataset/1\n") + kRecordedName + "\nexperiments:\n";
  std::vector<std::pair<std::string, std::string>> files;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& r = runs[i];
    const std::string name = fmt::format("run_{:03d}_{}_{:.2f}_M{}.csv", i, trajectory::ToString(r.run.shape), r.run.speed,
                                         r.window);
    std::string csv = "t,x,y,theta,x_r,y_r,theta_r,v_cmd,vn_cmd,w_cmd,v,vn,w\n";
    for (const auto& s : r.trace) {
      csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", s.t, s.robot.x, s.robot.y, s.robot.theta,
                         s.reference.x, s.reference.y, s.reference.theta, s.command.v, s.command.vn, s.command.w,
                         s.velocity.v, s.velocity.vn, s.velocity.w);
    }
    files.emplace_back(name, std::move(csv));
    manifest += fmt::format(
        "  - {{kind: trajectory_run, file: {}, trajectory: {}, speed: {}, window: {}, pose: [x, y, theta], "
        "reference: [x_r, y_r, theta_r], command: [v_cmd, vn_cmd, w_cmd], velocity: [v, vn, w]}}\n",
        name, trajectory::ToString(r.run.shape), r.run.speed, r.window);
  }
  // Every log first, the manifest last, all or none.
  files.emplace_back("dataset.yaml", std::move(manifest));
  WriteTree(dir, files);
  Note(g, fmt::format("wrote {} runs and their manifest to {}", runs.size(), dir));
}

void Emit(const GlobalOptions& g, const std::string& document, const std::string& output) {
  if (!output.empty()) WriteFileAtomic(output, document + "\n");
  if (g.json) std::cout << document << '\n';
}

}  // namespace

namespace {

void CheckSpeedOption(double speed) {
  if (!(speed > 0.0)) throw std::invalid_argument("--speeds: " + std::to_string(speed) + " m/s, expected > 0");
}

void CheckWindowOption(int m) {
  if (m < control::kMinWindow || m > control::kMaxWindow) {
    throw std::invalid_argument(
        fmt::format("--windows: M = {}, expected {} to {}", m, control::kMinWindow, control::kMaxWindow));
  }
}

// A value given twice in a list option would run (and count) the same cases twice. `same` says
// when two values mean the same thing; a repeat written differently is named with its first form.
template <typename T, typename Same = std::equal_to<T>>
void RefuseRepeats(const std::vector<T>& values, const char* option, const char* unit, Same same = {}) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (!same(values[j], values[i])) continue;
      const std::string as = values[j] == values[i] ? "" : fmt::format(" (as {})", values[j]);
      throw std::invalid_argument(
          fmt::format("{}: {}{} given twice{}, expected each value once", option, values[i], unit, as));
    }
  }
}

// Every trajectory at every speed, in that order.
std::vector<evaluation::ValidationCase> CasesOf(const RunOptions& o, control::FeedForwardMode mode) {
  // By shape, not by name: "8" is the eight.
  RefuseRepeats(o.trajectories, "--trajectory", "", [](const std::string& a, const std::string& b) {
    return trajectory::ParseReferenceShape(a) == trajectory::ParseReferenceShape(b);
  });
  RefuseRepeats(o.speeds, "--speeds", " m/s");
  std::vector<evaluation::ValidationCase> cases;
  for (const auto& name : o.trajectories) {
    for (double speed : o.speeds) {
      CheckSpeedOption(speed);
      evaluation::ValidationCase c;
      c.shape = trajectory::ParseReferenceShape(name);
      c.speed = speed;
      c.feedforward = mode;
      cases.push_back(c);
    }
  }
  return cases;
}

}  // namespace

void CheckValidatePlan(const ValidateStepOptions& o, double horizon) {
  std::vector<evaluation::ValidationCase> cases = CasesOf(o, control::FeedForwardMode::kFull);
  ApplyHorizon(cases, horizon);
  for (int m : o.windows) CheckWindowOption(m);
  RefuseRepeats(o.windows, "--windows", "");
  for (const auto& c : cases) evaluation::CheckValidationCase(c);
}

Loaded PrepareRuns(const RunOptions& o, tuning::ControllerConfig config, plant::RobotDescription robot) {
  Loaded l;
  l.config = std::move(config);
  l.robot = std::move(robot);
  control::FeedForwardMode mode = l.config.feedforward.mode;
  if (!o.feedforward.empty() && !control::ParseFeedForwardMode(o.feedforward.c_str(), &mode)) {
    throw std::invalid_argument("feedforward.mode: unknown mode '" + o.feedforward + "'");
  }
  l.cases = CasesOf(o, mode);
  l.options.plant = PlantKindOption(o.plant);
  l.options.seed = o.seed;
  if (!o.plots.empty()) MakePlotsFolder(o.plots);
  return l;
}


ValidateStepResult RunValidateStep(const ValidateStepOptions& o, Loaded l, double horizon, const GlobalOptions& g) {
  if (!o.record.empty()) {
    // Before any simulation: a recording that could not be written is found now, not after.
    RefuseReplacingAForeignManifest("--record", o.record, kRecordedName, "omnitune validate --record");
    RefuseWritingOverAnInput((std::filesystem::path(o.record) / "dataset.yaml").string());
  }
  ApplyHorizon(l.cases, horizon);
  if (!o.windows.empty()) {
    RefuseRepeats(o.windows, "--windows", "");
    std::vector<evaluation::ValidationCase> cases;
    for (const auto& c : l.cases) {
      for (int m : o.windows) {
        CheckWindowOption(m);
        evaluation::ValidationCase x = c;
        x.window = m;
        cases.push_back(x);
      }
    }
    l.cases = cases;
  }
  l.options.keep_trace = !o.record.empty() || !o.plots.empty();
  ValidateStepResult out;
  nlohmann::json doc = {{"format", "omnitune-validation/1"}, {"controller", o.controller},
         {"robot", l.robot.name}, {"runs", nlohmann::json::array()}};
  std::vector<evaluation::ValidationResult>& runs = out.runs;
  runs.resize(l.cases.size());
  Note(g, fmt::format("validate: {} runs on {} worker(s)", l.cases.size(), common::WorkerCount(o.jobs, l.cases.size())));
  {
    Progress progress(g, "validate", l.cases.size(), "runs");
    common::ParallelFor(l.cases.size(), o.jobs, [&](std::size_t i) {
      runs[i] = evaluation::RunValidation(l.config, l.robot, l.cases[i], l.options);
      progress.Tick();
    });
  }
  // The authors' controller beside each case: paper feed-forward at its best M.
  constexpr int kPaperMMin = 3, kPaperMMax = 22;
  std::vector<evaluation::ValidationResult>& paper = out.paper;
  if (o.compare_paper) {
    const auto per = static_cast<std::size_t>(kPaperMMax - kPaperMMin + 1);
    std::vector<evaluation::ValidationResult> sweep(l.cases.size() * per);
    Note(g, fmt::format("validate: {} runs of the authors' controller (paper feed-forward, M = {}..{})", sweep.size(),
                        kPaperMMin, kPaperMMax));
    evaluation::ValidationOptions po = l.options;
    po.keep_trace = false;
    if (!o.paper_controller.empty()) RequireFile(o.paper_controller, "--paper-controller");
    const tuning::ControllerConfig theirs =
        o.paper_controller.empty() ? l.config : tuning::ReadControllerConfig(o.paper_controller);
    Progress progress(g, "validate (authors' controller)", sweep.size(), "runs");
    common::ParallelFor(sweep.size(), o.jobs, [&](std::size_t i) {
      evaluation::ValidationCase c = l.cases[i / per];
      c.window = kPaperMMin + static_cast<int>(i % per);
      c.feedforward = control::FeedForwardMode::kPaper;
      sweep[i] = evaluation::RunValidation(theirs, l.robot, c, po);
      progress.Tick();
    });
    for (std::size_t ci = 0; ci < l.cases.size(); ++ci) {
      const evaluation::ValidationResult* best = nullptr;
      for (std::size_t k = 0; k < per; ++k) {
        const auto& r = sweep[ci * per + k];
        if (r.completed && (best == nullptr || r.metrics.e_h < best->metrics.e_h)) best = &r;
      }
      paper.push_back(best != nullptr ? *best : sweep[ci * per]);
    }
  }
  std::vector<std::string>& failures = out.failures;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& c = l.cases[i];
    const auto& r = runs[i];
    nlohmann::json run = RunJson(r, o.plant);
    if (o.compare_paper) {
      const auto& p = paper[i];
      run["paper"] = {{"M", p.window}, {"e_h", p.metrics.e_h}, {"e_h_paper", p.metrics.e_h_paper},
                      {"completed", p.completed}};
      run["e_h_change_vs_paper"] = r.metrics.e_h / p.metrics.e_h - 1.0;
      out.ours_sum += r.metrics.e_h;
      out.paper_sum += p.metrics.e_h;
    }
    doc["runs"].push_back(run);
    const std::string label = fmt::format("{} at {} m/s", trajectory::ToString(c.shape), c.speed);
    if (!r.completed) failures.push_back(label + ": did not finish");
    if (r.metrics.e_d_max > o.max_distance) {
      failures.push_back(fmt::format("{}: e_d,max = {:.3f} m > {:.3f} m", label, r.metrics.e_d_max, o.max_distance));
    }
    if (o.max_e_h > 0.0 && r.metrics.e_h > o.max_e_h) {
      failures.push_back(fmt::format("{}: e_h = {:.2f} > {:.2f}", label, r.metrics.e_h, o.max_e_h));
    }
  }
  doc["accepted"] = failures.empty();
  doc["failures"] = failures;
  if (o.compare_paper && out.paper_sum > 0.0) {
    doc["paper_comparison"] = {{"mean_e_h", out.ours_sum / static_cast<double>(runs.size())},
                               {"paper_mean_e_h", out.paper_sum / static_cast<double>(runs.size())},
                               {"change", out.ours_sum / out.paper_sum - 1.0}};
  }
  out.document = DocumentText(doc);
  if (!o.record.empty()) RecordRuns(o.record, runs, g);
  if (!o.plots.empty()) {
    std::vector<evaluation::RunTrace> traces;
    for (const auto& r : runs) traces.push_back(evaluation::TraceOf(r));
    out.figures = evaluation::WriteRunFigures(o.plots, "validation", traces);
    RecordFigures(g, out.figures, o.plots);
  }
  return out;
}

int FinishValidate(const ValidateStepResult& r, const ValidateStepOptions& o, const GlobalOptions& g) {
  const auto& runs = r.runs;
  const auto& paper = r.paper;
  const auto& failures = r.failures;
  Emit(g, r.document, o.output);
  if (!o.output.empty()) Note(g, "wrote " + o.output);
  if (!g.json) {
    PrintRuns(runs);
    if (o.compare_paper) {
      std::cout << fmt::format("\n{:<10} {:>7} {:>9} {:>8} {:>11} {:>9} {:>9}\n", "trajectory", "speed", "M (ours)",
                               "e_h", "M (paper)", "e_h paper", "change");
      std::cout << fmt::format("{:<10} {:>7} {:>9} {:>8} {:>11} {:>9} {:>9}\n", "", "[m/s]", "", "[-]", "best", "[-]",
                               "[%]");
      for (std::size_t i = 0; i < runs.size(); ++i) {
        std::cout << fmt::format("{:<10} {:>7.2f} {:>9} {:>8.3f} {:>11} {:>9.3f} {:>+9.1f}\n",
                                 trajectory::ToString(runs[i].run.shape), runs[i].run.speed, runs[i].window,
                                 runs[i].metrics.e_h, paper[i].window, paper[i].metrics.e_h,
                                 100.0 * (runs[i].metrics.e_h / paper[i].metrics.e_h - 1.0));
      }
      std::cout << fmt::format("mean e_h {:.3f} against the authors' controller's {:.3f}: {:+.1f} %\n",
                               r.ours_sum / static_cast<double>(runs.size()),
                               r.paper_sum / static_cast<double>(runs.size()), 100.0 * (r.ours_sum / r.paper_sum - 1.0));
    }
  }
  for (const auto& f : failures) Warn(f);
  if (!g.json) {
    std::string limits = fmt::format("e_d,max <= {:.3f} m", o.max_distance);
    if (o.max_e_h > 0.0) limits += fmt::format(", e_h <= {:.2f}", o.max_e_h);
    std::cout << (failures.empty()
                      ? fmt::format("verdict: accepted: {} run{}, every run finished with {}\n", runs.size(),
                                    runs.size() == 1 ? "" : "s", limits)
                      : fmt::format("verdict: rejected: {} of {} checks failed ({}; see the warnings)\n",
                                    failures.size(), runs.size(), limits));
  }
  return failures.empty() ? kExitOk : kExitRejected;
}


SweepStepResult RunSweepStep(const SweepStepOptions& o, const Loaded& l, const GlobalOptions& g) {
  if (o.m_min < control::kMinWindow || o.m_max > control::kMaxWindow || o.m_max < o.m_min) {
    throw std::invalid_argument(fmt::format("--m-min/--m-max: [{}, {}], expected {} <= m-min <= m-max <= {}", o.m_min,
                                            o.m_max, control::kMinWindow, control::kMaxWindow));
  }
  SweepStepResult out;
  nlohmann::json doc = {{"format", "omnitune-sweep/1"}, {"controller", o.controller},
         {"runs", nlohmann::json::array()}, {"best", nlohmann::json::array()}};
  const auto per_case = static_cast<std::size_t>(o.m_max - o.m_min + 1);
  std::vector<evaluation::ValidationResult>& all = out.all;
  all.resize(l.cases.size() * per_case);
  Note(g, fmt::format("sweep: {} runs on {} worker(s)", all.size(), common::WorkerCount(o.jobs, all.size())));
  {
    Progress progress(g, "sweep", all.size(), "runs");
    common::ParallelFor(all.size(), o.jobs, [&](std::size_t i) {
      evaluation::ValidationCase c = l.cases[i / per_case];
      c.window = o.m_min + static_cast<int>(i % per_case);
      all[i] = evaluation::RunValidation(l.config, l.robot, c, l.options);
      progress.Tick();
    });
  }
  for (std::size_t ci = 0; ci < l.cases.size(); ++ci) {
    const auto& c = l.cases[ci];
    evaluation::ValidationResult best;
    best.metrics.e_h = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < per_case; ++k) {
      const auto& r = all[ci * per_case + k];
      doc["runs"].push_back(RunJson(r, o.plant));
      if (r.completed && r.metrics.e_h < best.metrics.e_h) best = r;
    }
    Note(g, fmt::format("sweep: {} at {} m/s: best M = {}", trajectory::ToString(c.shape), c.speed, best.window));
    const SweepBest row{trajectory::ToString(c.shape), c.speed, best.window,
                        best.window * l.config.feedforward.point_spacing / c.speed, best.metrics.e_h};
    doc["best"].push_back({{"trajectory", row.trajectory}, {"speed", row.speed}, {"M", row.M},
                           {"time_window", row.time_window}, {"e_h", row.e_h}});
    out.best_windows.push_back(row);
    out.best.push_back(best);
  }
  out.document = DocumentText(doc);
  if (!o.plots.empty()) {
    const std::string file = (std::filesystem::path(o.plots) / "sweep_e_h.png").string();
    out.figures = {evaluation::WriteCurveFigure(file, evaluation::CurvesOf(all), "simulated sweep")};
    RecordFigures(g, out.figures, o.plots);
  }
  return out;
}

int FinishSweep(const SweepStepResult& r, const SweepStepOptions& o, const GlobalOptions& g) {
  Emit(g, r.document, o.output);
  if (!o.output.empty()) Note(g, "wrote " + o.output);
  if (!g.json) {
    std::cout << "best window per trajectory and speed:\n";
    PrintRuns(r.best);
  }
  return kExitOk;
}


Loaded LoadRuns(const RunOptions& o) {
  RequireFile(o.controller, "--controller");
  tuning::ControllerConfig config = tuning::ReadControllerConfig(o.controller);
  if (!o.robot.empty()) RequireFile(o.robot, "--robot");
  plant::RobotDescription robot = o.robot.empty() ? plant::Default5dpoRobot() : plant::LoadRobot(o.robot);
  return PrepareRuns(o, std::move(config), std::move(robot));
}

int RunValidate(const ValidateCommandOptions& o, const GlobalOptions& g) {
  // -1 is "no replay"; -7 ran the whole Monte-Carlo as if none had been asked for.
  if (o.mc.replay < -1) {
    throw std::invalid_argument(fmt::format("--replay: found {}, expected a sample index >= 0", o.mc.replay));
  }
  Loaded l = LoadRuns(o);
  if (o.mc.samples > 0) {
    if (!o.windows.empty() || o.compare_paper || !o.record.empty()) {
      throw std::invalid_argument("--samples: cannot be combined with --windows, --compare-paper or --record");
    }
    MonteCarloJob job{o.controller, o.robot, o.plant, o.feedforward, o.output, o.trajectories, o.speeds,
                      o.seed, o.jobs, o.max_distance, o.max_e_h, l.config, l.robot, l.cases, l.options};
    return RunMonteCarloValidate(g, o.mc, std::move(job));
  }
  if (!o.mc.models.empty() || o.mc.replay >= 0 || !o.mc.shard.shard.empty() || !o.mc.shard.slurm.empty()) {
    throw std::invalid_argument("--models, --replay, --shard, --slurm: need --samples N");
  }
  const ValidateStepResult r = RunValidateStep(o, std::move(l), o.mc.horizon, g);
  return FinishValidate(r, o, g);
}

int RunAutotune(const AutotuneCommandOptions& o, const GlobalOptions& g) {
  const Loaded l = LoadRuns(o);
  evaluation::AutotuneOptions opts;
  opts.cases = l.cases;
  opts.validation = l.options;
  opts.max_evaluations = o.max_evaluations;
  opts.grid_points = o.grid_points;
  opts.threads = o.jobs;
  opts.min_window = o.min_window;
  opts.max_window = o.max_window;
  opts.search_settling_time = !o.window_only;
  if (o.search_lead && o.no_search_lead) {
    throw std::invalid_argument("--search-lead, --no-search-lead: give one of them (neither: searched when the robot's "
                                "loop has a delay)");
  }
  const plant::LoopParams& loop = l.robot.loop;
  const double delay = loop.command_latency + loop.pose_latency + loop.reference_lag;
  opts.search_lead = o.search_lead || (!o.no_search_lead && delay > 0.0);
  if (!o.search_lead && !o.no_search_lead && delay > 0.0) {
    Note(g, fmt::format("autotune: the robot's loop has {:.3g} s of delay (latency {:.3g} + {:.3g} s, reference lag "
                        "{:.3g} s): the feed-forward lead is searched as well (--no-search-lead keeps it)",
                        delay, loop.command_latency, loop.pose_latency, loop.reference_lag));
  }
  opts.max_lead = o.max_lead;
  opts.lead_start = o.lead_start;
  opts.max_ms = o.max_ms;
  opts.max_saturation = o.max_saturation;
  if (o.draws != 0 || !o.models.empty() || !o.deadzone.empty()) {
    if (o.draws <= 0 || o.models.empty()) {
      throw std::invalid_argument("--draws, --models: the Monte-Carlo objective needs both (--draws N plants drawn "
                                  "from the spread of ident's models.json)");
    }
    CheckSpreadFlags(o.floor_friction_spread, o.loop_spread);
    opts.draws = o.draws;
    opts.spread = ReadPlantSpread(o.models, o.deadzone, o.floor_friction_spread, o.loop_spread);
    opts.draw_seed = o.seed;
    Note(g, fmt::format("autotune: Monte-Carlo objective: every case on the robot and on {} drawn plants (K {:.1f} %, "
                        "tau {:.1f} %, L {:.3f} s, dead zone {:.1f} %, floor friction {:.0f} %, loop {:.0f} %)",
                        o.draws, 100.0 * opts.spread.K, 100.0 * opts.spread.tau, opts.spread.L,
                        100.0 * opts.spread.dead_zone, 100.0 * opts.spread.floor_friction, 100.0 * opts.spread.latency));
  }
  Note(g, fmt::format("autotune: {} cases per evaluation, up to {} evaluations ({} on a window grid first), "
                               "on {} worker(s)",
                               opts.cases.size(), opts.max_evaluations,
                               std::min(opts.grid_points, opts.max_evaluations / 2) >= 2
                                   ? std::min(opts.grid_points, opts.max_evaluations / 2)
                                   : 0,
                               common::WorkerCount(o.jobs, opts.cases.size() * static_cast<std::size_t>(
                                                                                  std::max(opts.grid_points, 1)))));
  std::optional<Progress> progress;
  progress.emplace(g, "autotune", static_cast<std::size_t>(opts.max_evaluations), "evaluations");
  opts.progress = [&](int, double) { progress->Tick(); };
  const evaluation::AutotuneResult r = evaluation::Autotune(l.config, l.robot, opts);
  progress.reset();
  for (std::size_t k = 0; k < r.path.size(); ++k) {
    const auto& s = r.path[k];
    Note(g, fmt::format("autotune: evaluation {:>3}: time window {:.3f} s, settling {:.3f} s, lead {:.3f} s: "
                                 "{}",
                                 k + 1, s.time_window, s.settling_time, s.lead,
                                 s.note.empty() ? fmt::format("mean e_h {:.3f}{}", s.objective,
                                                              s.simulated ? "" : " (runs of an earlier point: same M)")
                                                : s.note));
  }
  Note(g, fmt::format("autotune: {} evaluations, {} simulated runs, mean e_h {:.3f} -> {:.3f}",
                               r.evaluations, r.simulations, r.initial_objective, r.objective));
  if (!o.output.empty()) {
    WriteFileAtomic(o.output, tuning::WriteControllerYaml(r.config));
    Note(g, "wrote " + o.output);
  }
  if (g.json) {
    std::cout << tuning::WriteControllerJson(r.config);
  } else {
    std::cout << fmt::format("settling time {:.3f} s, time window {:.3f} s, feed-forward lead {:.3f} s: mean e_h {:.3f} "
                             "(was {:.3f}); worst pose-loop Ms {:.3f}, saturated {:.1f} % of wheel ticks; {} "
                             "simulated runs\n",
                             r.settling_time, r.time_window, r.lead, r.objective, r.initial_objective,
                             r.worst_pose_ms, 100.0 * r.saturation, r.simulations);
    if (opts.draws > 0) {
      std::cout << fmt::format("Monte-Carlo objective: mean e_h {:.3f} on the robot, {:.3f} on the {} drawn plants\n",
                               r.nominal_objective, r.drawn_objective, opts.draws);
    }
    PrintRuns(r.runs);
    if (!r.message.empty()) std::cout << r.message << "\n";
    PrintMarginsOf(r.config, "margins (re-checked on the new gains, design models):");
  }
  return kExitOk;
}

}  // namespace omnitune::workflow
