#pragma once
/// Pose controller: PD per axis in the robot frame plus the feed-forward of eq. 9 computed from the
/// future window of the trajectory (paper sections 3.3 and 4, eqs. 1-2 and 9-15, figure 8).
///
/// At time t [s], with the trajectory index u = K_T (t - t_start), K_T = speed_scale / dt:
/// - reference pose P_ref(u): linear interpolation between P_floor(u) and the next point (heading
///   along the shortest turn); the final pose once u >= N - 1.
/// - error in the robot frame (eq. 2): e = R^-1(theta) (P_ref - P), e_theta wrapped to (-pi, pi],
///   with P = (x, y, theta) the measured pose and R^-1 of eq. 1.
/// - PD per axis j in (v, vn, w): u_j = Kc_j (e_j + Td_j de_j/dt). de/dt is the backward
///   difference over `period`, optionally low-pass filtered (time constant derivative_filter_tau),
///   initialised at the first sample after Start/Reset so a new trajectory gives no kick.
/// - feed-forward, eq. 9: H_j(s) = tau_j / K_j s^2 + 1 / K_j s, the inverse of the first-order
///   body model K_j / (tau_j s + 1) followed by the integrator from velocity to pose. Applied to
///   the reference, ff_j = (d_j + tau_j a_j) / K_j with d, a the reference velocity and
///   acceleration [m/s, m/s^2, rad/s, rad/s^2] from the window of M points (WindowDifferentiator),
///   scaled by K_T and K_T^2 and rotated into the robot frame with the measured heading.
/// - body velocity reference = PD + FF (robot frame), and the wheel speeds by kinematics (eq. 3-4).
/// - feedforward_lead (omnitune's extension, default 0): the FF window starts at u + K_T lead
///   instead of u, anticipating the loop's own delay; the PD keeps P_ref(u).
///
/// Feed-forward modes:
/// - kFull: velocity and acceleration at the current point from the quadratic fit, plus (by
///   default, frame_rotation_term) the term of the robot frame turning at the reference yaw rate.
/// - kVelocity: the velocity term only (a = 0).
/// - kNone: PD only.
/// - kPaper: the authors' code, to reproduce their results: line slope (window-centre velocity)
///   and the constrained acceleration of eqs. 11-13 scaled by K_T^2 / 25 instead of K_T^2
///   (or by K_T, paper_acceleration_scale, which is what the authors' real-robot logs show; the
///   two agree at the nominal speed).
///
/// Sousa, Costa, Sobreira, Moreira, "A Feed Forward Trajectory Control Algorithm for
/// Omnidirectional Robots", eqs. 1-2, 6-15.

#include <Eigen/Core>
#include <vector>

#include "omnitune/control/kinematics.h"
#include "omnitune/control/trajectory.h"
#include "omnitune/control/window_derivatives.h"

namespace omnitune::control {

enum class FeedForwardMode { kFull, kVelocity, kNone, kPaper };

/// "full", "velocity", "none" or "paper" (the omnitune-controller/1 spelling).
[[nodiscard]] const char* ToString(FeedForwardMode mode) noexcept;
/// Parses the spelling of ToString; returns false (and leaves *mode) for anything else.
[[nodiscard]] bool ParseFeedForwardMode(const char* text, FeedForwardMode* mode) noexcept;

/// The authors' acceleration scale divisor in kPaper mode (their K_T^2 / 25).
inline constexpr double kPaperAccelerationDivisor = 25.0;

/// How kPaper scales the window acceleration a2 [per point^2] to time [per s^2]. The correct scale
/// is K_T^2; the authors' code used less.
enum class PaperAccelerationScale {
  /// K_T^2 / 25 (NOTES.md; equal to K_T at the nominal speed, K_T = 25 points/s).
  kTimeScaleSquaredOver25,
  /// K_T: what the authors' ROS node logged on the real robot at every speed
  /// (trajectories/real-logs: px_r_2deriv = K_T a2 at 0.5, 0.75 and 1.0 m/s).
  kTimeScale,
};

/// One axis (v, vn or w): the first-order body model and the PD gains (eqs. 6-8).
struct PoseAxisParams {
  /// K [-]: gain of the body-velocity model, finite and > 0 (the paper uses 1).
  double K = 1.0;
  /// tau [s]: time constant of the body-velocity model, finite and >= 0.
  double tau = 0.0;
  /// Kc [1/s]: proportional gain (velocity per pose error), finite and >= 0.
  double Kc = 0.0;
  /// Td [s]: derivative time, finite and >= 0 (eq. 8 gives Td < 0 when infeasible).
  double Td = 0.0;
};

struct PoseControllerParams {
  /// Control period [s], finite and > 0 (the authors: 0.04 s).
  double period = 0.04;
  /// Axes v (along X^R), vn (along Y^R) and w (yaw).
  PoseAxisParams v, vn, w;
  /// Feed-forward mode.
  FeedForwardMode feedforward = FeedForwardMode::kFull;
  /// M: number of future points in the window, in [kMinWindow, kMaxWindow].
  int window = 10;
  /// kPaper only: the acceleration scale of the authors' code.
  PaperAccelerationScale paper_acceleration_scale = PaperAccelerationScale::kTimeScaleSquaredOver25;
  /// Time constant [s] of the first-order filter on the PD derivative, finite and >= 0;
  /// 0 is the raw backward difference (the authors').
  double derivative_filter_tau = 0.0;
  /// kFull only: add the term of the turning robot frame to the acceleration feed-forward,
  /// a_R = R^-1 a_W + w_ref (vn_R, -v_R), the exact time derivative of the robot-frame velocity
  /// R^-1(theta) v_W when the heading turns at the reference rate w_ref. The paper rotates a_W
  /// only (false); 4.5 times smaller tracking error on a turning circle in the closed-loop test.
  bool frame_rotation_term = true;
  /// Feed-forward lead [s], finite, in [0, 1]: the feed-forward (every mode but kNone) is taken
  /// from the window starting `feedforward_lead` ahead of the current reference, so that a loop
  /// with a known delay or lag (the robot's command latency, its slow wheel references) gets the
  /// velocity it must follow when the command takes effect. The PD keeps the current reference,
  /// so the feedback loop and its margins are unchanged. 0: the paper's feed-forward.
  double feedforward_lead = 0.0;
  /// Robot kinematics for the wheel-speed references.
  OmniKinematicsParams kinematics;

