// omnitune calibrate / predict: the simulated closed loop against recorded trajectory runs.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>

#include "option_values.h"
#include "omnitune/workflow/context.h"
#include "omnitune/plant/robot.h"
#include "omnitune/evaluation/calibrate.h"
#include "omnitune/evaluation/physics_calibration.h"
#include "omnitune/control/runtime_config.h"
#include "omnitune/ident/dataset.h"
#include "omnitune/tuning/controller_config.h"
#include "json_io.h"
#include "score_document.h"
#include "omnitune/workflow/commands.h"
#include "omnitune/workflow/steps.h"

namespace omnitune::workflow {

namespace {

struct Replay {
  std::vector<evaluation::RecordedRun> runs;
  tuning::ControllerConfig config;
  plant::RobotDescription robot;
  evaluation::CalibrationOptions options;
};

Replay LoadReplay(const ReplayCli& o, const GlobalOptions& g, bool need_runs = true) {
  RequireFile(o.dataset, "dataset");
  RequireFile(o.controller, "--controller");
  if (!o.robot.empty()) RequireFile(o.robot, "--robot");
  Replay r;
  r.config = tuning::ReadControllerConfig(o.controller);
  r.robot = o.robot.empty() ? plant::Default5dpoRobot() : plant::LoadRobot(o.robot);
  if (need_runs) {
    r.runs = LoadRecordedRuns(o.dataset, g);
    evaluation::CheckRunsMatchController(r.runs, r.config);
  }
  r.options.plant = PlantKindOption(o.plant);
  r.options.seed = o.seed;
  r.options.threads = o.jobs;
  if (!o.feedforward.empty()) {
    control::FeedForwardMode mode = control::FeedForwardMode::kFull;
    if (!control::ParseFeedForwardMode(o.feedforward.c_str(), &mode)) {
      throw std::invalid_argument("--feedforward: unknown mode '" + o.feedforward + "'");
    }
    r.options.feedforward = mode;
  }
  return r;
}

nlohmann::json LoopJson(const plant::LoopParams& l) {
  return {{"command_latency", l.command_latency}, {"pose_latency", l.pose_latency},
          {"reference_lag", l.reference_lag},     {"pose_noise", l.pose_noise},
          {"heading_noise", l.heading_noise}};
}

nlohmann::json PredictionJson(const std::vector<evaluation::CurvePrediction>& curves) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& c : curves) {
    nlohmann::json points = nlohmann::json::array();
    for (std::size_t k = 0; k < c.real.size(); ++k) {
      points.push_back({{"M", c.real[k].M}, {"real_e_h_paper", c.real[k].e_h_paper},
                        {"sim_e_h_paper", c.sim[k].e_h_paper}, {"real_e_h", c.real[k].e_h},
                        {"sim_e_h", c.sim[k].e_h}});
    }
    out.push_back({{"trajectory", c.trajectory},
                   {"speed", c.speed},
                   {"real_optimal_M", c.real_optimal_M},
                   {"sim_optimal_M", c.sim_optimal_M},
                   {"real_e_h_paper_at_optimum", c.real_at_optimum},
                   {"sim_e_h_paper_at_optimum", c.sim_at_optimum},
                   {"optimum_relative_error", c.optimum_error},
                   {"median_curve_relative_error", c.median_curve_error},
                   {"points", points}});
  }
  return out;
}

void PrintPrediction(const std::vector<evaluation::CurvePrediction>& curves) {
  std::cout << fmt::format("{:<12} {:>7} {:>10} {:>10} {:>14} {:>14} {:>12} {:>13}\n", "trajectory", "speed",
                           "real opt M", "sim opt M", "real e_h_pap", "sim e_h_pap", "error at", "median error");
  std::cout << fmt::format("{:<12} {:>7} {:>10} {:>10} {:>14} {:>14} {:>12} {:>13}\n", "", "[m/s]", "", "",
                           "at real opt", "at real opt", "optimum [%]", "on curve [%]");
  for (const auto& c : curves) {
    std::cout << fmt::format("{:<12} {:>7.2f} {:>10} {:>10} {:>14.3f} {:>14.3f} {:>12.1f} {:>13.1f}\n", c.trajectory,
                             c.speed, c.real_optimal_M, c.sim_optimal_M, c.real_at_optimum, c.sim_at_optimum,
                             100.0 * c.optimum_error, 100.0 * c.median_curve_error);
  }
}


