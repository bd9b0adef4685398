// control::Supervisor in closed loop with the Bullet robot, as the ROS 1 node runs it: odometry
// every pose period, the firmware's wheel PIs every 10 ms. With the node's default limits the
// supervised loop is the validated loop (the limits never bind on the paper's trajectories);
// with odometry that stops it commands zero within the timeout; with odometry late against the
// tick it extrapolates instead of reusing a pose.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "omnitune/control/runtime_config.h"
#include "omnitune/control/supervisor.h"
#include "omnitune/evaluation/tracking_metrics.h"
#include "omnitune/evaluation/validation.h"
#include "omnitune/plant/plant.h"
#include "omnitune/trajectory/reference.h"
#include "omnitune/tuning/controller_config.h"
#include "tuning/paper_controller.h"

namespace omnitune::testing {
namespace {

struct LoopOptions {
  double odometry_stops_at = 1e9;  ///< s: no odometry after this
  double odometry_delay = 0.0;     ///< s: how late each odometry reaches the controller
  bool timer = false;              ///< ticks on the controller's own clock, phase-shifted
  double tick_phase = 0.0;         ///< s: the controller's tick times are k period + phase
  double odometry_jitter = 0.0;    ///< s: uniform +/- jitter on each odometry's arrival
};

struct LoopRun {
  std::vector<control::Pose> robot, reference;
  std::vector<control::SupervisorOutput> outputs;
  std::vector<double> output_times;
  bool finished = false;
  control::SupervisorCounters counters;
};

// The robot: Bullet, encoders and wheel PIs at 10 ms; odometry (true pose and body velocity) at
// every pose period; the supervisor ticks on each odometry (lock-step) or on its own clock.
LoopRun RunLoop(const control::RuntimeConfig& config, trajectory::ReferenceShape shape, double speed,
                const control::SupervisorLimits& limits, const LoopOptions& o) {
  const plant::RobotDescription robot = plant::Default5dpoRobot();
  const int window = control::WindowForSpeed(config, speed);
  control::Supervisor supervisor(control::PoseParamsFrom(config, window), limits);
  control::Trajectory trajectory;
  trajectory.poses = trajectory::GenerateReferenceTrajectory(shape);
  supervisor.Load(trajectory, speed, window);
  const control::WheelPiParams pi_params = control::WheelPiParamsFrom(config);
  const int n = static_cast<int>(robot.wheels.size());
  std::vector<control::WheelPi> pis(static_cast<std::size_t>(n), control::WheelPi(pi_params));
  const double h = pi_params.period, period = config.pose.period;
  const int per_pose = static_cast<int>(std::lround(period / h));
  std::unique_ptr<plant::Plant> sim = plant::MakeBulletPlant(robot, 1);
  sim->Reset({trajectory.poses.front().x, trajectory.poses.front().y, trajectory.poses.front().theta});
  const double rad_per_tick = 2.0 * control::kPi / robot.TicksPerWheelRev();
  std::vector<std::int64_t> last(static_cast<std::size_t>(n), 0);
  control::WheelVector refs = control::WheelVector::Zero(n), voltages = control::WheelVector::Zero(n);
  const double t_end = trajectory.Duration(speed) + 5.0;
  LoopRun run;
  std::vector<control::OdometrySample> in_flight;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (long k = 0; static_cast<double>(k) * h < t_end; ++k) {
    const double t = static_cast<double>(k) * h;
    const plant::PlantState& s = sim->state();
    control::WheelVector measured(n);
    for (int i = 0; i < n; ++i) {
      const auto ticks = s.encoder_ticks[static_cast<std::size_t>(i)];
      measured[i] = static_cast<double>(ticks - last[static_cast<std::size_t>(i)]) * rad_per_tick / h;
      last[static_cast<std::size_t>(i)] = ticks;
    }
    if (k % per_pose == 0 && t < o.odometry_stops_at) {
      control::OdometrySample odom;
      odom.stamp = t;
      odom.received = t + o.odometry_delay + o.odometry_jitter * (2.0 * uniform(rng) - 1.0);
      odom.pose = {s.pose_W.x, s.pose_W.y, s.pose_W.theta};
      odom.twist = s.velocity_R;
      in_flight.push_back(odom);
    }
    // The tick of this 10 ms step, if any, and the odometry that has arrived by then.
    double now = t;
    bool due = false;
    if (o.timer) {
      now = std::ceil((t - o.tick_phase) / period - 1e-9) * period + o.tick_phase;
      due = now < t + h - 1e-9;
    }
    const auto deliver = [&](double until) {
      bool on_odometry = false;
      while (!in_flight.empty() && in_flight.front().received <= until) {
        (void)supervisor.OnOdometry(in_flight.front());
        if (!o.timer && supervisor.ShouldTickOnOdometry(in_flight.front().stamp)) on_odometry = true;
        in_flight.erase(in_flight.begin());
      }
      return on_odometry;
    };
    std::sort(in_flight.begin(), in_flight.end(), [](const auto& a, const auto& b) { return a.received < b.received; });
    bool tick = false;
    if (o.timer) {
      if (due) {
        (void)deliver(now);
        tick = supervisor.ShouldTickAt(now, now);
      }
    } else {
      tick = deliver(t + h - 1e-9);
    }
    if (tick) {
      const control::SupervisorOutput out = supervisor.Tick(now);
      if (out.publish) {
        for (int i = 0; i < n; ++i) refs[i] = out.wheel_speeds[i];
        run.outputs.push_back(out);
        run.output_times.push_back(now);
        if (out.state == control::RunState::kRunning || out.state == control::RunState::kFinished) {
          run.robot.push_back({s.pose_W.x, s.pose_W.y, s.pose_W.theta});
          run.reference.push_back(out.reference);
        }
      }
      if (out.state == control::RunState::kFinished) {
        run.finished = true;
        break;
      }
    } else if (!o.timer && k % per_pose == 0) {
      const control::SupervisorOutput out = supervisor.Watch(t);
      if (out.publish) {
        for (int i = 0; i < n; ++i) refs[i] = out.wheel_speeds[i];
        run.outputs.push_back(out);
        run.output_times.push_back(t);
      }
    }
    if (o.timer) (void)deliver(t + h - 1e-9);
    for (int i = 0; i < n; ++i) voltages[i] = pis[static_cast<std::size_t>(i)].Update(refs[i], measured[i]).voltage;
    sim->Step(voltages, h);
  }
  run.counters = supervisor.counters();
  return run;
}

using SupervisorLoop = PaperControllerTest;

TEST_F(SupervisorLoop, DefaultLimitsNeverBindOnThePapersTrajectories) {
  const tuning::ControllerConfig tuned = tuning::ReadControllerConfig(controller);
  const control::RuntimeConfig config = tuning::RuntimeConfigFrom(tuned);
  for (const auto shape : {trajectory::ReferenceShape::kSquare, trajectory::ReferenceShape::kSquareVaryingHeading,
                           trajectory::ReferenceShape::kEight}) {
    for (const double speed : {0.5, 0.75, 1.0}) {
      const LoopRun run = RunLoop(config, shape, speed, control::DefaultSupervisorLimits(config, speed), {});
      ASSERT_TRUE(run.finished);
      double linear = 0.0, angular = 0.0, accel = 0.0, angular_accel = 0.0;
      for (std::size_t i = 0; i < run.outputs.size(); ++i) {
        const control::BodyVelocity& b = run.outputs[i].body;
        linear = std::max(linear, std::hypot(b.v, b.vn));
        angular = std::max(angular, std::abs(b.w));
        if (i > 0) {
          const control::BodyVelocity& p = run.outputs[i - 1].body;
          accel = std::max(accel, std::hypot(b.v - p.v, b.vn - p.vn) / config.pose.period);
          angular_accel = std::max(angular_accel, std::abs(b.w - p.w) / config.pose.period);
        }
      }
      std::printf("%s at %.2f m/s: peak |(v, vn)| %.3f m/s, |w| %.3f rad/s, accel %.2f m/s^2, %.2f rad/s^2\n",
                  trajectory::ToString(shape), speed, linear, angular, accel, angular_accel);
      EXPECT_EQ(run.counters.limited, 0u) << trajectory::ToString(shape) << " at " << speed;
      EXPECT_EQ(run.counters.reused, 0u);
      EXPECT_EQ(run.counters.missed, 0u);
      evaluation::ValidationCase c;
      c.shape = shape;
      c.speed = speed;
      evaluation::ValidationOptions options;
      options.seed = 1;
      const evaluation::ValidationResult validated = evaluation::RunValidation(tuned, plant::Default5dpoRobot(), c, options);
      const evaluation::TrackingMetrics m = evaluation::ComputeTrackingMetrics(run.robot, run.reference, run.reference, {});
      EXPECT_NEAR(m.e_d_avg, validated.metrics.e_d_avg, 1e-9) << trajectory::ToString(shape) << " at " << speed;
      EXPECT_NEAR(m.e_d_max, validated.metrics.e_d_max, 1e-9);
    }
  }
}

// The node's stale-odometry case: odometry stops 4 s into the square at 0.5 m/s. Within the
// timeout (and one period) the command is zero and stays zero; nothing above the limits before.
TEST_F(SupervisorLoop, OdometryThatStopsGivesAZeroCommandWithinTheTimeout) {
  const control::RuntimeConfig config = tuning::RuntimeConfigFrom(tuning::ReadControllerConfig(controller));
  const control::SupervisorLimits limits = control::DefaultSupervisorLimits(config, 0.5);
  for (const bool timer : {false, true}) {
    LoopOptions o;
    o.odometry_stops_at = 4.0;
    o.timer = timer;
    o.tick_phase = 0.02;
    o.odometry_delay = 0.005;
    const LoopRun run = RunLoop(config, trajectory::ReferenceShape::kSquare, 0.5, limits, o);
    ASSERT_FALSE(run.finished);
    bool held = false;
    for (std::size_t i = 0; i < run.outputs.size(); ++i) {
      const double t = run.output_times[i];
      const control::BodyVelocity& b = run.outputs[i].body;
      EXPECT_LE(std::hypot(b.v, b.vn), limits.max_linear_speed + 1e-12);
      if (t > 4.0 + limits.odometry_timeout + config.pose.period) {
        EXPECT_EQ(run.outputs[i].state, control::RunState::kHolding) << "t = " << t << (timer ? " timer" : " odometry");
        EXPECT_EQ(b.v, 0.0);
        EXPECT_EQ(b.vn, 0.0);
        EXPECT_EQ(b.w, 0.0);
        EXPECT_EQ(run.outputs[i].wheel_speeds.cwiseAbs().maxCoeff(), 0.0);
        held = true;
      }
    }
    EXPECT_TRUE(held) << "no command after the odometry stopped";
    EXPECT_EQ(run.counters.watchdog_trips, 1u);
  }
}

// Odometry arriving about 1 ms before the tick, with +/- 2 ms of jitter: without extrapolation
// about half the ticks would run on the previous pose (40 ms old); with it the command's jumps
// between ticks stay within 1.5 times those of a good phase (odometry 20 ms before the tick).
TEST_F(SupervisorLoop, OdometryJustBeforeTheTickIsExtrapolatedNotReused) {
  const control::RuntimeConfig config = tuning::RuntimeConfigFrom(tuning::ReadControllerConfig(controller));
  const auto jumps = [&](double delay, bool extrapolate, control::SupervisorCounters* counters) {
    control::SupervisorLimits limits = control::DefaultSupervisorLimits(config, 0.5);
    limits.extrapolate = extrapolate;
    LoopOptions o;
    o.timer = true;
    o.tick_phase = 0.0;
    o.odometry_delay = 0.04 - delay;  // arrives `delay` before the next tick
    o.odometry_jitter = 0.002;
    const LoopRun run = RunLoop(config, trajectory::ReferenceShape::kSquare, 0.5, limits, o);
    EXPECT_TRUE(run.finished);
    double sum = 0.0;
    for (std::size_t i = 1; i < run.outputs.size(); ++i) {
      const control::BodyVelocity& a = run.outputs[i - 1].body;
      const control::BodyVelocity& b = run.outputs[i].body;
      sum += std::pow(b.v - a.v, 2) + std::pow(b.vn - a.vn, 2);
    }
    *counters = run.counters;
    return std::sqrt(sum / static_cast<double>(run.outputs.size() - 1));
  };
  control::SupervisorCounters good_counters, bad_counters, raw_counters;
  const double good = jumps(0.020, true, &good_counters);
  const double bad = jumps(0.001, true, &bad_counters);
  const double raw = jumps(0.001, false, &raw_counters);
  std::printf("command jumps between ticks, RMS: good phase %.4f m/s, 1 ms phase %.4f m/s extrapolated, %.4f m/s "
              "as is (%llu of %llu ticks on the previous pose)\n",
              good, bad, raw, static_cast<unsigned long long>(raw_counters.reused),
              static_cast<unsigned long long>(raw_counters.ticks));
  EXPECT_GT(raw_counters.reused, raw_counters.ticks / 10);  // the case is real: jitter crosses the tick
  EXPECT_LT(bad, 1.5 * good);
  EXPECT_EQ(good_counters.missed, 0u);
}

}  // namespace
}  // namespace omnitune::testing
