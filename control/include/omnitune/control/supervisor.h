#pragma once
/// Supervisor: the pose controller as a robot runs it, with the safety and timing a real robot
/// needs around it (odometry watchdog, velocity / acceleration / wheel-speed limits, zero command
/// on every stop, ticks that do not depend on the odometry's phase). It knows no middleware: the
/// ROS 1 node (apps/ros1) feeds it odometry and clock readings and publishes what Tick returns;
/// any other runtime can do the same.
///
/// Clock: every time is in seconds on one clock (the node's ROS time). An odometry sample has its
/// stamp (when the pose was measured) and its arrival time (when the runtime received it).
///
/// Tick (one per pose period):
/// - the pose for the tick's time `now`: the newest odometry moved over its age
///   a = now - stamp (clamped to [0, odometry_timeout]) with its twist (robot frame, as
///   nav_msgs/Odometry gives it): theta_m = theta + w a / 2, x += (v cos theta_m - vn sin theta_m) a,
///   y += (v sin theta_m + vn cos theta_m) a, theta += w a. With `extrapolate` off, or a zero
///   twist, the pose is the odometry's own; a tick on the same odometry as the previous tick is
///   counted (`reused`), never hidden.
/// - watchdog: the odometry is stale when its arrival is older than odometry_timeout, or its stamp
///   is (a clock far from the node's). While stale the supervisor commands zero, pauses the
///   trajectory clock (state kHolding) and, on fresh odometry, resumes the trajectory where it
///   paused (the PD state reset, so no derivative kick).
/// - limits, in this order: the linear speed |(v, vn)| <= max_linear_speed and |w| <=
///   max_angular_speed (scaled, direction kept); every wheel |omega_i| <= max_wheel_speed (the
///   body command scaled as a whole); the change from the previous command <= max_linear_accel
///   and max_angular_accel times the pose period. Each stage keeps the previous ones (they are
///   convex), so the command obeys all three. A stop (finish, cancel, watchdog, shutdown) is a
///   zero command at once: the robot's own deceleration applies.
/// - states: kIdle (no trajectory, or no odometry yet: nothing commanded), kRunning, kHolding
///   (stale odometry, zero commanded), kFinished (the reference reached its final pose, zero
///   commanded once), kCancelled (Cancel: zero once), kStopped (Shutdown: zero once).
///
/// Tick scheduling (ShouldTickAt): a timer tick whose successor is already due, or that follows the
/// last one by less than a quarter period, is dropped (a timer catching up after a stall fires
/// its missed ticks back to back: those are counted as missed, only the newest runs); the odometry trigger runs one tick per period
/// on the odometry stamps, within a quarter period of jitter, and re-anchors after a gap, so a gap
/// is never followed by a burst.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "omnitune/control/kinematics.h"
#include "omnitune/control/pose_controller.h"
#include "omnitune/control/runtime_config.h"
#include "omnitune/control/trajectory.h"

namespace omnitune::control {

struct SupervisorLimits {
  /// Odometry older than this [s] (arrival or stamp) stops the robot; finite, >= one pose period.
  double odometry_timeout = 0.2;
  /// Largest |(v, vn)| [m/s], > 0.
  double max_linear_speed = 1.0;
  /// Largest |w| [rad/s], > 0.
  double max_angular_speed = 3.0;
  /// Largest change of (v, vn) per second [m/s^2], > 0.
  double max_linear_accel = 5.0;
  /// Largest change of w per second [rad/s^2], > 0.
  double max_angular_accel = 15.0;
  /// Largest |wheel speed| [rad/s], > 0.
  double max_wheel_speed = 50.0;
  /// Move the odometry pose over its age with its twist (false: use it as it is).
  bool extrapolate = true;