nlohmann::json FitsJson(const std::vector<evaluation::LoopParameterFit>& fits) {
  nlohmann::json out = nlohmann::json::array();
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  for (const auto& f : fits) {
    out.push_back({{"name", evaluation::ToString(f.parameter)}, {"value", f.value}, {"sigma", num(f.sigma)},
                   {"ci95", {f.lo, f.hi}}, {"at_lower_bound", f.at_lower}, {"at_upper_bound", f.at_upper},
                   {"determined", f.determined}});
  }
  return out;
}

nlohmann::json PhysicsJson(const evaluation::PhysicsCalibrationResult& p) {
  nlohmann::json params = nlohmann::json::array();
  for (const auto& q : p.parameters) {
    params.push_back({{"name", evaluation::ToString(q.parameter)},
                      {"unit", evaluation::UnitOf(q.parameter)},
                      {"before", q.before},
                      {"after", q.after},
                      {"ci95", {q.lo, q.hi}},
                      {"log_uncertainty_before", q.log_uncertainty},
                      {"determined", q.determined},
                      {"at_bound", q.at_bound},
                      {"note", q.note}});
  }
  nlohmann::json steps = nlohmann::json::array();
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  for (const auto& s : p.steps) {
    steps.push_back({{"experiment", s.experiment}, {"file", s.file}, {"kind", s.kind}, {"motion", s.motion},
                     {"output", s.output}, {"t_step", s.t_step}, {"real_lag", s.real_lag}, {"real_K", s.real_K},
                     {"sigma_lag", s.sigma_lag}, {"sigma_K", s.sigma_K}, {"before_lag", num(s.before_lag)},
                     {"before_K", num(s.before_K)}, {"after_lag", num(s.after_lag)}, {"after_K", num(s.after_K)}});
  }
  return {{"parameters", params},          {"confounded", p.confounded},
          {"singular_values", p.singular_values}, {"steps", steps},
          {"notes", p.notes},               {"cost_before", p.cost_before},
          {"cost_after", p.cost_after},     {"iterations", p.iterations},
          {"replays", p.replays},           {"converged", p.converged},
          {"message", p.message}};
}

void PrintPhysics(const evaluation::PhysicsCalibrationResult& p) {
  std::cout << fmt::format("{:<18} {:>10} {:>12} {:>12} {:>25}  {}\n", "plant parameter", "unit", "before", "after",
                           "95 % interval", "status");
  for (const auto& q : p.parameters) {
    const std::string status = !q.determined ? q.note : q.at_bound ? q.note : "fitted";
    const std::string interval = q.determined ? fmt::format("{:.4g} .. {:.4g}", q.lo, q.hi) : "-";
    std::cout << fmt::format("{:<18} {:>10} {:>12.5g} {:>12.5g} {:>25}  {}\n", evaluation::ToString(q.parameter),
                             evaluation::UnitOf(q.parameter), q.before, q.after, interval, status);
  }
  for (const auto& c : p.confounded) std::cout << "confounded: " << c << '\n';
  std::cout << fmt::format("physics cost {:.4f} -> {:.4f} (mean squared weighted residual) after {} iterations, {} "
                           "replays of the step logs: {}\n\n",
                           p.cost_before, p.cost_after, p.iterations, p.replays, p.message);
  std::cout << fmt::format("{:<26} {:>5} {:>4} {:>6} {:>8} {:>9} {:>9} {:>9} {:>7} {:>7} {:>7}\n", "step log", "kind",
                           "mot", "output", "t [s]", "real [s]", "before", "after", "real K", "before", "after");
  std::cout << fmt::format("{:<26} {:>5} {:>4} {:>6} {:>8} {:>9} {:>9} {:>9} {:>7} {:>7} {:>7}\n", "", "", "", "",
                           "", "tau + L", "[s]", "[s]", "", "", "");
  auto cell = [](double v, int width, int digits) {
    return std::isfinite(v) ? fmt::format("{:>{}.{}f}", v, width, digits) : fmt::format("{:>{}}", "-", width);
  };
  for (const auto& s : p.steps) {
    const std::string file = s.file.size() > 26 ? "..." + s.file.substr(s.file.size() - 23) : s.file;
    std::cout << fmt::format("{:<26} {:>5} {:>4} {:>6} {:>8.2f} ", file, s.kind == "body_step" ? "body" : "wheel",
                             s.motion, s.output, s.t_step)
              << cell(s.real_lag, 9, 4) << ' ' << cell(s.before_lag, 9, 4) << ' ' << cell(s.after_lag, 9, 4) << ' '
              << cell(s.real_K, 7, 3) << ' ' << cell(s.before_K, 7, 3) << ' ' << cell(s.after_K, 7, 3) << '\n';
  }
  std::cout << '\n';
}

