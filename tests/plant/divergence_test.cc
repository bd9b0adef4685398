// A robot whose motor is too stiff for the physics step is refused where it is read; a run that
// diverges all the same (Bullet with an inertia it cannot integrate) stops with a message instead
// of logging a wheel at 9e18 encoder ticks or NaN (the cast to ticks of such a speed is undefined
// behaviour).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "omnitune/plant/plant.h"
#include "omnitune/plant/robot.h"
#include "testing/error_of.h"

namespace omnitune::plant {
namespace {

using ::testing::HasSubstr;
using omnitune::testing::ErrorOf;

RobotDescription StiffMotor() {
  RobotDescription robot = Default5dpoRobot();
  robot.path = "stiff.yaml";
  robot.motor.resistance = 1e-3;  // J / (N^2 Kt Ke / R) = 2.4e-5 s against a 0.002 s step
  return robot;
}

TEST(Divergence, TheDescriptionRefusesAMotorFasterThanThePhysicsStep) {
  RobotDescription viscous = Default5dpoRobot();
  viscous.motor.viscous_friction = 100;  // gave NaN wheel speeds from the first step
  EXPECT_THAT(ErrorOf([&] { viscous.Validate(); }), HasSubstr("viscous_friction 100 N m s/rad) is shorter than"));
  const RobotDescription sound = Default5dpoRobot();
  EXPECT_GT(sound.WheelTimeConstant(), 5 * sound.physics_step);  // about 0.016 s
  EXPECT_THAT(ErrorOf([] { StiffMotor().Validate(); }),
              HasSubstr("motor: the wheel's time constant J / (N^2 (Kt Ke / R + b)) = 2.35e-05 s"));
  RobotDescription finer = StiffMotor();
  finer.physics_step = 1e-5;  // the same motor with a step shorter than its time constant
  EXPECT_EQ(ErrorOf([&] { finer.Validate(); }), "(no error)");
}

// A yaw/tilt inertia ratio Bullet cannot integrate, every value within its range: the plant
// stops at the first physics step whose wheel speed is out of bounds.
TEST(Divergence, ABulletRunThatDivergesStopsWithTheWheelAndTime) {
  RobotDescription robot = Default5dpoRobot();
  robot.path = "tilt.yaml";
  robot.chassis_tilt_inertia = 1e-6;
  ASSERT_EQ(ErrorOf([&] { robot.Validate(); }), "(no error)");
  std::unique_ptr<Plant> plant = MakeBulletPlant(robot, 1);
  const std::string error = ErrorOf([&] {
    for (int k = 0; k < 100; ++k) plant->Step(control::WheelVector::Constant(3, 5.0), 0.01);
  });
  EXPECT_THAT(error, HasSubstr("tilt.yaml: the simulation diverged at t = "));
  EXPECT_THAT(error, HasSubstr("beyond 10 times its no-load speed (84.6 rad/s at supply.voltage)"));
}

}  // namespace
}  // namespace omnitune::plant
