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
using omnitune::testing::SourceDir;

// A shipped dataset's manifest whose experiments name their logs by absolute path, so that a
// copy elsewhere still reads them.
std::string WithAbsoluteFiles(std::string manifest, const std::string& dataset) {
  for (const char* folder : {"motors/", "deadzone/", "body/"}) {
    for (std::size_t at = manifest.find(std::string("file: ") + folder); at != std::string::npos;
         at = manifest.find(std::string("file: ") + folder, at + 1)) {
      manifest.insert(at + 6, SourceDir() + "/datasets/" + dataset + "/");
    }
  }
  return manifest;
}
using omnitune::testing::ReadFile;
using omnitune::testing::RunCli;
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
  manifest = WithAbsoluteFiles(manifest, "sim-omni4");
  WriteFile(tmp / "d.yaml", manifest);
  const auto r = RunCli("pipeline " + Quote(tmp / "d.yaml") + " -o " + Quote(tmp / "out"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("simulated_robot"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nowhere.yaml"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "out"));
}

}  // namespace

namespace {

// The mecanum half of issue 38: the shipped dataset datasets/sim-mecanum (plant/robots/mecanum-yb.yaml)
// through the whole chain, and the mecanum geometry in every document the chain writes.
TEST(MecanumPipeline, AcceptsTheShippedDataset) {
  const TempDir tmp;
  const auto r = RunCli("-q pipeline " + Quote(SourceDir() + "/datasets/sim-mecanum/dataset.yaml") + " -o " +
                        Quote(tmp / "out"));
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const auto doc = nlohmann::json::parse(ReadFile(tmp / "out/pipeline.json"));
  EXPECT_TRUE(doc["accepted"].get<bool>());
  const auto validation = nlohmann::json::parse(ReadFile(tmp / "out/validation.json"));
  ASSERT_EQ(validation["runs"].size(), 9u);
  for (const auto& run : validation["runs"]) EXPECT_LT(run["metrics"]["e_d_max"].get<double>(), 0.25);
  const std::string controller = ReadFile(tmp / "out/controller.yaml");
  EXPECT_NE(controller.find("robot: {kinematics: mecanum, half_length: 0.235, half_width: 0.15, roller_angles: "
                            "[45.0, -45.0, -45.0, 45.0]"),
            std::string::npos)
      << controller;
  const auto models = nlohmann::json::parse(ReadFile(tmp / "out/models.json"));
  EXPECT_EQ(models["robot"]["kinematics"], "mecanum");
  EXPECT_EQ(models["robot"]["roller_angles"].size(), 4u);
  // The runtime file carries the wheels' positions and the rollers; read back, it is a mecanum
  // robot again (the export's own check reads it).
  const auto runtime = nlohmann::json::parse(ReadFile(tmp / "out/omni_controller.json"));
  EXPECT_EQ(runtime["robot"]["roller_angles_deg"].size(), 4u) << runtime["robot"].dump();
  EXPECT_NE(ReadFile(tmp / "out/omni_controller.h").find("omnitune_roller_angles_deg[4] = {45.0, -45.0, -45.0, 45.0}"),
            std::string::npos);
}

// A mecanum robot the tool has not seen (other dimensions, wheels, mass and gearbox), simulated
// from the shipped plan: the pipeline designs for it and accepts it. Its yaw is much faster
// than its translation, so no one pose settling time suits all three axes with their margins:
// each axis gets its own.
TEST(MecanumPipeline, AcceptsAHeldOutVariant) {
  const TempDir tmp;
  std::string robot = ReadFile(SourceDir() + "/plant/robots/mecanum-yb.yaml");
  const auto set = [&](const std::string& from, const std::string& to) {
    const auto at = robot.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    robot.replace(at, from.size(), to);
  };
  set("name: mecanum-yb", "name: mecanum-heldout");
  set("half_length: 0.235", "half_length: 0.30");
  set("half_width: 0.15", "half_width: 0.22");
  set("diameter: 0.1 ", "diameter: 0.127 ");
  set("mass: 20.0", "mass: 28.0");
  set("yaw_inertia: 0.5", "yaw_inertia: 1.0");
  set("ratio: 26", "ratio: 30");
  WriteFile(tmp / "heldout.yaml", robot);
  const auto sim = RunCli("-q simulate --robot " + Quote(tmp / "heldout.yaml") + " --plan " +
                          Quote(SourceDir() + "/datasets/sim-mecanum/plan.yaml") + " -o " + Quote(tmp / "data"));
  ASSERT_EQ(sim.code, 0) << sim.err;
  const auto r = RunCli("pipeline " + Quote(tmp / "data/dataset.yaml") + " -o " + Quote(tmp / "out"));
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(nlohmann::json::parse(ReadFile(tmp / "out/pipeline.json"))["accepted"].get<bool>());
  EXPECT_NE((r.out + r.err).find("no one value suits every axis with its margins; per axis: v "), std::string::npos);
  const std::string controller = ReadFile(tmp / "out/controller.yaml");
  EXPECT_NE(controller.find(", settling_time: "), std::string::npos) << controller;
}

// A roller angle of 0 or 90 deg makes the mecanum map singular: exit 2 naming the key, in the
// robot description and in the dataset's robot block.
TEST(MecanumPipeline, ASingularRollerAngleIsNamed) {
  const TempDir tmp;
  for (const char* angle : {"0", "90"}) {
    std::string robot = ReadFile(SourceDir() + "/plant/robots/mecanum-yb.yaml");
    const std::string key = "roller_angles: 45 ";
    ASSERT_NE(robot.find(key), std::string::npos);
    robot.replace(robot.find(key), key.size(), std::string("roller_angles: ") + angle + " ");
    WriteFile(tmp / "bad.yaml", robot);
    const auto r = RunCli("simulate --robot " + Quote(tmp / "bad.yaml") + " --plan " +
                          Quote(SourceDir() + "/datasets/sim-mecanum/plan.yaml") + " -o " + Quote(tmp / "data"));
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("bad.yaml:12:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("wheels.roller_angles: found " + std::string(angle) + " deg"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(tmp / "data"));
  }
  std::string manifest = ReadFile(SourceDir() + "/datasets/sim-mecanum/dataset.yaml");
  const std::string key = "roller_angles: [45, -45, -45, 45]";
  ASSERT_NE(manifest.find(key), std::string::npos) << manifest;
  manifest.replace(manifest.find(key), key.size(), "roller_angles: [45, -45, 90, 45]");
  WriteFile(tmp / "d.yaml", manifest);
  const auto r = RunCli("check " + Quote(tmp / "d.yaml"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("robot.roller_angles[2]: found 90 deg"), std::string::npos) << r.err;
}

}  // namespace

namespace {

// A copy of the shipped mecanum manifest whose logs stay where they are.
std::string MecanumManifestElsewhere() {
  std::string manifest = WithAbsoluteFiles(ReadFile(SourceDir() + "/datasets/sim-mecanum/dataset.yaml"), "sim-mecanum");
  const std::string robot = "simulated_robot: '../../plant/robots/mecanum-yb.yaml'";
  manifest.replace(manifest.find(robot), robot.size(), "simulated_robot: '" + SourceDir() + "/plant/robots/mecanum-yb.yaml'");
  return manifest;
}

// Over-actuation: four wheel speeds for three body velocities. On the simulated robot one body
// motion explains every step's wheel speeds; an encoder that lies (a wrong resolution on w2)
// leaves a residual, and ident flags those steps and says so.
TEST(MecanumPipeline, AWheelAtOddsWithTheOthersIsFlagged) {
  const TempDir tmp;
  std::string manifest = MecanumManifestElsewhere();
  WriteFile(tmp / "good.yaml", manifest);
  const auto good = RunCli("ident " + Quote(tmp / "good.yaml") + " -o " + Quote(tmp / "good.json"));
  ASSERT_EQ(good.code, 0) << good.err;
  EXPECT_NE(good.err.find("kinematic residual of the wheel steps (4 wheels for 3 body velocities): median 0."),
            std::string::npos)
      << good.err;
  EXPECT_NE(good.err.find("; 0 segment(s) above 3 %"), std::string::npos) << good.err;
  const std::string key = "  w2: o2 * ";
  ASSERT_NE(manifest.find(key), std::string::npos) << manifest;
  manifest.replace(manifest.find(key), key.size(), "  w2: 0.85 * o2 * ");
  WriteFile(tmp / "bad.yaml", manifest);
  const auto bad = RunCli("ident " + Quote(tmp / "bad.yaml") + " -o " + Quote(tmp / "bad.json"));
  ASSERT_EQ(bad.code, 0) << bad.err;
  EXPECT_EQ(bad.err.find("; 0 segment(s) above 3 %"), std::string::npos) << bad.err;
  const auto doc = nlohmann::json::parse(ReadFile(tmp / "bad.json"));
  std::size_t flagged = 0;
  for (const auto& s : doc["segments"]) {
    flagged += s.contains("kinematic_residual") && s["kinematic_residual"].get<double>() > 0.03;
  }
  EXPECT_GE(flagged, 16u);  // every wheel of the two non-zero steps of at least two experiments
  EXPECT_NE(bad.err.find("have wheel speeds no body motion explains"), std::string::npos) << bad.err;
}

}  // namespace