// Leave-one-group-out: the loop fitted on the other groups' runs predicts the group's.
std::vector<CalibrationFold> RunFolds(const Replay& r, const CalibrateStepOptions& o, const GlobalOptions& g) {
  std::vector<CalibrationFold> folds;
  if (o.folds == "none") return folds;
  struct Grouping {
    const char* kind;
    std::function<std::string(const evaluation::RecordedRun&)> key;
  };
  const Grouping groupings[] = {
      {"speed", [](const evaluation::RecordedRun& x) { return fmt::format("{:.2f} m/s", x.speed); }},
      {"trajectory", [](const evaluation::RecordedRun& x) { return x.trajectory; }}};
  for (const Grouping& grouping : groupings) {
    if (o.folds != "auto" && o.folds != grouping.kind) continue;
    std::vector<std::string> keys;
    for (const auto& x : r.runs) {
      const std::string k = grouping.key(x);
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
    }
    if (keys.size() < 2) {
      if (o.folds != "auto") {
        throw std::invalid_argument(fmt::format("--folds {}: every run has the same {} ({}): nothing to hold out",
                                                grouping.kind, grouping.kind, keys.empty() ? "-" : keys.front()));
      }
      continue;
    }
    for (const std::string& k : keys) {
      std::vector<evaluation::RecordedRun> train, test;
      for (const auto& x : r.runs) (grouping.key(x) == k ? test : train).push_back(x);
      evaluation::CalibrationOptions fo = r.options;
      fo.progress = [&g, &k](int n, const plant::LoopParams& l, double cost) {
        Note(g, fmt::format("calibrate: fold without {}: evaluation {:>3}: command latency {:.4f} s, reference lag "
                            "{:.4f} s: cost {:.4f}",
                            k, n, l.command_latency, l.reference_lag, cost));
      };
      const evaluation::CalibrationResult c = evaluation::Calibrate(train, r.config, r.robot, fo);
      CalibrationFold f;
      f.kind = grouping.kind;
      f.held_out = k;
      f.train_runs = train.size();
      f.test_runs = test.size();
      f.loop = c.after;
      f.evaluations = c.evaluations;
      f.message = c.message;
      f.curves = evaluation::PredictRuns(test, r.config, c.robot, fo).curves;
      folds.push_back(std::move(f));
    }
  }
  return folds;
}

nlohmann::json FoldsJson(const std::vector<CalibrationFold>& folds) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& f : folds) {
    out.push_back({{"kind", f.kind},
                   {"held_out", f.held_out},
                   {"train_runs", f.train_runs},
                   {"test_runs", f.test_runs},
                   {"loop", LoopJson(f.loop)},
                   {"evaluations", f.evaluations},
                   {"message", f.message},
                   {"curves", PredictionJson(f.curves)}});
  }
  return out;
}

}  // namespace

