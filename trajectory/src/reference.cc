#include "omnitune/trajectory/reference.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "omnitune/control/axis.h"

namespace omnitune::trajectory {

namespace {

using control::kPi;
constexpr double kDeg = kPi / 180.0;

// A path parametrised by arc length s in [0, length].
struct Path {
  double length = 0.0;
  std::function<control::Pose(double)> at;
};

Path SquarePath(bool varying_heading) {
  // Corner headings of the varying-heading square: 0, -30, 0, +30, 0 degrees.
  const double corner_heading[5] = {0.0, -30.0 * kDeg, 0.0, 30.0 * kDeg, 0.0};
  const double cx[5] = {0.0, 2.0, 2.0, 0.0, 0.0};
  const double cy[5] = {0.0, 0.0, 2.0, 2.0, 0.0};
  Path p;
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

Path EightPath() {
  // Clockwise half-turn... the full left circle around (1,0) is split: from (0,0) clockwise over
  // the top to (2,0), the whole right circle anticlockwise around (3,0), then the lower half of
  // the left circle clockwise back to (0,0).
  Path p;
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

void SpeedProfile::Validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("speed profile: ") + name + " = " + std::to_string(v) +
                                  ", expected a finite value > 0");
    }
  };
  positive(nominal_speed, "nominal_speed");
  positive(start_speed, "start_speed");
  positive(acceleration, "acceleration");
  positive(final_speed, "final_speed");
  positive(dt, "dt");
  if (final_speed > nominal_speed) {
    throw std::invalid_argument("speed profile: final_speed exceeds nominal_speed");
  }
  if (!(final_distance >= 0.0)) throw std::invalid_argument("speed profile: final_distance < 0");
}

ReferenceShape ParseReferenceShape(const std::string& name) {
  if (name == "square") return ReferenceShape::kSquare;
  if (name == "square-th") return ReferenceShape::kSquareVaryingHeading;
  if (name == "eight" || name == "8") return ReferenceShape::kEight;
  throw std::invalid_argument("unknown trajectory '" + name + "', expected square, square-th or eight");
}

const char* ToString(ReferenceShape shape) noexcept {
  switch (shape) {
    case ReferenceShape::kSquare: return "square";
    case ReferenceShape::kSquareVaryingHeading: return "square-th";
    case ReferenceShape::kEight: return "eight";
  }
  return "?";
}

std::vector<control::Pose> GenerateReferenceTrajectory(ReferenceShape shape, const SpeedProfile& profile) {
  profile.Validate();
  const Path path = shape == ReferenceShape::kEight ? EightPath()
                                                    : SquarePath(shape == ReferenceShape::kSquareVaryingHeading);
  const double dv = profile.acceleration * profile.dt;
  std::vector<control::Pose> out{path.at(0.0)};
  double s = 0.0;
  double v = 0.0;
  bool braking = false;
  while (s < path.length) {
    const double remaining = path.length - s;
    // Brake once the distance left is what a constant deceleration to the final speed needs,
    // plus the slow approach.
    const double brake = (v * v - profile.final_speed * profile.final_speed) / (2.0 * profile.acceleration);
    if (!braking && v > 0.0 && remaining < brake + profile.final_distance) braking = true;
    if (braking) {
      v = remaining <= profile.final_distance + 1e-9 ? profile.final_speed
                                                     : std::max(profile.final_speed, v - dv);
    } else {
      v = v == 0.0 ? profile.start_speed : std::min(profile.nominal_speed, v + dv);
    }
    s = std::min(path.length, s + v * profile.dt);
    out.push_back(path.at(s));
  }
  return out;
}

}  // namespace omnitune::trajectory