  /// Throws std::invalid_argument naming the field, its value and the constraint.
  void Validate(double pose_period) const;
};

/// The limits a runtime takes when it is given none, for trajectories at `speed` [m/s]:
/// odometry_timeout = 5 pose periods; max_linear_speed = 1.5 speed + 0.25 m/s; max_angular_speed
/// = 2 speed + 1 rad/s (per m/s); max_linear_accel = 20 speed + 2 m/s^2; max_angular_accel =
/// 5 speed + 5 rad/s^2; max_wheel_speed = K v_max of the wheel model (the fastest the motor turns
/// the wheel at the supply voltage). On the paper's square, square-th and eight at 0.5-1 m/s
/// with the paper's controller none of them binds (the square's corners ask up to 17 m/s^2 at
/// 1 m/s, 1.31 times the speed, tests/tuning/supervisor_loop_test.cc); they stop a runaway, they
/// do not shape a run. A robot's own limits should replace them.
[[nodiscard]] SupervisorLimits DefaultSupervisorLimits(const RuntimeConfig& config, double speed);

enum class RunState { kIdle, kRunning, kHolding, kFinished, kCancelled, kStopped };

/// "idle", "running", "holding", "finished", "cancelled", "stopped".
[[nodiscard]] const char* ToString(RunState state) noexcept;

struct OdometrySample {
  double stamp = 0.0;     ///< when the pose was measured [s]
  double received = 0.0;  ///< when it arrived [s]
  Pose pose;              ///< world (odometry) frame
  BodyVelocity twist;     ///< robot frame [m/s, m/s, rad/s]
};

/// What a tick asks the runtime to do.
struct SupervisorOutput {
  /// Publish `body` and `wheel_speeds` (false: nothing to send, e.g. idle or already stopped).
  bool publish = false;
  BodyVelocity body;         ///< limited body velocity command (robot frame)
  WheelVector wheel_speeds;  ///< wheel speeds of `body` [rad/s]
  Pose reference;            ///< the reference pose (world frame)
  Pose pose;                 ///< the pose the tick used (extrapolated to `now`)
  double pose_age = 0.0;     ///< now - odometry stamp [s]
  bool reused = false;       ///< the same odometry as the previous tick
  bool limited = false;      ///< a limit changed the command
  bool finished = false;     ///< the trajectory is finished (state kFinished)
  RunState state = RunState::kIdle;
};

/// Counters since construction, for diagnostics.
struct SupervisorCounters {
  std::uint64_t ticks = 0;            ///< ticks run
  std::uint64_t missed = 0;           ///< periods without a tick (stalls, dropped catch-up ticks)
  std::uint64_t reused = 0;           ///< ticks on the previous tick's odometry
  std::uint64_t limited = 0;          ///< ticks whose command a limit changed
  std::uint64_t watchdog_trips = 0;   ///< transitions to kHolding
  std::uint64_t odometry = 0;         ///< odometry samples taken
  std::uint64_t odometry_rejected = 0;  ///< non-finite or out-of-order samples
  double max_pose_age = 0.0;          ///< the oldest pose a running tick used [s]
};

class Supervisor {
 public:
  /// Throws std::invalid_argument for invalid parameters or limits.
  Supervisor(const PoseControllerParams& params, const SupervisorLimits& limits);

  /// A new trajectory, started at the next tick (replacing any other). Throws
  /// std::invalid_argument for an invalid trajectory or window (M in [kMinWindow, kMaxWindow]).
  void Load(const Trajectory& trajectory, double speed_scale, int window);
  /// Stops the trajectory: the next Tick commands zero once (state kCancelled).
  void Cancel() noexcept;
  /// The runtime is shutting down: returns the zero command to send (state kStopped).
  [[nodiscard]] SupervisorOutput Shutdown() noexcept;

  /// Takes an odometry sample; non-finite ones and stamps older than the newest are refused
  /// (counted, false).
  bool OnOdometry(const OdometrySample& sample) noexcept;

  /// Timer trigger: whether the timer's tick due at `expected` and fired at `now` runs. A tick
  /// that a newer one has already overtaken (expected + period <= now: a timer catching up
  /// after a stall), or that comes less than a quarter period after the last one that ran (a
  /// timer that re-anchors its schedule after a stall), is dropped and counted as missed, so a
  /// stall never gives a burst.
  [[nodiscard]] bool ShouldTickAt(double now, double expected) noexcept;
  /// Odometry trigger: whether the sample with this stamp starts a tick (one per period).
  [[nodiscard]] bool ShouldTickOnOdometry(double stamp) noexcept;

