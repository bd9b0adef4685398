// Calibration of the default robot against the paper's Tables 1-3: open-loop wheel steps, closed-
// loop body steps and dead-zone staircases, measured (gain, 63 % rise time, largest still level)
// on the simulated ground truth. The per-motion differences come from the physics only: the
// robot description has no per-motion parameter, and the physics tests below switch the causes
// off (roller friction, the yaw inertia's difference from the reflected mass) to show it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "omnitune/plant/simulate.h"
#include "step_measure.h"

namespace omnitune::plant {
namespace {

using testing::Component;
using testing::BodyStep;
using testing::MeasureStep;
using testing::StepFigures;

constexpr double kT = 0.01;

// Open-loop step lo -> hi while moving (from rest to hi, down to lo, up to hi) on the most loaded
// wheel.
StepFigures WheelStep(const RobotDescription& robot, control::Axis m, double hi, double lo) {
  PlannedExperiment e;
  e.kind = PlanKind::kWheelStep;
  e.motion = m;
  e.file = "x.csv";
  e.levels = {hi, lo, hi};
  e.hold = 1.5;
  e.lead = 0.2;
  const ExperimentLog log = RunExperiment(robot, e, 1, 11);
  const control::WheelVector pattern = MotionPattern(robot, m);
  int j = 0;
  pattern.cwiseAbs().maxCoeff(&j);
  const std::size_t k_step = static_cast<std::size_t>(std::lround((e.lead + 2 * e.hold) / kT));
  const double sign = pattern[j] > 0 ? 1.0 : -1.0;
  const double u0 = sign * log.voltage[k_step - 1][j], u1 = sign * log.voltage[k_step][j];
  return MeasureStep([&](std::size_t k) { return sign * log.true_wheel_speed[k][j]; }, k_step, 150,
                     u0, u1);
}

// Largest staircase level [V on the most loaded wheel] at which that wheel did not turn.
double DeadZone(const RobotDescription& robot, control::Axis m, int trial, double start = 0.0) {
  PlannedExperiment e;
  e.kind = PlanKind::kDeadzone;
  e.motion = m;
  e.file = "x{n}.csv";
  e.start = start > 0 ? start : m == control::Axis::kW ? 1.0 : 2.6;
  e.stop = m == control::Axis::kW ? 2.4 : 4.4;
  e.step = 0.05;
  e.hold = 0.6;
  e.rest = 0.2;
  e.lead = 0.2;
  const ExperimentLog log = RunExperiment(robot, e, trial, TrialSeed(7, 0, trial));
  const control::WheelVector pattern = MotionPattern(robot, m);
  int j = 0;
  pattern.cwiseAbs().maxCoeff(&j);
  double still = 0.0;
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    const double v = std::fabs(log.voltage[k][j]);
    if (v < 0.5) continue;
    if (std::fabs(log.true_wheel_speed[k][j]) > 0.3) return still;  // 0.3 rad/s: clearly turning
    if (k + 1 < log.t.size() && std::fabs(log.voltage[k + 1][j]) < 0.5)
      still = v;  // held the whole level
  }
  return still;
}

// Tolerances: the paper's per-wheel spread (Table 1: tau from 0.22 to 0.31 s for v and vn,
// 0.09 to 0.15 s for w; K from 2.43 to 3.03 rad/s/V) bounds what "near" can mean.
TEST(Calibration, WheelStepsMatchTable1) {
  const RobotDescription robot = Default5dpoRobot();
  const StepFigures v = WheelStep(robot, control::Axis::kV, 4.7, 2.8);
  const StepFigures vn = WheelStep(robot, control::Axis::kVn, 6.6, 4.1);
  const StepFigures w = WheelStep(robot, control::Axis::kW, 4.4, 1.7);
  std::printf(
      "wheel steps: v K=%.3f tau=%.3f | vn K=%.3f tau=%.3f | w K=%.3f tau=%.3f "
      "(paper: K 2.74; tau 0.256 / 0.250 / 0.120)\n",
      v.gain, v.tau, vn.gain, vn.tau, w.gain, w.tau);
  for (const StepFigures* f : {&v, &vn, &w}) {
    EXPECT_NEAR(f->gain, 2.74, 0.2);
  }
  EXPECT_NEAR(v.tau, 0.256, 0.03);
  EXPECT_NEAR(vn.tau, 0.250, 0.04);
  EXPECT_NEAR(w.tau, 0.120, 0.02);
  EXPECT_GT(v.tau / w.tau, 1.7);  // paper: 2.1
}

TEST(Calibration, BodyStepsNearTable3) {
  const RobotDescription robot = Default5dpoRobot();
  const StepFigures v = BodyStep(robot, control::Axis::kV, 0.25, 0.75);
  const StepFigures vn = BodyStep(robot, control::Axis::kVn, 0.25, 0.75);
  const StepFigures w = BodyStep(robot, control::Axis::kW, 1.0, 3.0);
  std::printf(
      "body steps: v K=%.3f tau=%.3f | vn K=%.3f tau=%.3f | w K=%.3f tau=%.3f "
      "(paper medians: K 1.020 / 1.031 / 0.979; tau 0.121 / 0.106 / 0.091)\n",
      v.gain, v.tau, vn.gain, vn.tau, w.gain, w.tau);
  for (const StepFigures* f : {&v, &vn, &w}) EXPECT_NEAR(f->gain, 1.0, 0.04);
  // The simulated wheel loop is the linear IMC design on the simulated wheels, which gives
  // 0.14 s for v and vn; the real robot was about 20 % (v) and 35 % (vn) faster (docs/plant.md).
  EXPECT_NEAR(v.tau, 0.121, 0.035);
  EXPECT_NEAR(vn.tau, 0.106, 0.045);
  EXPECT_NEAR(w.tau, 0.091, 0.02);
  EXPECT_LT(w.tau, v.tau);
}

TEST(Calibration, DeadZonesMatchTable2) {
  const RobotDescription robot = Default5dpoRobot();
  for (int trial = 1; trial <= 2; ++trial) {
    const double v = DeadZone(robot, control::Axis::kV, trial);
    const double vn = DeadZone(robot, control::Axis::kVn, trial);
    const double w = DeadZone(robot, control::Axis::kW, trial);
    std::printf(
        "dead zones (trial %d): v %.2f  vn %.2f  w %.2f V (paper medians 3.52 / 3.50 / 1.63)\n",
        trial, v, vn, w);
    // Paper Table 2 ranges: v 2.70-3.66, vn 3.23-3.51, w 1.36-2.04 V.
    EXPECT_NEAR(v, 3.52, 0.3);
    EXPECT_NEAR(vn, 3.50, 0.3);
    EXPECT_NEAR(w, 1.63, 0.25);
  }
}

// Without roller friction only the motors' static friction remains: every motion starts at the
// same voltage. The v/w difference of the default robot is the rollers'.
TEST(CalibrationPhysics, RollerFrictionMakesTheTranslationDeadZone) {
  RobotDescription robot = Default5dpoRobot();
  robot.roller_friction = robot.roller_static_friction = 0.0;
  robot.friction_spread = 0.0;
  const double v = DeadZone(robot, control::Axis::kV, 1, 1.0);
  const double w = DeadZone(robot, control::Axis::kW, 1, 1.0);
  EXPECT_NEAR(w, 1.63, 0.1);
  EXPECT_NEAR(v, w, 0.1);
}

// With a yaw inertia whose reflection to the wheels equals that of the mass (I = 2 m l^2 for
// the paper's layout) rotation and translation have the same wheel time constant.
TEST(CalibrationPhysics, YawInertiaVersusMassMakesTheTimeConstants) {
  RobotDescription robot = Default5dpoRobot();
  const double l = robot.wheels.wheel_distance[0];
  robot.chassis_yaw_inertia =
      2.0 * robot.TotalMass() * l * l - (robot.TotalYawInertia() - robot.chassis_yaw_inertia);
  const StepFigures v = WheelStep(robot, control::Axis::kV, 4.7, 2.8);
  const StepFigures w = WheelStep(robot, control::Axis::kW, 4.7, 2.8);
  EXPECT_NEAR(w.tau / v.tau, 1.0, 0.05);
}

}  // namespace
}  // namespace omnitune::plant
