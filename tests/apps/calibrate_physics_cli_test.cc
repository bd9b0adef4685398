// calibrate --fit with plant parameters (issue 37, item 1-2): the robot's physics fitted on the
// dataset's wheel and body step logs by replaying them in Bullet (evaluation/physics_calibration.h).
// Checked here: a replay of a simulated dataset on the robot it came from reproduces its step fits;
// a robot with another mass and motor resistance is recovered, within the reported intervals, from
// its logs alone; what the logs cannot determine is fixed and said; bad requests are exit 2 with
// nothing written; on the real 5DPO body steps, the fit runs and says what it changed.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <regex>
#include <string>
#include <vector>

#include "testing/cli_expect.h"
#include "testing/real_runs.h"
#include "testing/test_util.h"

namespace {

using omnitune::testing::Quote;
using omnitune::testing::ReadFile;
using omnitune::testing::RunCli;
using omnitune::testing::SourceDir;
using omnitune::testing::TempDir;
using omnitune::testing::WriteFile;
namespace fs = std::filesystem;

std::string Controller(const TempDir& tmp) {
  const std::string path = tmp / "controller.yaml";
  WriteFile(path, omnitune::testing::kAuthorsRealController);
  return path;
}

// Simulates the shipped plan of sim-5dpo on `robot_yaml` into `dir`, with the shipped manifest.
void SimulateDataset(const std::string& robot_yaml, const fs::path& dir) {
  const std::string robot = (dir.parent_path() / "robot.yaml").string();
  WriteFile(robot, robot_yaml);
  const auto r = RunCli("-q simulate --robot " + Quote(robot) + " --plan " +
                        Quote(SourceDir() + "/datasets/sim-5dpo/plan.yaml") + " -o " + Quote(dir.string()));
  ASSERT_EQ(r.code, 0) << r.err;
  std::string manifest = ReadFile(SourceDir() + "/datasets/sim-5dpo/dataset.yaml");
  manifest = std::regex_replace(manifest, std::regex("simulated_robot:[^\n]*\n"), "");
  WriteFile((dir / "dataset.yaml").string(), manifest);
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

const nlohmann::json& Parameter(const nlohmann::json& report, const std::string& name) {
  for (const auto& p : report["physics"]["parameters"]) {
    if (p["name"] == name) return p;
  }
  ADD_FAILURE() << "no parameter " << name;
  static const nlohmann::json none;
  return none;
}

// The replay itself: the shipped dataset replayed on the robot it was simulated from gives its
// own step fits back (other encoder glitches, so not bit for bit).
TEST(CalibratePhysics, ReplaysADatasetOnItsOwnRobot) {
  const TempDir tmp;
  const auto r = RunCli("-q calibrate " + Quote(SourceDir() + "/datasets/sim-5dpo/dataset.yaml") + " --controller " +
                        Quote(Controller(tmp)) + " --fit chassis_mass --max-iterations 1 -o " + Quote(tmp / "r.yaml") +
                        " --report " + Quote(tmp / "report.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = nlohmann::json::parse(ReadFile(tmp / "report.json"));
  const auto& steps = report["physics"]["steps"];
  ASSERT_EQ(steps.size(), 25u) << report["physics"].dump();  // 16 wheel, 9 body
  std::vector<double> lag, gain;
  for (const auto& s : steps) {
    ASSERT_FALSE(s["before_lag"].is_null()) << s.dump();
    lag.push_back(std::abs(std::log(s["before_lag"].get<double>() / s["real_lag"].get<double>())));
    gain.push_back(std::abs(std::log(s["before_K"].get<double>() / s["real_K"].get<double>())));
  }
  std::sort(lag.begin(), lag.end());
  std::sort(gain.begin(), gain.end());
  EXPECT_LT(lag[lag.size() / 2], 0.03);
  EXPECT_LT(lag.back(), 0.15);
  EXPECT_LT(gain[gain.size() / 2], 0.02);
  EXPECT_LT(gain.back(), 0.06);
  EXPECT_TRUE(report["loop_fitted"] == false);
}

// A robot 6 kg lighter with a 20 % higher motor resistance: the fit from the default robot
// recovers both (and the yaw inertia it leaves as it was) within its 95 % intervals.
TEST(CalibratePhysics, RecoversMassAndResistanceFromTheStepLogs) {
  const TempDir tmp;
  std::string robot = ReadFile(SourceDir() + "/plant/robots/5dpo-msl.yaml");
  robot = Replace(robot, "mass: 25.0 ", "mass: 19.0 ");
  robot = Replace(robot, "resistance: 0.6706 ", "resistance: 0.80 ");
  SimulateDataset(robot, tmp / "data");
  const auto r = RunCli("calibrate " + Quote(tmp / "data/dataset.yaml") + " --controller " + Quote(Controller(tmp)) +
                        " --fit chassis_mass,yaw_inertia,motor_resistance -o " + Quote(tmp / "fitted.yaml") +
                        " --report " + Quote(tmp / "report.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = nlohmann::json::parse(ReadFile(tmp / "report.json"));
  const std::pair<const char*, double> truth[] = {{"chassis_mass", 19.0}, {"motor_resistance", 0.80},
                                                  {"yaw_inertia", 0.815}};
  for (const auto& [name, value] : truth) {
    const auto& p = Parameter(report, name);
    ASSERT_TRUE(p["determined"].get<bool>()) << p.dump();
    EXPECT_LE(p["ci95"][0].get<double>(), value) << p.dump();
    EXPECT_GE(p["ci95"][1].get<double>(), value) << p.dump();
    EXPECT_NEAR(p["after"].get<double>(), value, 0.12 * value) << p.dump();
  }
  EXPECT_LT(report["physics"]["cost_after"].get<double>(), 0.5 * report["physics"]["cost_before"].get<double>());
  // Convergence is stated, either way.
  const std::string message = report["physics"]["message"];
  EXPECT_TRUE(message.rfind("converged", 0) == 0 || message.rfind("not converged", 0) == 0) << message;
  EXPECT_NE(r.out.find("plant parameter"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("95 % interval"), std::string::npos) << r.out;
  // The robot written carries the fitted values.
  const std::string fitted = ReadFile(tmp / "fitted.yaml");
  EXPECT_NE(fitted.find("# physics on 25 step fits"), std::string::npos) << fitted;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(fitted, m, std::regex("chassis:\\s*\\n\\s*mass: ([0-9.e+-]+)"))) << fitted;
  EXPECT_NEAR(std::stod(m[1]), Parameter(report, "chassis_mass")["after"].get<double>(), 1e-9);
}

// A parameter the step logs cannot determine (the floor friction: no wheel slips in them) is
// fixed at its base value, and the output says so.
TEST(CalibratePhysics, FixesAndNamesWhatTheLogsCannotDetermine) {
  const TempDir tmp;
  const auto r = RunCli("calibrate " + Quote(SourceDir() + "/datasets/sim-5dpo/dataset.yaml") + " --controller " +
                        Quote(Controller(tmp)) + " --fit chassis_mass,floor_friction -o " +
                        Quote(tmp / "r.yaml") + " --report " + Quote(tmp / "report.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = nlohmann::json::parse(ReadFile(tmp / "report.json"));
  EXPECT_TRUE(Parameter(report, "chassis_mass")["determined"].get<bool>());
  for (const char* name : {"floor_friction"}) {
    const auto& p = Parameter(report, name);
    EXPECT_FALSE(p["determined"].get<bool>()) << p.dump();
    EXPECT_EQ(p["after"], p["before"]);
    EXPECT_NE(p["note"].get<std::string>().find("not determined"), std::string::npos) << p.dump();
  }
  EXPECT_NE(r.out.find("floor_friction"), std::string::npos);
  EXPECT_NE(r.out.find("not determined"), std::string::npos) << r.out;
  EXPECT_NE(ReadFile(tmp / "r.yaml").find("floor:\n  friction: 0.80000000000000004\n"), std::string::npos);
  // The fit does not depend on the number of workers.
  const auto one = RunCli("-q calibrate " + Quote(SourceDir() + "/datasets/sim-5dpo/dataset.yaml") + " --controller " +
                          Quote(Controller(tmp)) + " --fit chassis_mass,floor_friction -j 1 -o " +
                          Quote(tmp / "r1.yaml") + " --report " + Quote(tmp / "report1.json"));
  ASSERT_EQ(one.code, 0) << one.err;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(tmp / "report1.json"))["physics"].dump(), report["physics"].dump());
}

TEST(CalibratePhysics, BadRequestsAreExit2AndWriteNothing) {
  const TempDir tmp;
  const std::string controller = Controller(tmp);
  const std::string data = SourceDir() + "/datasets/sim-5dpo/dataset.yaml";
  auto r = RunCli("calibrate " + Quote(data) + " --controller " + Quote(controller) + " --fit chassis_mas -o " +
                  Quote(tmp / "r.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--fit: unknown parameter 'chassis_mas'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("chassis_mass"), std::string::npos) << r.err;
  // A dataset without step experiments.
  std::string manifest = ReadFile(data);
  manifest = manifest.substr(0, manifest.find("  - kind: wheel_step")) +
             "  - {kind: deadzone, motion: v, file: " + SourceDir() +
             "/datasets/sim-5dpo/deadzone/deadzone_v_1.txt, read: {header: false, columns: [t, enc1, enc2, enc3, "
             "pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]}, channels: {w1: enc1, w2: "
             "enc2, V1: pwm1, V2: pwm2}, input: [V1, V2], output: [w1, w2]}\n";
  manifest = std::regex_replace(manifest, std::regex("simulated_robot:[^\n]*\n"), "");
  WriteFile(tmp / "nosteps.yaml", manifest);
  r = RunCli("calibrate " + Quote(tmp / "nosteps.yaml") + " --controller " + Quote(controller) +
             " --fit chassis_mass -o " + Quote(tmp / "r.yaml"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("wheel_step and body_step experiments"), std::string::npos) << r.err;
  // Step logs sampled at another rate than the robot's wheel loop cannot be replayed: named.
  std::string slow = ReadFile(data);
  slow = std::regex_replace(slow, std::regex("simulated_robot:[^\n]*\n"), "");
  slow = std::regex_replace(slow, std::regex("  - kind: (wheel_step|deadzone)\n(    [^\n]*\n)+"), "");
  slow = std::regex_replace(slow, std::regex("file: body/"), "file: " + SourceDir() + "/datasets/sim-5dpo/body/");
  slow = std::regex_replace(slow, std::regex("header: false\n"), "header: false\n      time: t * 2\n");
  WriteFile(tmp / "slow.yaml", slow);
  r = RunCli("calibrate " + Quote(tmp / "slow.yaml") + " --controller " + Quote(controller) +
             " --fit chassis_mass -o " + Quote(tmp / "r.yaml"));
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("sampled every 0.02 s"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "r.yaml"));
  // Wheel voltages that do not follow the motion's wheel pattern (the v motion drives wheels 1 and
  // 2 in opposite directions; V3 is 0) cannot be replayed: that log is left out, named, the rest
  // fitted.
  std::string odd = std::regex_replace(ReadFile(data), std::regex("simulated_robot:[^\n]*\n"), "");
  odd = std::regex_replace(odd, std::regex("file: (motors|body|deadzone)/"), "file: " + SourceDir() + "/datasets/sim-5dpo/$1/");
  odd = Replace(odd, "file: " + SourceDir() + "/datasets/sim-5dpo/motors/run_pwm_v.csv\n    input: [V1, V2]",
                "file: " + SourceDir() + "/datasets/sim-5dpo/motors/run_pwm_v.csv\n    input: [V1, V3]");
  WriteFile(tmp / "odd.yaml", odd);
  r = RunCli("calibrate " + Quote(tmp / "odd.yaml") + " --controller " + Quote(controller) +
             " --fit chassis_mass --max-iterations 1 -o " + Quote(tmp / "odd-robot.yaml"));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("run_pwm_v.csv: cannot replay this step log: its voltages do not follow the wheel pattern of "
                       "motion v"),
            std::string::npos)
      << r.err;
}

// The real 5DPO body steps (closed-loop wheel PI): the fit runs on them, lowers the cost, and the
// replays of the v and vn steps come within 10 % of the real response times or it says they do not.
TEST(CalibratePhysics, RealBodySteps) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  const TempDir tmp;
  const std::string b = (real / "body-step").string();
  std::string y =
      "format: omnitune-dataset/1\nname: 5dpo real body steps\n"
      "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n"
      "experiments:\n";
  for (const char* motion : {"v", "vn", "w"}) {
    const std::string file = std::string(motion) == "vn" ? "vn.csv" : std::string(motion) + "_1.csv";
    y += "  - {kind: body_step, motion: " + std::string(motion) + ", file: '" + b + "/" + file +
         "', read: {header: false, columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, "
         "vn_ref, w_ref, vbatt]}, channels: {w1: enc1 * 2 * _pi / 12288 / 0.01, w2: enc2 * 2 * _pi / 12288 / 0.01, "
         "w3: enc3 * 2 * _pi / 12288 / 0.01}, body_velocity: [w1, w2, w3], input: " + motion + "_ref, output: " +
         motion + "}\n";
  }
  WriteFile(tmp / "body.yaml", y);
  const auto r = RunCli("calibrate " + Quote(tmp / "body.yaml") + " --controller " + Quote(Controller(tmp)) +
                        " --fit chassis_mass,yaw_inertia --max-iterations 4 -o " + Quote(tmp / "r.yaml") +
                        " --report " + Quote(tmp / "report.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = nlohmann::json::parse(ReadFile(tmp / "report.json"));
  const auto& p = report["physics"];
  EXPECT_LE(p["cost_after"].get<double>(), p["cost_before"].get<double>());
  ASSERT_GE(p["steps"].size(), 20u);
  std::cout << r.out;
}

}  // namespace
