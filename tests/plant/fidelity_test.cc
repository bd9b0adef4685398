// Fidelity: wheel speeds held by the wheel PI give the body velocity of the kinematics (paper
// eq. 3-4) on both plants, with little heading drift, and the two plants agree.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "omnitune/control/kinematics.h"
#include "omnitune/control/wheel_pi.h"
#include "omnitune/plant/plan.h"
#include "omnitune/plant/plant.h"

namespace omnitune::plant {
namespace {

struct HeldRun {
  control::BodyVelocity mean;   // over the last second
  double heading_change = 0.0;  // [rad] over the whole run
};

// Holds the wheel-speed references of `cmd` for 4 s with the paper's wheel PI at 100 Hz on the
// true wheel speeds; returns the mean body velocity over the last second.
HeldRun HoldWheelSpeeds(Plant& plant, const control::BodyVelocity& cmd) {
  const RobotDescription& robot = plant.robot();
  const control::OmniKinematics kin(robot.KinematicsParams());
  const control::WheelVector ref = kin.WheelSpeeds(cmd);
  std::vector<control::WheelPi> pis;
  for (int i = 0; i < plant.num_wheels(); ++i) pis.emplace_back(PaperWheelPi());
  plant.Reset(Pose2{});
  HeldRun r;
  control::WheelVector u(plant.num_wheels());
  const int samples = 400;
  for (int k = 0; k < samples; ++k) {
    for (int i = 0; i < plant.num_wheels(); ++i) {
      u[i] = pis[static_cast<std::size_t>(i)].Update(ref[i], plant.state().wheel_speed[i]).voltage;
    }
    plant.Step(u, robot.sample_period);
    if (k >= samples - 100) {
      r.mean.v += plant.state().velocity_R.v / 100;
      r.mean.vn += plant.state().velocity_R.vn / 100;
      r.mean.w += plant.state().velocity_R.w / 100;
    }
  }
  r.heading_change = plant.state().pose_W.theta;
  return r;
}

// 2 % of the commanded speed (the acceptance), with a floor for zero components: 2 % of
// the command's magnitude, rotation counted at the wheel distance.
void ExpectNear(const control::BodyVelocity& got, const control::BodyVelocity& want, double l,
                const char* what) {
  const double scale = std::sqrt(want.v * want.v + want.vn * want.vn + l * l * want.w * want.w);
  EXPECT_NEAR(got.v, want.v, std::max(0.02 * std::fabs(want.v), 0.02 * scale)) << what;
  EXPECT_NEAR(got.vn, want.vn, std::max(0.02 * std::fabs(want.vn), 0.02 * scale)) << what;
  EXPECT_NEAR(got.w * l, want.w * l, std::max(0.02 * std::fabs(want.w * l), 0.02 * scale)) << what;
}

class Fidelity : public ::testing::TestWithParam<control::BodyVelocity> {};

TEST_P(Fidelity, CommandedWheelSpeedsGiveTheKinematicBodyVelocity) {
  const RobotDescription robot = Default5dpoRobot();
  const control::BodyVelocity cmd = GetParam();
  const double l = robot.wheels.wheel_distance[0];
  auto bullet = MakeBulletPlant(robot, 3);
  auto ideal = MakeIdealPlant(robot);
  const HeldRun b = HoldWheelSpeeds(*bullet, cmd);
  const HeldRun i = HoldWheelSpeeds(*ideal, cmd);
  std::printf(
      "cmd (%.3f, %.3f, %.3f): bullet (%.4f, %.4f, %.4f) ideal (%.4f, %.4f, %.4f) heading drift "
      "%.4f rad\n",
      cmd.v, cmd.vn, cmd.w, b.mean.v, b.mean.vn, b.mean.w, i.mean.v, i.mean.vn, i.mean.w,
      b.heading_change - 4.0 * cmd.w);
  ExpectNear(b.mean, cmd, l, "bullet vs kinematics");
  ExpectNear(i.mean, cmd, l, "ideal vs kinematics");
  ExpectNear(b.mean, i.mean, l, "bullet vs ideal");
  if (cmd.w == 0.0) {
    // Pure translation: under 0.5 deg of heading over 4 s.
    EXPECT_LT(std::fabs(b.heading_change), 0.5 * 3.14159265358979 / 180);
  }
}

std::string MotionName(const ::testing::TestParamInfo<control::BodyVelocity>& p) {
  static const char* const kNames[] = {"PureV",    "PureVn",   "PureW",
                                       "MixedVVn", "MixedAll", "MixedAllReverse"};
  return kNames[p.index];
}

INSTANTIATE_TEST_SUITE_P(
    Motions, Fidelity,
    ::testing::Values(control::BodyVelocity{0.5, 0.0, 0.0}, control::BodyVelocity{0.0, 0.5, 0.0},
                      control::BodyVelocity{0.0, 0.0, 2.0}, control::BodyVelocity{-0.4, 0.3, 0.0},
                      control::BodyVelocity{0.4, 0.3, 1.0}, control::BodyVelocity{0.3, -0.5, -1.5}),
    MotionName);

// The Bullet chassis rides on its wheels: no sinking, no bouncing at speed.
TEST(Fidelity, ChassisStaysOnItsWheels) {
  const RobotDescription robot = Default5dpoRobot();
  auto plant = MakeBulletPlant(robot, 1);
  const HeldRun r = HoldWheelSpeeds(*plant, {0.8, 0.4, 1.0});
  (void)r;
  EXPECT_NEAR(plant->state().height, robot.com_height, 1e-3);
}

}  // namespace
}  // namespace omnitune::plant
