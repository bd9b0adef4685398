// omnitune score DATASET.yaml: the tracking metrics of recorded trajectory runs, the e_h(M)
// curves per trajectory and speed, and the closed-loop identification of the body velocity.
#include <memory>
#include <optional>

#include "common.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/workflow/steps.h"

namespace omnitune::app {

void RegisterScore(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand(
      "score", "Tracking metrics of recorded trajectory runs (kind trajectory_run), e_h(M) curves, closed-loop models");
  struct Opts {
    std::string dataset, output, models, plots, write_controller;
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
  sub->add_option("--plots", o->plots,
                  "Folder for one figure per run (path against the reference, errors over time: recorded_NN.png) "
                  "and the e_h(M) curves (score_e_h.png)");
  sub->add_option("--write-controller", o->write_controller,
                  "Also write the controller the runs were recorded with, read from their logs' headers "
                  "(omnitune-controller/1 YAML for calibrate --controller; the 5DPO trajectory logger writes it)");
  reg.Add(sub, [o, &reg]() -> int {
    RequireFile(o->dataset, "dataset");
    // Read and checked first: a log without the header is exit 2 before anything is written.
    const std::string recorded = o->write_controller.empty() ? std::string() : RecordedControllerYaml(o->dataset);
    if (!o->plots.empty()) MakePlotsFolder(o->plots);
    std::optional<tuning::ModelsInput> models;
    if (!o->models.empty()) {
      RequireFile(o->models, "--models");
      models = tuning::ReadModels(o->models);
    }
    const ScoreStepResult r = RunScoreStep(o->dataset, models ? &*models : nullptr, o->drop_first_row, o->plots,
                                           reg.global);
    FinishScore(r, o->output, reg.global);
    if (!o->write_controller.empty()) {
      WriteFileAtomic(o->write_controller, recorded);
      Note(reg.global, "wrote " + o->write_controller + " (the controller the runs were recorded with)");
    }
    return kExitOk;
  });
}

}  // namespace omnitune::app
