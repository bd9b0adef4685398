#pragma once
/// The paper's reference trajectories, generated (section 5): a 2 x 2 m square
/// (0,0)-(2,0)-(2,2)-(0,2)-(0,0) with constant heading; the same square with the heading
/// 0, -30, 0, +30, 0 degrees at its corners, varying linearly along the sides; and an 8 of two
/// circles of radius 1 m centred at (1,0) and (3,0). Points are one `dt` apart in time at the
/// nominal speed. The speed profile keeps |v| continuous: start at `start_speed`, accelerate at
/// `acceleration` up to `nominal_speed`, corners at full speed, decelerate once near the end
/// and hold `final_speed` over the last `final_distance`.

#include <functional>
#include <string>
#include <vector>

#include "omnitune/control/trajectory.h"

namespace omnitune::trajectory {

/// A reference shape: an index into ReferenceShapes(), the registry of shapes by name. The
/// built-in shapes have constants; a shape added to the registry is reached by its name.
struct ReferenceShape {
  int index = 0;
  static const ReferenceShape kSquare;                ///< "square"
  static const ReferenceShape kSquareVaryingHeading;  ///< "square-th"
  static const ReferenceShape kEight;                 ///< "eight"
  friend constexpr bool operator==(ReferenceShape a, ReferenceShape b) noexcept { return a.index == b.index; }
  friend constexpr bool operator!=(ReferenceShape a, ReferenceShape b) noexcept { return a.index != b.index; }
};
inline constexpr ReferenceShape ReferenceShape::kSquare{0};
inline constexpr ReferenceShape ReferenceShape::kSquareVaryingHeading{1};
inline constexpr ReferenceShape ReferenceShape::kEight{2};

/// A path parametrised by arc length s in [0, length] [m], with the heading along it.
struct ShapePath {
  double length = 0.0;
  std::function<control::Pose(double)> at;
};

/// One registered shape: its name (and other spellings), what it is, and its path.
struct ShapeEntry {
  const char* name;
  std::vector<const char*> aliases;
  const char* description;
  ShapePath (*path)();
};

/// Every shape, in the order of the ReferenceShape constants (trajectory/src/shapes.cc). A new
/// shape is a path function and a row there.
[[nodiscard]] const std::vector<ShapeEntry>& ReferenceShapes();
/// "square, square-th or eight": the names, for messages and help texts.
[[nodiscard]] std::string ReferenceShapeChoices();

struct SpeedProfile {
  /// Cruise speed [m/s] (> 0); the trajectory files are written at the nominal 1 m/s and
  /// played at other speeds with a speed scale.
  double nominal_speed = 1.0;
  /// Speed of the first step [m/s] (> 0).
  double start_speed = 0.04;
  /// Acceleration and deceleration [m/s^2] (> 0).
  double acceleration = 1.0;
  /// Speed held over the last `final_distance` [m/s] (> 0, <= nominal_speed).
  double final_speed = 0.1;
  /// Length of the slow approach to the goal [m] (>= 0).
  double final_distance = 0.10;
  /// Time between points [s] (> 0).
  double dt = 0.04;

  void Validate() const;
};

/// Parses a registered name or alias (throws std::invalid_argument listing the names otherwise).
[[nodiscard]] ReferenceShape ParseReferenceShape(const std::string& name);
[[nodiscard]] const char* ToString(ReferenceShape shape) noexcept;

/// The trajectory, one pose every profile.dt seconds, first pose at the start, last at the goal.
[[nodiscard]] std::vector<control::Pose> GenerateReferenceTrajectory(ReferenceShape shape,
                                                                 const SpeedProfile& profile = {});

}  // namespace omnitune::trajectory
