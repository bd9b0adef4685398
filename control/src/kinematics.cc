#include "omnitune/control/kinematics.h"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "check.h"

namespace omnitune::control {

namespace {
using internal::kPi;

// Short text of a value for messages (std::to_string prints 1e300 as 301 digits).
std::string Format(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}
}

OmniKinematicsParams OmniKinematicsParams::Omni3(double wheel_distance, double wheel_diameter,
                                                 const Eigen::Vector3d& signs) {
  OmniKinematicsParams p;
  for (int i = 0; i < 3; ++i) {
    p.wheels.push_back({kOmni3AnglesDeg[i] * kPi / 180.0, wheel_distance, wheel_diameter, signs[i]});
  }
  return p;
}

void WheelLayout::Add(double angle_deg, double distance, double diameter, double sign) {
  wheel_angles_deg.push_back(angle_deg);
  wheel_distance.push_back(distance);
  wheel_diameter.push_back(diameter);
  wheel_signs.push_back(sign);
}

OmniKinematicsParams WheelLayout::KinematicsParams() const {
  OmniKinematicsParams p;
  for (std::size_t i = 0; i < wheel_angles_deg.size(); ++i) {
    p.wheels.push_back({wheel_angles_deg[i] * kPi / 180.0, wheel_distance[i], wheel_diameter[i], wheel_signs[i]});
  }
  return p;
}

void OmniKinematicsParams::Validate() const {
  const auto n = wheels.size();
  if (n < 3 || n > static_cast<std::size_t>(kMaxWheels)) {
    throw std::invalid_argument("kinematics: " + std::to_string(n) +
                                " wheels given, expected between 3 and " +
                                std::to_string(kMaxWheels));
  }
  for (std::size_t i = 0; i < n; ++i) {
    const OmniWheel& w = wheels[i];
    const std::string where = "kinematics: wheel " + std::to_string(i + 1) + ": ";
    if (!std::isfinite(w.mount_angle))
      throw std::invalid_argument(where + "mount_angle is not finite");
    if (!(w.distance > 0.0) || !std::isfinite(w.distance)) {
      throw std::invalid_argument(where + "distance = " + Format(w.distance) +
                                  " m, expected a finite value > 0");
    }
    if (!(w.diameter > 0.0) || !std::isfinite(w.diameter)) {
      throw std::invalid_argument(where + "diameter = " + Format(w.diameter) +
                                  " m, expected a finite value > 0");
    }
    // Bounds of a mobile robot, not of arithmetic: 1e300 m passes "finite" yet makes the
    // Jacobian underflow to rank 0.
    if (w.distance > kMaxWheelDistance) {
      throw std::invalid_argument(where + "distance = " + Format(w.distance) +
                                  " m, expected a value in (0, 10] m");
    }
    if (w.diameter > kMaxWheelDiameter) {
      throw std::invalid_argument(where + "diameter = " + Format(w.diameter) +
                                  " m, expected a value in (0, 2] m");
    }
    if (w.sign != 1.0 && w.sign != -1.0) {
      throw std::invalid_argument(where + "sign = " + Format(w.sign) +
                                  ", expected +1 or -1");
    }
  }
  // The rank test of the constructor, here too, so that readers report it with their location.
  Eigen::MatrixXd jacobian(static_cast<Eigen::Index>(n), 3);
  for (std::size_t i = 0; i < n; ++i) {
    const OmniWheel& w = wheels[i];
    const auto r = static_cast<Eigen::Index>(i);
    jacobian(r, 0) = std::sin(w.mount_angle);
    jacobian(r, 1) = -std::cos(w.mount_angle);
    jacobian(r, 2) = -w.distance;
  }
  const Eigen::Matrix3d normal = jacobian.transpose() * jacobian;
  if (Eigen::FullPivLU<Eigen::Matrix3d>(normal).rank() < 3) {
    throw std::invalid_argument(
        "kinematics: the wheels' rolling directions do not span (v, vn, w); check mount angles");
  }
}

OmniKinematics::OmniKinematics(const OmniKinematicsParams& params) : params_(params) {
  params_.Validate();
  const int n = static_cast<int>(params_.wheels.size());
  jacobian_.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    const OmniWheel& w = params_.wheels[static_cast<std::size_t>(i)];
    const double scale = w.sign * 2.0 / w.diameter;
    jacobian_(i, 0) = scale * std::sin(w.mount_angle);
    jacobian_(i, 1) = -scale * std::cos(w.mount_angle);
    jacobian_(i, 2) = -scale * w.distance;
  }
  const Eigen::Matrix3d normal = jacobian_.transpose() * jacobian_;
  Eigen::FullPivLU<Eigen::Matrix3d> lu(normal);
  if (lu.rank() < 3) {
    throw std::invalid_argument(
        "kinematics: the wheels' rolling directions do not span (v, vn, w); check mount angles");
  }
  pseudo_inverse_ = lu.inverse() * jacobian_.transpose();
}

WheelVector OmniKinematics::WheelSpeeds(const BodyVelocity& body) const noexcept {
  return jacobian_ * Eigen::Vector3d(body.v, body.vn, body.w);
}

BodyVelocity OmniKinematics::BodyFromWheels(const WheelVector& wheel_speeds) const noexcept {
  const Eigen::Vector3d b = pseudo_inverse_ * wheel_speeds;
  return {b[0], b[1], b[2]};
}

}  // namespace omnitune::control
