// Robot descriptions and plans: the default files, and clear messages for bad ones.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>

#include "omnitune/plant/plan.h"
#include "omnitune/plant/robot.h"
#include "omnitune/plant/simulate.h"
#include "slurp.h"
#include "testing/test_util.h"

namespace omnitune::plant {
namespace {

using omnitune::plant::testing::DropLines;
using omnitune::plant::testing::ReplaceAll;
using omnitune::plant::testing::Slurp;
using omnitune::testing::SourceDir;
using omnitune::testing::TempDir;
using omnitune::testing::WriteFile;
using ::testing::HasSubstr;

std::string DefaultRobotPath() { return SourceDir() + "/plant/robots/5dpo-msl.yaml"; }

TEST(RobotDescription, DefaultFileIsTheBuiltInRobot) {
  const RobotDescription f = LoadRobot(DefaultRobotPath());
  const RobotDescription d = Default5dpoRobot();
  ASSERT_EQ(f.wheels.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(f.wheels.wheel_angles_deg[i], d.wheels.wheel_angles_deg[i]);
    EXPECT_EQ(f.wheels.wheel_distance[i], 0.191367);
    EXPECT_EQ(f.wheels.wheel_diameter[i], 0.098566);
    EXPECT_EQ(f.wheels.wheel_signs[i], -1.0);
  }
  EXPECT_EQ(f.name, d.name);
  EXPECT_EQ(f.wheel_mass, d.wheel_mass);
  EXPECT_EQ(f.wheel_inertia, d.wheel_inertia);
  EXPECT_EQ(f.chassis_mass, d.chassis_mass);
  EXPECT_EQ(f.chassis_yaw_inertia, d.chassis_yaw_inertia);
  EXPECT_EQ(f.chassis_tilt_inertia, d.chassis_tilt_inertia);
  EXPECT_EQ(f.com_height, d.com_height);
  EXPECT_EQ(f.gear_ratio, 12.0);
  EXPECT_EQ(f.motor.resistance, d.motor.resistance);
  EXPECT_EQ(f.motor.torque_constant, d.motor.torque_constant);
  EXPECT_EQ(f.motor.back_emf_constant, d.motor.back_emf_constant);
  EXPECT_EQ(f.motor.rotor_inertia, d.motor.rotor_inertia);
  EXPECT_EQ(f.motor.viscous_friction, d.motor.viscous_friction);
  EXPECT_EQ(f.motor.coulomb_friction, d.motor.coulomb_friction);
  EXPECT_EQ(f.motor.static_friction, d.motor.static_friction);
  EXPECT_EQ(f.supply_voltage, d.supply_voltage);
  EXPECT_EQ(f.pwm_max, 1023);
  EXPECT_EQ(f.vbatt_resolution, d.vbatt_resolution);
  EXPECT_EQ(f.vbatt_noise, d.vbatt_noise);
  EXPECT_EQ(f.encoder_pulses, 1024);
  EXPECT_EQ(f.TicksPerWheelRev(), 12288.0);
  EXPECT_EQ(f.sample_period, 0.01);
  EXPECT_EQ(f.glitch_missed, d.glitch_missed);
  EXPECT_EQ(f.glitch_double, d.glitch_double);
  EXPECT_EQ(f.floor_friction, d.floor_friction);
  EXPECT_EQ(f.roller_friction, d.roller_friction);
  EXPECT_EQ(f.roller_static_friction, d.roller_static_friction);
  EXPECT_EQ(f.friction_spread, d.friction_spread);
  EXPECT_EQ(f.physics_step, 0.002);
  EXPECT_EQ(f.solver_iterations, d.solver_iterations);
  EXPECT_EQ(f.rest_solver_iterations, d.rest_solver_iterations);
  EXPECT_TRUE(f.IsOmni3());
  // The motor's free-wheel gain is the paper's K (Table 1 mean 2.7374 rad/s/V) within 1 %.
  EXPECT_NEAR(f.WheelGain(), 2.7374, 0.03);
}

// Writes the default description with `from` replaced by `to` and returns the load error.
std::string LoadError(const TempDir& tmp, const std::string& from, const std::string& to) {
  std::string text = Slurp(DefaultRobotPath());
  const std::string edited =
      to == "<drop line>" ? DropLines(text, from) : ReplaceAll(text, from, to);
  EXPECT_NE(edited, text) << "pattern not found: " << from;
  const std::string path = tmp / "robot.yaml";
  WriteFile(path, edited);
  try {
    (void)LoadRobot(path);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(RobotDescription, BadFilesGiveFileLineAndKey) {
  const TempDir tmp;
  const std::string f = tmp / "robot.yaml";
  EXPECT_THAT(LoadError(tmp, "  mass: 25.0 ", "<drop line>"),
              HasSubstr(f + ":17:3: chassis.mass: missing"));
  EXPECT_THAT(LoadError(tmp, "mass: 25.0", "mass: -25.0"),
              HasSubstr(f + ":17:9: chassis.mass: found '-25.0', expected a value > 0"));
  EXPECT_THAT(LoadError(tmp, "resistance: 0.6706", "resistance: 0"),
              HasSubstr("motor.resistance: found '0', expected a value > 0 [ohm]"));
  EXPECT_THAT(LoadError(tmp, "angles: [-60, 60, 180]", "angles: [-60, 60]"),
              HasSubstr(f + ":10:11: wheels.angles: has 2 entries but wheels.count is 3"));
  EXPECT_THAT(LoadError(tmp, "signs: [-1, -1, -1]", "signs: [-1, -1]"),
              HasSubstr("wheels.signs: has 2 entries, expected one per wheel (3)"));
  EXPECT_THAT(LoadError(tmp, "signs: [-1, -1, -1]", "signs: [-1, 2, -1]"),
              HasSubstr("wheels.signs[1]: found '2'"));
  EXPECT_THAT(LoadError(tmp, "ratio: 12", "ratio: twelve"),
              HasSubstr("gearbox.ratio: found 'twelve', expected a number"));
  EXPECT_THAT(LoadError(tmp, "ratio: 12", "ratio: 12\n  backlash: 0.1"),
              HasSubstr("gearbox.backlash: unknown key, expected one of: ratio"));
  EXPECT_THAT(LoadError(tmp, "static_friction: 0.06752", "static_friction: 0.01"),
              HasSubstr("motor.static_friction: found '0.01', expected >= motor.coulomb_friction"));
  EXPECT_THAT(LoadError(tmp, "omnitune-robot/1", "omnitune-robot/2"),
              HasSubstr("format: found 'omnitune-robot/2'"));
  EXPECT_THAT(
      LoadError(tmp, "sample_period: 0.01 ", "sample_period: 0.0105 "),
      HasSubstr("encoder.sample_period = 0.0105, expected a whole multiple of physics.step"));
  EXPECT_THAT(LoadError(tmp, "chassis:", "chassis: ["), HasSubstr("YAML syntax error"));
}

// Values no robot this tool simulates can have (issue 15: a mass of 1e300 used to simulate and
// exit 0): refused with the file, the key and the range.
TEST(RobotDescription, AbsurdPhysicalValuesAreRefusedWithTheirRange) {
  const TempDir tmp;
  const std::string f = tmp / "robot.yaml";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"  mass: 25.0 ", "  mass: 1e300 "},
      {"mass: 0.4 ", "mass: 1e9 "},
      {"yaw_inertia: 0.815", "yaw_inertia: 1e300"},
      {"ratio: 12", "ratio: 1e9"},
      {"resistance: 0.6706", "resistance: 1e300"},
      {"torque_constant: 0.027779", "torque_constant: 1e6"},
      {"rotor_inertia: 1.4e-5", "rotor_inertia: 50"},
      {"static_friction: 0.06752", "static_friction: 1e9"},
      {"voltage: 28.2", "voltage: 1e9"},
      {"pwm_max: 1023", "pwm_max: 2000000000"},
      {"pulses_per_rev: 1024", "pulses_per_rev: 2000000000"},
      {"friction: 0.8 ", "friction: 1e12 "},
  };
  const std::vector<std::string> expected = {
      "chassis.mass = 1e+300, expected in [0.01, 10000] kg",
      "wheels.mass = 1000000000, expected in [0.001, 100] kg",
      "chassis.yaw_inertia = 1e+300, expected in [1e-6, 10000] kg m^2",
      "gearbox.ratio = 1000000000, expected in [0.1, 10000]",
      "motor.resistance = 1e+300, expected in [0.001, 1000] ohm",
      "motor.torque_constant = 1000000, expected in [0.0001, 100] N m/A",
      "motor.rotor_inertia = 50, expected in [0, 1] kg m^2",
      "motor.static_friction = 1000000000, expected in [0, 1000] N m",
      "supply.voltage = 1000000000, expected in [0.1, 1000] V",
      "supply.pwm_max = 2000000000, expected in [1, 1000000]",
      "encoder.pulses_per_rev = 2000000000, expected in [1, 10000000]",
      "floor.friction = 1e+12, expected in (0, 10]",
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string error = LoadError(tmp, cases[i].first, cases[i].second);
    EXPECT_EQ(error.rfind(f + ":", 0), 0U) << error;  // the file, then the line of the value
    EXPECT_THAT(error, HasSubstr(": " + expected[i])) << cases[i].second;
  }
}

// A mass, an inertia, a gear ratio or a motor constant of 1e-300 was accepted: the simulation ran to
// exit 0 and logged a robot that never moved. Each has a physically sensible lower bound.
TEST(RobotDescription, VanishingPhysicalValuesAreRefusedWithTheirRange) {
  const TempDir tmp;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"  mass: 25.0 ", "chassis.mass = 1e-300, expected in [0.01, 10000] kg"},
      {"mass: 0.4 ", "wheels.mass = 1e-300, expected in [0.001, 100] kg"},
      {"inertia: 6.0e-4", "wheels.inertia = 1e-300, expected in [1e-8, 10] kg m^2"},
      {"tilt_inertia: 0.6", "chassis.tilt_inertia = 1e-300, expected in [1e-6, 10000] kg m^2"},
      {"com_height: 0.1", "chassis.com_height = 1e-300, expected in [0.001, 5] m"},
      {"ratio: 12", "gearbox.ratio = 1e-300, expected in [0.1, 10000]"},
      {"resistance: 0.6706", "motor.resistance = 1e-300, expected in [0.001, 1000] ohm"},
      {"back_emf_constant: 0.027779", "motor.back_emf_constant = 1e-300, expected in [0.0001, 100] V s/rad"},
      {"voltage: 28.2", "supply.voltage = 1e-300, expected in [0.1, 1000] V"},
      {"diameter: 0.098566", "diameter = 1e-300, expected in [0.005, 2] m"},
  };
  for (const auto& [key, message] : cases) {
    const std::string name = key.substr(0, key.find(':') + 1);
    const std::string error = LoadError(tmp, key, name + " 1e-300");
    EXPECT_THAT(error, HasSubstr(message)) << key;
  }
}

