#pragma once
/// The runtime settings beyond the tuned gains, and their one schema.
///
/// `RuntimeSettings` holds them; `RuntimeSettingSpecs()` describes each one once: its key in the
/// controller document's `runtime` block, its dotted key and header constant in the runtime file
/// (`omnitune export`), its type, its allowed range and the message that states it. Every reader
/// and writer of both documents (tuning's controller document, control's runtime file in its four
/// formats) and both checks iterate this table, so a new setting is a field below plus one row of
/// the table (control/src/runtime_settings.cc), and then its use.

#include <initializer_list>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "omnitune/control/pose_controller.h"
#include "omnitune/control/wheel_pi.h"

namespace omnitune::control {

/// Runtime settings beyond the tuned gains. The defaults are the library's defaults.
struct RuntimeSettings {
  /// Wheel PI anti-windup scheme.
  AntiWindup anti_windup = AntiWindup::kConditional;
  /// Kb [1/s] of back-calculation, in [0, 1000] (0: 1/Ti).
  double back_calculation_gain = 0.0;
  /// Clear the wheel PI integrator when the reference is exactly 0.
  bool reset_on_zero_reference = true;
  /// Time constant [s] of the PD derivative filter, in [0, 10] (0: raw difference).
  double derivative_filter_tau = 0.0;
  /// Feed-forward lead [s] in [0, 1] (PoseControllerParams::feedforward_lead; 0: none).
  double feedforward_lead = 0.0;
  /// kFull: add the turning-frame term to the acceleration feed-forward.
  bool frame_rotation_term = true;
  /// kPaper: the acceleration scale of the authors' code.
  PaperAccelerationScale paper_acceleration_scale = PaperAccelerationScale::kTimeScaleSquaredOver25;
  /// dt [s] between trajectory points at the nominal speed (the authors' files: 0.04 s), > 0.
  double trajectory_dt = 0.04;
  /// Smallest and largest M the window rule returns, kMinWindow <= window_min <= window_max <=
  /// kMaxWindow.
  int window_min = kMinWindow;
  int window_max = kMaxWindow;
};

/// Where a setting sits among the runtime file's other keys (the writers emit the settings of an
/// anchor, in table order, at that place).
enum class SettingAnchor {
  kWheelPi,          ///< after wheel_pi.v_max
  kPose,             ///< after pose.settling_time
  kFeedforward,      ///< after feedforward.time_window
  kWindowRule,       ///< after feedforward.window_M
  kTrajectory,       ///< last
};

/// (spelling, library value) of every value of an enum, for SettingSpec::spellings and the
/// runtime file's enum keys (ToString of each value is its spelling).
template <typename E>
[[nodiscard]] std::vector<std::pair<std::string, int>> EnumSpellings(std::initializer_list<E> values) {
  std::vector<std::pair<std::string, int>> out;
  for (E e : values) out.emplace_back(ToString(e), static_cast<int>(e));
  return out;
}

/// One runtime setting.
struct SettingSpec {
  enum class Type { kDouble, kInt, kBool, kEnum };
  const char* name = "";         ///< key in the controller document's `runtime` block
  const char* runtime_key = "";  ///< dotted key of the runtime file
  const char* header = "";       ///< header constant after "<prefix>_"
  const char* comment = "";      ///< meaning and unit (the header's comment)
  SettingAnchor anchor = SettingAnchor::kTrajectory;
  Type type = Type::kDouble;
  double RuntimeSettings::*real = nullptr;  ///< kDouble
  int RuntimeSettings::*integer = nullptr;  ///< kInt
  bool RuntimeSettings::*flag = nullptr;    ///< kBool
  /// kEnum: the value as the library's int, and back; `spellings` name every value.
  int (*get_enum)(const RuntimeSettings&) = nullptr;
  void (*set_enum)(RuntimeSettings&, int) = nullptr;
  std::vector<std::pair<std::string, int>> spellings;
  /// Allowed range of a number: lo <= x (lo < x when lo_open) and x <= hi. For kInt the lower
  /// end may be another setting's value (`lo_setting`, window_max >= window_min).
  double lo = 0.0;
  bool lo_open = false;
  double hi = 1e300;
  int RuntimeSettings::*lo_setting = nullptr;
  /// What an allowed value is, for messages ("a lead in [0, 1] s"); for kInt the range is added.
  const char* expected = "";
  /// Where the controllers take it (either may be empty: a setting of the window rule is read
  /// by WindowForSpeed).
  void (*to_wheel_pi)(const RuntimeSettings&, WheelPiParams&) = nullptr;
  void (*to_pose)(const RuntimeSettings&, PoseControllerParams&) = nullptr;
};

/// Every runtime setting, in the order of the controller document's `runtime` block.
[[nodiscard]] const std::vector<SettingSpec>& RuntimeSettingSpecs();

/// Copies every setting into the controller parameters it belongs to (either may be null).
void ApplyRuntimeSettings(const RuntimeSettings& settings, WheelPiParams* wheel_pi, PoseControllerParams* pose);

/// The value of a kDouble or kInt setting as a double; of a kBool or kEnum as its int.
[[nodiscard]] double SettingValue(const SettingSpec& spec, const RuntimeSettings& settings);
/// Sets a setting from a number (kBool: non-zero is true; kEnum: the library's int value).
void SetSetting(const SettingSpec& spec, RuntimeSettings& settings, double value);
/// The spelling of an enum setting's value, or of a bool ("true"/"false").
[[nodiscard]] std::string SettingSpelling(const SettingSpec& spec, const RuntimeSettings& settings);
/// Parses an enum's spelling; false when it is not one.
[[nodiscard]] bool ParseSettingSpelling(const SettingSpec& spec, const std::string& text, RuntimeSettings& settings);
/// "conditional or back_calculation": the spellings, for messages.
[[nodiscard]] std::string SpellingChoices(const SettingSpec& spec);

/// Checks a number against the spec's range: nothing when allowed, else "expected ..." (the
/// text after "found X, "). `settings` gives the value of `lo_setting`.
[[nodiscard]] std::optional<std::string> CheckSettingValue(const SettingSpec& spec, double value,
                                                           const RuntimeSettings& settings);

/// The first setting out of its range as {runtime key, "found ..., expected ..."}, or nothing.
[[nodiscard]] std::optional<std::pair<std::string, std::string>> CheckRuntimeSettings(
    const RuntimeSettings& settings);

}  // namespace omnitune::control
