// omnitune score DATASET.yaml: the tracking metrics of recorded trajectory runs, the e_h(M)
// curves per trajectory and speed, and the closed-loop identification of the body velocity.
#include <fmt/format.h>

#include <filesystem>
#include <iostream>

#include "omnitune/workflow/context.h"
#include "omnitune/common/statistics.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/evaluation/score.h"
#include "json_io.h"
#include "score_document.h"
#include "omnitune/workflow/steps.h"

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

void FinishScore(const ScoreStepResult& r, const std::string& output, const GlobalOptions& g) {
  EmitDocument(g, r.document, output, [&]() { std::cout << r.tables; });
}

}  // namespace omnitune::workflow
