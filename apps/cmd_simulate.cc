// omnitune simulate --robot ROBOT.yaml --plan PLAN.yaml -o DIR
#include <memory>

#include "common.h"
#include "omnitune/plant/plant.h"
#include "omnitune/workflow/commands.h"

namespace omnitune::app {

void RegisterSimulate(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand(
      "simulate", "Record a dataset of experiments in the Bullet simulation of a robot");
  auto o = std::make_shared<SimulateOptions>();
  sub->add_option("--robot", o->robot, "Robot description (omnitune-robot/1 YAML)")->required();
  sub->add_option("--plan", o->plan, "Experiment plan (omnitune-plan/1 YAML)")->required();
  sub->add_option("-o,--output", o->output, "Output folder for the CSV logs and dataset.yaml")
      ->required();
  sub->add_option("--plant", o->plant,
                  "bullet (rigid bodies, default) or ideal (no slip, no dry friction)")
      ->check(CLI::IsMember(plant::PlantKindNames()));
  reg.Add(sub, [o, &reg]() -> int { return RunSimulate(*o, reg.global); });
}

}  // namespace omnitune::app
