// Closed-loop validation on the simulated robot and the NLopt autotuning.
#include "omnitune/evaluation/validation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "omnitune/plant/robot.h"
#include "omnitune/evaluation/autotune.h"
#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::tuning {

using namespace ::omnitune::evaluation;  // the evaluation of the controllers designed here
namespace {

using ::omnitune::testing::TempDir;
using ::omnitune::testing::WriteFile;
using ::omnitune::testing::kPaperControllerYaml;


ControllerConfig PaperConfig() {
  TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  return ReadControllerConfig(dir / "c.yaml");
}

TEST(Validation, WindowFromTheTimeWindow) {
  ControllerConfig c = PaperConfig();
  // 0.40 s at 0.5 / 0.75 / 1.0 m/s with points 0.04 m apart: M = 5 / 8 / 10 (paper section 5.1).
  EXPECT_EQ(WindowForSpeed(c, 0.5), 5);
  EXPECT_EQ(WindowForSpeed(c, 0.75), 8);
  EXPECT_EQ(WindowForSpeed(c, 1.0), 10);
  c.feedforward.window_sizes = {{1.0, 16}};
  EXPECT_EQ(WindowForSpeed(c, 1.0), 16);
  c.feedforward.time_window = 0.01;
  EXPECT_EQ(WindowForSpeed(c, 0.5), control::kMinWindow);
}

TEST(Validation, ParamsCarryTheConfiguration) {
  const ControllerConfig c = PaperConfig();
  const control::WheelPiParams pi = WheelPiParamsFrom(c);
  EXPECT_DOUBLE_EQ(pi.Kc, 0.5480);
  EXPECT_DOUBLE_EQ(pi.dead_zone.V0, 1.3030);
  const control::PoseControllerParams pose = PoseParamsFrom(c, 8, control::FeedForwardMode::kVelocity);
  EXPECT_DOUBLE_EQ(pose.vn.Kc, 4.7225);
  EXPECT_DOUBLE_EQ(pose.w.Td, 0.0128);
  EXPECT_EQ(pose.window, 8);
  EXPECT_EQ(pose.feedforward, control::FeedForwardMode::kVelocity);
}

// The paper's central claim (section 5.1, Fig. 12): PD alone lags the reference; the
// feed-forward removes the lag. On the ideal plant the lag is the only error source.
TEST(Validation, FeedForwardRemovesThePdLagOnTheIdealPlant) {
  const ControllerConfig c = PaperConfig();
  const plant::RobotDescription robot = plant::Default5dpoRobot();
  ValidationOptions ideal;
  ideal.plant = plant::PlantKind::kIdeal;
  ValidationCase run{trajectory::ReferenceShape::kSquareVaryingHeading, 0.75, 0, control::FeedForwardMode::kFull, {}};
  const ValidationResult full = RunValidation(c, robot, run, ideal);
  run.feedforward = control::FeedForwardMode::kNone;
  const ValidationResult pd = RunValidation(c, robot, run, ideal);
  ASSERT_TRUE(full.completed);
  ASSERT_TRUE(pd.completed);
  EXPECT_EQ(full.window, 8);
  EXPECT_GT(full.metrics.samples, 200u);
  // PD only: a delay of about 0.2 s at 0.75 m/s gives e_d around 0.1-0.2 m (the paper: 0.238 m max).
  EXPECT_GT(pd.metrics.e_d_avg, 0.05);
  EXPECT_LT(full.metrics.e_d_avg, 0.2 * pd.metrics.e_d_avg);
  EXPECT_LT(full.metrics.e_h, 0.5 * pd.metrics.e_h);
  // Spatially PD only still follows the path closely (e_t ~ e_t with FF), as the paper notes.
  EXPECT_LT(pd.metrics.e_t_avg, 0.5 * pd.metrics.e_d_avg);
}

TEST(Validation, BulletRobotFollowsTheEightAtOneMetrePerSecond) {
  const ControllerConfig c = PaperConfig();
  const ValidationResult r = RunValidation(c, plant::Default5dpoRobot(), {trajectory::ReferenceShape::kEight, 1.0, 0, control::FeedForwardMode::kFull, {}});
  ASSERT_TRUE(r.completed);
  // Paper Table 4 (SimTwo, 8-shape at 1 m/s, M = 10): e_d,avg 0.014 m, e_t,avg 0.012 m, e_theta,avg 0.51 deg.
  EXPECT_LT(r.metrics.e_d_avg, 0.03);
  EXPECT_LT(r.metrics.e_t_avg, 0.03);
  EXPECT_LT(r.metrics.e_theta_avg_deg, 2.0);
  EXPECT_LT(r.saturated_fraction, 0.05);
}

TEST(Validation, RejectsMismatchedRobotAndBadSpeed) {
  const ControllerConfig c = PaperConfig();
  plant::RobotDescription robot = plant::Default5dpoRobot();
  EXPECT_THROW((void)RunValidation(c, robot, {trajectory::ReferenceShape::kSquare, -1.0, 0, control::FeedForwardMode::kFull, {}}),
               std::invalid_argument);
  robot.wheels.Add(robot.wheels.wheel_angles_deg[0], robot.wheels.wheel_distance[0], robot.wheels.wheel_diameter[0],
                   robot.wheels.wheel_signs[0]);
  EXPECT_THROW((void)RunValidation(c, robot, {trajectory::ReferenceShape::kSquare, 1.0, 0, control::FeedForwardMode::kFull, {}}),
               std::invalid_argument);
}

TEST(Autotune, RetuneRedesignsThePd) {
  const ControllerConfig c = PaperConfig();
  const ControllerConfig r = Retune(c, 0.7, 0.64);
  // Same settling time: the gains of the paper (Table 3 medians rounded in the fixture).
  EXPECT_NEAR(r.pose.axes[0].Kc, 5.4176, 2e-3);
  EXPECT_NEAR(r.pose.axes[0].Td, 0.0745, 2e-4);
  EXPECT_DOUBLE_EQ(r.feedforward.time_window, 0.64);
  EXPECT_FALSE(r.margins.has_value());
  // 1.0 s is beyond w's limit (tau > T_sett / 8.106 fails for tau = 0.0908 s).
  EXPECT_THROW((void)Retune(c, 1.0, 0.4), std::invalid_argument);
}

TEST(Autotune, NeverReturnsAWorseConfiguration) {
  const ControllerConfig c = PaperConfig();
  AutotuneOptions options;
  options.cases = {{trajectory::ReferenceShape::kSquare, 1.0, 0, control::FeedForwardMode::kFull, {}}};
  options.validation.plant = plant::PlantKind::kIdeal;
  options.max_evaluations = 8;
  const AutotuneResult r = Autotune(c, plant::Default5dpoRobot(), options);
  EXPECT_GT(r.evaluations, 1);
  EXPECT_LE(r.objective, r.initial_objective);
  ASSERT_EQ(r.runs.size(), 1u);
  EXPECT_NEAR(r.runs[0].metrics.e_h, r.objective, 1e-9);
  EXPECT_GE(r.time_window, options.min_window);
  EXPECT_LE(r.time_window, options.max_window);
  options.cases.clear();
  EXPECT_THROW((void)Autotune(c, plant::Default5dpoRobot(), options), std::invalid_argument);
}

// The grid stage runs its points as one parallel batch and the local search reuses the runs of
// windows with the same M: the path, the simulations and the result are the same for any
// number of workers.
TEST(Autotune, SameResultForAnyNumberOfWorkers) {
  const ControllerConfig c = PaperConfig();
  AutotuneOptions options;
  options.cases = {{trajectory::ReferenceShape::kSquare, 1.0, 0, control::FeedForwardMode::kFull, {}},
                   {trajectory::ReferenceShape::kEight, 0.5, 0, control::FeedForwardMode::kFull, {}}};
  options.validation.plant = plant::PlantKind::kIdeal;
  options.max_evaluations = 14;
  options.threads = 1;
  const AutotuneResult one = Autotune(c, plant::Default5dpoRobot(), options);
  options.threads = 3;
  const AutotuneResult three = Autotune(c, plant::Default5dpoRobot(), options);
  ASSERT_EQ(one.path.size(), three.path.size());
  for (std::size_t k = 0; k < one.path.size(); ++k) {
    EXPECT_EQ(one.path[k].time_window, three.path[k].time_window) << k;
    EXPECT_EQ(one.path[k].settling_time, three.path[k].settling_time) << k;
    EXPECT_EQ(one.path[k].objective, three.path[k].objective) << k;
  }
  EXPECT_EQ(one.objective, three.objective);
  EXPECT_EQ(one.simulations, three.simulations);
  // The grid (7 windows: half the budget) came first, then the local search; revisited
  // plateaus cost no simulation, so fewer runs than evaluations x cases.
  EXPECT_GE(one.path.size(), 8u);
  EXPECT_LT(one.simulations, static_cast<int>(options.cases.size()) * (one.evaluations + 1));
  EXPECT_LE(one.objective, one.initial_objective);
  ASSERT_EQ(one.runs.size(), 2u);
  EXPECT_NEAR((one.runs[0].metrics.e_h + one.runs[1].metrics.e_h) / 2.0, one.objective, 1e-9);
}

}  // namespace
}  // namespace omnitune::tuning
