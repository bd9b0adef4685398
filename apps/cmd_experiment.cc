// omnitune experiment [--robot ROBOT.yaml] [limits] -o plan.yaml: the identification experiments.
#include <memory>

#include "common.h"
#include "omnitune/workflow/commands.h"

namespace omnitune::app {

void RegisterExperiment(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("experiment", "Design the identification experiments of a robot within stated limits "
                                               "(a plan that simulate plays)");
  auto o = std::make_shared<ExperimentOptions>();
  sub->add_option("--robot", o->robot, "Robot description (omnitune-robot/1; default: the built-in 5DPO robot)");
  sub->add_option("-o,--output", o->output, "The plan (omnitune-plan/1 YAML; stdout if omitted)");
  sub->add_option("--max-voltage", o->max_voltage, "Largest motor voltage [V] (0: 80 % of the supply)")
      ->capture_default_str();
  sub->add_option("--max-speed", o->max_speed, "Largest body speed [m/s]")->capture_default_str();
  sub->add_option("--max-angular-speed", o->max_angular_speed, "Largest body rotation speed [rad/s]")
      ->capture_default_str();
  sub->add_option("--max-wheel-speed", o->max_wheel_speed, "Largest wheel speed [rad/s] (0: none)")->capture_default_str();
  sub->add_option("--area", o->area, "Side of the square floor area available [m]")->capture_default_str();
  sub->add_option("--max-time", o->max_time, "Longest total recording [s]")->capture_default_str();
  sub->add_option("--seed", o->seed, "Seed of the plan (simulate's random draws)")->capture_default_str();
  reg.Add(sub, [o, &reg]() -> int { return RunExperiment(*o, reg.global); });
}

}  // namespace omnitune::app
