// A four-wheeled omni robot through the whole chain (issue 38, the omni4 half): the shipped
// dataset datasets/sim-omni4 (simulated from plant/robots/omni4-rf.yaml, which its manifest
// names) gives models, a dead-zone compensation, a controller of four wheel loops whose margins
// pass, and a validation on that robot that accepts it.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>

#include "testing/cli_expect.h"
#include "testing/test_util.h"

namespace {

using omnitune::testing::Quote;
using omnitune::testing::ReadFile;
using omnitune::testing::RunCli;
using omnitune::testing::SourceDir;
using omnitune::testing::TempDir;
using omnitune::testing::WriteFile;

TEST(Omni4Pipeline, AcceptsTheShippedDataset) {
  const TempDir tmp;
  const auto r = RunCli("-q pipeline " + Quote(SourceDir() + "/datasets/sim-omni4/dataset.yaml") + " -o " +
                        Quote(tmp / "out"));
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const auto doc = nlohmann::json::parse(ReadFile(tmp / "out/pipeline.json"));
  EXPECT_TRUE(doc["accepted"].get<bool>());
  const std::string md = ReadFile(tmp / "out/report.md");
  EXPECT_NE(md.find("| robot | 4 omni wheels at 45, 135, 225, 315 deg (kinematics: omni)"), std::string::npos) << md;
  EXPECT_NE(md.find("on the robot the dataset was simulated from"), std::string::npos);
  // The robot's 12 V supply is the saturation (the paper's 24 V would wind up), and the paper's
  // 0.7 s settling time, infeasible for this faster robot, gives way to a feasible one.
  const std::string controller = ReadFile(tmp / "out/controller.yaml");
  EXPECT_NE(controller.find("v_max: 12.0"), std::string::npos) << controller;
  EXPECT_EQ(controller.find("settling_time: 0.7\n"), std::string::npos) << controller;
  const auto validation = nlohmann::json::parse(ReadFile(tmp / "out/validation.json"));
  ASSERT_EQ(validation["runs"].size(), 9u);
  for (const auto& run : validation["runs"]) EXPECT_LT(run["metrics"]["e_d_max"].get<double>(), 0.25);
  // The exported runtime file drives four wheels.
  const auto runtime = nlohmann::json::parse(ReadFile(tmp / "out/omni_controller.json"));
  EXPECT_EQ(runtime["robot"]["wheel_angles_deg"].size(), 4u) << runtime["robot"].dump();
}

// simulated_robot names a file: a missing one is exit 2 naming the key, before any step.
TEST(Omni4Pipeline, AMissingSimulatedRobotIsNamed) {
  const TempDir tmp;
  std::string manifest = ReadFile(SourceDir() + "/datasets/sim-omni4/dataset.yaml");
  const std::string key = "simulated_robot: '../../plant/robots/omni4-rf.yaml'";
  ASSERT_NE(manifest.find(key), std::string::npos);
  manifest.replace(manifest.find(key), key.size(), "simulated_robot: 'nowhere.yaml'");
  // The logs stay where they are: the experiments' files are made absolute.
  for (const char* folder : {"motors/", "deadzone/", "body/"}) {
    for (std::size_t at = manifest.find(std::string("file: ") + folder); at != std::string::npos;
         at = manifest.find(std::string("file: ") + folder, at + 1)) {
      manifest.insert(at + 6, SourceDir() + "/datasets/sim-omni4/");
    }
  }
  WriteFile(tmp / "d.yaml", manifest);
  const auto r = RunCli("pipeline " + Quote(tmp / "d.yaml") + " -o " + Quote(tmp / "out"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("simulated_robot"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nowhere.yaml"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "out"));
}

}  // namespace