  /// One tick at `now` (the trajectory's clock: the node's time with the timer trigger, the
  /// odometry stamp with the odometry trigger), `clock` the node's time (for the arrival age).
  [[nodiscard]] SupervisorOutput Tick(double now, double clock) noexcept;
  [[nodiscard]] SupervisorOutput Tick(double now) noexcept { return Tick(now, now); }
  /// The watchdog alone, at the node's time `clock`: call it every period whatever the trigger
  /// (the odometry trigger has no tick without odometry). Running on stale odometry it holds
  /// and returns the zero command; holding it returns the zero command again (every call).
  [[nodiscard]] SupervisorOutput Watch(double clock) noexcept;

  [[nodiscard]] RunState state() const noexcept { return state_; }
  [[nodiscard]] const SupervisorCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const SupervisorLimits& limits() const noexcept { return limits_; }
  [[nodiscard]] const PoseController& controller() const noexcept { return controller_; }
  /// The last running tick's distance from the pose to the reference [m] and heading error [rad].
  [[nodiscard]] double distance_error() const noexcept { return distance_error_; }
  [[nodiscard]] double heading_error() const noexcept { return heading_error_; }
  /// The newest odometry's frame-free data (valid once one was taken).
  [[nodiscard]] bool has_odometry() const noexcept { return has_odometry_; }
  [[nodiscard]] const OdometrySample& odometry() const noexcept { return odometry_; }
  /// Whether the newest odometry is stale at trajectory time `now` and node time `clock` (or
  /// there is none).
  [[nodiscard]] bool Stale(double now, double clock) const noexcept;

 private:
  SupervisorOutput Zero(RunState state) noexcept;
  void Hold() noexcept;
  void Limit(BodyVelocity* body, bool* limited) const noexcept;

  PoseController controller_;
  SupervisorLimits limits_;
  double period_;
  RunState state_ = RunState::kIdle;
  bool loaded_ = false;        // a trajectory waits for its first tick
  bool zero_pending_ = false;  // a stop's zero command is still to be sent by Tick
  double speed_scale_ = 1.0;
  Trajectory trajectory_;
  // Trajectory clock: trajectory time = now - clock_offset_ while running; paused while holding.
  double clock_offset_ = 0.0;
  double paused_at_ = 0.0;     // trajectory time when holding began
  double last_trajectory_time_ = 0.0;  // of the last running tick
  bool has_odometry_ = false;
  OdometrySample odometry_;
  std::uint64_t last_tick_odometry_ = 0;  // counters_.odometry at the last running tick
  bool has_last_run_ = false;
  double last_run_ = 0.0;      // ShouldTickAt
  bool has_grid_ = false;
  double next_tick_ = 0.0;     // ShouldTickOnOdometry
  BodyVelocity previous_;      // the last command sent
  double distance_error_ = 0.0, heading_error_ = 0.0;
  SupervisorCounters counters_;
};

/// A path as a runtime receives it: poses and, when `times` is not empty, the time [s] of each
/// (one per pose, non-decreasing, relative to any origin).
struct PathInput {
  std::vector<Pose> poses;
  std::vector<double> times;
};

/// A path turned into a trajectory the pose controller plays.
struct PathTrajectory {
  Trajectory trajectory;
  double speed_scale = 1.0;  ///< to pass to Supervisor::Load / PoseController::Start
  double speed = 0.0;        ///< the path's mean speed [m/s] (for the window rule)
};

/// Resamples a path. Without times, a geometric path played at `speed` [m/s]: points every
/// `point_spacing` [m] of arc length (a turn on the spot counts `rotation_radius` [m] per rad), at
/// speed scale speed * dt / point_spacing, so the nominal 1 m/s trajectories and a path at
/// `speed` share the window rule. With times, a time-parameterised path: the poses' own times
/// (from the first), sampled at dt / s with s its mean speed [m/s], played at speed scale s
/// (s = point_spacing / dt when it does not move). Poses are interpolated linearly, headings along
/// the shortest turn. Throws std::invalid_argument naming the pose at fault (non-finite values,
/// times that go back, a timed path of zero duration, more than max_points samples).
[[nodiscard]] PathTrajectory TrajectoryFromPath(const PathInput& path, double speed, double dt,
                                                double point_spacing, double rotation_radius = 0.25,
                                                std::size_t max_points = 1000000);

}  // namespace omnitune::control