CalibrateStepResult RunCalibrateStep(const CalibrateStepOptions& o, const GlobalOptions& g) {
  CalibrateStepResult out;
  if (o.folds != "none" && o.folds != "speed" && o.folds != "trajectory" && o.folds != "auto") {
    throw std::invalid_argument("--folds: '" + o.folds + "', expected none, speed, trajectory or auto");
  }
  std::vector<evaluation::LoopParameter> loop;
  std::vector<evaluation::PlantParameter> physical;
  for (const auto& name : o.fit) {
    if (const auto p = evaluation::ParseLoopParameter(name)) {
      loop.push_back(*p);
    } else if (const auto q = evaluation::ParsePlantParameter(name)) {
      physical.push_back(*q);
    } else {
      std::string plants;
      for (auto q2 : evaluation::kAllPlantParameters) plants += std::string(", ") + evaluation::ToString(q2);
      throw std::invalid_argument("--fit: unknown parameter '" + name +
                                  "', expected command_latency, pose_latency or reference_lag (the loop, fitted on "
                                  "trajectory runs) or a plant parameter (fitted on step logs): " + plants.substr(2));
    }
  }
  Replay r = LoadReplay(o, g, !loop.empty());
  if (!physical.empty()) {
    const ident::Dataset ds = ident::LoadManifest(o.dataset);
    std::vector<ident::TimeSeries> logs(ds.experiments.size());
    std::size_t steps = 0;
    for (std::size_t i = 0; i < ds.experiments.size(); ++i) {
      const auto& x = ds.experiments[i];
      if (x.kind != ident::ExperimentKind::kWheelStep && x.kind != ident::ExperimentKind::kBodyStep) continue;
      logs[i] = ident::LoadExperiment(ds, x);
      ++steps;
    }
    evaluation::PhysicsCalibrationOptions po;
    po.parameters = physical;
    po.pi = control::WheelPiParamsFrom(r.config);
    po.plant = r.options.plant;
    po.seed = r.options.seed;
    po.threads = r.options.threads;
    po.max_iterations = o.max_iterations;
    po.progress = [&g](int replays, double cost) {
      Note(g, fmt::format("calibrate: physics: {:>3} replays of the step logs, cost {:.4f}", replays, cost));
    };
    Note(g, fmt::format("calibrate: physics: {} step logs, up to {} Levenberg-Marquardt iterations", steps,
                        o.max_iterations));
    out.physics = evaluation::CalibratePhysics(ds, logs, r.robot, po);
    for (const auto& note : out.physics->notes) Note(g, "calibrate: physics: " + note);
    r.robot = out.physics->robot;  // the loop is fitted on the fitted plant
  }
  out.loop_fitted = !loop.empty();
  if (loop.empty()) {
    out.result.robot = r.robot;
    out.result.before = out.result.after = r.robot.loop;
    out.result.message = "the loop was not fitted (no loop parameter in --fit)";
  } else {
  r.options.parameters = loop;
  r.options.max_evaluations = o.max_evaluations;
  r.options.max_latency = o.max_latency;
  r.options.max_reference_lag = o.max_lag;
  r.options.progress = [&g](int k, const plant::LoopParams& l, double cost) {
    Note(g, fmt::format("calibrate: evaluation {:>3}: command latency {:.4f} s, pose latency {:.4f} s, "
                        "reference lag {:.4f} s: cost {:.4f}",
                        k, l.command_latency, l.pose_latency, l.reference_lag, cost));
  };
  Note(g, fmt::format("calibrate: {} runs, up to {} evaluations", r.runs.size(), o.max_evaluations));
  out.result = evaluation::Calibrate(r.runs, r.config, r.robot, r.options);
  std::vector<evaluation::TrackingMetrics> real, sim_before, sim_after;
  for (const auto& x : out.result.runs) {
    real.push_back(x.real);
    sim_before.push_back(x.before);
    sim_after.push_back(x.after);
  }
  out.before = evaluation::CompareCurves(r.runs, real, sim_before);
  out.after = evaluation::CompareCurves(r.runs, real, sim_after);
  out.folds = RunFolds(r, o, g);
  }
  const evaluation::CalibrationResult& c = out.result;
  const auto& before = out.before;
  const auto& after = out.after;

  nlohmann::json runs = nlohmann::json::array();
  for (const auto& x : c.runs) {
    runs.push_back({{"file", x.file}, {"trajectory", x.trajectory}, {"speed", x.speed}, {"window", x.window},
                    {"real", MetricsJson(x.real)}, {"before", MetricsJson(x.before)},
                    {"after", MetricsJson(x.after)}, {"cost_before", x.cost_before},
                    {"cost_after", x.cost_after}});
  }
  nlohmann::json path = nlohmann::json::array();
  for (const auto& s : c.path) path.push_back({{"evaluation", s.evaluation}, {"loop", LoopJson(s.loop)}, {"cost", s.cost}});
  out.document = DocumentText({{"format", "omnitune-calibration/1"},
                  {"dataset", o.dataset},
                  {"controller", o.controller},
                  {"base_robot", o.robot.empty() ? std::string("built-in 5dpo-msl") : o.robot},
                  {"robot", o.output},
                  {"plant", o.plant},
                  {"fitted", o.fit},
                  {"before", LoopJson(c.before)},
                  {"after", LoopJson(c.after)},
                  {"cost_before", c.cost_before},
                  {"cost_after", c.cost_after},
                  {"evaluations", c.evaluations},
                  {"message", c.message},
                  {"start", c.start},
                  {"fits", FitsJson(c.fits)},
                  {"confounded", c.confounded},
                  {"curves_before", PredictionJson(before)},
                  {"curves_after", PredictionJson(after)},
                  {"runs", runs},
                  {"path", path},
                  {"loop_fitted", out.loop_fitted},
                  {"folds", FoldsJson(out.folds)},
                  {"physics", out.physics ? PhysicsJson(*out.physics) : nlohmann::json(nullptr)}});
  std::string header = "# Calibrated by omnitune calibrate from " + o.dataset + " with " + o.controller + "\n";
  if (out.physics) {
    std::string changed;
    for (const auto& q : out.physics->parameters) {
      if (q.determined) changed += (changed.empty() ? "" : ", ") + std::string(evaluation::ToString(q.parameter));
    }
    header += fmt::format("# physics on {} step fits ({}), cost {:.4f} -> {:.4f}: {}\n", out.physics->steps.size(),
                          out.physics->message, out.physics->cost_before, out.physics->cost_after,
                          changed.empty() ? std::string("nothing changed") : changed + " changed");
  }
  if (out.loop_fitted) {
    header += "# loop on " + std::to_string(c.runs.size()) + " runs, cost " + fmt::format("{:.4f}", c.cost_before) +
              " -> " + fmt::format("{:.4f}", c.cost_after) + ": the loop section changed\n";
  }
  out.robot_yaml = header + plant::WriteRobotYaml(c.robot);
  return out;
}

