#pragma once
/// Simulated plants of an omnidirectional robot, behind a small interface (no physics-engine type
/// here). Inputs are the wheel motor voltages [V] in the measured convention of
/// control/kinematics.h: a positive voltage drives the wheel towards a positive measured speed
/// phi_i = s_i * 2 / D_i * v_i (paper eq. 3-4). Every physics step (fixed, 1 kHz by default) the
/// plant updates its ground truth: pose in the world frame, body velocity in the robot frame,
/// wheel speeds, wheel angles and quantised cumulative encoder counts.
///
/// - MakeBulletPlant: chassis and omni wheels as Bullet rigid bodies (double precision) joined by
///   hinges; each wheel touches the floor at one point (a sphere) whose friction grips along the
///   rolling direction (coefficient floor.friction) and lets the passive rollers slide along the
///   axle against roller friction (floor.roller_friction / roller_static_friction); motor torque
///   from the DC motor model as torque impulses; motor dry friction as a bounded hinge motor.
/// - MakeIdealPlant: no slip, no dry friction: the rigid-body dynamics reduced to the wheel
///   coordinates (chassis mass and yaw inertia reflected to the wheels, plus the axle inertia),
///   the linear motor model and exact kinematics. A fast reference without Bullet.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "omnitune/control/kinematics.h"
#include "omnitune/control/trajectory.h"
#include "omnitune/plant/robot.h"

namespace omnitune::plant {

/// Planar pose in the world frame: x, y [m], theta [rad] (not wrapped); the runtime's type.
using Pose2 = control::Pose;

/// Ground truth after the latest physics step.
struct PlantState {
  double t = 0.0;                    ///< simulated time [s] since Reset
  Pose2 pose_W;                      ///< chassis pose in the world frame
  control::BodyVelocity velocity_R;  ///< v, vn [m/s], w [rad/s] in the robot frame
  control::WheelVector wheel_speed;  ///< phi_dot_i [rad/s], measured convention
  control::WheelVector wheel_angle;  ///< phi_i [rad] since Reset, measured convention
  std::array<std::int64_t, control::kMaxWheels> encoder_ticks{};  ///< floor(phi_i * ticks/rad)
  control::WheelVector voltage;                                   ///< applied motor voltages [V]
  double height = 0.0;  ///< chassis centre-of-mass height [m] (Bullet only)
};

class Plant {
 public:
  virtual ~Plant() = default;
  /// Restarts at rest at `pose`, t = 0, encoder counts 0. Deterministic for the plant's seed:
  /// the same calls after Reset give bit-identical states.
  virtual void Reset(const Pose2& pose) = 0;
  /// Holds `voltages` (one per wheel, clamped to +/- the supply voltage) for `duration` [s],
  /// rounded to whole physics steps (at least one).
  virtual void Step(const control::WheelVector& voltages, double duration) = 0;
  [[nodiscard]] virtual const PlantState& state() const = 0;
  [[nodiscard]] virtual const RobotDescription& robot() const = 0;
  [[nodiscard]] int num_wheels() const { return static_cast<int>(robot().wheels.size()); }
};

/// The Bullet plant. `seed` draws this run's dry-friction factors (floor.friction_spread).
/// Throws std::invalid_argument if the description does not validate.
[[nodiscard]] std::unique_ptr<Plant> MakeBulletPlant(const RobotDescription& robot,
                                                     std::uint64_t seed);

/// The ideal plant (no Bullet). Deterministic; the seed is unused.
[[nodiscard]] std::unique_ptr<Plant> MakeIdealPlant(const RobotDescription& robot,
                                                    std::uint64_t seed = 0);

/// The simulated plants by name: "bullet" and "ideal" (the `--plant` option of every command).
enum class PlantKind { kBullet, kIdeal };
[[nodiscard]] const char* ToString(PlantKind kind) noexcept;
/// Every kind's name, for option checks and help texts.
[[nodiscard]] std::vector<std::string> PlantKindNames();
/// Parses "bullet" or "ideal"; std::nullopt otherwise.
[[nodiscard]] std::optional<PlantKind> ParsePlantKind(std::string_view name) noexcept;
/// The plant of that kind (MakeBulletPlant or MakeIdealPlant).
[[nodiscard]] std::unique_ptr<Plant> MakePlant(PlantKind kind, const RobotDescription& robot,
                                               std::uint64_t seed);

}  // namespace omnitune::plant