TEST(RobotDescription, ValidateNamesTheField) {
  RobotDescription d = Default5dpoRobot();
  d.wheel_mass = -1;
  try {
    d.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("wheels.mass = -1, expected in [0.001, 100] kg"));
  }
}

const char* kPlan = R"(format: omnitune-plan/1
name: p
seed: 3
experiments:
  - kind: wheel_step
    motion: v
    file: a.csv
    levels: [4.7, 2.8]
    hold: 1.0
  - kind: deadzone
    motion: w
    file: dz_{n}.txt
    repeat: 2
    start: 1.0
    step: 0.1
    stop: 2.0
    hold: 0.5
)";

std::string PlanError(const TempDir& tmp, const std::string& from, const std::string& to) {
  std::string text = kPlan;
  const std::string edited =
      to == "<drop line>" ? DropLines(text, from) : ReplaceAll(text, from, to);
  EXPECT_NE(edited, text) << "pattern not found: " << from;
  const std::string path = tmp / "plan.yaml";
  WriteFile(path, edited);
  try {
    (void)LoadPlan(path);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Plan, ReadsAGoodPlan) {
  const TempDir tmp;
  WriteFile(tmp / "plan.yaml", kPlan);
  const Plan p = LoadPlan(tmp / "plan.yaml");
  ASSERT_EQ(p.experiments.size(), 2u);
  EXPECT_EQ(p.seed, 3u);
  EXPECT_EQ(p.experiments[0].levels, (std::vector<double>{4.7, 2.8}));
  EXPECT_EQ(p.experiments[1].FileOf(2), "dz_2.txt");
  EXPECT_DOUBLE_EQ(p.experiments[0].Duration(), 2.0 + 2.0);
  EXPECT_EQ(p.experiments[0].pi.Kc, PaperWheelPi().Kc);
}

TEST(Plan, BadPlansGiveFileLineAndKey) {
  const TempDir tmp;
  const std::string f = tmp / "plan.yaml";
  EXPECT_THAT(PlanError(tmp, "kind: wheel_step", "kind: ramp"),
              HasSubstr(f + ":5:11: experiments[0].kind: unknown kind 'ramp'"));
  EXPECT_THAT(PlanError(tmp, "motion: v\n", "motion: x\n"),
              HasSubstr("experiments[0].motion: unknown motion 'x'"));
  EXPECT_THAT(PlanError(tmp, "    levels: [4.7, 2.8]", "<drop line>"),
              HasSubstr(f + ":5:5: experiments[0].levels: missing"));
  EXPECT_THAT(PlanError(tmp, "hold: 1.0", "hold: -1"),
              HasSubstr("experiments[0].hold: found '-1', expected a value > 0"));
  EXPECT_THAT(PlanError(tmp, "file: dz_{n}.txt", "file: dz.txt"), HasSubstr("needs '{n}'"));
  EXPECT_THAT(PlanError(tmp, "stop: 2.0", "stop: 0.5"),
              HasSubstr("experiments[1].stop: found '0.5', expected >= start"));
  EXPECT_THAT(PlanError(tmp, "seed: 3", "seed: 3\nspeed: 2"), HasSubstr("speed: unknown key"));
  EXPECT_THAT(PlanError(tmp, "hold: 1.0", "hold: 1.0\n    controller: {Kc: 0.5}"),
              HasSubstr("experiments[0].controller: only for kind body_step"));
  EXPECT_THAT(PlanError(tmp, "file: a.csv", "file: dz_1.txt"),
              HasSubstr("'dz_1.txt' is written by another experiment"));
}

// "file: ." named the output folder ("<out>/.: is a folder", no plan key); "{n}" twice replaced
// only the first.
TEST(Plan, FileNamesTheOutputFolderOrRepeatsTheTrialNumber) {
  const TempDir tmp;
  EXPECT_THAT(PlanError(tmp, "file: a.csv", "file: ."),
              HasSubstr("experiments[0].file: '.' names the output folder itself, expected a file name"));
  EXPECT_THAT(PlanError(tmp, "file: a.csv", "file: ~/w.csv"),
              HasSubstr("experiments[0].file: '~/w.csv' starts with '~', which is not expanded to a home folder"));
  EXPECT_THAT(PlanError(tmp, "file: a.csv", "file: '~'"), HasSubstr("starts with '~'"));
  WriteFile(tmp / "plan.yaml", ReplaceAll(kPlan, "file: dz_{n}.txt", "file: 't{n}/dz_{n}_{n}.txt'"));
  EXPECT_EQ(LoadPlan(tmp / "plan.yaml").experiments[1].FileOf(12), "t12/dz_12_12.txt");
}

// A wheel step of 1e300 V ran with the PWM clamped at its maximum and exit 0: levels are bounded
// where the plan is read, and by the robot's supply voltage where the plan meets the robot.
TEST(Plan, LevelsAreBoundedByThePlanAndByTheSupply) {
  const TempDir tmp;
  EXPECT_THAT(PlanError(tmp, "levels: [4.7, 2.8]", "levels: [4.7, 1e300]"),
              HasSubstr("experiments[0].levels[1]: found 1e+300, expected a level in [-1000, 1000] V"));
  WriteFile(tmp / "plan.yaml", ReplaceAll(kPlan, "levels: [4.7, 2.8]", "levels: [4.7, 40]"));
  const Plan plan = LoadPlan(tmp / "plan.yaml");
  const RobotDescription robot = LoadRobot(DefaultRobotPath());
  try {
    (void)SimulatePlan(robot, plan, PlantKind::kIdeal, "r.yaml", "plan.yaml");
    FAIL() << "a 40 V step on a 28.2 V supply ran";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("experiments[0].levels[1]: found 40 V, expected at most the supply voltage of "
                                    "r.yaml (28.2 V, supply.voltage); the PWM would saturate"));
  }
  WriteFile(tmp / "plan.yaml", ReplaceAll(kPlan, "stop: 2.0", "stop: 30.0"));
  EXPECT_THROW((void)SimulatePlan(robot, LoadPlan(tmp / "plan.yaml"), PlantKind::kIdeal, "", ""),
               std::invalid_argument);
  WriteFile(tmp / "plan.yaml", ReplaceAll(kPlan, "hold: 1.0", "hold: 1e-9"));
  try {
    (void)SimulatePlan(robot, LoadPlan(tmp / "plan.yaml"), PlantKind::kIdeal, "r.yaml", "plan.yaml");
    FAIL() << "a level held for 1e-9 s ran";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("experiments[0].hold: found 1e-09 s, expected at least one sample period of "
                                    "r.yaml (0.01 s, encoder.sample_period)"));
  }
}

}  // namespace
}  // namespace omnitune::plant

