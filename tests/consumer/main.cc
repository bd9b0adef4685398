// A robot runtime linking only omnitune::control.
#include <cmath>
#include <cstdio>

#include "omnitune/control/kinematics.h"

int main() {
  const omnitune::control::OmniKinematics kin(
      omnitune::control::OmniKinematicsParams::Omni3(0.191367, 0.098566));
  const auto speeds = kin.WheelSpeeds({0.5, 0.0, 0.0});
  const auto body = kin.BodyFromWheels(speeds);
  std::printf("v = %.6f\n", body.v);
  return std::abs(body.v - 0.5) < 1e-12 ? 0 : 1;
}
