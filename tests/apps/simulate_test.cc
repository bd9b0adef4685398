// omnitune simulate: exit codes and messages for bad input, a small good run that inspect reads.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "../plant/slurp.h"
#include "testing/cli_expect.h"
#include "testing/test_util.h"

namespace omnitune {
namespace {

namespace fs = std::filesystem;
using plant::testing::RunOmnitune;
using ::testing::HasSubstr;
using testing::SourceDir;
using testing::TempDir;
using testing::WriteFile;
using testing::PaperRobotFile;
using testing::ReadFile;

const char* kSmallPlan = R"(format: omnitune-plan/1
name: small
experiments:
  - kind: wheel_step
    motion: w
    file: motors/w.csv
    levels: [4.4, 1.7]
    hold: 0.5
    lead: 0.2
  - kind: body_step
    motion: v
    file: body/v.csv
    levels: [0.25, 0.5]
    hold: 0.5
    lead: 0.2
)";

TEST(SimulateCli, WritesADatasetThatInspectReads) {
  const TempDir tmp;
  WriteFile(tmp / "plan.yaml", kSmallPlan);
  const auto r = RunOmnitune("simulate --robot '" + PaperRobotFile() + "' --plan '" + tmp / "plan.yaml" +
                             "' -o '" + tmp / "out" + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(tmp / "out/motors/w.csv"));
  EXPECT_TRUE(fs::exists(tmp / "out/body/v.csv"));
  const auto inspect = RunOmnitune("inspect --json '" + tmp / "out/dataset.yaml" + "'");
  ASSERT_EQ(inspect.code, 0) << inspect.err;
  EXPECT_THAT(inspect.out, HasSubstr("\"kind\": \"body_step\""));
  // The headerless body log has the 14 columns of the real robot's logs.
  const std::string body = ReadFile(tmp / "out/body/v.csv");
  const std::string first = body.substr(0, body.find('\n'));
  EXPECT_EQ(std::count(first.begin(), first.end(), ','), 13);
}

TEST(SimulateCli, BadRobotExitsTwoWithTheKey) {
  const TempDir tmp;
  WriteFile(tmp / "plan.yaml", kSmallPlan);
  std::string robot = ReadFile(PaperRobotFile());
  robot = plant::testing::ReplaceAll(robot, "mass: 25.0", "mass: -3");
  WriteFile(tmp / "robot.yaml", robot);
  const auto r = RunOmnitune("simulate --robot '" + tmp / "robot.yaml" + "' --plan '" +
                             tmp / "plan.yaml" + "' -o '" + tmp / "out" + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr(tmp / "robot.yaml" +
                               ":17:9: chassis.mass: found '-3', expected a value > 0 [kg]"));
  EXPECT_FALSE(fs::exists(tmp / "out"));
}

TEST(SimulateCli, WheelCountNotMatchingTheAnglesExitsTwo) {
  const TempDir tmp;
  WriteFile(tmp / "plan.yaml", kSmallPlan);
  std::string robot = ReadFile(PaperRobotFile());
  robot = plant::testing::ReplaceAll(robot, "count: 3", "count: 4");
  WriteFile(tmp / "robot.yaml", robot);
  const auto r = RunOmnitune("simulate --robot '" + tmp / "robot.yaml" + "' --plan '" +
                             tmp / "plan.yaml" + "' -o '" + tmp / "out" + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("wheels.angles: has 3 entries but wheels.count is 4"));
}

TEST(SimulateCli, BadPlanExitsTwo) {
  const TempDir tmp;
  WriteFile(tmp / "plan.yaml",
            plant::testing::ReplaceAll(std::string(kSmallPlan), "hold: 0.5\n    lead: 0.2\n  - kind",
                                       "hold: 0\n    lead: 0.2\n  - kind"));
  const auto r = RunOmnitune("simulate --robot '" + PaperRobotFile() + "' --plan '" + tmp / "plan.yaml" +
                             "' -o '" + tmp / "out" + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr(tmp / "plan.yaml" +
                               ":8:11: experiments[0].hold: found '0', expected a value > 0"));
  const auto missing = RunOmnitune("simulate --robot '" + PaperRobotFile() + "' --plan '" +
                                   tmp / "nope.yaml" + "' -o '" + tmp / "out" + "'");
  EXPECT_EQ(missing.code, 2);
  EXPECT_THAT(missing.err, HasSubstr("--plan"));
}

TEST(SimulateCli, IdealPlantOption) {
  const TempDir tmp;
  WriteFile(tmp / "plan.yaml", kSmallPlan);
  const auto r = RunOmnitune("simulate --plant ideal --robot '" + PaperRobotFile() + "' --plan '" +
                             tmp / "plan.yaml" + "' -o '" + tmp / "out" + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(tmp / "out/dataset.yaml"));
}

}  // namespace
}  // namespace omnitune
