#include "omnitune/control/runtime_config.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "omnitune/control/runtime_file.h"
#include "check.h"

namespace omnitune::control {

namespace {


std::string Num(double x) { return FormatRuntimeDouble(x); }

template <typename E>
bool ParseEnum(const char* text, std::initializer_list<E> values, E* out) noexcept {
  for (E e : values) {
    if (std::strcmp(text, ToString(e)) == 0) {
      *out = e;
      return true;
    }
  }
  return false;
}

using Problem = RuntimeConfig::Problem;

std::optional<Problem> Positive(const std::string& key, double x) {
  if (std::isfinite(x) && x > 0.0) return std::nullopt;
  return Problem{key, "found " + Num(x) + ", expected a finite value > 0"};
}

std::optional<Problem> NonNegative(const std::string& key, double x) {
  if (std::isfinite(x) && x >= 0.0) return std::nullopt;
  return Problem{key, "found " + Num(x) + ", expected a finite value >= 0"};
}

std::optional<Problem> Finite(const std::string& key, double x) {
  if (std::isfinite(x)) return std::nullopt;
  return Problem{key, "found " + Num(x) + ", expected a finite value"};
}

}  // namespace

const char* ToString(AntiWindup mode) noexcept {
  return mode == AntiWindup::kBackCalculation ? "back_calculation" : "conditional";
}

bool ParseAntiWindup(const char* text, AntiWindup* mode) noexcept {
  return ParseEnum(text, {AntiWindup::kConditional, AntiWindup::kBackCalculation}, mode);
}

const char* ToString(PaperAccelerationScale scale) noexcept {
  return scale == PaperAccelerationScale::kTimeScale ? "kt" : "kt_squared_over_25";
}

bool ParsePaperAccelerationScale(const char* text, PaperAccelerationScale* scale) noexcept {
  return ParseEnum(text, {PaperAccelerationScale::kTimeScaleSquaredOver25, PaperAccelerationScale::kTimeScale}, scale);
}

namespace {

// A controller of the motors alone (kinematics "motors"): a count and a sign per motor.
std::optional<Problem> CheckMotorsOnly(const WheelLayout& robot) {
  const std::size_t n = robot.wheel_signs.size();
  if (n < 1 || n > static_cast<std::size_t>(kMaxWheels)) {
    return Problem{"robot.motors", "found " + std::to_string(n) + ", expected 1 to " + std::to_string(kMaxWheels)};
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (robot.wheel_signs[i] != 1.0 && robot.wheel_signs[i] != -1.0) {
      return Problem{"robot.wheel_signs[" + std::to_string(i) + "]",
                     "found " + Num(robot.wheel_signs[i]) + ", expected 1 or -1"};
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<Problem> RuntimeConfig::Check() const {
  if (robot.kinematics == kMotorsOnly) {
    if (auto p = CheckMotorsOnly(robot)) return p;
  } else if (auto p = CheckWheels()) {
    return p;
  }
  return CheckLoops();
}

std::optional<Problem> RuntimeConfig::CheckWheels() const {
  const std::size_t n = robot.wheel_angles_deg.size();
  if (n < 3 || n > static_cast<std::size_t>(kMaxWheels)) {
    return Problem{"robot.wheel_angles_deg",
                   "found " + std::to_string(n) + " wheels, expected 3 to " + std::to_string(kMaxWheels)};
  }
  const std::pair<const char*, const std::vector<double>*> lists[] = {
      {"robot.wheel_distance", &robot.wheel_distance}, {"robot.wheel_diameter", &robot.wheel_diameter}, {"robot.wheel_signs", &robot.wheel_signs}};
  for (const auto& [key, list] : lists) {
    if (list->size() != n) {
      return Problem{key, "found " + std::to_string(list->size()) + " values, expected one per wheel (" +
                              std::to_string(n) + ", as robot.wheel_angles_deg)"};
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    if (auto p = Finite("robot.wheel_angles_deg" + idx, robot.wheel_angles_deg[i])) return p;
    if (auto p = Positive("robot.wheel_distance" + idx, robot.wheel_distance[i])) return p;
    if (auto p = Positive("robot.wheel_diameter" + idx, robot.wheel_diameter[i])) return p;
    if (robot.wheel_signs[i] != 1.0 && robot.wheel_signs[i] != -1.0) {
      return Problem{"robot.wheel_signs" + idx, "found " + Num(robot.wheel_signs[i]) + ", expected 1 or -1"};
    }
  }
  if (robot.IsMecanum()) {
    if (robot.roller_angles_deg.size() != 4 || n != 4) {
      return Problem{"robot.roller_angles_deg", "found " + std::to_string(robot.roller_angles_deg.size()) +
                                                    " roller angles for " + std::to_string(n) + " wheels, expected 4 and 4"};
    }
    for (std::size_t i = 0; i < 4; ++i) {
      if (std::string p = MecanumRollerProblem(robot.roller_angles_deg[i]); !p.empty()) {
        return Problem{"robot.roller_angles_deg[" + std::to_string(i) + "]", std::move(p)};
      }
    }
  } else if (!robot.roller_angles_deg.empty()) {
    return Problem{"robot.roller_angles_deg", "found roller angles on a robot of kinematics " + robot.kinematics +
                                                  ", expected them on mecanum robots only"};
  }
  try {
    KinematicsParamsFrom(*this).Validate();
  } catch (const std::invalid_argument& e) {
    return Problem{"robot", e.what()};
  }
  return std::nullopt;
}

std::optional<Problem> RuntimeConfig::CheckLoops() const {
  for (const auto& [key, x] : {std::pair{"wheel_pi.K", wheel_pi.K}, {"wheel_pi.tau", wheel_pi.tau}, {"wheel_pi.L", wheel_pi.L},
                               {"wheel_pi.tau_cl", wheel_pi.tau_cl}}) {
    if (auto p = Finite(key, x)) return p;
  }
  if (auto p = Positive("wheel_pi.Kc", wheel_pi.Kc)) return p;
  if (auto p = Positive("wheel_pi.Ti", wheel_pi.Ti)) return p;
  if (auto p = Positive("wheel_pi.period", wheel_pi.period)) return p;
  if (auto p = Positive("wheel_pi.v_max", wheel_pi.v_max)) return p;
  const double V0 = dead_zone.V0, Vd = dead_zone.Vd, v_max = wheel_pi.v_max;
  if (auto p = NonNegative("dead_zone.V0", V0)) return p;
  if (!(V0 < v_max)) return Problem{"dead_zone.V0", "found " + Num(V0) + ", expected below wheel_pi.v_max = " + Num(v_max)};
  if (!(Vd >= 0.0 && Vd <= V0)) return Problem{"dead_zone.Vd", "found " + Num(Vd) + ", expected 0 <= Vd <= V0 = " + Num(V0)};
  if (auto p = Positive("pose.period", pose.period)) return p;
  if (auto p = Positive("pose.settling_time", pose.settling_time)) return p;
  for (int i = 0; i < kNumAxes; ++i) {
    const PoseAxisConfig* a = &pose.axes[static_cast<std::size_t>(i)];
    const std::string k = std::string("pose.") + kAxisNames[i] + ".";
    if (auto p = Positive(k + "K", a->K)) return p;
    if (auto p = Positive(k + "tau", a->tau)) return p;
    if (auto p = Positive(k + "Kc", a->Kc)) return p;
    if (auto p = NonNegative(k + "Td", a->Td)) return p;
  }
  if (auto p = Positive("feedforward.time_window", feedforward.time_window)) return p;
  if (auto p = Positive("feedforward.point_spacing", feedforward.point_spacing)) return p;
  if (auto p = CheckRuntimeSettings(settings)) return Problem{p->first, p->second};
  const auto range = [](int lo, int hi) { return "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"; };
  const std::vector<WindowSize>& table = feedforward.window_sizes;
  for (std::size_t i = 0; i < table.size(); ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    if (auto p = Positive("feedforward.window_speeds" + idx, table[i].speed)) return p;
    const int m = table[i].M;
    if (m < settings.window_min || m > settings.window_max) {
      return Problem{"feedforward.window_M" + idx,
                     "found " + std::to_string(m) + ", expected " + range(settings.window_min, settings.window_max)};
    }
  }
  return std::nullopt;
}

void RuntimeConfig::Validate() const {
  if (const auto p = Check()) throw std::invalid_argument(p->key + ": " + p->what);
}

OmniKinematicsParams KinematicsParamsFrom(const RuntimeConfig& c) {
  const WheelLayout& r = c.robot;
  const std::size_t n = r.size();
  if (r.wheel_distance.size() != n || r.wheel_diameter.size() != n || r.wheel_signs.size() != n) {
    throw std::invalid_argument("robot: the wheel lists differ in length");
  }
  return r.KinematicsParams();
}

WheelPiParams WheelPiParamsFrom(const RuntimeConfig& c) {
  WheelPiParams p;
  p.Kc = c.wheel_pi.Kc;
  p.Ti = c.wheel_pi.Ti;
  p.period = c.wheel_pi.period;
  p.v_max = c.wheel_pi.v_max;
  p.dead_zone.V0 = c.dead_zone.V0;
  p.dead_zone.Vd = c.dead_zone.Vd;
  ApplyRuntimeSettings(c.settings, &p, nullptr);
  p.Validate();
  return p;
}

PoseControllerParams PoseParamsFrom(const RuntimeConfig& c, int window, FeedForwardMode mode) {
  PoseControllerParams p;
  p.period = c.pose.period;
  PoseAxisParams* axes[kNumAxes] = {&p.v, &p.vn, &p.w};
  for (std::size_t a = 0; a < c.pose.axes.size(); ++a) {
    const PoseAxisConfig& x = c.pose.axes[a];
    *axes[a] = {x.K, x.tau, x.Kc, x.Td};
  }
  p.feedforward = mode;
  p.window = window;
  ApplyRuntimeSettings(c.settings, nullptr, &p);
  p.kinematics = KinematicsParamsFrom(c);
  p.Validate();
  return p;
}

PoseControllerParams PoseParamsFrom(const RuntimeConfig& c, int window) {
  return PoseParamsFrom(c, window, c.feedforward.mode);
}

int WindowForSpeed(const RuntimeConfig& c, double speed) {
  if (!std::isfinite(speed) || !(speed > 0.0)) {
    throw std::invalid_argument("speed: found " + Num(speed) + ", expected a finite value > 0 m/s");
  }
  const auto clamp = [&](long m) {
    return static_cast<int>(std::min<long>(std::max<long>(m, c.settings.window_min), c.settings.window_max));
  };
  for (const WindowSize& e : c.feedforward.window_sizes) {
    if (std::abs(e.speed - speed) < 1e-9) return clamp(e.M);
  }
  // Half-way cases (0.40 s at 0.75 m/s is 7.5 points) round up; the 1e-9 absorbs binary error.
  const double points = c.feedforward.time_window * speed / c.feedforward.point_spacing;
  if (!std::isfinite(points) || points > 1e9) return clamp(c.settings.window_max);
  return clamp(std::lround(std::floor(points + 0.5 + 1e-9)));
}

}  // namespace omnitune::control
