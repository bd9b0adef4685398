// omnitune validate / sweep / autotune: the tuned controller on simulated trajectory runs.
#include <memory>

#include "common.h"
#include "options.h"
#include "omnitune/workflow/commands.h"

namespace omnitune::app {

void RegisterValidate(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("validate", "Tracking metrics of the tuned controller on simulated trajectory runs");
  auto o = std::make_shared<ValidateCommandOptions>();
  AddRunOptions(sub, *o);
  AddMonteCarloOptions(sub, o->mc);
  sub->add_option("-o,--output", o->output, "Validation report (omnitune-validation/1 JSON)");
  AddValidateOptions(sub, *o);
  reg.Add(sub, [o, &reg]() -> int { return RunValidate(*o, reg.global); });
}

void RegisterSweep(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("sweep", "Tracking metrics over window sizes M and speeds (the paper's Fig. 11)");
  auto o = std::make_shared<SweepStepOptions>();
  AddRunOptions(sub, *o);
  sub->add_option("-o,--output", o->output, "Sweep report (omnitune-sweep/1 JSON)");
  sub->add_option("--m-min", o->m_min, "Smallest window size M")->capture_default_str();
  sub->add_option("--m-max", o->m_max, "Largest window size M")->capture_default_str();
  sub->add_option("--plots", o->plots, "Folder for the e_h(M) curves, one panel per trajectory (sweep_e_h.png)");
  reg.Add(sub, [o, &reg]() -> int {
    const Loaded l = LoadRuns(*o);
    const SweepStepResult r = RunSweepStep(*o, l, reg.global);
    return FinishSweep(r, *o, reg.global);
  });
}

void RegisterAutotune(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("autotune", "Search the settling time and feed-forward window (NLopt) for better tracking");
  auto o = std::make_shared<AutotuneCommandOptions>();
  AddRunOptions(sub, *o);
  sub->add_option("-o,--output", o->output, "Improved controller configuration (YAML)");
  sub->add_option("--max-evaluations", o->max_evaluations, "Largest number of objective evaluations")->capture_default_str();
  sub->add_option("--grid-points", o->grid_points,
                  "Time windows tried first on an even grid, in one parallel batch (at most half the evaluations; < 2: none)")
      ->capture_default_str();
  sub->add_option("--min-window", o->min_window, "Smallest time window [s]")->capture_default_str();
  sub->add_option("--max-window", o->max_window, "Largest time window [s]")->capture_default_str();
  sub->add_flag("--window-only", o->window_only, "Keep the settling time; search the time window only");
  sub->add_flag("--search-lead", o->search_lead,
                "Search the feed-forward lead [s] as well (the default on a robot whose loop has a delay: latency "
                "or lag, as a calibrated one has)");
  sub->add_flag("--no-search-lead", o->no_search_lead, "Keep the configuration's feed-forward lead");
  sub->add_option("--max-lead", o->max_lead, "Largest feed-forward lead [s]")->capture_default_str();
  sub->add_option("--lead-start", o->lead_start,
                  "Where the lead search starts [s] (default: the configuration's lead, else the robot's loop delay)");
  sub->add_option("--max-ms", o->max_ms, "Bound on every pose loop's Ms (0: the configuration's max_ms, else 2)")
      ->capture_default_str();
  sub->add_option("--max-saturation", o->max_saturation, "Cap on the mean share of saturated wheel ticks")
      ->capture_default_str();
  sub->add_option("--draws", o->draws,
                  "Monte-Carlo objective: also run every case on N plants drawn from the spread of --models "
                  "(0: the robot only)")
      ->capture_default_str();
  sub->add_option("--models", o->models, "ident's models.json: the spread the plants are drawn from (with --draws)");
  sub->add_option("--deadzone", o->deadzone, "deadzone's deadzone.json: the dead zone's spread (with --draws)");
  sub->add_option("--floor-friction-spread", o->floor_friction_spread, "Relative spread of the floor friction")
      ->capture_default_str();
  sub->add_option("--loop-spread", o->loop_spread, "Relative spread of the loop's latencies and lag")
      ->capture_default_str();
  reg.Add(sub, [o, &reg]() -> int { return RunAutotune(*o, reg.global); });
}

}  // namespace omnitune::app