  /// Throws std::invalid_argument naming the field, its value and the constraint.
  void Validate() const;
};

/// What one pose-control tick produces.
struct PoseControlCommand {
  /// Body velocity reference in the robot frame (PD + FF) [m/s, m/s, rad/s].
  BodyVelocity body;
  /// The feed-forward part of `body`.
  BodyVelocity feedforward;
  /// Wheel speed references [rad/s] (eq. 3-4 with signs), one per wheel.
  WheelVector wheel_speeds;
  /// Reference pose in the world frame (heading wrapped).
  Pose reference;
  /// Error in the robot frame (eq. 2): x along X^R, y along Y^R [m], theta wrapped [rad].
  Pose error_R;
  /// Trajectory index u (clamped to [0, N - 1]).
  double index = 0.0;
  /// True once the reference has reached the final pose (u >= N - 1).
  bool finished = false;
  /// False when no trajectory is loaded; the command is then zero.
  bool active = false;
};

/// Construction and Start may allocate and throw; Update never does.
class PoseController {
 public:
  explicit PoseController(const PoseControllerParams& params);

  /// Loads a trajectory (validated; throws std::invalid_argument) to be played from t_start [s]
  /// at speed_scale (> 0) and resets the PD state. Allocates only if the trajectory grows.
  void Start(const Trajectory& trajectory, double t_start, double speed_scale = 1.0);

  /// Unloads the trajectory; Update then returns an inactive zero command.
  void Stop() noexcept;

  /// Clears the PD state: the next Update re-initialises the derivative (no kick).
  void Reset() noexcept;

  /// Changes M (throws std::invalid_argument out of range); recomputes the pseudo-inverses.
  void SetWindow(int window);

  /// One tick at time t [s] (same clock as t_start) with the measured world pose.
  [[nodiscard]] PoseControlCommand Update(const Pose& measured, double t) noexcept;

  [[nodiscard]] const PoseControllerParams& params() const noexcept { return params_; }
  [[nodiscard]] const OmniKinematics& kinematics() const noexcept { return kinematics_; }
  [[nodiscard]] const WindowDifferentiator& differentiator() const noexcept { return diff_; }
  /// K_T [points/s] of the loaded trajectory (0 when none).
  [[nodiscard]] double time_scale() const noexcept { return k_t_; }
  [[nodiscard]] bool active() const noexcept { return active_; }

 private:
  PoseControllerParams params_;
  OmniKinematics kinematics_;
  WindowDifferentiator diff_;
  std::vector<Pose> poses_;
  double t_start_ = 0.0;
  double k_t_ = 0.0;
  bool active_ = false;
  // PD state, per axis (x^R, y^R, theta).
  bool has_previous_ = false;
  Eigen::Vector3d previous_error_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d derivative_ = Eigen::Vector3d::Zero();
  double filter_alpha_ = 0.0;  // weight of the previous filtered derivative
};

}  // namespace omnitune::control
