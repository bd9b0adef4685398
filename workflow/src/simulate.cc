// omnitune simulate --robot ROBOT.yaml --plan PLAN.yaml -o DIR
#include <fmt/format.h>

#include <filesystem>
#include <iostream>

#include "json_io.h"
#include "omnitune/plant/plan.h"
#include "omnitune/plant/robot.h"
#include "omnitune/plant/simulate.h"
#include "option_values.h"
#include "omnitune/workflow/commands.h"

namespace omnitune::workflow {

int RunSimulate(const SimulateOptions& o, const GlobalOptions& g) {
  RequireFile(o.robot, "--robot");
  RequireFile(o.plan, "--plan");
  const plant::RobotDescription robot = plant::LoadRobot(o.robot);
  const plant::Plan plan = plant::LoadPlan(o.plan);
  namespace fs = std::filesystem;
  if (fs::exists(o.output) && !fs::is_directory(o.output)) {
    throw std::invalid_argument("-o: '" + o.output + "' exists and is not a folder");
  }
  RefuseReplacingAForeignManifest("-o", o.output, "by omnitune simulate", "omnitune simulate");
  Note(g, fmt::format("simulating {} experiment(s) of plan '{}' on robot '{}'",
                               plan.experiments.size(), plan.name, robot.name));
  // The robot file as the manifest's folder reaches it, so the pipeline validates on it.
  std::error_code ec;
  const fs::path robot_file = fs::relative(fs::absolute(o.robot), fs::absolute(o.output), ec);
  const plant::SimulatedDataset data = plant::SimulatePlan(
      robot, plan, PlantKindOption(o.plant),
      fs::path(o.robot).filename().string(), fs::path(o.plan).filename().string(),
      ec || robot_file.empty() ? fs::absolute(o.robot).lexically_normal().string() : robot_file.generic_string());
  // Every log first, the manifest last: a failure leaves no manifest pointing at missing logs.
  nlohmann::json doc = {{"format", "omnitune-simulate/1"},
                        {"output", o.output},
                        {"files", nlohmann::json::array()}};
  WriteTree(o.output, data.files);
  for (const auto& [rel, content] : data.files) {
    const fs::path path = fs::path(o.output) / rel;
    doc["files"].push_back({{"path", path.string()}, {"bytes", content.size()}});
  }
  if (g.json) {
    PrintJson(doc);
  } else {
    for (const auto& f : doc["files"]) std::cout << f["path"].get<std::string>() << '\n';
  }
  return kExitOk;
}

}  // namespace omnitune::workflow
