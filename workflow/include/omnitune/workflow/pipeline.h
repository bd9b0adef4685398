#pragma once
// omnitune pipeline DATASET.yaml -o OUTDIR: ident, deadzone, tune, (score, calibrate), validate,
// (sweep) and the exports in one run, into a fresh folder that replaces OUTDIR only when every
// step has run, with a report (report.md, report.html) built from the steps' results.

#include <functional>
#include <string>
#include <vector>

#include "omnitune/workflow/context.h"
#include "omnitune/workflow/steps.h"

namespace omnitune::workflow {

struct PipelineOptions {
  std::string manifest, output, robot, plant = "bullet", dead_time = "fit", runs_controller;
  int calibrate_evaluations = 30;
  bool sweep = false;
  /// Fills the tune and validate options (and validate's horizon [s]) from the user's extra
  /// step options; called once the dataset and the input files are checked, before any step.
  std::function<void(TuneStepOptions& tune, ValidateStepOptions& validate, double& horizon)> step_options;
};

/// Runs the pipeline; the exit code (0 accepted, 1 validation rejected, else the failed step's).
int RunPipeline(const PipelineOptions& o, const GlobalOptions& g);

}  // namespace omnitune::workflow
