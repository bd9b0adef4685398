// omnitune deadzone [DATASET.yaml] [--table trials.csv] [-o deadzone.json]: dead-zone trials,
// their statistics per motion (paper Table 2) and the compensation block's V0 and Vd.
#include <filesystem>
#include <memory>

#include "common.h"
#include "omnitune/workflow/steps.h"

namespace omnitune::app {

namespace {

struct Opts : DeadzoneStepOptions {
  std::string output = "deadzone.json";
  bool output_given = false;
  bool strict = false;  // fail on a trial without a dead zone instead of leaving it out
  bool skip_invalid = false;  // the default since strict exists; kept for old scripts
};

}  // namespace

void RegisterDeadzone(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand(
      "deadzone",
      "Dead-zone statistics and compensation parameters from staircase experiments "
      "(kind: deadzone) and/or a table of hand-read trials");
  auto o = std::make_shared<Opts>();
  sub->add_option("dataset", o->manifest,
                  "Dataset manifest (omnitune-dataset/1 YAML); optional with --table");
  sub->add_option(
      "--table", o->table,
      "CSV of hand-read trials: columns motion,voltage (one row per trial) or trial,v_V,vn_V,w_V");
  auto* output = sub->add_option("-o,--output", o->output,
                                 "Output file (omnitune-deadzone/1 JSON); without -o an existing deadzone.json is not "
                                 "replaced")
                      ->capture_default_str();
  sub->add_option("--v0-ratio", o->compensation.v0_ratio,
                  "V0 = ratio x the smallest per-motion median dead zone, in (0, 1]")
      ->capture_default_str();
  sub->add_option("--reduction", o->compensation.reduction, "Vd = V0 x (1 - reduction), in [0, 1)")
      ->capture_default_str();
  sub->add_option("--settle-time", o->analysis.settle_time,
                  "Seconds skipped at the start of each hold before judging rest or motion")
      ->capture_default_str();
  sub->add_option("--min-hold", o->analysis.min_hold,
                  "Shortest constant-input run that counts as a hold [s]")
      ->capture_default_str();
  sub->add_option("--level-tolerance", o->analysis.level_tolerance,
                  "Relative tolerance for samples of one input level")
      ->capture_default_str();
  sub->add_option("--noise-sigmas", o->analysis.noise_sigmas,
                  "At-rest band in robust standard deviations of the zero-input output (at least "
                  "one quantum)")
      ->capture_default_str();
  sub->add_option("--plots", o->plots,
                  "Folder for one plot per trial: staircase, wheel speeds, detected levels (PNG)");
  sub->add_flag("--strict", o->strict,
                "Fail (exit 1, nothing written) when a trial gives no dead zone, instead of leaving it "
                "out of the statistics with a warning");
  sub->add_flag("--skip-invalid", o->skip_invalid,
                "Leave trials that give no dead zone out of the statistics (the default; kept for old "
                "scripts)");
  reg.Add(sub, [o, &reg, output]() -> int {
    o->output_given = output->count() > 0;
    RefuseOutputOverInput(o->output, {{"dataset", o->manifest}, {"--table", o->table}});
    if (!o->output_given && std::filesystem::exists(o->output)) {
      throw std::invalid_argument("-o not given and '" + o->output + "' exists: not replacing it; give -o " +
                                  o->output + " to replace it, or -o another path");
    }
    const DeadzoneStepResult r = RunDeadzoneStep(*o, reg.global);
    return FinishDeadzone(r, o->strict, o->output, reg.global);
  });
}

}  // namespace omnitune::app
