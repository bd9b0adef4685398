#pragma once
/// Closed-loop validation of a controller configuration on a simulated robot: the runtime
/// controllers of omnitune::control (wheel PI + dead-zone compensation at the wheel period, pose
/// PD + feed-forward at the pose period) drive a plant (Bullet or ideal) along one of the paper's
/// reference trajectories, and the run is scored with the paper's error measures (eq. 16).
///
/// Per wheel period T_w (0.01 s): read the encoders (ticks since the last read, the robot's own
/// speed estimate), run each wheel PI on its reference, hold the voltages for T_w. Every
/// T_p / T_w wheel periods (0.04 / 0.01 = 4) the pose controller runs on the robot's pose (the
/// simulator's ground truth: the paper's experiments used a global localisation) and sets new
/// wheel-speed references. Metrics use the pose-control ticks while the trajectory is played.
///
/// The robot's `loop` parameters (plant/robot.h) put the real loop around the plant: the pose
/// the controller sees is the true pose `pose_latency` seconds ago (linear interpolation between
/// wheel periods) plus seeded Gaussian noise; each new set of wheel references reaches the
/// wheel controllers `command_latency` seconds after it was computed (within a wheel period, the
/// period's reference is the time-weighted mean of the old and the new one, so the effect is
/// continuous in the latency), through a first-order lag `reference_lag`. All zero: the ideal
/// loop. Metrics are scored on the poses the controller saw, like a real run's log.

#include <cstdint>
#include <string>
#include <vector>

#include "omnitune/control/pose_controller.h"
#include "omnitune/control/wheel_pi.h"
#include "omnitune/plant/plant.h"
#include "omnitune/plant/robot.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/trajectory/reference.h"
#include "omnitune/evaluation/tracking_metrics.h"

#include "omnitune/evaluation/design.h"

namespace omnitune::evaluation {

/// Wheel PI parameters of a configuration (gains, period, saturation, dead-zone compensation).
[[nodiscard]] control::WheelPiParams WheelPiParamsFrom(const ControllerConfig& config);

/// Pose-controller parameters of a configuration with window M and the given feed-forward mode.
[[nodiscard]] control::PoseControllerParams PoseParamsFrom(const ControllerConfig& config, int window,
                                                           control::FeedForwardMode mode);

/// M for a nominal speed: the configuration's window_sizes entry for that speed if present,
/// otherwise round(time_window x speed / point_spacing), at least the controller's minimum.
[[nodiscard]] int WindowForSpeed(const ControllerConfig& config, double speed);

struct ValidationCase {
  trajectory::ReferenceShape shape = trajectory::ReferenceShape::kSquare;
  /// Nominal speed [m/s] (> 0): the trajectory, written at 1 m/s, is played at this scale.
  double speed = 1.0;
  /// M; 0 takes WindowForSpeed.
  int window = 0;
  control::FeedForwardMode feedforward = control::FeedForwardMode::kFull;
  /// A reference trajectory of its own (one pose every 0.04 s at 1 m/s, world frame); empty:
  /// the generated `shape`.
  std::vector<control::Pose> reference;
};

struct ValidationOptions {
  /// The simulated plant.
  plant::PlantKind plant = plant::PlantKind::kBullet;
  /// Seed of the plant's random draws.
  std::uint64_t seed = 1;
  /// Tracking tolerances of the heuristic.
  TrackingTolerances tolerances;
  /// Keep the per-tick trace in the result.
  bool keep_trace = false;
};

/// One pose-control tick of a run.
struct TraceSample {
  double t = 0.0;
  control::Pose robot;       ///< the pose the controller saw (after latency and noise)
  control::Pose reference;
  control::BodyVelocity command;   ///< the pose controller's output, robot frame
  control::BodyVelocity velocity;  ///< the robot's true body velocity, robot frame
};

struct ValidationResult {
  ValidationCase run;
  int window = 0;               ///< the M used
  TrackingMetrics metrics;
  double duration = 0.0;        ///< simulated time [s]
  double saturated_fraction = 0.0;  ///< share of wheel ticks with a saturated voltage
  bool completed = false;       ///< the reference reached the final pose
  std::vector<TraceSample> trace;  ///< when options.keep_trace
};

/// The longest run RunValidation plays [s of simulated time]: the trajectory's duration at the
/// case's speed (after a horizon has cut it). Beyond it a run would take minutes to hours.
inline constexpr double kMaxValidationSeconds = 600.0;
/// The fastest nominal speed a case may ask for [m/s] (the limit trajectory runs are read with).
inline constexpr double kMaxValidationSpeed = 100.0;

/// The checks of a case that need neither a controller nor a robot: the speed in
/// (0, kMaxValidationSpeed], the reference trajectory well formed, and at most
/// kMaxValidationSeconds of simulated time. Throws std::invalid_argument naming the case.
void CheckValidationCase(const ValidationCase& run);

/// Runs one case. Throws std::invalid_argument for an invalid configuration or case (the checks
/// of CheckValidationCase, and a controller that does not fit the robot).
[[nodiscard]] ValidationResult RunValidation(const ControllerConfig& config,
                                             const plant::RobotDescription& robot,
                                             const ValidationCase& run,
                                             const ValidationOptions& options = {});

}  // namespace omnitune::evaluation