namespace omnitune::plant {
namespace {

TEST(RobotDescriptionWriter, RoundTripsEveryKeyIncludingTheLoop) {
  RobotDescription d = Default5dpoRobot();
  d.name = "a \"quoted\" name";
  d.loop = {0.11, 0.02, 0.07, 0.001, 0.002};
  const omnitune::testing::TempDir dir;
  omnitune::testing::WriteFile(dir / "r.yaml", WriteRobotYaml(d));
  const RobotDescription e = LoadRobot(dir / "r.yaml");
  EXPECT_EQ(e.name, d.name);
  EXPECT_EQ(e.loop.command_latency, 0.11);
  EXPECT_EQ(e.loop.pose_latency, 0.02);
  EXPECT_EQ(e.loop.reference_lag, 0.07);
  EXPECT_EQ(e.loop.pose_noise, 0.001);
  EXPECT_EQ(e.loop.heading_noise, 0.002);
  EXPECT_EQ(e.motor.static_friction, d.motor.static_friction);
  EXPECT_EQ(e.roller_static_friction, d.roller_static_friction);
  EXPECT_EQ(e.wheels.size(), d.wheels.size());
  EXPECT_EQ(e.wheels.wheel_angles_deg[1], d.wheels.wheel_angles_deg[1]);
  EXPECT_EQ(WriteRobotYaml(e), WriteRobotYaml(d));
}

// Range checks run on the description once read; their messages still carry the line.
TEST(RobotDescription, RangeMessagesNameTheLineOfTheValue) {
  const TempDir dir;
  const std::string base = Slurp(SourceDir() + "/plant/robots/5dpo-msl.yaml");
  const std::size_t at = base.find("ratio: ");
  ASSERT_NE(at, std::string::npos);
  const std::size_t line = 1 + static_cast<std::size_t>(std::count(base.begin(), base.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  const std::size_t column = at - base.rfind('\n', at) + 7;  // 1-based column of the value
  const std::size_t end = base.find_first_of(" \n", at + 7);
  WriteFile(dir / "r.yaml", base.substr(0, at) + "ratio: 1e9" + base.substr(end));
  try {
    (void)omnitune::plant::LoadRobot(dir / "r.yaml");
    FAIL() << "accepted a gear ratio of 1e9";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("r.yaml:" + std::to_string(line) + ":" + std::to_string(column) +
                                    ": gearbox.ratio = 1000000000, expected in [0.1, 10000]"));
  }
}

TEST(RobotDescriptionWriter, BadLoopValuesAreNamed) {
  const omnitune::testing::TempDir dir;
  const std::string base = omnitune::testing::ReadFile(omnitune::testing::SourceDir() + "/plant/robots/5dpo-msl.yaml");
  omnitune::testing::WriteFile(dir / "neg.yaml", base + "loop: {command_latency: -0.1}\n");
  try {
    (void)LoadRobot(dir / "neg.yaml");
    FAIL() << "accepted a negative latency";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("loop.command_latency"), std::string::npos) << e.what();
  }
  omnitune::testing::WriteFile(dir / "big.yaml", base + "loop: {pose_latency: 5}\n");
  EXPECT_THROW((void)LoadRobot(dir / "big.yaml"), std::invalid_argument);
  omnitune::testing::WriteFile(dir / "key.yaml", base + "loop: {latency: 0.1}\n");
  try {
    (void)LoadRobot(dir / "key.yaml");
    FAIL() << "accepted an unknown key";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("loop.latency"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace omnitune::plant
