// The registry of reference shapes (the paper's section 5), in the order of the ReferenceShape
// constants. A new shape is a path function here and a row of ReferenceShapes(); every command
// that takes --trajectory then knows it by name.
#include <algorithm>
#include <cmath>

#include "omnitune/control/axis.h"
#include "omnitune/trajectory/reference.h"

namespace omnitune::trajectory {

namespace {

using control::kPi;
constexpr double kDeg = kPi / 180.0;


ShapePath SquarePath(bool varying_heading) {
  // Corner headings of the varying-heading square: 0, -30, 0, +30, 0 degrees.
  const double corner_heading[5] = {0.0, -30.0 * kDeg, 0.0, 30.0 * kDeg, 0.0};
  const double cx[5] = {0.0, 2.0, 2.0, 0.0, 0.0};
  const double cy[5] = {0.0, 0.0, 2.0, 2.0, 0.0};
  ShapePath p;
  p.length = 8.0;
  p.at = [=](double s) {
    s = std::clamp(s, 0.0, 8.0);
    const int side = std::min(3, static_cast<int>(s / 2.0));
    const double f = (s - 2.0 * side) / 2.0;
    control::Pose pose;
    pose.x = cx[side] + f * (cx[side + 1] - cx[side]);
    pose.y = cy[side] + f * (cy[side + 1] - cy[side]);
    pose.theta = varying_heading ? corner_heading[side] + f * (corner_heading[side + 1] - corner_heading[side]) : 0.0;
    return pose;
  };
  return p;
}

ShapePath EightPath() {
  // Clockwise half-turn... the full left circle around (1,0) is split: from (0,0) clockwise over
  // the top to (2,0), the whole right circle anticlockwise around (3,0), then the lower half of
  // the left circle clockwise back to (0,0).
  ShapePath p;
  p.length = 4.0 * kPi;
  p.at = [](double s) {
    s = std::clamp(s, 0.0, 4.0 * kPi);
    control::Pose pose;
    if (s <= kPi) {
      const double a = kPi - s;  // 180 deg -> 0 deg, clockwise
      pose.x = 1.0 + std::cos(a);
      pose.y = std::sin(a);
    } else if (s <= 3.0 * kPi) {
      const double a = kPi + (s - kPi);  // 180 deg -> 540 deg, anticlockwise around (3,0)
      pose.x = 3.0 + std::cos(a);
      pose.y = std::sin(a);
    } else {
      const double a = -(s - 3.0 * kPi);  // 0 deg -> -180 deg, clockwise
      pose.x = 1.0 + std::cos(a);
      pose.y = std::sin(a);
    }
    return pose;
  };
  return p;
}

}  // namespace

const std::vector<ShapeEntry>& ReferenceShapes() {
  static const std::vector<ShapeEntry> shapes = {
      {"square", {}, "the 2 x 2 m square (0,0)-(2,0)-(2,2)-(0,2)-(0,0), constant heading",
       [] { return SquarePath(false); }},
      {"square-th", {}, "the same square, heading 0, -30, 0, +30, 0 deg at its corners, linear along the sides",
       [] { return SquarePath(true); }},
      {"eight", {"8"}, "an 8 of two circles of radius 1 m centred at (1,0) and (3,0)", [] { return EightPath(); }},
  };
  return shapes;
}

}  // namespace omnitune::trajectory
