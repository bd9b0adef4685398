// omnitune simulate --robot ROBOT.yaml --plan PLAN.yaml -o DIR
#include <fmt/format.h>

#include <filesystem>
#include <iostream>

#include "common.h"
#include "omnitune/plant/plan.h"
#include "omnitune/plant/robot.h"
#include "omnitune/plant/simulate.h"

namespace omnitune::app {

namespace fs = std::filesystem;

void RegisterSimulate(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand(
      "simulate", "Record a dataset of experiments in the Bullet simulation of a robot");
  struct Opts {
    std::string robot, plan, output, plant = "bullet";
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--robot", o->robot, "Robot description (omnitune-robot/1 YAML)")->required();
  sub->add_option("--plan", o->plan, "Experiment plan (omnitune-plan/1 YAML)")->required();
  sub->add_option("-o,--output", o->output, "Output folder for the CSV logs and dataset.yaml")
      ->required();
  sub->add_option("--plant", o->plant,
                  "bullet (rigid bodies, default) or ideal (no slip, no dry friction)")
      ->check(CLI::IsMember(plant::PlantKindNames()));
  reg.Add(sub, [o, &reg]() -> int {
    RequireFile(o->robot, "--robot");
    RequireFile(o->plan, "--plan");
    const plant::RobotDescription robot = plant::LoadRobot(o->robot);
    const plant::Plan plan = plant::LoadPlan(o->plan);
    namespace fs = std::filesystem;
    if (fs::exists(o->output) && !fs::is_directory(o->output)) {
      throw std::invalid_argument("-o: '" + o->output + "' exists and is not a folder");
    }
    RefuseReplacingAForeignManifest("-o", o->output, "by omnitune simulate", "omnitune simulate");
    Note(reg.global, fmt::format("simulating {} experiment(s) of plan '{}' on robot '{}'",
                                 plan.experiments.size(), plan.name, robot.name));
    const plant::SimulatedDataset data = plant::SimulatePlan(
        robot, plan, *plant::ParsePlantKind(o->plant),
        fs::path(o->robot).filename().string(), fs::path(o->plan).filename().string());
    // Every log first, the manifest last: a failure leaves no manifest pointing at missing logs.
    nlohmann::json doc = {{"format", "omnitune-simulate/1"},
                          {"output", o->output},
                          {"files", nlohmann::json::array()}};
    WriteTree(o->output, data.files);
    for (const auto& [rel, content] : data.files) {
      const fs::path path = fs::path(o->output) / rel;
      doc["files"].push_back({{"path", path.string()}, {"bytes", content.size()}});
    }
    if (reg.global.json) {
      PrintJson(doc);
    } else {
      for (const auto& f : doc["files"]) std::cout << f["path"].get<std::string>() << '\n';
    }
    return kExitOk;
  });
}

}  // namespace omnitune::app
