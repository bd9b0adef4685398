#include "omnitune/control/runtime_settings.h"

#include <cmath>
#include <string>

#include "check.h"
#include "omnitune/control/runtime_config.h"
#include "omnitune/control/runtime_file.h"

namespace omnitune::control {

namespace {

SettingSpec Real(const char* name, const char* runtime_key, const char* header, SettingAnchor anchor,
                 double RuntimeSettings::*member, double lo, bool lo_open, double hi, const char* expected,
                 const char* comment) {
  SettingSpec s;
  s.name = name, s.runtime_key = runtime_key, s.header = header, s.anchor = anchor, s.comment = comment;
  s.type = SettingSpec::Type::kDouble, s.real = member;
  s.lo = lo, s.lo_open = lo_open, s.hi = hi, s.expected = expected;
  return s;
}

SettingSpec Flag(const char* name, const char* runtime_key, const char* header, SettingAnchor anchor,
                 bool RuntimeSettings::*member, const char* comment) {
  SettingSpec s;
  s.name = name, s.runtime_key = runtime_key, s.header = header, s.anchor = anchor, s.comment = comment;
  s.type = SettingSpec::Type::kBool, s.flag = member, s.expected = "true or false";
  return s;
}

SettingSpec Integer(const char* name, const char* runtime_key, const char* header, SettingAnchor anchor,
                    int RuntimeSettings::*member, double lo, int RuntimeSettings::*lo_setting, double hi,
                    const char* comment) {
  SettingSpec s;
  s.name = name, s.runtime_key = runtime_key, s.header = header, s.anchor = anchor, s.comment = comment;
  s.type = SettingSpec::Type::kInt, s.integer = member;
  s.lo = lo, s.lo_setting = lo_setting, s.hi = hi, s.expected = "an integer";
  return s;
}

std::vector<SettingSpec> MakeSpecs() {
  using A = SettingAnchor;
  using S = RuntimeSettings;
  std::vector<SettingSpec> specs;
  {
    SettingSpec s;
    s.name = "anti_windup", s.runtime_key = "wheel_pi.anti_windup", s.header = "wheel_pi_anti_windup";
    s.anchor = A::kWheelPi, s.type = SettingSpec::Type::kEnum, s.comment = "anti-windup scheme";
    s.get_enum = [](const S& x) { return static_cast<int>(x.anti_windup); };
    s.set_enum = [](S& x, int v) { x.anti_windup = static_cast<AntiWindup>(v); };
    s.spellings = EnumSpellings({AntiWindup::kConditional, AntiWindup::kBackCalculation});
    s.to_wheel_pi = [](const S& x, WheelPiParams& p) { p.anti_windup = x.anti_windup; };
    specs.push_back(std::move(s));
  }
  specs.push_back(Real("back_calculation_gain", "wheel_pi.back_calculation_gain", "wheel_pi_back_calculation_gain",
                       A::kWheelPi, &S::back_calculation_gain, 0.0, false, 1e3, "a gain in [0, 1000]",
                       "back-calculation gain Kb [1/s] (0: 1/Ti)"));
  specs.back().to_wheel_pi = [](const S& x, WheelPiParams& p) { p.back_calculation_gain = x.back_calculation_gain; };
  specs.push_back(Flag("reset_on_zero_reference", "wheel_pi.reset_on_zero_reference", "wheel_pi_reset_on_zero_reference",
                       A::kWheelPi, &S::reset_on_zero_reference,
                       "clear the integrator when the reference is 0 (1 yes, 0 no)"));
  specs.back().to_wheel_pi = [](const S& x, WheelPiParams& p) { p.reset_on_zero_reference = x.reset_on_zero_reference; };
  specs.push_back(Real("derivative_filter_tau", "pose.derivative_filter_tau", "pose_derivative_filter_tau", A::kPose,
                       &S::derivative_filter_tau, 0.0, false, 10.0, "a time constant in [0, 10] s",
                       "PD derivative filter time constant [s] (0: raw difference)"));
  specs.back().to_pose = [](const S& x, PoseControllerParams& p) { p.derivative_filter_tau = x.derivative_filter_tau; };
  specs.push_back(Real("feedforward_lead", "feedforward.lead", "feedforward_lead", A::kFeedforward,
                       &S::feedforward_lead, 0.0, false, 1.0, "a lead in [0, 1] s",
                       "feed-forward lead [s]: the window starts this far ahead (0: none)"));
  specs.back().to_pose = [](const S& x, PoseControllerParams& p) { p.feedforward_lead = x.feedforward_lead; };
  specs.push_back(Flag("frame_rotation_term", "pose.frame_rotation_term", "pose_frame_rotation_term", A::kPose,
                       &S::frame_rotation_term, "full feed-forward: turning-frame term (1 yes, 0 no)"));
  specs.back().to_pose = [](const S& x, PoseControllerParams& p) { p.frame_rotation_term = x.frame_rotation_term; };
  {
    SettingSpec s;
    s.name = "paper_acceleration_scale", s.runtime_key = "pose.paper_acceleration_scale";
    s.header = "pose_paper_acceleration_scale", s.anchor = A::kPose, s.type = SettingSpec::Type::kEnum;
    s.comment = "paper feed-forward: acceleration scale";
    s.get_enum = [](const S& x) { return static_cast<int>(x.paper_acceleration_scale); };
    s.set_enum = [](S& x, int v) { x.paper_acceleration_scale = static_cast<PaperAccelerationScale>(v); };
    s.spellings = EnumSpellings({PaperAccelerationScale::kTimeScaleSquaredOver25, PaperAccelerationScale::kTimeScale});
    s.to_pose = [](const S& x, PoseControllerParams& p) { p.paper_acceleration_scale = x.paper_acceleration_scale; };
    specs.push_back(std::move(s));
  }
  specs.push_back(Real("trajectory_dt", "trajectory.dt", "trajectory_dt", A::kTrajectory, &S::trajectory_dt, 1e-4, false,
                       10.0, "a value in [0.0001, 10] s", "time between trajectory points at the nominal speed [s]"));
  specs.push_back(Integer("window_min", "feedforward.window_min", "feedforward_window_min", A::kWindowRule,
                          &S::window_min, kMinWindow, nullptr, kMaxWindow, "smallest M of the window rule [points]"));
  specs.push_back(Integer("window_max", "feedforward.window_max", "feedforward_window_max", A::kWindowRule,
                          &S::window_max, kMinWindow, &S::window_min, kMaxWindow, "largest M of the window rule [points]"));
  return specs;
}

}  // namespace

const std::vector<SettingSpec>& RuntimeSettingSpecs() {
  static const std::vector<SettingSpec> specs = MakeSpecs();
  return specs;
}

void ApplyRuntimeSettings(const RuntimeSettings& settings, WheelPiParams* wheel_pi, PoseControllerParams* pose) {
  for (const SettingSpec& spec : RuntimeSettingSpecs()) {
    if (wheel_pi && spec.to_wheel_pi) spec.to_wheel_pi(settings, *wheel_pi);
    if (pose && spec.to_pose) spec.to_pose(settings, *pose);
  }
}

double SettingValue(const SettingSpec& spec, const RuntimeSettings& settings) {
  switch (spec.type) {
    case SettingSpec::Type::kDouble:
      return settings.*spec.real;
    case SettingSpec::Type::kInt:
      return settings.*spec.integer;
    case SettingSpec::Type::kBool:
      return settings.*spec.flag ? 1.0 : 0.0;
    case SettingSpec::Type::kEnum:
      return spec.get_enum(settings);
  }
  return 0.0;
}

void SetSetting(const SettingSpec& spec, RuntimeSettings& settings, double value) {
  switch (spec.type) {
    case SettingSpec::Type::kDouble:
      settings.*spec.real = value;
      return;
    case SettingSpec::Type::kInt:
      settings.*spec.integer = static_cast<int>(value);
      return;
    case SettingSpec::Type::kBool:
      settings.*spec.flag = value != 0.0;
      return;
    case SettingSpec::Type::kEnum:
      spec.set_enum(settings, static_cast<int>(value));
      return;
  }
}

std::string SettingSpelling(const SettingSpec& spec, const RuntimeSettings& settings) {
  if (spec.type == SettingSpec::Type::kBool) return settings.*spec.flag ? "true" : "false";
  const int v = static_cast<int>(SettingValue(spec, settings));
  for (const auto& [text, value] : spec.spellings) {
    if (value == v) return text;
  }
  return "?";
}

bool ParseSettingSpelling(const SettingSpec& spec, const std::string& text, RuntimeSettings& settings) {
  for (const auto& [spelling, value] : spec.spellings) {
    if (spelling == text) {
      spec.set_enum(settings, value);
      return true;
    }
  }
  return false;
}

std::string SpellingChoices(const SettingSpec& spec) {
  std::string out;
  for (std::size_t i = 0; i < spec.spellings.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == spec.spellings.size() ? " or " : ", ") + spec.spellings[i].first;
  }
  return out;
}

