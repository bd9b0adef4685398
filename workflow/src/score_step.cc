// omnitune score DATASET.yaml: the tracking metrics of recorded trajectory runs, the e_h(M)
// curves per trajectory and speed, and the closed-loop identification of the body velocity.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <iostream>

#include "omnitune/workflow/context.h"
#include "omnitune/common/statistics.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/evaluation/score.h"
#include "json_io.h"
#include "score_document.h"
#include "omnitune/workflow/steps.h"
#include "omnitune/ident/dataset.h"
#include "omnitune/ident/logged_controller.h"
#include "omnitune/tuning/controller_config.h"

namespace omnitune::workflow {

ScoreStepResult RunScoreStep(const std::string& dataset, const tuning::ModelsInput* models, bool drop_first_row,
                             const std::string& plots, const GlobalOptions& g) {
  ScoreStepResult out;
  out.runs = LoadRecordedRuns(dataset, g, drop_first_row ? 1 : 0);
  const auto& runs = out.runs;
  for (const auto& r : runs) out.scored.push_back(evaluation::ScoreRun(r));
  const auto& scored = out.scored;
  const nlohmann::json doc = ScoreJson(dataset, runs, scored, models);
  out.document = DocumentText(doc);
  out.tables = ScoreTables(doc);
  for (const auto& [axis, x] : doc["closed_loop"].items()) {
    if (x.contains("difference")) out.closed_loop_notes.emplace_back(axis, x["difference"]["note"].get<std::string>());
  }
  {
    std::vector<evaluation::CurveSample> samples;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      samples.push_back({runs[i].trajectory, runs[i].speed, runs[i].window, scored[i].metrics.e_h,
                         scored[i].metrics.e_h_paper});
    }
    out.curves = evaluation::BuildCurves(samples);
  }
  if (!plots.empty()) {
    std::vector<evaluation::RunTrace> traces;
    for (const auto& r : runs) traces.push_back(evaluation::TraceOf(r));
    out.figures = evaluation::WriteRunFigures(plots, "recorded", traces);
    const std::string file = (std::filesystem::path(plots) / "score_e_h.png").string();
    out.figures.push_back(evaluation::WriteCurveFigure(file, out.curves, "recorded runs"));
    RecordFigures(g, out.figures, plots);
  }
  return out;
}

std::string RecordedControllerYaml(const std::string& dataset) {
  const ident::Dataset ds = ident::LoadManifest(dataset);
  std::optional<ident::LoggedController> first;
  std::string first_file;
  std::map<double, int> windows;  // speed -> M of the first run at it
  for (const ident::ExperimentSpec& x : ds.experiments) {
    if (x.kind != ident::ExperimentKind::kTrajectoryRun) continue;
    const std::string at = x.where + ": " + x.file;
    const std::optional<ident::LoggedController> c = ident::ReadLoggedController(x.path);
    if (!c) {
      throw std::invalid_argument(at + ": no controller in the log's header (the 5DPO trajectory logger writes Tctrl, "
                                  "kp, tau, kc, td and Nfuture): --write-controller needs it in every run; write the "
                                  "controller file by hand otherwise (docs/calibrate.md)");
    }
    if (!first) {
      first = c;
      first_file = x.file;
    } else {
      const auto same = [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)); };
      const auto differ = [&](const char* key, const std::array<double, 3>& a, const std::array<double, 3>& b) {
        for (std::size_t k = 0; k < 3; ++k) {
          if (!same(a[k], b[k])) {
            throw std::invalid_argument(fmt::format(
                "{}: {} {} = {} differs from {} in {}: the runs were recorded with different controllers; score "
                "them in separate datasets",
                at, key, control::kAxisNames[k], b[k], a[k], first_file));
          }
        }
      };
      if (!same(first->pose_rate, c->pose_rate)) {
        throw std::invalid_argument(fmt::format("{}: Tctrl = {} Hz differs from {} Hz in {}", at, c->pose_rate,
                                                first->pose_rate, first_file));
      }
      differ("kp", first->K, c->K);
      differ("tau", first->tau, c->tau);
      differ("kc", first->Kc, c->Kc);
      differ("td", first->Td, c->Td);
    }
    windows.emplace(x.run.speed, c->future_points);
  }
  if (!first) throw std::invalid_argument(dataset + ": no trajectory_run experiment to read a controller from");
  if (!ds.robot) {
    throw std::invalid_argument(dataset + ": robot: missing: the controller needs the wheel layout (the manifest's "
                                "robot section, docs/dataset.md)");
  }
  tuning::ControllerConfig c;
  c.robot = *ds.robot;
  // Not in the logs: the wheel PI of the paper (Table 1's model, eq. 5 with tau_cl = tau / 1.5),
  // and the dead-zone compensation of the authors' firmware (V0 = 1.5 V, Vd = 1.0 V; the paper's
  // rule gives 1.303 / 0.5212 V, their firmware ran these).
  c.wheel_pi = {2.737442, 0.208736, 0.0, 0.139157, 0.547957, 0.208736, 0.01, 24.0};
  c.dead_zone.V0 = 1.5;
  c.dead_zone.Vd = 1.0;
  c.pose.period = 1.0 / first->pose_rate;
  for (std::size_t a = 0; a < 3; ++a) {
    c.pose.axes[a] = {first->K[a], first->tau[a], first->Kc[a], first->Td[a], 0.0};
  }
  c.feedforward.mode = control::FeedForwardMode::kPaper;
  for (const auto& [speed, M] : windows) c.feedforward.window_sizes.push_back({speed, M});
  tuning::ValidateControllerConfig(c);
  return fmt::format("# The controller the trajectory runs of {} were recorded with, read from their logs' headers\n"
                     "# (pose loop at {} Hz, body models and PD gains per axis, the window M per speed; feed-forward\n"
                     "# paper, the authors' code). The wheel PI and the dead-zone compensation are not in the logs:\n"
                     "# the paper's PI (Kc = 0.547957 V/(rad/s), Ti = 0.208736 s) and the authors' firmware's\n"
                     "# compensation (V0 = 1.5 V, Vd = 1.0 V).\n",
                     dataset, first->pose_rate) +
         tuning::WriteControllerYaml(c);
}

void FinishScore(const ScoreStepResult& r, const std::string& output, const GlobalOptions& g) {
  EmitDocument(g, r.document, output, [&]() { std::cout << r.tables; });
}

}  // namespace omnitune::workflow
