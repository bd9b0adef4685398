#pragma once
/// The robot description (`format: omnitune-robot/1`, YAML): everything the simulation of a
/// three-wheeled (or N-wheeled) omnidirectional robot needs. See docs/plant.md for the format.
///
/// Wheel geometry follows control/kinematics.h (paper eq. 3-4): wheel i at mounting angle
/// alpha_i and distance l_i, diameter D_i, direction sign s_i of its measured speed. The DC motor
/// of every wheel (through a gearbox of ratio N) obeys, on the motor side,
///
///   i = (V - Ke * N * phi_dot) / R                          [A]     (no inductance)
///   tau_wheel = N * (Kt * i - b * N * phi_dot) - N * tau_f  [N m]   at the wheel
///
/// with V [V] the applied voltage, phi_dot [rad/s] the wheel speed, R [ohm], Kt [N m/A],
/// Ke [V s/rad], b [N m s/rad] the motor-side viscous friction and tau_f [N m] the motor-side
/// dry friction: static (tau_s, while the wheel is at rest) or Coulomb (tau_c, while it turns).
/// The passive rollers of each omni wheel slide along the wheel axle against a dry friction of
/// coefficient mu_roller (static mu_roller_s) times the wheel's normal load.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "omnitune/control/kinematics.h"

namespace omnitune::plant {

/// DC motor, motor side (before the gearbox).
struct MotorParams {
  double resistance = 0.0;         ///< R [ohm], > 0 (winding, driver and wiring)
  double torque_constant = 0.0;    ///< Kt [N m/A], > 0
  double back_emf_constant = 0.0;  ///< Ke [V s/rad], > 0
  double rotor_inertia = 0.0;      ///< J_m [kg m^2], >= 0 (reflected N^2 J_m to the wheel)
  double viscous_friction = 0.0;   ///< b [N m s/rad], >= 0
  double coulomb_friction = 0.0;   ///< tau_c [N m] while turning, >= 0
  double static_friction = 0.0;    ///< tau_s [N m] to break away, >= tau_c (gives the dead zone)
};

/// What the closed loop adds around the plant on the real robot (section `loop`, optional; all
/// zero by default, which is the ideal loop). Applied by the closed-loop simulation
/// (evaluation/validation.h), fitted from real trajectory runs by `omnitune calibrate`.
struct LoopParams {
  /// Delay [s] from the pose controller's output to the wheel controllers' references (serial
  /// link, firmware cycle), >= 0, at most 1 s. Fractions of a wheel period blend the old and the
  /// new reference over the period in which the new one arrives.
  double command_latency = 0.0;
  /// Age [s] of the pose the pose controller sees (localisation pipeline), >= 0, at most 1 s;
  /// interpolated between physics steps.
  double pose_latency = 0.0;
  /// First-order lag [s] of the wheel-speed references in the wheel firmware, >= 0 (0: none).
  double reference_lag = 0.0;
  /// Standard deviation of the measured position [m] and heading [rad], >= 0 (seeded).
  double pose_noise = 0.0;
  double heading_noise = 0.0;
};

struct RobotDescription {
  std::string path;  ///< the file it was read from (for messages), empty if built in code
  std::string name;

  /// The wheel layout (kinematics "omni" unless the angles are the paper's).
  control::WheelLayout wheels;
  double wheel_mass = 0.0;     ///< [kg] per wheel, > 0
  double wheel_inertia = 0.0;  ///< [kg m^2] of one wheel about its axle, > 0

  double chassis_mass = 0.0;          ///< [kg] without the wheels, > 0
  double chassis_yaw_inertia = 0.0;   ///< [kg m^2] about the vertical axis through the centre, > 0
  double chassis_tilt_inertia = 0.0;  ///< [kg m^2] about the horizontal axes, > 0
  double com_height = 0.0;            ///< [m] height of the chassis centre of mass, > 0

  double gear_ratio = 1.0;  ///< N, motor turns per wheel turn, > 0
  MotorParams motor;

  double supply_voltage = 0.0;    ///< battery voltage [V], > 0
  int pwm_max = 1023;             ///< PWM full scale (V = pwm / pwm_max * vbatt), > 0
  double vbatt_resolution = 0.0;  ///< logged battery voltage quantum [V], >= 0 (0: exact)
  double vbatt_noise = 0.0;       ///< std of the logged battery voltage [V], >= 0

  int encoder_pulses = 1024;    ///< encoder ticks per motor revolution, > 0
  double sample_period = 0.01;  ///< encoder read and wheel control period [s], > 0
  double glitch_missed = 0.0;   ///< probability a read returns 0 (its ticks come in the next read)
  double glitch_double = 0.0;   ///< probability a read returns twice the true count