std::optional<std::string> CheckSettingValue(const SettingSpec& spec, double value, const RuntimeSettings& settings) {
  if (spec.type == SettingSpec::Type::kBool || spec.type == SettingSpec::Type::kEnum) return std::nullopt;
  if (spec.type == SettingSpec::Type::kInt) {
    const double lo = spec.lo_setting ? static_cast<double>(settings.*spec.lo_setting) : spec.lo;
    if (value == std::floor(value) && value >= lo && value <= spec.hi) return std::nullopt;
    return "expected an integer in [" + std::to_string(static_cast<int>(lo)) + ", " +
           std::to_string(static_cast<int>(spec.hi)) + "]";
  }
  const bool above = spec.lo_open ? value > spec.lo : value >= spec.lo;
  if (std::isfinite(value) && above && value <= spec.hi) return std::nullopt;
  return std::string("expected ") + spec.expected;
}

std::optional<std::pair<std::string, std::string>> CheckRuntimeSettings(const RuntimeSettings& settings) {
  for (const SettingSpec& spec : RuntimeSettingSpecs()) {
    const double v = SettingValue(spec, settings);
    if (auto what = CheckSettingValue(spec, v, settings)) {
      const std::string found = spec.type == SettingSpec::Type::kInt ? std::to_string(static_cast<int>(v))
                                                                     : FormatRuntimeDouble(v);
      return std::pair{std::string(spec.runtime_key), "found " + found + ", " + *what};
    }
  }
  return std::nullopt;
}

}  // namespace omnitune::control
