// omnitune simulate --robot ROBOT.yaml --plan PLAN.yaml -o DIR
#include "common.h"

namespace omnitune::app {

void RegisterSimulate(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("simulate", "Record a dataset of experiments in the Bullet simulation of a robot");
  struct Opts {
    std::string robot, plan, output;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--robot", o->robot, "Robot description (omnitune-robot/1 YAML)")->required();
  sub->add_option("--plan", o->plan, "Experiment plan (omnitune-plan/1 YAML)")->required();
  sub->add_option("-o,--output", o->output, "Output folder for the CSV logs and dataset.yaml")->required();
  reg.Add(sub, [o]() -> int {
    RequireFile(o->robot, "--robot");
    RequireFile(o->plan, "--plan");
    throw NotBuiltError("the Bullet plant is not built yet (issue 7)");
  });
}

}  // namespace omnitune::app
