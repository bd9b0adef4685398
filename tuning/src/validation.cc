#include "omnitune/tuning/validation.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "omnitune/plant/plant.h"
#include "omnitune/tuning/feedforward.h"

namespace omnitune::tuning {

namespace {
constexpr double kPi = 3.14159265358979323846;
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

ValidationResult RunValidation(const ControllerConfig& config, const plant::RobotDescription& robot,
                               const ValidationCase& run, const ValidationOptions& options) {
  if (!(run.speed > 0.0) || !std::isfinite(run.speed)) {
    throw std::invalid_argument("validation: speed = " + std::to_string(run.speed) + " m/s, expected > 0");
  }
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

  control::Trajectory trajectory;
  trajectory.dt = 0.04;
  trajectory.poses = GenerateReferenceTrajectory(run.shape);

  std::unique_ptr<plant::Plant> plant =
      options.bullet ? plant::MakeBulletPlant(robot, options.seed) : plant::MakeIdealPlant(robot, options.seed);
  const control::Pose& start = trajectory.poses.front();
  plant->Reset({start.x, start.y, start.theta});

  control::PoseController pose(pose_params);
  std::vector<control::WheelPi> pis(static_cast<std::size_t>(n), control::WheelPi(pi_params));
  pose.Start(trajectory, 0.0, run.speed);

  const double rad_per_tick = 2.0 * kPi / robot.TicksPerWheelRev();
  std::vector<std::int64_t> last_ticks(static_cast<std::size_t>(n), 0);
  control::WheelVector voltages = control::WheelVector::Zero(n);
  control::WheelVector references = control::WheelVector::Zero(n);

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
    control::WheelVector measured(n);
    for (int i = 0; i < n; ++i) {
      const auto ticks = s.encoder_ticks[static_cast<std::size_t>(i)];
      measured[i] = static_cast<double>(ticks - last_ticks[static_cast<std::size_t>(i)]) * rad_per_tick / wheel_period;
      last_ticks[static_cast<std::size_t>(i)] = ticks;
    }
    if (k % ticks_per_pose == 0) {
      if (t > t_end) break;
      const control::Pose measured_pose{s.pose_W.x, s.pose_W.y, s.pose_W.theta};
      const control::PoseControlCommand cmd = pose.Update(measured_pose, t);
      references = cmd.wheel_speeds;
      if (cmd.active) {
        robot_poses.push_back(measured_pose);
        reference_poses.push_back(cmd.reference);
        if (options.keep_trace) result.trace.push_back({t, measured_pose, cmd.reference, cmd.body});
      }
      if (cmd.finished) {
        result.completed = true;
        break;
      }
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

}  // namespace omnitune::tuning
