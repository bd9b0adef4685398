// The mecanum robot in the Bullet plant: its rollers (an anisotropic contact, free across the
// roller axis, gripping along it) make the wheel speeds of the mecanum kinematics give the body
// velocity they stand for, strafing included, and a change of direction at speed is followed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "omnitune/control/kinematics.h"
#include "omnitune/control/wheel_pi.h"
#include "omnitune/plant/plan.h"
#include "omnitune/plant/plant.h"
#include "testing/test_util.h"

namespace omnitune::plant {
namespace {

RobotDescription Mecanum() { return LoadRobot(omnitune::testing::SourceDir() + "/plant/robots/mecanum-yb.yaml"); }

// Holds the wheel references of `cmd` with a wheel PI per wheel for `seconds` from the plant's
// present state; returns the mean body velocity over the last 0.5 s.
control::BodyVelocity Hold(Plant& plant, std::vector<control::WheelPi>& pis, const control::BodyVelocity& cmd,
                           double seconds, bool print = false) {
  const RobotDescription& robot = plant.robot();
  const control::OmniKinematics kin(robot.KinematicsParams());
  const control::WheelVector ref = kin.WheelSpeeds(cmd);
  control::WheelVector u(plant.num_wheels());
  const int samples = static_cast<int>(std::lround(seconds / robot.sample_period));
  const int tail = static_cast<int>(std::lround(0.5 / robot.sample_period));
  control::BodyVelocity mean;
  for (int k = 0; k < samples; ++k) {
    for (int i = 0; i < plant.num_wheels(); ++i) {
      u[i] = pis[static_cast<std::size_t>(i)].Update(ref[i], plant.state().wheel_speed[i]).voltage;
    }
    plant.Step(u, robot.sample_period);
    const auto& s = plant.state();
    if (print) {
      std::printf("%5.2f v %6.3f vn %6.3f w %6.3f | w %6.2f %6.2f %6.2f %6.2f | u %6.2f %6.2f %6.2f %6.2f z %.4f\n", s.t,
                  s.velocity_R.v, s.velocity_R.vn, s.velocity_R.w, s.wheel_speed[0], s.wheel_speed[1], s.wheel_speed[2],
                  s.wheel_speed[3], u[0], u[1], u[2], u[3], s.height);
    }
    if (k >= samples - tail) {
      mean.v += s.velocity_R.v / tail;
      mean.vn += s.velocity_R.vn / tail;
      mean.w += s.velocity_R.w / tail;
    }
  }
  return mean;
}

std::vector<control::WheelPi> Pis(const Plant& plant) {
  control::WheelPiParams p = PaperWheelPi();
  p.Kc = 1.1;
  p.Ti = 0.078;
  p.v_max = plant.robot().supply_voltage;
  return std::vector<control::WheelPi>(static_cast<std::size_t>(plant.num_wheels()), control::WheelPi(p));
}

TEST(MecanumPlant, WheelSpeedsGiveTheirBodyVelocity) {
  const auto plant = MakeBulletPlant(Mecanum(), 1);
  for (const control::BodyVelocity cmd : {control::BodyVelocity{0.5, 0, 0}, control::BodyVelocity{0, 0.5, 0},
                                          control::BodyVelocity{0, 0, 1.5}, control::BodyVelocity{0.3, -0.3, 0.5}}) {
    plant->Reset(Pose2{});
    auto pis = Pis(*plant);
    const control::BodyVelocity got = Hold(*plant, pis, cmd, 3.0);
    const double scale = std::hypot(cmd.v, cmd.vn) + 0.3 * std::fabs(cmd.w);
    EXPECT_NEAR(got.v, cmd.v, 0.03 * scale) << cmd.v << " " << cmd.vn << " " << cmd.w;
    EXPECT_NEAR(got.vn, cmd.vn, 0.03 * scale) << cmd.v << " " << cmd.vn << " " << cmd.w;
    EXPECT_NEAR(got.w * 0.3, cmd.w * 0.3, 0.03 * scale) << cmd.v << " " << cmd.vn << " " << cmd.w;
  }
}

// Two diagonal wheels driven, the other two braked by their motors: the robot moves along the
// driven wheels' roller axes at the speed of the kinematics. With the weight on one diagonal
// (a rigid four-legged table) the driven wheels used to spin without grip.
TEST(MecanumPlant, EveryWheelCarriesItsShare) {
  const auto plant = MakeBulletPlant(Mecanum(), 1);
  plant->Reset(Pose2{});
  control::WheelVector u(4);
  u << -12, 0, 0, -12;
  for (int k = 0; k < 100; ++k) plant->Step(u, 0.02);
  const auto& s = plant->state();
  const control::OmniKinematics kin(plant->robot().KinematicsParams());
  const control::BodyVelocity want = kin.BodyFromWheels(s.wheel_speed);
  EXPECT_LT(s.velocity_R.v, -0.2);
  EXPECT_NEAR(s.velocity_R.v, want.v, 0.03 * std::fabs(want.v));
  EXPECT_NEAR(s.velocity_R.vn, want.vn, 0.03 * std::fabs(want.v));
}

TEST(MecanumPlant, TurnsACornerAtSpeed) {
  const auto plant = MakeBulletPlant(Mecanum(), 1);
  plant->Reset(Pose2{});
  auto pis = Pis(*plant);
  (void)Hold(*plant, pis, {0.75, 0, 0}, 2.0);
  // A command the wheels cannot follow (a corner taken by the pose loop), then the strafe.
  (void)Hold(*plant, pis, {-0.5, 1.2, 0}, 0.4);
  const control::BodyVelocity got = Hold(*plant, pis, {0, 0.75, 0}, 1.0);
  EXPECT_NEAR(got.v, 0.0, 0.03);
  EXPECT_NEAR(got.vn, 0.75, 0.03);
}

}  // namespace
}  // namespace omnitune::plant