void FinishCalibrate(const CalibrateStepResult& r, const std::string& output, const std::string& report,
                   const GlobalOptions& g) {
  const evaluation::CalibrationResult& c = r.result;
  const auto& before = r.before;
  const auto& after = r.after;
  // Both or neither: a report that cannot be written leaves the robot file as it was.
  std::vector<std::pair<std::string, std::string>> files = {{output, r.robot_yaml}};
  if (!report.empty()) files.emplace_back(report, r.document + "\n");
  common::WriteFilesAtomic(files);
  Note(g, "wrote " + output + (report.empty() ? "" : " and " + report));
  if (g.json) {
    std::cout << r.document << '\n';
    return;
  }
  if (r.physics) PrintPhysics(*r.physics);
  if (!r.loop_fitted) return;
  std::cout << fmt::format("{:<18} {:>12} {:>12}\n", "loop parameter", "before [s]", "after [s]");
  const std::pair<const char*, double plant::LoopParams::*> fields[] = {
      {"command_latency", &plant::LoopParams::command_latency},
      {"pose_latency", &plant::LoopParams::pose_latency},
      {"reference_lag", &plant::LoopParams::reference_lag}};
  for (const auto& [name, field] : fields) {
    std::cout << fmt::format("{:<18} {:>12.4f} {:>12.4f}\n", name, c.before.*field, c.after.*field);
  }
  for (const auto& f : c.fits) {
    std::string where;
    if (f.at_lower) where = "; at its lower bound: the runs ask for none (or less)";
    if (f.at_upper) where = "; at its upper bound: the runs ask for more (raise the bound, or check the model)";
    std::cout << fmt::format("{:<18} {:.4f} s, 95 % interval {:.4f} .. {:.4f} s{}{}\n", evaluation::ToString(f.parameter),
                             f.value, f.lo, f.hi, f.determined ? "" : "; not determined by the runs", where);
  }
  for (const auto& x : c.confounded) std::cout << "confounded: " << x << '\n';
  if (!c.start.empty()) std::cout << c.start << '\n';
  std::cout << fmt::format("cost {:.4f} -> {:.4f} after {} evaluations ({})\n\n", c.cost_before, c.cost_after,
                           c.evaluations, c.message);
  std::cout << fmt::format("{:<24} {:>6} {:>3} {:>10} {:>10} {:>10}\n", "run", "speed", "M", "real e_h_p",
                           "sim before", "sim after");
  for (const auto& x : c.runs) {
    std::string file = x.file.size() > 24 ? "..." + x.file.substr(x.file.size() - 21) : x.file;
    std::cout << fmt::format("{:<24} {:>6.2f} {:>3} {:>10.3f} {:>10.3f} {:>10.3f}\n", file, x.speed, x.window,
                             x.real.e_h_paper, x.before.e_h_paper, x.after.e_h_paper);
  }
  std::cout << "\nbefore calibration:\n";
  PrintPrediction(before);
  std::cout << "after calibration:\n";
  PrintPrediction(after);
  for (const auto& f : r.folds) {
    std::cout << fmt::format("\nheld out: {} (the loop fitted on the other {} runs: command latency {:.4f} s, "
                             "reference lag {:.4f} s; {})\n",
                             f.held_out, f.train_runs, f.loop.command_latency, f.loop.reference_lag, f.message);
    PrintPrediction(f.curves);
  }
}


int RunPredict(const ReplayCli& o, const GlobalOptions& g) {
  const Replay r = LoadReplay(o, g);
  const evaluation::PredictionResult p = evaluation::PredictRuns(r.runs, r.config, r.robot, r.options);
  nlohmann::json doc = {{"format", "omnitune-prediction/1"}, {"dataset", o.dataset}, {"controller", o.controller},
                        {"robot", o.robot.empty() ? std::string("built-in 5dpo-msl") : o.robot},
                        {"curves", PredictionJson(p.curves)}};
  EmitDocument(g, DocumentText(doc), o.output, [&]() { PrintPrediction(p.curves); });
  return kExitOk;
}

}  // namespace omnitune::workflow
