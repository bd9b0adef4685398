// omnitune score DATASET.yaml: the tracking metrics of recorded trajectory runs, the e_h(M)
// curves per trajectory and speed, and the closed-loop identification of the body velocity.
#include <fmt/format.h>

#include <iostream>

#include "common.h"
#include "omnitune/ident/statistics.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/tuning/score.h"
#include "score_json.h"

namespace omnitune::app {

void RegisterScore(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand(
      "score", "Tracking metrics of recorded trajectory runs (kind trajectory_run), e_h(M) curves, closed-loop models");
  struct Opts {
    std::string dataset, output, models;
    bool drop_first_row = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("dataset", o->dataset, "Dataset manifest (omnitune-dataset/1) with trajectory_run experiments")
      ->required();
  sub->add_option("-o,--output", o->output, "Score report (omnitune-score/1 JSON)");
  sub->add_option("--models", o->models,
                  "Step-identified models (omnitune-models/1, from ident) to compare the closed-loop models with");
  sub->add_flag("--drop-first-row", o->drop_first_row,
                "Leave out each run's first active row, as the authors' own analysis did (reproduces their Table 5 "
                "exactly; the default keeps every row)");
  reg.Add(sub, [o, &reg]() -> int {
    RequireFile(o->dataset, "dataset");
    std::optional<tuning::ModelsInput> models;
    if (!o->models.empty()) {
      RequireFile(o->models, "--models");
      models = tuning::ReadModels(o->models);
    }
    const std::vector<tuning::RecordedRun> runs = LoadRecordedRuns(o->dataset, reg.global, o->drop_first_row ? 1 : 0);
    std::vector<tuning::ScoredRun> scored;
    for (const auto& r : runs) scored.push_back(tuning::ScoreRun(r));
    const nlohmann::json doc = ScoreJson(o->dataset, runs, scored, models ? &*models : nullptr);
    EmitDocument(reg.global, doc, o->output, [&]() { PrintScoreTables(doc); });
    return kExitOk;
  });
}

}  // namespace omnitune::app
