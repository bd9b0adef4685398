// Pose controller: reference, robot-frame error, PD without kick, feed-forward modes, closed loop.
#include "omnitune/control/pose_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>
#include "testing/constants.h"

namespace omnitune::control {
namespace {

using omnitune::testing::kPi;
// Exact polynomial data through least squares and a few products: rounding only.
constexpr double kPoseTol = 1e-9;

PoseControllerParams Params(FeedForwardMode mode = FeedForwardMode::kFull, int window = 8) {
  PoseControllerParams p;
  p.period = 0.04;
  // The paper's Bessel PD with the fitted body models (NOTES.md).
  p.v = {1.019650, 0.121203, 5.31322, 0.0745};
  p.vn = {1.031418, 0.105652, 4.57866, 0.0473};
  p.w = {0.978735, 0.090826, 4.14804, 0.0128};
  p.feedforward = mode;
  p.window = window;
  p.kinematics = OmniKinematicsParams::Omni3(0.191367, 0.098566, -Eigen::Vector3d::Ones());
  return p;
}

// x = 0.04 k: 1 m/s at the nominal dt = 0.04 s; heading constant.
Trajectory Line(int n, double heading = 0.0) {
  Trajectory t;
  for (int k = 0; k < n; ++k) t.poses.push_back({0.04 * k, 0.0, heading});
  return t;
}

TEST(PoseController, OnAStraightLineTheCommandIsTheFeedForwardVelocity) {
  PoseController pc(Params());
  pc.Start(Line(100), 10.0);
  EXPECT_DOUBLE_EQ(pc.time_scale(), 25.0);
  const double t = 10.0 + 0.5;  // u = 12.5
  const PoseControlCommand c = pc.Update({0.5, 0.0, 0.0}, t);
  EXPECT_TRUE(c.active);
  EXPECT_FALSE(c.finished);
  EXPECT_NEAR(c.index, 12.5, 1e-12);
  EXPECT_NEAR(c.reference.x, 0.5, 1e-12);
  EXPECT_NEAR(c.error_R.x, 0.0, 1e-12);
  EXPECT_NEAR(c.body.v, 1.0 / 1.019650, kPoseTol);  // FF of eq. 9: (v + tau a) / K with a = 0
  EXPECT_NEAR(c.body.vn, 0.0, kPoseTol);
  EXPECT_NEAR(c.body.w, 0.0, kPoseTol);
  const WheelVector expected = pc.kinematics().WheelSpeeds(c.body);
  ASSERT_EQ(c.wheel_speeds.size(), 3);
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(c.wheel_speeds[i], expected[i]);
}

TEST(PoseController, ErrorAndFeedForwardAreInTheRobotFrame) {
  PoseControllerParams p = Params();
  PoseController pc(p);
  pc.Start(Line(100), 0.0);
  // Robot 0.1 m behind the reference in x and heading +90 deg: the world +x is the robot's -y.
  const PoseControlCommand c = pc.Update({0.4, 0.0, kPi / 2.0}, 0.5);
  EXPECT_NEAR(c.error_R.x, 0.0, 1e-12);
  EXPECT_NEAR(c.error_R.y, -0.1, 1e-12);
  EXPECT_NEAR(c.error_R.theta, -kPi / 2.0, 1e-12);
  EXPECT_NEAR(c.feedforward.v, 0.0, kPoseTol);
  EXPECT_NEAR(c.feedforward.vn, -1.0 / p.vn.K, kPoseTol);
  // First sample: no derivative term.
  EXPECT_NEAR(c.body.vn, p.vn.Kc * -0.1 - 1.0 / p.vn.K, kPoseTol);
  EXPECT_NEAR(c.body.w, p.w.Kc * -kPi / 2.0, kPoseTol);
}

TEST(PoseController, SpeedScaleSetsTheTimeScale) {
  PoseController pc(Params(FeedForwardMode::kVelocity));
  pc.Start(Line(100), 0.0, 0.5);
  EXPECT_DOUBLE_EQ(pc.time_scale(), 12.5);
  const PoseControlCommand c = pc.Update({0.2, 0.0, 0.0}, 0.4);  // u = 5
  EXPECT_NEAR(c.index, 5.0, 1e-12);
  EXPECT_NEAR(c.reference.x, 0.2, 1e-12);
  EXPECT_NEAR(c.body.v, 0.5 / 1.019650, kPoseTol);
}

TEST(PoseController, InterpolatesTheReferenceAlongTheShortestTurn) {
  Trajectory t;
  t.poses = {{0.0, 0.0, 3.0}, {0.1, 0.2, -3.0}, {0.2, 0.4, -2.9}};
  PoseController pc(Params(FeedForwardMode::kNone));
  pc.Start(t, 0.0);
  const PoseControlCommand c = pc.Update({0.0, 0.0, 0.0}, 0.01);  // u = 0.25
  EXPECT_NEAR(c.reference.x, 0.025, 1e-12);
  EXPECT_NEAR(c.reference.y, 0.05, 1e-12);
  // From 3.0 to -3.0 the short way is +0.283 rad through pi.
  EXPECT_NEAR(c.reference.theta, 3.0 + 0.25 * (2.0 * kPi - 6.0), 1e-12);
}

TEST(PoseController, HoldsTheFinalPoseAndReportsFinished) {
  PoseController pc(Params());
  pc.Start(Line(20), 0.0);
  const double t_end = Line(20).Duration();
  EXPECT_NEAR(t_end, 0.76, 1e-12);
  EXPECT_FALSE(pc.Update({0.0, 0.0, 0.0}, t_end - 0.01).finished);
  pc.Reset();
  const PoseControlCommand c = pc.Update({0.76, 0.0, 0.0}, t_end + 3.0);
  EXPECT_TRUE(c.finished);
  EXPECT_NEAR(c.index, 19.0, 1e-12);
  EXPECT_NEAR(c.reference.x, 0.76, 1e-12);
  EXPECT_NEAR(c.feedforward.v, 0.0, 1e-12);  // the window is all final pose
  EXPECT_NEAR(c.body.v, 0.0, 1e-12);
  // Before the start the reference is the first pose.
  const PoseControlCommand early = pc.Update({0.0, 0.0, 0.0}, -5.0);
  EXPECT_NEAR(early.index, 0.0, 1e-15);
}

TEST(PoseController, InactiveWithoutATrajectory) {
  PoseController pc(Params());
  PoseControlCommand c = pc.Update({1.0, 2.0, 0.0}, 0.0);
  EXPECT_FALSE(c.active);
  EXPECT_EQ(c.body.v, 0.0);
  ASSERT_EQ(c.wheel_speeds.size(), 3);
  EXPECT_EQ(c.wheel_speeds.norm(), 0.0);
  pc.Start(Line(10), 0.0);
  EXPECT_TRUE(pc.Update({0.0, 0.0, 0.0}, 0.0).active);
  pc.Stop();
  EXPECT_FALSE(pc.Update({0.0, 0.0, 0.0}, 0.0).active);
}

TEST(PoseController, DerivativeStartsAtTheFirstSampleWithoutKick) {
  PoseControllerParams p = Params(FeedForwardMode::kNone);
  PoseController pc(p);
  Trajectory hold;
  hold.poses = {{1.0, 0.0, 0.0}};
  pc.Start(hold, 0.0);
  // A 1 m error at the first sample: P only (a raw difference from 0 would add Kc Td / T).
  EXPECT_NEAR(pc.Update({0.0, 0.0, 0.0}, 0.0).body.v, p.v.Kc * 1.0, kPoseTol);
  // Same error: derivative zero.
  EXPECT_NEAR(pc.Update({0.0, 0.0, 0.0}, 0.04).body.v, p.v.Kc * 1.0, kPoseTol);
  // Error shrinks by 0.02 m in one period: derivative -0.5 m/s.
  EXPECT_NEAR(pc.Update({0.02, 0.0, 0.0}, 0.08).body.v, p.v.Kc * (0.98 + p.v.Td * -0.5), kPoseTol);
  // A new trajectory resets the derivative: no kick from the jump in the error.
  Trajectory far;
  far.poses = {{3.0, 0.0, 0.0}};
  pc.Start(far, 0.12);
  EXPECT_NEAR(pc.Update({0.02, 0.0, 0.0}, 0.12).body.v, p.v.Kc * 2.98, kPoseTol);
}

TEST(PoseController, HeadingErrorDerivativeIsWrapped) {
  PoseControllerParams p = Params(FeedForwardMode::kNone);
  PoseController pc(p);
  Trajectory hold;
  hold.poses = {{0.0, 0.0, kPi}};
  pc.Start(hold, 0.0);
  (void)pc.Update({0.0, 0.0, -kPi + 0.01}, 0.0);  // error wrap(pi - (-pi + 0.01)) = -0.01
  const PoseControlCommand c = pc.Update({0.0, 0.0, kPi - 0.01}, 0.04);  // error +0.01
  EXPECT_NEAR(c.error_R.theta, 0.01, 1e-12);
  EXPECT_NEAR(c.body.w, p.w.Kc * (0.01 + p.w.Td * 0.02 / 0.04), kPoseTol);
}

TEST(PoseController, FilteredDerivative) {
  PoseControllerParams p = Params(FeedForwardMode::kNone);
  p.derivative_filter_tau = 0.04;  // alpha = 0.5
  PoseController pc(p);
  Trajectory hold;
  hold.poses = {{1.0, 0.0, 0.0}};
  pc.Start(hold, 0.0);
  (void)pc.Update({0.0, 0.0, 0.0}, 0.0);
  // Raw derivative -0.5 m/s, filtered 0.5 * 0 + 0.5 * -0.5.
  EXPECT_NEAR(pc.Update({0.02, 0.0, 0.0}, 0.04).body.v, p.v.Kc * (0.98 + p.v.Td * -0.25), kPoseTol);
  // Then no change: 0.5 * -0.25.
  EXPECT_NEAR(pc.Update({0.02, 0.0, 0.0}, 0.08).body.v, p.v.Kc * (0.98 + p.v.Td * -0.125), kPoseTol);
}

// x = a (u / K_T)^2 / 2 in time: constant acceleration a = 0.5 m/s^2 from rest.
Trajectory Parabola(int n, double accel) {
  Trajectory t;
  for (int k = 0; k < n; ++k) {
    const double time = 0.04 * k;
    t.poses.push_back({0.5 * accel * time * time, 0.0, 0.0});
  }
  return t;
}

TEST(PoseController, FeedForwardModesOnAConstantAcceleration) {
  const double accel = 0.5;
  const double t = 1.0;  // u = 25: the robot should be at 0.25 m moving at 0.5 m/s
  const Pose on_track{0.25, 0.0, 0.0};
  const PoseAxisParams axis = Params().v;
  PoseController full(Params(FeedForwardMode::kFull));
  full.Start(Parabola(200, accel), 0.0);
  EXPECT_NEAR(full.Update(on_track, t).feedforward.v, (0.5 + axis.tau * accel) / axis.K, kPoseTol);
  PoseController velocity(Params(FeedForwardMode::kVelocity));
  velocity.Start(Parabola(200, accel), 0.0);
  EXPECT_NEAR(velocity.Update(on_track, t).feedforward.v, 0.5 / axis.K, kPoseTol);
  PoseController none(Params(FeedForwardMode::kNone));
  none.Start(Parabola(200, accel), 0.0);
  EXPECT_EQ(none.Update(on_track, t).feedforward.v, 0.0);
  // The authors' variant: window-centre velocity (M - 1) / 2 points ahead, and the constrained
  // acceleration (biased by 1 - S3 / S4) scaled by K_T^2 / 25 instead of K_T^2.
  const int m = 8;
  PoseController paper(Params(FeedForwardMode::kPaper, m));
  paper.Start(Parabola(200, accel), 0.0);
  const double centre_velocity = accel * (t + 0.04 * (m - 1) / 2.0);
  const double bias = 1.0 - 784.0 / 4676.0;  // S3 / S4 for M = 8
  const double paper_accel = accel * bias / 25.0;
  EXPECT_NEAR(paper.Update(on_track, t).feedforward.v,
              (centre_velocity + axis.tau * paper_accel) / axis.K, kPoseTol);
}

TEST(PoseController, SetWindowRecomputesThePseudoInverses) {
  PoseController pc(Params(FeedForwardMode::kPaper, 3));
  pc.SetWindow(24);
  EXPECT_EQ(pc.differentiator().window(), 24);
  EXPECT_EQ(pc.params().window, 24);
  EXPECT_EQ(pc.differentiator().estimator(), WindowEstimator::kPaper);
  EXPECT_THROW(pc.SetWindow(2), std::invalid_argument);
  EXPECT_EQ(pc.differentiator().window(), 24);
}

// Closed loop with the body model the FF inverts: per axis K / (tau s + 1) from the velocity
// reference to the body velocity, integrated to the world pose, on a 1 m circle at 1 m/s with
// the heading turning too. With the exact model the full FF removes the PD's lag.
double RunCircle(FeedForwardMode mode, int window, bool frame_rotation_term = true) {
  PoseControllerParams p = Params(mode, window);
  p.frame_rotation_term = frame_rotation_term;
  PoseController pc(p);
  Trajectory circle;
  const int n = 250;
  for (int k = 0; k < n; ++k) {
    const double phi = 0.04 * k;  // rad, 1 m/s on radius 1
    circle.poses.push_back({std::sin(phi), 1.0 - std::cos(phi), WrapAngle(0.5 * phi)});
  }
  pc.Start(circle, 0.0);
  Pose pose{0.0, 0.0, 0.0};
  Eigen::Vector3d vel = Eigen::Vector3d::Zero();  // robot frame
  // Start on the trajectory's initial velocity so the comparison is about tracking, not start-up.
  vel << 1.0, 0.0, 0.5;
  const double h = 0.001;
  double sum_sq = 0.0;
  int samples = 0;
  BodyVelocity ref;
  for (int step = 0; step < 9000; ++step) {
    const double t = step * h;
    if (step % 40 == 0) {
      const PoseControlCommand c = pc.Update(pose, t);
      ref = c.body;
      if (t > 1.0 && !c.finished) {
        sum_sq += c.error_R.x * c.error_R.x + c.error_R.y * c.error_R.y;
        ++samples;
      }
    }
    const PoseAxisParams* axes[3] = {&p.v, &p.vn, &p.w};
    const double r[3] = {ref.v, ref.vn, ref.w};
    for (int i = 0; i < 3; ++i) vel[i] += h / axes[i]->tau * (axes[i]->K * r[i] - vel[i]);
    const double c = std::cos(pose.theta), s = std::sin(pose.theta);
    pose.x += h * (c * vel[0] - s * vel[1]);
    pose.y += h * (s * vel[0] + c * vel[1]);
    pose.theta = WrapAngle(pose.theta + h * vel[2]);
  }
  return std::sqrt(sum_sq / samples);
}

TEST(PoseController, FeedForwardRemovesTheLagInClosedLoop) {
  const double none = RunCircle(FeedForwardMode::kNone, 8);
  const double velocity = RunCircle(FeedForwardMode::kVelocity, 8);
  const double full_paper_rotation = RunCircle(FeedForwardMode::kFull, 8, false);
  const double full = RunCircle(FeedForwardMode::kFull, 8);
  // PD alone lags by about v / Kc = 0.19 m at 1 m/s. Measured RMS: none 197 mm, velocity 12.9 mm,
  // full with a_W rotated only (the paper) 9.2 mm, full with the turning-frame term 2.6 mm; what
  // is left is the 40 ms zero-order hold.
  EXPECT_GT(none, 0.1);
  EXPECT_LT(velocity, none / 10.0);
  EXPECT_LT(full_paper_rotation, velocity);
  EXPECT_GT(full_paper_rotation, 0.006);
  EXPECT_LT(full, full_paper_rotation / 2.5);
  EXPECT_LT(full, 0.004);
}

TEST(PoseController, FullModeAddsTheTurningFrameTerm) {
  // Constant world velocity 1 m/s along x while the heading turns at 0.5 rad/s: a_W = 0, but the
  // robot-frame velocity v_R = (cos th, -sin th) turns, d v_R / dt = w (vn_R, -v_R).
  Trajectory t;
  for (int k = 0; k < 100; ++k) t.poses.push_back({0.04 * k, 0.0, 0.02 * k});
  const double th = 0.5;  // at t = 1 s
  const Pose on_track{1.0, 0.0, th};
  const PoseAxisParams v = Params().v, vn = Params().vn;
  PoseController full(Params(FeedForwardMode::kFull));
  full.Start(t, 0.0);
  const PoseControlCommand c = full.Update(on_track, 1.0);
  EXPECT_NEAR(c.feedforward.v, (std::cos(th) + v.tau * 0.5 * -std::sin(th)) / v.K, kPoseTol);
  EXPECT_NEAR(c.feedforward.vn, (-std::sin(th) - vn.tau * 0.5 * std::cos(th)) / vn.K, kPoseTol);
  PoseControllerParams p = Params(FeedForwardMode::kFull);
  p.frame_rotation_term = false;
  PoseController rotated_only(p);
  rotated_only.Start(t, 0.0);
  const PoseControlCommand r = rotated_only.Update(on_track, 1.0);
  EXPECT_NEAR(r.feedforward.v, std::cos(th) / v.K, kPoseTol);
  EXPECT_NEAR(r.feedforward.vn, -std::sin(th) / vn.K, kPoseTol);
}

void ExpectInvalid(const PoseControllerParams& p, const std::string& needle) {
  try {
    PoseController pc(p);
    ADD_FAILURE() << "expected std::invalid_argument containing '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(PoseControllerParams, ValidateNamesFieldValueAndConstraint) {
  PoseControllerParams p = Params();
  p.v.K = 0.0;
  ExpectInvalid(p, "pose: v: K = 0, expected a finite value > 0");
  p = Params();
  p.w.Td = -0.01;
  ExpectInvalid(p, "pose: w: Td = -0.01, expected a finite value >= 0");
  p = Params();
  p.period = -1.0;
  ExpectInvalid(p, "pose: period = -1");
  p = Params();
  p.window = 100;
  ExpectInvalid(p, "feedforward: window = 100, expected an integer in [3, 64]");
  p = Params();
  p.kinematics.wheels.clear();
  ExpectInvalid(p, "kinematics: 0 wheels given");
}

TEST(PoseController, StartRejectsBadTrajectories) {
  PoseController pc(Params());
  Trajectory empty;
  try {
    pc.Start(empty, 0.0);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "trajectory: poses is empty, expected at least one pose");
  }
  Trajectory bad = Line(5);
  bad.poses[3].theta = std::nan("");
  try {
    pc.Start(bad, 0.0);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "trajectory: poses[3].theta = nan, expected a finite value");
  }
  EXPECT_THROW(pc.Start(Line(5), 0.0, 0.0), std::invalid_argument);
  Trajectory slow = Line(5);
  slow.dt = 0.0;
  EXPECT_THROW(pc.Start(slow, 0.0), std::invalid_argument);
  EXPECT_FALSE(pc.active());
}

TEST(FeedForwardMode, RoundTripsItsSpelling) {
  for (FeedForwardMode m : {FeedForwardMode::kFull, FeedForwardMode::kVelocity,
                            FeedForwardMode::kNone, FeedForwardMode::kPaper}) {
    FeedForwardMode parsed = FeedForwardMode::kNone;
    EXPECT_TRUE(ParseFeedForwardMode(ToString(m), &parsed));
    EXPECT_EQ(parsed, m);
  }
  FeedForwardMode m = FeedForwardMode::kFull;
  EXPECT_FALSE(ParseFeedForwardMode("Full", &m));
  EXPECT_FALSE(ParseFeedForwardMode(nullptr, &m));
  EXPECT_EQ(m, FeedForwardMode::kFull);
}

}  // namespace
}  // namespace omnitune::control

