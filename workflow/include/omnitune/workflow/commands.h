#pragma once
// The commands whose whole body is workflow: each runs, prints its tables (or its document with
// --json), writes its files and returns the exit code. The command line only binds their options.

#include <cstdint>
#include <string>
#include <vector>

#include "omnitune/workflow/context.h"
#include "omnitune/workflow/montecarlo.h"
#include "omnitune/workflow/steps.h"

namespace omnitune::workflow {

/// omnitune inspect: what a manifest resolves to (omnitune-inspect/1), one line per experiment
/// with `brief`.
int RunInspect(const std::string& manifest, bool brief, const GlobalOptions& g);

struct SimulateOptions {
  std::string robot, plan, output, plant = "bullet";
};
/// omnitune simulate: the plan's experiments on the robot, logs and dataset.yaml into o.output.
int RunSimulate(const SimulateOptions& o, const GlobalOptions& g);

/// omnitune predict: replays recorded runs in simulation (omnitune-prediction/1).
int RunPredict(const ReplayCli& o, const GlobalOptions& g);

/// omnitune validate: the runs (or, with mc.samples, the Monte-Carlo validation).
struct ValidateCommandOptions : ValidateStepOptions {
  MonteCarloFlags mc;
};
int RunValidate(const ValidateCommandOptions& o, const GlobalOptions& g);

/// omnitune autotune: the settling time, the window and optionally the lead searched (NLopt).
struct AutotuneCommandOptions : RunOptions {
  int max_evaluations = 30;
  int grid_points = 8;
  double min_window = 0.1, max_window = 1.0;
  bool window_only = false;
  bool search_lead = false;
  double max_lead = 0.4, max_ms = 0.0, max_saturation = 0.05, lead_start = -1.0;
};
int RunAutotune(const AutotuneCommandOptions& o, const GlobalOptions& g);

}  // namespace omnitune::workflow
