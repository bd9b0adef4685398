// The Monte-Carlo sampler: draws, their realisation on the robot, shards, distributions and the
// independence of the results from the number of workers.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>

#include "omnitune/plant/robot.h"
#include "omnitune/evaluation/monte_carlo.h"
#include "omnitune/tuning/controller_config.h"
#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::tuning {

using namespace ::omnitune::evaluation;  // the evaluation of the controllers designed here
namespace {

PlantSpread Wide() {
  PlantSpread s;
  s.K = 0.1;
  s.tau = 0.2;
  s.L = 0.01;
  s.dead_zone = 0.15;
  s.floor_friction = 0.1;
  s.latency = 0.2;
  return s;
}

TEST(MonteCarlo, DrawsDependOnSeedAndIndexOnly) {
  const PlantSpread s = Wide();
  const PlantDraw a = DrawPlant(s, 7, 3), b = DrawPlant(s, 7, 3), c = DrawPlant(s, 7, 4), d = DrawPlant(s, 8, 3);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.K_factor, b.K_factor);
  EXPECT_NE(a.seed, c.seed);
  EXPECT_NE(a.K_factor, c.K_factor);
  EXPECT_NE(a.seed, d.seed);
  // One spread at zero leaves the other parameters' draws as they were.
  PlantSpread no_k = s;
  no_k.K = 0.0;
  const PlantDraw e = DrawPlant(no_k, 7, 3);
  EXPECT_EQ(e.K_factor, 1.0);
  EXPECT_EQ(e.tau_factor, a.tau_factor);
  EXPECT_EQ(e.loop_factors, a.loop_factors);
}

TEST(MonteCarlo, LogNormalFactorsHaveTheirSpread) {
  // Over 4000 draws the log-factors' standard deviation is the spread to within 4 % (the
  // sample standard deviation's relative error is about 1 / sqrt(2 n) = 1.1 %).
  const PlantSpread s = Wide();
  constexpr int kN = 4000;
  double sum = 0.0, sum2 = 0.0;
  std::set<std::uint64_t> seeds;
  for (int i = 0; i < kN; ++i) {
    const PlantDraw d = DrawPlant(s, 1, static_cast<std::size_t>(i));
    const double x = std::log(d.tau_factor);
    sum += x;
    sum2 += x * x;
    seeds.insert(d.seed);
  }
  const double mean = sum / kN, sd = std::sqrt(sum2 / kN - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4.0 * s.tau / std::sqrt(kN));
  EXPECT_NEAR(sd, s.tau, 0.04 * s.tau);
  EXPECT_EQ(seeds.size(), static_cast<std::size_t>(kN));
}

TEST(MonteCarlo, DrawMovesTheMotorModelByItsFactors) {
  const plant::RobotDescription nominal = plant::Default5dpoRobot();
  PlantDraw d;
  d.K_factor = 1.2;
  d.tau_factor = 0.7;
  d.dead_zone_factor = 1.5;
  d.floor_friction_factor = 0.9;
  d.L_offset = 0.02;
  const plant::RobotDescription r = ApplyDraw(nominal, d);
  constexpr double kTol = 1e-12;  // closed-form algebra, rounding only
  EXPECT_NEAR(r.WheelGain() / nominal.WheelGain(), 1.2, kTol);
  // tau of the free wheel: axle inertia R / (N^2 (Kt Ke + R b)) (the rotor inertia is unchanged).
  const auto tau = [](const plant::RobotDescription& x) {
    const auto& m = x.motor;
    return x.AxleInertia() * m.resistance /
           (x.gear_ratio * x.gear_ratio * (m.torque_constant * m.back_emf_constant + m.resistance * m.viscous_friction));
  };
  EXPECT_NEAR(tau(r) / tau(nominal), 0.7, kTol);
  const auto breakaway = [](const plant::RobotDescription& x) {
    return x.motor.static_friction * x.motor.resistance / x.motor.torque_constant;
  };
  EXPECT_NEAR(breakaway(r) / breakaway(nominal), 1.5, kTol);
  EXPECT_NEAR(r.floor_friction / nominal.floor_friction, 0.9, kTol);
  EXPECT_NEAR(r.loop.command_latency, nominal.loop.command_latency + 0.02, kTol);
  EXPECT_EQ(r.motor.torque_constant, r.motor.back_emf_constant);
  // The loop factors scale the calibrated latencies and lag.
  plant::RobotDescription looped = nominal;
  looped.loop.command_latency = 0.05;
  looped.loop.pose_latency = 0.02;
  looped.loop.reference_lag = 0.1;
  d.loop_factors = {1.5, 0.5, 2.0};
  const plant::RobotDescription l = ApplyDraw(looped, d);
  EXPECT_NEAR(l.loop.command_latency, 0.05 * 1.5 + 0.02, kTol);
  EXPECT_NEAR(l.loop.pose_latency, 0.01, kTol);
  EXPECT_NEAR(l.loop.reference_lag, 0.2, kTol);
  d.L_offset = -1.0;  // a dead time below zero is clamped to none
  EXPECT_EQ(ApplyDraw(looped, d).loop.command_latency, 0.0);
  // A tau factor the motor cannot give is refused, not clamped.
  d.tau_factor = 50.0;
  EXPECT_THROW((void)ApplyDraw(nominal, d), std::invalid_argument);
}

