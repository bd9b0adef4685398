// omnitune tune --models models.json [--deadzone deadzone.json] [-o controller.yaml]
#include "common.h"

namespace omnitune::app {

void RegisterTune(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("tune", "IMC PI wheel gains, Bessel-pole PD pose gains and feed-forward from identified models");
  struct Opts {
    std::string models, deadzone, output = "controller.yaml";
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--models", o->models, "ident output (omnitune-models/1 JSON)")->required();
  sub->add_option("--deadzone", o->deadzone, "deadzone output (omnitune-deadzone/1 JSON)");
  sub->add_option("-o,--output", o->output, "Controller configuration (omnitune-controller/1 YAML)");
  reg.Add(sub, [o]() -> int {
    (void)ReadJsonFile(o->models);
    if (!o->deadzone.empty()) (void)ReadJsonFile(o->deadzone);
    throw NotBuiltError("controller tuning is not built yet (issue 5)");
  });
}

}  // namespace omnitune::app
