#pragma once
/// The robot runtime's configuration (`omnitune-runtime/1`): everything the controllers of
/// omnitune::control need, in the shape `omnitune export` writes it (ROS 2 / ROS 1 parameter
/// files, C header, JSON; runtime_file.h), and the one mapping from it to the parameter
/// structs of WheelPi, PoseController and OmniKinematics. `omnitune validate` (through
/// evaluation::WheelPiParamsFrom / PoseParamsFrom / WindowForSpeed) and a robot loading an exported
/// file both go through the functions below, so they run the same controller.
///
/// Units: SI (s, V, m, rad/s); wheel mounting angles in degrees as in the controller document.
///
/// Window size for a speed s [m/s] (WindowForSpeed): the table entry whose speed equals s
/// (within 1e-9 m/s) if there is one, otherwise M = round(time_window s / point_spacing)
/// (half-way cases up); either way clamped to [window_min, window_max], a sub-range of the
/// controller's [kMinWindow, kMaxWindow] = [3, 64].

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "omnitune/control/kinematics.h"
#include "omnitune/control/pose_controller.h"
#include "omnitune/control/runtime_settings.h"
#include "omnitune/control/wheel_pi.h"

namespace omnitune::control {

/// The `format` value of every exported runtime file.
inline constexpr const char* kRuntimeFormat = "omnitune-runtime/1";

/// "conditional" or "back_calculation".
[[nodiscard]] const char* ToString(AntiWindup mode) noexcept;
[[nodiscard]] bool ParseAntiWindup(const char* text, AntiWindup* mode) noexcept;
/// "kt_squared_over_25" or "kt".
[[nodiscard]] const char* ToString(PaperAccelerationScale scale) noexcept;
[[nodiscard]] bool ParsePaperAccelerationScale(const char* text, PaperAccelerationScale* scale) noexcept;

/// The wheel loop: the identified model and the design target (K, tau, L, tau_cl; informational
/// on the robot) and the PI gains, period and saturation.
struct WheelPiConfig {
  double K = 0.0;       ///< wheel model gain [rad/s/V]
  double tau = 0.0;     ///< wheel model time constant [s]
  double L = 0.0;       ///< wheel model dead time [s]
  double tau_cl = 0.0;  ///< requested closed-loop time constant [s]
  double Kc = 0.0;      ///< PI proportional gain [V/(rad/s)], > 0
  double Ti = 0.0;      ///< PI integral time [s], > 0
  double period = 0.01; ///< wheel loop period [s], > 0
  double v_max = 24.0;  ///< voltage saturation [V], > 0
};

/// The motor dead-zone compensation (paper Algorithm 1).
struct DeadZoneConfig {
  double V0 = 0.0;  ///< motor dead zone [V] (0: no compensation), 0 <= Vd <= V0 < v_max
  double Vd = 0.0;  ///< reduced dead zone after compensation [V]
};

/// One axis of the pose loop: body model (used by the feed-forward) and PD gains.
struct PoseAxisConfig {
  double K = 1.0;    ///< body model gain [-], > 0
  double tau = 0.0;  ///< body model time constant [s], > 0
  double Kc = 0.0;   ///< PD proportional gain [1/s], > 0
  double Td = 0.0;   ///< PD derivative time [s], >= 0
  /// Body model dead time [s], >= 0: not used by the controller and not in the runtime file, but
  /// part of the loop `tune` judged the margins on (the controller document's optional `L`).
  double L = 0.0;
  /// Design settling time of this axis [s] when it is not the pose's (tune may choose one per
  /// axis); 0: the pose's settling_time. Informational, not in the runtime file.
  double settling_time = 0.0;
};

struct PoseConfig {
  double period = 0.04;        ///< pose loop period [s], > 0
  double settling_time = 0.7;  ///< design settling time [s] (informational)
  std::array<PoseAxisConfig, kNumAxes> axes;  ///< v, vn, w
};

/// One entry of the speed -> M table.
struct WindowSize {
  double speed = 0.0;  ///< nominal speed [m/s], > 0
  int M = 0;           ///< future-window size [points], in [window_min, window_max]
};

struct FeedforwardConfig {
  FeedForwardMode mode = FeedForwardMode::kFull;  ///< full | velocity | none | paper
  double time_window = 0.40;    ///< future window [s], > 0
  double point_spacing = 0.04;  ///< trajectory point spacing at the nominal speed [m], > 0
  std::vector<WindowSize> window_sizes;  ///< M for each speed (may be empty)
};

/// The controller as the robot runs it: the runtime file's content, and the base of tuning's
/// controller document (which adds the design's margins), so both are one aggregate.
struct RuntimeConfig {
  /// The wheel layout (the runtime file's robot.* keys; `kinematics` is not written there).
  WheelLayout robot;
  WheelPiConfig wheel_pi;
  DeadZoneConfig dead_zone;
  PoseConfig pose;
  FeedforwardConfig feedforward;
  RuntimeSettings settings;

  /// The first problem found as {key, "found ..., expected ..."} in the runtime file's key names
  /// (`wheel_pi.Kc`, `feedforward.window_M[2]`), or nothing when the configuration is valid.
  struct Problem {
    std::string key;
    std::string what;
  };
  [[nodiscard]] std::optional<Problem> Check() const;
  /// Throws std::invalid_argument "key: found ..., expected ..." for the first problem.
  void Validate() const;

 private:
  [[nodiscard]] std::optional<Problem> CheckWheels() const;
  [[nodiscard]] std::optional<Problem> CheckLoops() const;
};

/// Kinematics of the configured robot (degrees to radians).
[[nodiscard]] OmniKinematicsParams KinematicsParamsFrom(const RuntimeConfig& config);

/// Wheel PI: gains, period, saturation, dead-zone compensation, anti-windup, zero-reference reset.
[[nodiscard]] WheelPiParams WheelPiParamsFrom(const RuntimeConfig& config);

/// Pose controller with window M and feed-forward mode `mode` (validate's override), plus the
/// configured derivative filter, frame-rotation term, paper acceleration scale and kinematics.
/// Throws std::invalid_argument for an invalid result (e.g. M out of range).
[[nodiscard]] PoseControllerParams PoseParamsFrom(const RuntimeConfig& config, int window,
                                                  FeedForwardMode mode);
/// The same with the configured mode.
[[nodiscard]] PoseControllerParams PoseParamsFrom(const RuntimeConfig& config, int window);

/// M for the speed [m/s] by the rule in the header comment. Throws std::invalid_argument for a
/// speed that is not finite and > 0.
[[nodiscard]] int WindowForSpeed(const RuntimeConfig& config, double speed);

}  // namespace omnitune::control