  double floor_friction = 0.8;          ///< wheel-floor friction along the rolling direction, > 0
  double roller_friction = 0.0;         ///< roller (along the axle) Coulomb coefficient, >= 0
  double roller_static_friction = 0.0;  ///< roller breakaway coefficient, >= roller_friction
  double friction_spread =
      0.0;  ///< relative std of the dry frictions between runs (seeded), [0, 0.5]

  LoopParams loop;  ///< latencies and noise of the closed loop around the plant

  double physics_step = 0.002;      ///< fixed physics step [s], > 0, divides sample_period
  int solver_iterations = 8;        ///< Bullet solver iterations per step while moving, >= 1
  int rest_solver_iterations = 40;  ///< iterations near rest (breakaway of the dry frictions), >= 1

  /// Encoder ticks per wheel revolution: encoder_pulses * gear_ratio (12288 for the 5DPO robot).
  [[nodiscard]] double TicksPerWheelRev() const noexcept { return encoder_pulses * gear_ratio; }
  /// Total mass [kg] and yaw inertia [kg m^2] of chassis and wheels (wheels as point masses).
  [[nodiscard]] double TotalMass() const noexcept;
  [[nodiscard]] double TotalYawInertia() const noexcept;
  /// Inertia about the axle of a wheel with its reflected rotor: wheel_inertia + N^2 J_m.
  [[nodiscard]] double AxleInertia() const noexcept;
  /// Steady-state gain [rad/s/V] of a free wheel: Kt / (N (Kt Ke + R b)).
  [[nodiscard]] double WheelGain() const noexcept;
  /// Time constant [s] with which a free wheel's speed settles under the motor's back-EMF and
  /// resistance and its viscous friction: AxleInertia() / (N^2 (Kt Ke / R + b)). The plants
  /// integrate the motor torque explicitly,
  /// so a physics step much longer than this diverges; Validate requires at least one step.
  [[nodiscard]] double WheelTimeConstant() const noexcept;
  /// A wheel speed [rad/s] no sound simulation reaches: 10 times the no-load speed at the full
  /// supply, 10 V / (Ke N). Past it (or at a speed that is not finite) the plants stop with
  /// ThrowDiverged.
  [[nodiscard]] double DivergedWheelSpeed() const noexcept;
  /// Physics steps per sample period.
  [[nodiscard]] int StepsPerSample() const noexcept;
  /// The Bullet plant's cost per simulated second relative to the default physics (a 0.002 s
  /// step, up to 50 solver iterations in all; the default 8 + 40 costs 1): (0.002 s /
  /// physics.step) x (solver_iterations + rest_solver_iterations) / 50, at least the step ratio.
  /// Run lengths are bounded in these default-equivalent seconds (CheckPhysicsWork), so a fine
  /// step with many iterations cannot turn a short run into an hour of work.
  [[nodiscard]] double RelativePhysicsCost() const noexcept;

  [[nodiscard]] control::OmniKinematicsParams KinematicsParams() const;
  /// True when the layout is the paper's (three wheels at -60, 60, 180 deg).
  [[nodiscard]] bool IsOmni3() const noexcept;

  /// Throws std::invalid_argument naming the key, its value and the constraint.
  void Validate() const;
};

/// Reads and validates an omnitune-robot/1 file. Throws std::invalid_argument
/// "file:line:col: key: what, expected ..." on unknown or missing keys, bad types or values.
[[nodiscard]] RobotDescription LoadRobot(const std::string& path);

/// Parses an omnitune-robot/1 document held in memory exactly as LoadRobot does after reading
/// the file; `path` names it in messages.
[[nodiscard]] RobotDescription ParseRobot(std::string_view text, const std::string& path);

/// The description as an omnitune-robot/1 YAML document (every key written; LoadRobot reads it
/// back to the same values).
[[nodiscard]] std::string WriteRobotYaml(const RobotDescription& robot);

/// Throws std::invalid_argument: the simulation of `robot` diverged at time `t` [s], wheel `wheel`
/// (0-based) turning at `speed` [rad/s]; names the robot's file and the keys that make it so.
[[noreturn]] void ThrowDiverged(const RobotDescription& robot, double t, int wheel, double speed);

/// The calibrated 5DPO MSL robot (the content of plant/robots/5dpo-msl.yaml).
[[nodiscard]] RobotDescription Default5dpoRobot();

/// Throws std::invalid_argument when `simulated` seconds on the Bullet plant of `robot` would cost
/// more than `limit` seconds at the default physics (RelativePhysicsCost), naming `what` (the
/// run or the plan), the physics settings and what would bring it within the limit.
void CheckPhysicsWork(const RobotDescription& robot, double simulated, double limit, const std::string& what);

}  // namespace omnitune::plant
