// control::Supervisor's rules one by one (tests/tuning/supervisor_loop_test.cc runs it in closed
// loop): tick scheduling, the watchdog, limits, stops, and paths turned into trajectories.
#include "omnitune/control/supervisor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace omnitune::control {
namespace {

PoseControllerParams Params() {
  PoseControllerParams p;
  p.period = 0.04;
  p.v = {1.0, 0.12, 5.4, 0.07};
  p.vn = {1.0, 0.11, 4.7, 0.05};
  p.w = {1.0, 0.09, 4.1, 0.01};
  p.window = 5;
  p.kinematics = OmniKinematicsParams::Omni3(0.191367, 0.098566, -Eigen::Vector3d::Ones());
  return p;
}

Trajectory Line(int points, double spacing = 0.04) {
  Trajectory t;
  for (int k = 0; k < points; ++k) t.poses.push_back({spacing * k, 0.0, 0.0});
  return t;
}

OdometrySample Odometry(double t, Pose pose = {}, BodyVelocity twist = {}) { return {t, t, pose, twist}; }

TEST(Supervisor, TimerTicksThatCatchUpAfterAStallAreDroppedAndCounted) {
  Supervisor s(Params(), SupervisorLimits{});
  EXPECT_TRUE(s.ShouldTickAt(0.0, 0.0));
  EXPECT_TRUE(s.ShouldTickAt(0.041, 0.04));
  // A 105 ms stall: the timer then fires the ticks due at 0.08, 0.12 and 0.16 s back to back.
  EXPECT_FALSE(s.ShouldTickAt(0.185, 0.08));
  EXPECT_FALSE(s.ShouldTickAt(0.1851, 0.12));
  EXPECT_TRUE(s.ShouldTickAt(0.1852, 0.16));  // the newest one due runs
  EXPECT_FALSE(s.ShouldTickAt(0.18521, 0.1852));  // roscpp's re-anchored tick right after it
  EXPECT_TRUE(s.ShouldTickAt(0.2001, 0.20));
  EXPECT_EQ(s.counters().missed, 3u);
}

TEST(Supervisor, OdometryTriggerKeepsOneTickPerPeriodThroughJitterAndGaps) {
  Supervisor s(Params(), SupervisorLimits{});
  EXPECT_TRUE(s.ShouldTickOnOdometry(10.0));
  EXPECT_TRUE(s.ShouldTickOnOdometry(10.0399));  // a little early: still this period's tick
  EXPECT_TRUE(s.ShouldTickOnOdometry(10.0801));
  EXPECT_FALSE(s.ShouldTickOnOdometry(10.0901));  // 100 Hz odometry between the ticks
  EXPECT_TRUE(s.ShouldTickOnOdometry(10.12));
  // A 136 ms gap, then odometry 0.5 ms apart: one tick, re-anchored, no burst.
  EXPECT_TRUE(s.ShouldTickOnOdometry(10.296));
  EXPECT_FALSE(s.ShouldTickOnOdometry(10.2965));
  EXPECT_FALSE(s.ShouldTickOnOdometry(10.297));
  EXPECT_TRUE(s.ShouldTickOnOdometry(10.336));
  EXPECT_GE(s.counters().missed, 3u);
}

TEST(Supervisor, StaleOdometryHoldsWithZeroAndResumesWherePaused) {
  SupervisorLimits limits;
  limits.odometry_timeout = 0.2;
  Supervisor s(Params(), limits);
  s.Load(Line(200), 1.0, 5);
  EXPECT_FALSE(s.Tick(0.0).publish);  // no odometry yet: nothing commanded
  ASSERT_TRUE(s.OnOdometry(Odometry(0.0)));
  SupervisorOutput out = s.Tick(0.0);
  EXPECT_EQ(out.state, RunState::kRunning);
  EXPECT_TRUE(out.publish);
  out = s.Tick(0.04);
  EXPECT_TRUE(out.reused);
  EXPECT_GT(std::abs(out.body.v), 0.0);
  out = s.Tick(0.24);  // the last odometry is 0.24 s old
  EXPECT_EQ(out.state, RunState::kHolding);
  EXPECT_TRUE(out.publish);
  EXPECT_EQ(out.body.v, 0.0);
  EXPECT_EQ(out.wheel_speeds.cwiseAbs().maxCoeff(), 0.0);
  out = s.Tick(0.28);
  EXPECT_EQ(out.state, RunState::kHolding);
  EXPECT_TRUE(out.publish);
  ASSERT_TRUE(s.OnOdometry(Odometry(5.0)));
  out = s.Tick(5.0);
  EXPECT_EQ(out.state, RunState::kRunning);
  EXPECT_NEAR(out.reference.x, 0.04 * 25 * 0.04, 1e-9);  // trajectory time 0.04 s: it paused
  EXPECT_EQ(s.counters().watchdog_trips, 1u);
}

TEST(Supervisor, WatchStopsTheOdometryTriggerWhenOdometryStops) {
  Supervisor s(Params(), SupervisorLimits{});
  s.Load(Line(200), 1.0, 5);
  ASSERT_TRUE(s.OnOdometry(Odometry(1.0)));
  ASSERT_TRUE(s.Tick(1.0).publish);
  EXPECT_FALSE(s.Watch(1.1).publish);  // fresh enough
  const SupervisorOutput out = s.Watch(1.25);
  EXPECT_TRUE(out.publish);
  EXPECT_EQ(out.state, RunState::kHolding);
  EXPECT_EQ(out.body.v, 0.0);
}

TEST(Supervisor, ExtrapolatesThePoseOverItsAgeWithTheTwist) {
  Supervisor s(Params(), SupervisorLimits{});
  s.Load(Line(200), 1.0, 5);
  ASSERT_TRUE(s.OnOdometry(Odometry(1.0, {1.0, 2.0, control::kPi / 2}, {0.5, 0.0, 0.0})));
  const SupervisorOutput out = s.Tick(1.03);
  EXPECT_NEAR(out.pose_age, 0.03, 1e-12);
  EXPECT_NEAR(out.pose.x, 1.0, 1e-12);
  EXPECT_NEAR(out.pose.y, 2.0 + 0.5 * 0.03, 1e-12);  // robot x axis points along world y
}

TEST(Supervisor, LimitsSpeedWheelsAndAcceleration) {
  SupervisorLimits limits;
  limits.max_linear_speed = 0.3;
  limits.max_linear_accel = 2.0;  // 0.08 m/s per tick
  Supervisor s(Params(), limits);
  s.Load(Line(400, 0.08), 1.0, 5);  // 2 m/s
  double previous = 0.0;
  for (int k = 0; k < 20; ++k) {
    const double t = 0.04 * k;
    ASSERT_TRUE(s.OnOdometry(Odometry(t, {0.9 * t, 0.0, 0.0})));
    const SupervisorOutput out = s.Tick(t);
    const double speed = std::hypot(out.body.v, out.body.vn);
    EXPECT_LE(speed, 0.3 + 1e-12);
    EXPECT_LE(std::abs(speed - previous), 0.08 + 1e-12);
    previous = speed;
    if (k > 0) {
      EXPECT_TRUE(out.limited);
    }
  }
  EXPECT_NEAR(previous, 0.3, 1e-9);
  SupervisorLimits wheels;
  wheels.max_wheel_speed = 2.0;
  Supervisor w(Params(), wheels);
  w.Load(Line(400, 0.08), 1.0, 5);
  ASSERT_TRUE(w.OnOdometry(Odometry(0.0)));
  (void)w.Tick(0.0);
  ASSERT_TRUE(w.OnOdometry(Odometry(0.04)));
  const SupervisorOutput out = w.Tick(0.04);
  EXPECT_LE(out.wheel_speeds.cwiseAbs().maxCoeff(), 2.0 + 1e-9);
}

TEST(Supervisor, FinishCancelAndShutdownSendZeroOnce) {
  Supervisor s(Params(), SupervisorLimits{});
  s.Load(Line(3), 1.0, 3);
  ASSERT_TRUE(s.OnOdometry(Odometry(0.0)));
  EXPECT_EQ(s.Tick(0.0).state, RunState::kRunning);
  ASSERT_TRUE(s.OnOdometry(Odometry(0.1)));
  SupervisorOutput out = s.Tick(0.1);
  EXPECT_EQ(out.state, RunState::kFinished);
  EXPECT_TRUE(out.publish);
  EXPECT_EQ(out.body.v, 0.0);
  EXPECT_FALSE(s.Tick(0.14).publish);  // once

  s.Load(Line(200), 1.0, 5);
  (void)s.Tick(0.18);
  s.Cancel();
  out = s.Tick(0.22);
  EXPECT_EQ(out.state, RunState::kCancelled);
  EXPECT_TRUE(out.publish);
  EXPECT_EQ(out.body.v, 0.0);
  EXPECT_FALSE(s.Tick(0.26).publish);
  out = s.Shutdown();
  EXPECT_TRUE(out.publish);
  EXPECT_EQ(out.state, RunState::kStopped);
  EXPECT_EQ(out.wheel_speeds.size(), 3);
}

TEST(Supervisor, RefusesBadOdometryAndBadLimits) {
  Supervisor s(Params(), SupervisorLimits{});
  EXPECT_FALSE(s.OnOdometry(Odometry(1.0, {std::nan(""), 0.0, 0.0})));
  EXPECT_TRUE(s.OnOdometry(Odometry(1.0)));
  EXPECT_FALSE(s.OnOdometry(Odometry(0.5)));  // older than the newest
  EXPECT_EQ(s.counters().odometry_rejected, 2u);
  SupervisorLimits bad;
  bad.odometry_timeout = 0.01;
  try {
    Supervisor x(Params(), bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "odometry_timeout: found 0.01 s, expected in [0.04, 10] s (at least one pose period)");
  }
  bad = SupervisorLimits{};
  bad.max_wheel_speed = -1.0;
  EXPECT_THROW(Supervisor(Params(), bad), std::invalid_argument);
}

TEST(TrajectoryFromPath, AGeometricPathIsPlayedAtTheGivenSpeed) {
  PathInput path;
  for (int k = 0; k <= 10; ++k) path.poses.push_back({0.1 * k, 0.0, 0.0});  // 0.1 m apart
  const PathTrajectory p = TrajectoryFromPath(path, 0.5, 0.04, 0.04);
  ASSERT_EQ(p.trajectory.poses.size(), 26u);  // 1 m at 0.04 m
  EXPECT_NEAR(p.trajectory.poses[1].x, 0.04, 1e-12);
  EXPECT_DOUBLE_EQ(p.speed_scale, 0.5);
  EXPECT_NEAR(p.trajectory.Duration(p.speed_scale), 1.0 / 0.5, 1e-9);  // 0.5 m/s, not 1.25
}

TEST(TrajectoryFromPath, StampsAreHonouredAsTimes) {
  PathInput path;
  path.poses = {{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {1.0, 1.0, 0.0}};
  path.times = {100.0, 104.0, 106.0};  // 0.25 m/s, then 0.5 m/s
  const PathTrajectory p = TrajectoryFromPath(path, 1.0, 0.04, 0.04);
  EXPECT_NEAR(p.speed, 2.0 / 6.0, 1e-12);
  EXPECT_NEAR(p.trajectory.Duration(p.speed_scale), 6.0, 0.04);
  // At t = 2.4 s the reference is 0.6 m along the first segment (point u = K_T t, K_T = s / dt).
  const double u = 2.4 * p.speed_scale / 0.04;
  EXPECT_NEAR(u, 20.0, 1e-9);
  EXPECT_NEAR(p.trajectory.poses[20].x, 0.6, 1e-9);
  path.times = {100.0, 99.0, 106.0};
  try {
    (void)TrajectoryFromPath(path, 1.0, 0.04, 0.04);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "path pose 1: time -1 s goes back (previous 0 s)");
  }
}

}  // namespace
}  // namespace omnitune::control
