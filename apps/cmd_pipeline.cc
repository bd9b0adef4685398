// omnitune pipeline DATASET.yaml -o OUTDIR: the options; the run is workflow/pipeline.h.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common.h"
#include "options.h"
#include "omnitune/workflow/pipeline.h"

namespace omnitune::app {

namespace {

// Parses the extra options of a step (--tune-args, --validate-args) with the step's own option
// definitions; an unknown or malformed one is bad input naming `option`. `parsed` runs after
// the parse, while the options `define` added still exist.
void ParseStepArgs(const std::string& option, const std::string& step, const std::vector<std::string>& args,
                   const std::function<void(CLI::App*)>& define, const std::function<void()>& parsed = {}) {
  CLI::App parser{"", step};
  parser.allow_extras();
  define(&parser);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    parser.parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw std::invalid_argument(option + ": " + e.what() + " (the options of 'omnitune " + step + " --help')");
  }
  const std::vector<std::string> extra = parser.remaining();
  if (!extra.empty()) {
    throw std::invalid_argument(option + ": '" + extra.front() + "' is not an option of " + step +
                                " here (the options of 'omnitune " + step + " --help', except the files the "
                                "pipeline passes itself)");
  }
  if (parsed) parsed();
}

}  // namespace

void RegisterPipeline(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("pipeline", "Run ident, deadzone, tune, validate and export in one go, with a report");
  struct Opts : PipelineOptions {
    std::vector<std::string> tune_args, validate_args;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("dataset", o->manifest, "Dataset manifest (omnitune-dataset/1 YAML)")->required();
  sub->add_option("-o,--output", o->output, "Output folder (replaced as a whole when the run succeeds)")->required();
  sub->add_option("--robot", o->robot, "Robot description for validation (default: the built-in 5DPO robot)");
  sub->add_option("--plant", o->plant, "Plant for validation")->check(CLI::IsMember(plant::PlantKindNames()))->capture_default_str();
  sub->add_option("--dead-time", o->dead_time, "ident --dead-time")->check(CLI::IsMember({"fit", "zero"}))->capture_default_str();
  sub->add_option("--tune-args", o->tune_args, "Extra options for tune, e.g. --tune-args=--settling-time,0.6")->delimiter(',');
  sub->add_option("--validate-args", o->validate_args,
                  "Extra options for validate (those of trajectories, speeds, seed, jobs and feed-forward apply to "
                  "the sweep too)")
      ->delimiter(',');
  sub->add_option("--runs-controller", o->runs_controller,
                  "The controller the dataset's trajectory runs were recorded with: calibrate the plant on them "
                  "before validating (without it the runs are only scored)");
  sub->add_option("--calibrate-evaluations", o->calibrate_evaluations, "calibrate --max-evaluations")
      ->capture_default_str();
  sub->add_flag("--sweep", o->sweep,
                "Also sweep the window size M (sweep, M = 3..22 per trajectory and speed) and show the e_h(M) curves "
                "in the report");
  reg.Add(sub, [o, &reg]() -> int {
    // The steps' extra options, parsed by the steps' own definitions before any work.
    // By a plain pointer: the options own this function, and a shared_ptr here would never free them.
    o->step_options = [opts = o.get()](TuneStepOptions& tune, ValidateStepOptions& validate, double& horizon) {
      CLI::Option* wheel_period = nullptr;
      ParseStepArgs(
          "--tune-args", "tune", opts->tune_args, [&](CLI::App* p) { wheel_period = AddTuneOptions(p, tune); },
          [&]() { tune.wheel_period_given = wheel_period->count() > 0; });
      ParseStepArgs("--validate-args", "validate", opts->validate_args, [&](CLI::App* p) {
        AddRunOptions(p, validate, false);
        AddValidateOptions(p, validate);
        p->add_option("--horizon", horizon, "Play only the first S seconds of each trajectory [s] (0: all)");
      });
    };
    return RunPipeline(*o, reg.global);
  });
}

}  // namespace omnitune::app
