#include "omnitune/evaluation/validation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <random>
#include <utility>
#include <memory>
#include <stdexcept>

#include "omnitune/plant/plant.h"
#include "omnitune/tuning/feedforward.h"
#include "omnitune/control/axis.h"

namespace omnitune::evaluation {

namespace {
using control::kPi;
}

// The mapping lives in omnitune::control (runtime_config.h), shared with the robot's loader.
control::WheelPiParams WheelPiParamsFrom(const ControllerConfig& c) {
  return control::WheelPiParamsFrom(RuntimeConfigFrom(c));
}

control::PoseControllerParams PoseParamsFrom(const ControllerConfig& c, int window,
                                             control::FeedForwardMode mode) {
  return control::PoseParamsFrom(RuntimeConfigFrom(c), window, mode);
}

int WindowForSpeed(const ControllerConfig& c, double speed) {
  return control::WindowForSpeed(RuntimeConfigFrom(c), speed);
}

namespace {

// Pose history at the wheel period, interpolated at an earlier time.
class PoseHistory {
 public:
  void Push(double t, const control::Pose& p) { samples_.push_back({t, p}); }
  control::Pose At(double t) const {
    if (samples_.empty()) return {};
    if (t <= samples_.front().first) return samples_.front().second;
    // Samples are pushed in time order; search from the back (t is close to the newest).
    std::size_t i = samples_.size() - 1;
    while (i > 0 && samples_[i - 1].first > t) --i;
    if (i == 0 || samples_[i].first <= t) return samples_[i].second;
    const auto& [t0, p0] = samples_[i - 1];
    const auto& [t1, p1] = samples_[i];
    const double f = (t - t0) / (t1 - t0);
    return {p0.x + f * (p1.x - p0.x), p0.y + f * (p1.y - p0.y), p0.theta + f * (p1.theta - p0.theta)};
  }

 private:
  std::vector<std::pair<double, control::Pose>> samples_;
};

// Wheel references issued at pose ticks, delivered `latency` later; the reference over a wheel
// period [a, b) is the time-weighted mean of those in effect during it.
class DelayedCommands {
 public:
  DelayedCommands(double latency, int wheels) : latency_(latency), zero_(control::WheelVector::Zero(wheels)) {}
  void Issue(double t, const control::WheelVector& refs) { commands_.push_back({t + latency_, refs}); }
  control::WheelVector Over(double a, double b) {
    // Drop commands superseded before a.
    while (commands_.size() > 1 && commands_[1].first <= a) commands_.pop_front();
    control::WheelVector sum = control::WheelVector::Zero(zero_.size());
    double s = a;
    control::WheelVector current = zero_;
    std::size_t i = 0;
    if (!commands_.empty() && commands_[0].first <= a) {
      current = commands_[0].second;
      i = 1;
    }
    // No switch within the period: exactly the reference in effect (bit-identical to no delay).
    if (i >= commands_.size() || commands_[i].first >= b) return current;
    for (; i < commands_.size() && commands_[i].first < b; ++i) {
      sum += (commands_[i].first - s) * current;
      s = commands_[i].first;
      current = commands_[i].second;
    }
    sum += (b - s) * current;
    return sum / (b - a);
  }

