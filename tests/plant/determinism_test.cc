// Determinism: the same seed gives bit-identical runs; a different seed draws other friction
// factors and encoder glitches.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "omnitune/plant/simulate.h"

namespace omnitune::plant {
namespace {

PlannedExperiment Staircase() {
  PlannedExperiment e;
  e.kind = PlanKind::kDeadzone;
  e.motion = control::Axis::kV;
  e.file = "dz.csv";
  e.start = 3.0;
  e.step = 0.1;
  e.stop = 3.8;
  e.hold = 0.4;
  e.rest = 0.1;
  return e;
}

TEST(Determinism, SameSeedSameLog) {
  const RobotDescription robot = Default5dpoRobot();
  const ExperimentLog a = RunExperiment(robot, Staircase(), 1, 42);
  const ExperimentLog b = RunExperiment(robot, Staircase(), 1, 42);
  EXPECT_EQ(FormatLog(robot, a), FormatLog(robot, b));
  ASSERT_EQ(a.true_pose.size(), b.true_pose.size());
  for (std::size_t k = 0; k < a.true_pose.size(); ++k) {
    ASSERT_EQ(a.true_pose[k].x, b.true_pose[k].x) << k;  // bit for bit
    ASSERT_EQ(a.true_pose[k].theta, b.true_pose[k].theta) << k;
  }
}

TEST(Determinism, OtherSeedOtherLog) {
  const RobotDescription robot = Default5dpoRobot();
  const ExperimentLog a = RunExperiment(robot, Staircase(), 1, 42);
  const ExperimentLog b = RunExperiment(robot, Staircase(), 1, 43);
  EXPECT_NE(FormatLog(robot, a), FormatLog(robot, b));
}

TEST(Determinism, ResetRestartsTheSameRun) {
  const RobotDescription robot = Default5dpoRobot();
  auto plant = MakeBulletPlant(robot, 5);
  control::WheelVector u(3);
  u << 5.0, -3.0, 2.0;
  plant->Step(u, 0.5);
  const PlantState first = plant->state();
  plant->Reset(Pose2{});
  EXPECT_EQ(plant->state().t, 0.0);
  EXPECT_EQ(plant->state().encoder_ticks[0], 0);
  plant->Step(u, 0.5);
  EXPECT_EQ(plant->state().pose_W.x, first.pose_W.x);
  EXPECT_EQ(plant->state().pose_W.theta, first.pose_W.theta);
  EXPECT_EQ(plant->state().encoder_ticks[1], first.encoder_ticks[1]);
}

// Encoder counts are the quantised wheel angle, in the measured convention.
TEST(Determinism, EncoderTicksFollowTheWheelAngle) {
  const RobotDescription robot = Default5dpoRobot();
  auto plant = MakeBulletPlant(robot, 5);
  control::WheelVector u(3);
  u << 6.0, 6.0, 6.0;
  plant->Step(u, 1.0);
  const PlantState& s = plant->state();
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(s.wheel_speed[i], 5.0);  // positive voltage, positive measured speed
    EXPECT_NEAR(static_cast<double>(s.encoder_ticks[static_cast<std::size_t>(i)]),
                s.wheel_angle[i] * 12288 / (2 * 3.14159265358979323846), 1.0);
  }
}

}  // namespace
}  // namespace omnitune::plant

namespace omnitune::plant {
namespace {

// Encoder glitches at their configured rates: a missed read is 0 and its ticks come with the
// next read (the count is conserved); a doubled read is twice the count.
TEST(EncoderGlitches, RatesAndShapes) {
  RobotDescription robot = Default5dpoRobot();
  robot.glitch_missed = 0.05;
  robot.glitch_double = 0.03;
  PlannedExperiment e;
  e.kind = PlanKind::kWheelStep;
  e.motion = control::Axis::kW;
  e.file = "w.csv";
  e.levels = {6.0};
  e.hold = 20.0;
  e.lead = 0.0;
  const ExperimentLog log = RunExperiment(robot, e, 1, 9);
  std::vector<std::int64_t> steady;
  for (std::size_t k = 200; k + 1 < log.t.size(); ++k) steady.push_back(log.counts[k][0]);
  std::nth_element(steady.begin(), steady.begin() + static_cast<std::ptrdiff_t>(steady.size() / 2),
                   steady.end());
  const double typical = static_cast<double>(steady[steady.size() / 2]);
  ASSERT_GT(typical, 100.0);
  int zeros = 0, doubles = 0, n = 0;
  std::int64_t read = 0;
  for (std::size_t k = 200; k + 1 < log.t.size(); ++k) {  // from 2 s: steady speed
    const std::int64_t c = log.counts[k][0];
    read += c;
    ++n;
    if (c == 0) ++zeros;
    if (static_cast<double>(c) > 1.5 * typical)
      ++doubles;  // twice the count (so is a read after a missed one)
  }
  EXPECT_NEAR(zeros / static_cast<double>(n), 0.05, 0.015);
  EXPECT_NEAR((doubles - zeros) / static_cast<double>(n), 0.03, 0.015);
  EXPECT_GT(read, 0);
}

}  // namespace
}  // namespace omnitune::plant
