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
  /// The feed-forward lead: searched when forced (--search-lead), never when --no-search-lead,
  /// else when the robot's loop has a delay (command or pose latency, reference lag).
  bool search_lead = false;
  bool no_search_lead = false;
  double max_lead = 0.4, max_ms = 0.0, max_saturation = 0.05, lead_start = -1.0;
  /// Monte-Carlo objective: plants drawn from the spread of --models (and --deadzone).
  int draws = 0;
  std::string models, deadzone;
  double floor_friction_spread = 0.1, loop_spread = 0.2;
};
int RunAutotune(const AutotuneCommandOptions& o, const GlobalOptions& g);

/// omnitune check: whether the dataset can determine what the chain identifies, per experiment
/// and parameter (omnitune-check/1); 0 when everything the chain needs is identifiable, 1 naming
/// what is not and what to record instead.
struct CheckOptions {
  std::string manifest;
  std::string output;      ///< the document (omnitune-check/1), "" for none
  double min_snr = 10.0;   ///< a step's size over the noise of its holds, at least
  double min_hold_taus = 4.0;  ///< a hold's length in time constants, at least
  double min_transient_samples = 3.0;  ///< samples per time constant, at least
  double max_K_width = 0.10;    ///< 95 % half-width of K over K, at most (a warning above)
  double max_tau_width = 0.25;  ///< the same for tau
};
int RunCheck(const CheckOptions& o, const GlobalOptions& g);

/// omnitune experiment: the identification experiments for a robot within stated limits, as a
/// plan (omnitune-plan/1) that simulate plays: wheel steps per motion between two non-zero
/// levels, dead-zone staircases, body steps per axis.
struct ExperimentOptions {
  std::string robot;           ///< robot description ("" for the built-in 5DPO robot)
  std::string output;          ///< the plan
  double max_voltage = 0.0;    ///< largest motor voltage [V] (0: 80 % of the supply)
  double max_speed = 0.5;      ///< largest body speed [m/s]
  double max_angular_speed = 3.0;  ///< largest body rotation speed [rad/s]
  double max_wheel_speed = 0.0;    ///< largest wheel speed [rad/s] (0: none)
  double area = 4.0;           ///< side of the square floor area available [m]
  double max_time = 900.0;     ///< longest total recording [s]
  std::uint64_t seed = 1;
};
int RunExperiment(const ExperimentOptions& o, const GlobalOptions& g);

}  // namespace omnitune::workflow
