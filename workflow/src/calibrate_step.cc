// omnitune calibrate / predict: the simulated closed loop against recorded trajectory runs.
#include <fmt/format.h>

#include <iostream>

#include "option_values.h"
#include "omnitune/workflow/context.h"
#include "omnitune/plant/robot.h"
#include "omnitune/evaluation/calibrate.h"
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

Replay LoadReplay(const ReplayCli& o, const GlobalOptions& g) {
  RequireFile(o.dataset, "dataset");
  RequireFile(o.controller, "--controller");
  if (!o.robot.empty()) RequireFile(o.robot, "--robot");
  Replay r;
  r.config = tuning::ReadControllerConfig(o.controller);
  r.robot = o.robot.empty() ? plant::Default5dpoRobot() : plant::LoadRobot(o.robot);
  r.runs = LoadRecordedRuns(o.dataset, g);
  evaluation::CheckRunsMatchController(r.runs, r.config);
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

}  // namespace

CalibrateStepResult RunCalibrateStep(const CalibrateStepOptions& o, const GlobalOptions& g) {
  CalibrateStepResult out;
  Replay r = LoadReplay(o, g);
  r.options.parameters.clear();
  for (const auto& name : o.fit) {
    const auto p = evaluation::ParseLoopParameter(name);
    if (!p) {
      throw std::invalid_argument("--fit: unknown parameter '" + name +
                                  "', expected command_latency, pose_latency or reference_lag");
    }
    r.options.parameters.push_back(*p);
  }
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
  const evaluation::CalibrationResult& c = out.result;
  std::vector<evaluation::TrackingMetrics> real, sim_before, sim_after;
  for (const auto& x : c.runs) {
    real.push_back(x.real);
    sim_before.push_back(x.before);
    sim_after.push_back(x.after);
  }
  out.before = evaluation::CompareCurves(r.runs, real, sim_before);
  out.after = evaluation::CompareCurves(r.runs, real, sim_after);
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
                  {"curves_before", PredictionJson(before)},
                  {"curves_after", PredictionJson(after)},
                  {"runs", runs},
                  {"path", path}});
  out.robot_yaml = "# Calibrated by omnitune calibrate from " + o.dataset + " with " + o.controller +
                     "\n# (" + std::to_string(c.runs.size()) + " runs, cost " + fmt::format("{:.4f}", c.cost_before) +
                     " -> " + fmt::format("{:.4f}", c.cost_after) + "); loop: is what changed.\n" +
                     plant::WriteRobotYaml(c.robot);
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
  std::cout << fmt::format("{:<18} {:>12} {:>12}\n", "loop parameter", "before [s]", "after [s]");
  const std::pair<const char*, double plant::LoopParams::*> fields[] = {
      {"command_latency", &plant::LoopParams::command_latency},
      {"pose_latency", &plant::LoopParams::pose_latency},
      {"reference_lag", &plant::LoopParams::reference_lag}};
  for (const auto& [name, field] : fields) {
    std::cout << fmt::format("{:<18} {:>12.4f} {:>12.4f}\n", name, c.before.*field, c.after.*field);
  }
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