namespace omnitune::control {
namespace {

// A trajectory with changing velocity (a quarter circle after a straight), to see the lead.
Trajectory Bend() {
  Trajectory t;
  t.dt = 0.04;
  for (int k = 0; k < 50; ++k) t.poses.push_back({0.04 * k, 0.0, 0.0});
  for (int k = 1; k <= 60; ++k) {
    const double a = 1.5707963267948966 * k / 60.0;
    t.poses.push_back({1.96 + std::sin(a), 1.0 - std::cos(a), 0.0});
  }
  return t;
}

TEST(PoseControllerLead, TheFeedForwardIsTheOneOfTheLeadLaterAndThePdIsUnchanged) {
  PoseControllerParams base;
  base.period = 0.04;
  base.v = {1.0, 0.12, 5.4, 0.07};
  base.vn = {1.0, 0.11, 4.7, 0.05};
  base.w = {1.0, 0.09, 4.1, 0.01};
  base.window = 8;
  base.kinematics = OmniKinematicsParams::Omni3(0.191367, 0.098566, -Eigen::Vector3d::Ones());
  PoseControllerParams led = base;
  constexpr double kLead = 0.16;  // [s]: four points at 1 m/s
  led.feedforward_lead = kLead;
  const Trajectory bend = Bend();
  PoseController a(base), b(led), later(base);
  a.Start(bend, 0.0, 1.0);
  b.Start(bend, 0.0, 1.0);
  later.Start(bend, -kLead, 1.0);  // the same trajectory started kLead earlier
  bool differs = false;
  for (int k = 0; k < 80; ++k) {
    const double t = 0.04 * k;
    const Pose robot{0.04 * k - 0.01, 0.002, 0.01};
    const PoseControlCommand ca = a.Update(robot, t);
    const PoseControlCommand cb = b.Update(robot, t);
    const PoseControlCommand cl = later.Update(robot, t);
    // The reference and the error (hence the PD) are the unshifted ones.
    EXPECT_EQ(cb.reference.x, ca.reference.x);
    EXPECT_EQ(cb.error_R.y, ca.error_R.y);
    // The feed-forward is that of the reference kLead later, up to the rounding of the index
    // (an index a hair below a whole point starts the window one point earlier: 1e-4 m/s).
    EXPECT_NEAR(cb.feedforward.v, cl.feedforward.v, 2e-4) << t;
    EXPECT_NEAR(cb.feedforward.vn, cl.feedforward.vn, 2e-4) << t;
    differs = differs || std::abs(cb.feedforward.vn - ca.feedforward.vn) > 0.05;
  }
  EXPECT_TRUE(differs) << "the lead changed nothing on a bend";
  PoseControllerParams bad = base;
  bad.feedforward_lead = -0.1;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  bad.feedforward_lead = 2.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace omnitune::control
