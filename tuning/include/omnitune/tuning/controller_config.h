#pragma once
/// The controller configuration document (`format: omnitune-controller/1`, docs/tuning.md):
/// everything the robot runtime needs (wheel PI, dead-zone compensation, pose PD, feed-forward),
/// written by `tune` as YAML (or JSON with --json), read by `export`, `validate` and others.
///
///   format: omnitune-controller/1
///   robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}
///   wheel_pi:   {K: 2.7374, tau: 0.2087, L: 0.0, tau_cl: 0.1392, Kc: 0.5480, Ti: 0.2087, period: 0.01, v_max: 24.0}
///   dead_zone:  {V0: 1.3030, Vd: 0.5212}
///   pose:
///     period: 0.04
///     settling_time: 0.7
///     v:  {K: 1.0, tau: 0.1212, Kc: 5.4176, Td: 0.0745}
///     vn: {K: 1.0, tau: 0.1057, Kc: 4.7225, Td: 0.0473}
///     w:  {K: 1.0, tau: 0.0908, Kc: 4.0598, Td: 0.0128}
///   feedforward: {mode: full, time_window: 0.40, point_spacing: 0.04,
///                 window_sizes: [{speed: 0.5, M: 5}, {speed: 0.75, M: 8}, {speed: 1.0, M: 10}]}
///   runtime: {anti_windup: conditional, back_calculation_gain: 0.0, reset_on_zero_reference: true,
///             derivative_filter_tau: 0.0, frame_rotation_term: true,
///             paper_acceleration_scale: kt_squared_over_25, trajectory_dt: 0.04, window_min: 3, window_max: 64}
///   margins: {max_ms: 2.0, wheel_pi: {stable: true, gain_margin: .., ...}, v: {...}, vn: {...}, w: {...}}
///
/// Extensions beyond the interface contract (all optional when read): robot.wheel_angles (kinematics
/// omni), feedforward.point_spacing [m] and window_sizes (M per speed), and `margins` (what
/// `tune` computed; informational), `runtime` (control::RuntimeSettings; every key optional). Units: SI (s, V, rad/s, m).

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "omnitune/control/runtime_config.h"
#include "omnitune/ident/dataset.h"

namespace omnitune::tuning {

inline constexpr const char* kControllerFormat = "omnitune-controller/1";

// The controller's parts are the runtime's (control/runtime_config.h), by their names here.
using control::DeadZoneConfig;
using control::FeedforwardConfig;
using control::PoseAxisConfig;
using control::PoseConfig;
using control::WheelPiConfig;
using control::WindowSize;

/// Entries of the speed -> M table, far above any robot's (the sweep's speeds). 100,000 entries
/// took `export` 15 s: each speed is compared with those before it.
inline constexpr std::size_t kMaxWindowSizes = 256;

/// Margin figures of one loop (infinite values mean "no crossover").
struct MarginFigures {
  bool stable = false;
  double gain_margin = 0.0;       ///< factor
  double phase_margin_deg = 0.0;  ///< [deg]
  double delay_margin = 0.0;      ///< [s]
  double Ms = 0.0;                ///< peak sensitivity
  double bandwidth = 0.0;         ///< closed-loop bandwidth [rad/s]
  double worst_Ms = 0.0;          ///< largest Ms over the fitted spread (0: not computed)
  bool stable_over_spread = true; ///< every corner of the spread is stable
};

struct MarginsConfig {
  double max_ms = 2.0;  ///< acceptance bound on Ms
  MarginFigures wheel_pi;
  std::array<MarginFigures, 3> pose;  ///< v, vn, w
};

/// The controller document: the runtime's configuration (robot, wheel_pi, dead_zone, pose,
/// feedforward and the runtime settings, one aggregate with the runtime file's) plus what only
/// the design carries.
/// One motor's own wheel PI (the document's `motor_pi` list): its model and IMC gains, for motors
/// whose models differ by more than their uncertainty (the firmware export's per-motor loops).
struct MotorPi {
  std::string name;  ///< the motor's output channel in the models ("w1")
  double K = 0.0, tau = 0.0, L = 0.0;  ///< its model [rad/s/V], [s], [s]
  double tau_cl = 0.0, Kc = 0.0, Ti = 0.0;  ///< [s], [V/(rad/s)], [s]
};

struct ControllerConfig : control::RuntimeConfig {
  /// False for a wheel-only controller (tuned from wheel models alone): `pose`, `feedforward`
  /// and the pose margins are then absent from the document and meaningless here.
  bool has_pose = true;
  /// Per-motor wheel PIs, one per motor in order (empty: every motor takes `wheel_pi`).
  std::vector<MotorPi> motor_pi;
  std::optional<MarginsConfig> margins;
};

/// The runtime's part of a configuration (the base aggregate, as a copy): what `export` writes and what
/// `validate` maps to controller parameters through control::WheelPiParamsFrom / PoseParamsFrom.
[[nodiscard]] control::RuntimeConfig RuntimeConfigFrom(const ControllerConfig& config);

/// The document as YAML (flow mappings per block, shortest round-trip numbers).
[[nodiscard]] std::string WriteControllerYaml(const ControllerConfig& config);
/// The same document as JSON text (2-space indent).
[[nodiscard]] std::string WriteControllerJson(const ControllerConfig& config);

/// Reads a controller configuration (YAML, or JSON, which is YAML too) strictly: unknown or
/// missing keys, wrong types, a wrong format and invalid values throw std::invalid_argument
/// "file:line:col: key: found ..., expected ...".
/// A document without `pose` (a wheel-only controller) is read only with `allow_wheel_only`;
/// otherwise it throws "file:line:col: pose: missing: ... has only the wheel loop ..." so a
/// command that needs the pose loop says so (exit 2).
[[nodiscard]] ControllerConfig ReadControllerConfig(const std::string& path, bool allow_wheel_only = false);

/// Parses a controller configuration held in memory exactly as ReadControllerConfig does after
/// reading the file; `path` names it in messages.
[[nodiscard]] ControllerConfig ParseControllerConfig(std::string_view text, const std::string& path,
                                                     bool allow_wheel_only = false);

/// Checks the values (gains finite, periods and time constants > 0, 0 <= Vd <= V0, a known
/// feed-forward mode, a valid robot); throws std::invalid_argument naming the key.
void ValidateControllerConfig(const ControllerConfig& config);

}  // namespace omnitune::tuning
