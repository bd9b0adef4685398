// The dead zone implied by the steps from and to zero (zero_step.h): the algebra on known
// numbers, a simulated motor with a dead zone through FitStep, and the bundled simulated robot
// (datasets/sim-5dpo), whose plant's friction is known.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "omnitune/ident/dataset.h"
#include "omnitune/ident/models.h"
#include "omnitune/ident/step_fit.h"
#include "omnitune/ident/zero_step.h"
#include "testing/test_util.h"

namespace omnitune::ident {
namespace {

ZeroStep Step(const std::string& motor, bool from_zero, double level, double K_apparent, double K) {
  ZeroStep z;
  z.motor = motor;
  z.motion = "w";
  z.from_zero = from_zero;
  z.level = level;
  z.K_apparent = K_apparent;
  z.K_apparent_se = 0.01;
  z.gain = {K, 0.02, "motor+motion"};
  return z;
}

TEST(StepDeadZone, ApparentGainGivesTheOffset) {
  // K = 3, V_dz = 1.2: a step from 0 to 3 V reaches 3 (3 - 1.2) = 5.4, K_a = 1.8; from -6 V to 0
  // decays from -3 (6 - 1.2) = -14.4, K_a = 2.4.
  const std::vector<ZeroStep> steps = {Step("w1", true, 3.0, 1.8, 3.0), Step("w1", false, -6.0, 2.4, 3.0),
                                       Step("w1", true, -3.0, 1.8, 3.0), Step("w2", true, 3.0, 2.0, 3.0)};
  const StepDeadZoneReport r = EstimateStepDeadZone(steps);
  ASSERT_EQ(r.steps.size(), 4u);
  EXPECT_NEAR(r.steps[0].V_dz, 1.2, 1e-12);
  EXPECT_NEAR(r.steps[1].V_dz, 1.2, 1e-12);
  EXPECT_NEAR(r.steps[3].V_dz, 1.0, 1e-12);
  // First-order propagation: se = A / K sqrt(se_a^2 + (K_a / K)^2 u^2).
  const double se = 3.0 / 3.0 * std::hypot(0.01, 0.6 * 0.02);
  EXPECT_NEAR(r.steps[0].V_dz_ci95[1] - r.steps[0].V_dz, 1.959963984540054 * se, 1e-12);
  ASSERT_EQ(r.motors.count("w1"), 1u);
  EXPECT_EQ(r.motors.at("w1").n, 3u);
  EXPECT_EQ(r.motors.at("w1").from_zero, 2u);
  EXPECT_EQ(r.motors.at("w1").to_zero, 1u);
  EXPECT_NEAR(r.motors.at("w1").mean, 1.2, 1e-12);
  // All three equal: the interval of the mean is the shared gain's uncertainty alone,
  // (|A| - V) / K u_K for the mean step.
  const double common = ((3.0 - 1.2) + (6.0 - 1.2) + (3.0 - 1.2)) / 3.0 / 3.0 * 0.02;
  EXPECT_NEAR(r.motors.at("w1").mean_ci95[1] - 1.2, 1.959963984540054 * common, 1e-9);
  // One step: no interval.
  EXPECT_TRUE(std::isnan(r.motors.at("w2").mean_ci95[0]));
  EXPECT_EQ(r.all.n, 4u);
  EXPECT_NEAR(r.all.mean, 1.15, 1e-12);
  // Student t: mean -/+ t(3) s / 2 over the four, combined with the shared gain's part.
  EXPECT_GT(r.all.mean_ci95[1] - r.all.mean, StudentT95(3) * r.all.std / 2.0);
  EXPECT_EQ(r.motions.at("w").n, 4u);
}

TEST(StepDeadZone, StudentQuantileAndBadInput) {
  EXPECT_NEAR(StudentT95(1), 12.706, 1e-3);
  EXPECT_NEAR(StudentT95(10), 2.228, 1e-3);
  EXPECT_NEAR(StudentT95(60), 2.000, 2e-3);   // tables: 2.000
  EXPECT_NEAR(StudentT95(120), 1.980, 2e-3);  // tables: 1.980
  EXPECT_THROW((void)StudentT95(0), std::invalid_argument);
  try {
    (void)EstimateStepDeadZone({Step("w1", true, 3.0, 1.8, 0.0)});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("w1"), std::string::npos) << e.what();
  }
  StepDeadZoneOptions o;
  o.min_steps = 1;
  EXPECT_THROW((void)EstimateStepDeadZone({}, o), std::invalid_argument);
}

// A motor with a dead zone simulated sample by sample (effective input sign(u) max(|u| - V, 0)),
// stepped 0 -> A -> 2A -> 0 -> -A -> -2A -> 0: the fits of the four zero steps give V.
TEST(StepDeadZone, SimulatedMotorThroughTheFit) {
  constexpr double kT = 0.01, kK = 2.8, kTau = 0.12, kV = 0.9, kA = 2.5;
  std::mt19937 rng(12);
  std::normal_distribution<double> noise(0.0, 0.05);
  const std::vector<double> levels = {0, kA, 2 * kA, 0, -kA, -2 * kA, 0};
  const int per = 200;
  std::vector<double> t, u, y;
  double x = 0.0;
  for (double level : levels) {
    for (int k = 0; k < per; ++k) {
      t.push_back(static_cast<double>(t.size()) * kT);
      u.push_back(level);
      y.push_back(kK * x + noise(rng));
      const double ue = std::abs(level) > kV ? level - std::copysign(kV, level) : 0.0;
      const double a = std::exp(-kT / kTau);
      x = a * x + (1.0 - a) * ue;
    }
  }
  const SegmentationResult seg = FindSteps(t, u);
  ASSERT_EQ(seg.segments.size(), 6u);
  std::vector<ZeroStep> steps;
  std::vector<double> nonzero_K;
  for (std::size_t i = 0; i < seg.segments.size(); ++i) {
    const StepSegment& s = seg.segments[i];
    StepFitData d = MakeStepFitData(t, u, y, s, 2.0);
    const StepFitResult f = FitStep(d);
    ASSERT_TRUE(f.valid) << i << ": " << f.reason;
    if (s.valid) {
      nonzero_K.push_back(f.model.K);
      continue;
    }
    ZeroStep z;
    z.segment = i;
    z.motor = "w";
    z.from_zero = s.reason == "step from zero";
    z.level = z.from_zero ? s.u_after : s.u_before;
    z.K_apparent = f.model.K;
    z.K_apparent_se = 0.5 * (f.K_ci95[1] - f.K_ci95[0]) / 1.96;
    steps.push_back(z);
  }
  ASSERT_EQ(nonzero_K.size(), 2u);
  ASSERT_EQ(steps.size(), 4u);
  // Between two non-zero levels of one sign the dead zone cancels: K itself.
  for (double K : nonzero_K) EXPECT_NEAR(K / kK, 1.0, 0.02);
  const double K = 0.5 * (nonzero_K[0] + nonzero_K[1]);
  // The gain's standard uncertainty: the two fits' spread (noise-free enough to be ~0 here).
  const double uK = std::abs(nonzero_K[0] - nonzero_K[1]) / 2.0;
  for (auto& z : steps) z.gain = {K, uK, "motor"};
  const StepDeadZoneReport r = EstimateStepDeadZone(steps);
  // Each step within 0.1 V (2 % of K on a 5 V level) and its own interval covering the truth;
  // their mean within 0.05 V. (The mean's interval is not asserted: the four steps share a
  // 0.002 V offset, 0.1 % of K_a, that their spread cannot show.)
  for (const auto& z : r.steps) {
    std::printf("step %zu: level %+.2f V, K_a %.4f, V_dz %.4f V [%.4f, %.4f]\n", z.step.segment, z.step.level,
                z.step.K_apparent, z.V_dz, z.V_dz_ci95[0], z.V_dz_ci95[1]);
    EXPECT_NEAR(z.V_dz, kV, 0.1) << z.step.segment;
    EXPECT_LE(z.V_dz_ci95[0], kV) << z.step.segment;
    EXPECT_GE(z.V_dz_ci95[1], kV) << z.step.segment;
  }
  std::printf("K %.4f +/- %.4f, mean V_dz %.4f [%.4f, %.4f]\n", K, uK, r.all.mean, r.all.mean_ci95[0],
              r.all.mean_ci95[1]);
  EXPECT_NEAR(r.all.mean, kV, 0.05);
}

// The bundled simulated robot: the plant's dry friction is 0.76 V while turning and 1.63 V to
// break away (plant/robots/5dpo-msl.yaml). The steps from and to zero of motion w (the wheels
// alone against the robot's rotation, no roller friction) give the turning friction; the
// staircases give the breakaway (1.60-1.71 V, docs/deadzone.md).
TEST(StepDeadZone, SimulatedRobotDataset) {
  const Dataset ds = LoadManifest(::omnitune::testing::SourceDir() + "/datasets/sim-5dpo/dataset.yaml");
  std::vector<TimeSeries> logs;
  for (const auto& x : ds.experiments) logs.push_back(LoadExperiment(ds, x));
  const IdentReport r = Identify(ds, logs);
  const StepDeadZoneReport& dz = r.step_dead_zone;
  std::printf("sim-5dpo dead zone from steps: all n %zu mean %.3f V [%.3f, %.3f]; w n %zu mean %.3f V [%.3f, %.3f]\n",
              dz.all.n, dz.all.mean, dz.all.mean_ci95[0], dz.all.mean_ci95[1], dz.motions.at("w").n,
              dz.motions.at("w").mean, dz.motions.at("w").mean_ci95[0], dz.motions.at("w").mean_ci95[1]);
  EXPECT_GE(dz.all.n, 10u);
  ASSERT_EQ(dz.motions.count("w"), 1u);
  const DeadZoneSummary& w = dz.motions.at("w");
  EXPECT_GE(w.n, 6u);
  // Within 15 % of the plant's 0.76 V (measured 0.67 V: the rotation's own friction and the
  // motor's back-EMF make the offset seen in the speed slightly smaller than the torque's).
  EXPECT_NEAR(w.mean, 0.76, 0.15 * 0.76);
  // Below the breakaway the staircases read.
  EXPECT_LT(w.mean_ci95[1], 1.6);
  for (const auto& [motor, d] : dz.motors) EXPECT_GE(d.n, 3u) << motor;
}

}  // namespace
}  // namespace omnitune::ident
