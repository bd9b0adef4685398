// omnitune sweep --controller controller.yaml ...
#include "common.h"

namespace omnitune::app {

void RegisterSweep(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("sweep", "Tracking metrics over window sizes and speeds");
  struct Opts {
    std::string controller, robot, output;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--controller", o->controller, "Controller configuration (omnitune-controller/1 YAML)")->required();
  sub->add_option("--robot", o->robot, "Robot description (omnitune-robot/1 YAML)");
  sub->add_option("-o,--output", o->output, "Output file");
  (void)reg;
  reg.Add(sub, [o]() -> int {
    RequireFile(o->controller, "--controller");
    if (!o->robot.empty()) RequireFile(o->robot, "--robot");
    throw NotBuiltError("'sweep' needs the controllers and the plant, which are not built yet");
  });
}

}  // namespace omnitune::app
