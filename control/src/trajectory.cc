#include "omnitune/control/trajectory.h"

#include <cmath>
#include <string>

#include "check.h"

namespace omnitune::control {

namespace {
using internal::kPi;
constexpr double kTwoPi = 2.0 * kPi;
}  // namespace

double WrapAngle(double angle) noexcept {
  if (angle > -kPi && angle <= kPi) return angle;  // the common case, exact
  double wrapped = std::remainder(angle, kTwoPi);  // in [-pi, pi]
  if (wrapped <= -kPi) wrapped += kTwoPi;
  return wrapped;
}

void Trajectory::Validate() const {
  internal::RequirePositive("trajectory", "dt", dt);
  if (poses.empty()) {
    throw std::invalid_argument("trajectory: poses is empty, expected at least one pose");
  }
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Pose& p = poses[k];
    const char* names[3] = {"x", "y", "theta"};
    const double values[3] = {p.x, p.y, p.theta};
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(values[c])) {
        internal::ThrowInvalid("trajectory", "poses[" + std::to_string(k) + "]." + names[c],
                               values[c], "a finite value");
      }
    }
  }
}

double Trajectory::Duration(double speed_scale) const noexcept {
  if (poses.size() < 2 || !(speed_scale > 0.0)) return 0.0;
  return static_cast<double>(poses.size() - 1) * dt / speed_scale;
}

}  // namespace omnitune::control
