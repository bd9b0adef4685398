#pragma once
/// The body axes and the constants every module shares: the one definition of each.
///
/// The robot frame follows REP 103: X^R forward, Y^R to the left, yaw counter-clockwise. A body
/// velocity has three axes, always in this order: v [m/s] along X^R, vn [m/s] along Y^R and
/// w [rad/s] about Z. The names "v", "vn" and "w" are the keys of every document (models,
/// controller, runtime files, plans, scores): spell them through `AxisName`, never as literals.

#include <array>
#include <optional>
#include <string_view>

namespace omnitune::control {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegree = kPi / 180.0;  ///< one degree [rad]

/// A body axis (also the type of motion an identification experiment excites).
enum class Axis { kV = 0, kVn = 1, kW = 2 };

inline constexpr int kNumAxes = 3;
/// Their names in document order.
inline constexpr const char* kAxisNames[kNumAxes] = {"v", "vn", "w"};

/// "v", "vn" or "w".
[[nodiscard]] constexpr const char* AxisName(Axis axis) noexcept {
  return kAxisNames[static_cast<int>(axis)];
}
/// Parses "v", "vn" or "w"; std::nullopt otherwise.
[[nodiscard]] constexpr std::optional<Axis> ParseAxis(std::string_view text) noexcept {
  for (const Axis axis : {Axis::kV, Axis::kVn, Axis::kW}) {
    if (text == AxisName(axis)) return axis;
  }
  return std::nullopt;
}

}  // namespace omnitune::control
