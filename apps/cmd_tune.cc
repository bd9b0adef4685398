// omnitune tune --models models.json [--deadzone deadzone.json] [-o controller.yaml]
#include <memory>
#include <optional>

#include "common.h"
#include "options.h"
#include "omnitune/tuning/inputs.h"

namespace omnitune::app {

void RegisterTune(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("tune", "IMC PI wheel gains, Bessel-pole PD pose gains and feed-forward from identified models");
  struct TuneCli : TuneStepOptions {
    std::string models, deadzone, output = "controller.yaml";
  };
  auto o = std::make_shared<TuneCli>();
  sub->add_option("--models", o->models, "ident output (omnitune-models/1 JSON)")->required();
  sub->add_option("--deadzone", o->deadzone, "deadzone output (omnitune-deadzone/1 JSON); without it no compensation");
  sub->add_option("-o,--output", o->output, "Controller configuration (omnitune-controller/1 YAML)")->capture_default_str();
  CLI::Option* wheel_period = AddTuneOptions(sub, *o);
  reg.Add(sub, [o, &reg, wheel_period]() -> int {
    const GlobalOptions& g = reg.global;
    o->wheel_period_given = wheel_period->count() > 0;
    RequireFile(o->models, "--models");
    if (!o->deadzone.empty()) RequireFile(o->deadzone, "--deadzone");
    RefuseOutputOverInput(o->output, {{"--models", o->models}, {"--deadzone", o->deadzone}, {"--dataset", o->dataset}});
    const tuning::ModelsInput models = tuning::ReadModels(o->models);
    std::optional<tuning::DeadzoneInput> dz;
    if (!o->deadzone.empty()) dz = tuning::ReadDeadzone(o->deadzone);
    const TuneStepResult r = RunTuneStep(*o, models, dz, g);
    PrintTune(r, *o, g);
    return FinishTune(r, *o, o->output, g);
  });
}

}  // namespace omnitune::app
