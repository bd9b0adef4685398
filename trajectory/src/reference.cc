#include "omnitune/trajectory/reference.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "omnitune/control/axis.h"

namespace omnitune::trajectory {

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
  const auto& shapes = ReferenceShapes();
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    bool match = name == shapes[i].name;
    for (const char* alias : shapes[i].aliases) match = match || name == alias;
    if (match) return ReferenceShape{static_cast<int>(i)};
  }
  throw std::invalid_argument("unknown trajectory '" + name + "', expected " + ReferenceShapeChoices());
}

const char* ToString(ReferenceShape shape) noexcept {
  const auto& shapes = ReferenceShapes();
  return shape.index >= 0 && static_cast<std::size_t>(shape.index) < shapes.size() ? shapes[static_cast<std::size_t>(shape.index)].name
                                                                                    : "?";
}

std::string ReferenceShapeChoices() {
  const auto& shapes = ReferenceShapes();
  std::string out;
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == shapes.size() ? " or " : ", ") + std::string(shapes[i].name);
  }
  return out;
}

std::vector<control::Pose> GenerateReferenceTrajectory(ReferenceShape shape, const SpeedProfile& profile) {
  profile.Validate();
  const ShapePath path = ReferenceShapes().at(static_cast<std::size_t>(shape.index)).path();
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