 private:
  double latency_;
  control::WheelVector zero_;
  std::deque<std::pair<double, control::WheelVector>> commands_;
};

// The reference of a case at 1 m/s (0.04 m between poses), checked.
control::Trajectory ReferenceOf(const ValidationCase& run) {
  control::Trajectory trajectory;
  trajectory.dt = 0.04;
  trajectory.poses = run.reference.empty() ? trajectory::GenerateReferenceTrajectory(run.shape) : run.reference;
  trajectory.Validate();
  return trajectory;
}

}  // namespace

void CheckValidationCase(const ValidationCase& run) {
  if (!(run.speed > 0.0) || !(run.speed <= kMaxValidationSpeed)) {
    throw std::invalid_argument(fmt::format("validation: speed = {} m/s, expected a speed in (0, {}] m/s", run.speed,
                                            kMaxValidationSpeed));
  }
  // The run's cost grows with its simulated time (and the metrics with its square): a slow speed
  // such as 0.001 m/s would simulate for hours.
  const double played = ReferenceOf(run).Duration(run.speed);
  if (!(played <= kMaxValidationSeconds)) {
    throw std::invalid_argument(fmt::format(
        "validation: {} at {} m/s lasts {:.0f} s of simulated time, at most {} s (a speed of at least {:.3g} m/s, or "
        "a shorter --horizon)",
        run.reference.empty() ? ToString(run.shape) : "the reference trajectory", run.speed, played,
        kMaxValidationSeconds, run.speed * played / kMaxValidationSeconds));
  }
}

ValidationResult RunValidation(const ControllerConfig& config, const plant::RobotDescription& robot,
                               const ValidationCase& run, const ValidationOptions& options) {
  CheckValidationCase(run);
  const int window = run.window > 0 ? run.window : WindowForSpeed(config, run.speed);
  const control::PoseControllerParams pose_params = PoseParamsFrom(config, window, run.feedforward);
  const control::WheelPiParams pi_params = WheelPiParamsFrom(config);
  const int n = static_cast<int>(robot.wheels.size());
  if (n != static_cast<int>(pose_params.kinematics.wheels.size())) {
    throw std::invalid_argument("validation: the robot description has " + std::to_string(n) +
                                " wheels but the controller configuration " +
                                std::to_string(pose_params.kinematics.wheels.size()));
  }
  const double wheel_period = pi_params.period;
  const int ticks_per_pose = std::max(1, static_cast<int>(std::lround(pose_params.period / wheel_period)));
  const plant::LoopParams& loop = robot.loop;

  const control::Trajectory trajectory = ReferenceOf(run);
  if (options.plant == plant::PlantKind::kBullet) {
    plant::CheckPhysicsWork(robot, trajectory.Duration(run.speed), kMaxValidationSeconds,
                     fmt::format("validation: {} at {} m/s on robot '{}'",
                                 run.reference.empty() ? ToString(run.shape) : "the reference trajectory", run.speed,
                                 robot.name));
  }

  std::unique_ptr<plant::Plant> plant = plant::MakePlant(options.plant, robot, options.seed);
  const control::Pose& start = trajectory.poses.front();
  plant->Reset({start.x, start.y, start.theta});

  control::PoseController pose(pose_params);
  std::vector<control::WheelPi> pis(static_cast<std::size_t>(n), control::WheelPi(pi_params));
  pose.Start(trajectory, 0.0, run.speed);

  const double rad_per_tick = 2.0 * kPi / robot.TicksPerWheelRev();
  std::vector<std::int64_t> last_ticks(static_cast<std::size_t>(n), 0);
  control::WheelVector voltages = control::WheelVector::Zero(n);
  control::WheelVector references = control::WheelVector::Zero(n);
  PoseHistory history;
  DelayedCommands delayed(loop.command_latency, n);
  const double lag_gain = loop.reference_lag > 0.0 ? 1.0 - std::exp(-wheel_period / loop.reference_lag) : 1.0;
  std::mt19937_64 noise_rng(options.seed * 0x9E3779B97F4A7C15ULL + 0x5851F42D4C957F2DULL);
  std::normal_distribution<double> normal(0.0, 1.0);

  ValidationResult result;
  result.run = run;
  result.window = window;
  std::vector<control::Pose> robot_poses, reference_poses;
  // Play the trajectory, then stop once the reference has reached the goal.
  const double t_end = trajectory.Duration(run.speed) + 3.0 * pose_params.period;
  long saturated = 0, wheel_ticks = 0;
  for (long k = 0;; ++k) {
    const double t = static_cast<double>(k) * wheel_period;
    const plant::PlantState& s = plant->state();
    history.Push(t, s.pose_W);
    control::WheelVector measured(n);
    for (int i = 0; i < n; ++i) {
      const auto ticks = s.encoder_ticks[static_cast<std::size_t>(i)];
      measured[i] = static_cast<double>(ticks - last_ticks[static_cast<std::size_t>(i)]) * rad_per_tick / wheel_period;
      last_ticks[static_cast<std::size_t>(i)] = ticks;
    }
    if (k % ticks_per_pose == 0) {
      if (t > t_end) break;
      control::Pose measured_pose = loop.pose_latency > 0.0 ? history.At(t - loop.pose_latency) : s.pose_W;
      if (loop.pose_noise > 0.0) {
        measured_pose.x += loop.pose_noise * normal(noise_rng);
        measured_pose.y += loop.pose_noise * normal(noise_rng);
      }
      if (loop.heading_noise > 0.0) measured_pose.theta += loop.heading_noise * normal(noise_rng);
      const control::PoseControlCommand cmd = pose.Update(measured_pose, t);
      delayed.Issue(t, cmd.wheel_speeds);
      if (cmd.active) {
        robot_poses.push_back(measured_pose);
        reference_poses.push_back(cmd.reference);
        if (options.keep_trace) result.trace.push_back({t, measured_pose, cmd.reference, cmd.body, s.velocity_R});
      }
      if (cmd.finished) {
        result.completed = true;
        break;
      }
    }
    if (loop.reference_lag > 0.0) {
      references += lag_gain * (delayed.Over(t, t + wheel_period) - references);
    } else {
      references = delayed.Over(t, t + wheel_period);
    }
    for (int i = 0; i < n; ++i) {
      const control::WheelPiCommand u = pis[static_cast<std::size_t>(i)].Update(references[i], measured[i]);
      voltages[i] = u.voltage;
      saturated += u.saturated ? 1 : 0;
      ++wheel_ticks;
    }
    plant->Step(voltages, wheel_period);
    result.duration = t + wheel_period;
  }
  result.saturated_fraction = wheel_ticks > 0 ? static_cast<double>(saturated) / static_cast<double>(wheel_ticks) : 0.0;
  result.metrics = ComputeTrackingMetrics(robot_poses, reference_poses, reference_poses, options.tolerances);
  return result;
}

}  // namespace omnitune::evaluation