TEST(MonteCarlo, ShardsCoverTheSamplesOnce) {
  for (std::size_t n : {1u, 2u, 3u, 7u, 10u}) {
    std::size_t next = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const SampleRange r = ShardRange(10, i, n);
      EXPECT_EQ(r.first, next);
      EXPECT_GE(r.last - r.first, 10 / n);
      EXPECT_LE(r.last - r.first, 10 / n + 1);
      next = r.last;
    }
    EXPECT_EQ(next, 10u);
  }
  EXPECT_THROW((void)ShardRange(10, 2, 2), std::invalid_argument);
  EXPECT_THROW((void)ShardRange(3, 0, 4), std::invalid_argument);
}

TEST(MonteCarlo, SummarizeQuantiles) {
  const Distribution d = DistributionOf({5, 1, 4, 2, 3});
  EXPECT_EQ(d.n, 5u);
  EXPECT_DOUBLE_EQ(d.median, 3.0);
  EXPECT_DOUBLE_EQ(d.p95, 4.8);  // position 0.95 * 4 = 3.8 between 4 and 5
  EXPECT_DOUBLE_EQ(d.worst, 5.0);
  EXPECT_DOUBLE_EQ(d.mean, 3.0);
  EXPECT_THROW((void)DistributionOf({}), std::invalid_argument);
}

TEST(MonteCarlo, SpreadFromStatisticsAndIntervals) {
  // std 0.03 and a 95 % half-width of 1.96 x 0.04 around 1: sqrt(0.03^2 + 0.04^2) = 0.05.
  EXPECT_NEAR(RelativeSpread(1.0, 0.03, 1.96 * 0.04), 0.05, 1e-12);
  EXPECT_NEAR(RelativeSpread(2.0, 0.06, 0.0), 0.03, 1e-12);
  EXPECT_THROW((void)RelativeSpread(0.0, 0.1, 0.1), std::invalid_argument);
  PlantSpread bad;
  bad.tau = -0.1;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

TEST(MonteCarlo, ResultsDoNotDependOnWorkersOrRanges) {
  omnitune::testing::TempDir dir;
  omnitune::testing::WriteFile(dir / "c.yaml", omnitune::testing::kPaperControllerYaml);
  const ControllerConfig config = ReadControllerConfig(dir / "c.yaml");
  MonteCarloOptions o;
  o.samples = 6;
  o.seed = 11;
  o.spread = Wide();
  ValidationCase c;
  c.shape = trajectory::ReferenceShape::kSquare;
  c.speed = 1.0;
  // A short reference (the first 1.2 m of the square) keeps each Bullet run short.
  c.reference = trajectory::GenerateReferenceTrajectory(trajectory::ReferenceShape::kSquare);
  c.reference.resize(31);
  ValidationCase e = c;
  e.speed = 0.5;
  o.cases = {c, e};
  o.threads = 1;
  const plant::RobotDescription robot = plant::Default5dpoRobot();
  const auto one = RunMonteCarlo(config, robot, o);
  o.threads = 3;
  const auto three = RunMonteCarlo(config, robot, o);
  o.range = {2, 5};
  const auto part = RunMonteCarlo(config, robot, o);
  ASSERT_EQ(one.size(), 6u);
  ASSERT_EQ(part.size(), 3u);
  std::set<double> distinct;
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].draw.index, i);
    EXPECT_EQ(one[i].case_index, i % 2);
    EXPECT_EQ(one[i].result.metrics.e_h, three[i].result.metrics.e_h) << i;
    EXPECT_EQ(one[i].result.metrics.e_d_max, three[i].result.metrics.e_d_max) << i;
    distinct.insert(one[i].result.metrics.e_d_avg);
  }
  for (std::size_t i = 0; i < part.size(); ++i) {
    EXPECT_EQ(part[i].draw.index, i + 2);
    EXPECT_EQ(part[i].result.metrics.e_h, one[i + 2].result.metrics.e_h);
  }
  EXPECT_EQ(distinct.size(), 6u) << "the drawn plants should track differently";
  const MonteCarloSample alone = RunMonteCarloSample(config, robot, o, 4);
  EXPECT_EQ(alone.result.metrics.e_h, one[4].result.metrics.e_h);
}

}  // namespace
}  // namespace omnitune::tuning
