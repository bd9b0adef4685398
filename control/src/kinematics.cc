#include "omnitune/control/kinematics.h"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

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

// Row i of the map from (v, vn, w) to the rim speed [m/s] (before the 2 / D and sign scale).
// Omni wheels use eq. 3 as written (bit for bit the paper's form); other wheels the general
// roller constraint of kinematics.h.
Eigen::RowVector3d RimRow(const OmniWheel& w) {
  if (w.IsOmni()) return {std::sin(w.mount_angle), -std::cos(w.mount_angle), -w.distance};
  const double px = w.distance * std::cos(w.mount_angle), py = w.distance * std::sin(w.mount_angle);
  const double u = w.DriveAngle(), a = u + kPi / 2.0 + w.roller_angle;
  const double ax = std::cos(a), ay = std::sin(a);
  const double along = -std::sin(w.roller_angle);  // a . u
  return Eigen::RowVector3d(ax, ay, -ax * py + ay * px) / along;
}

// Mecanum rollers within 5 deg of 0 or 90 deg leave the map nearly singular.
constexpr double kMinMecanumRollerDeg = 5.0;

// The smallest |sin(gamma)| accepted: rollers within ~5.7 deg of the axle barely drive.
constexpr double kMinRollerSine = 0.1;

constexpr const char* kRankMessage =
    "kinematics: the wheels' rolling directions do not span (v, vn, w); check mount angles";
constexpr const char* kMecanumRankMessage =
    "kinematics: the mecanum wheels' rollers do not span (v, vn, w); check roller_angles (expected "
    "45 or -45 deg in an X: +45 front-left and rear-right, -45 front-right and rear-left; "
    "0 and 90 deg are singular)";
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

std::vector<double> MecanumRollers(double magnitude_deg) {
  std::vector<double> r;
  for (const double sign : kMecanumRollersDeg) r.push_back(sign / 45.0 * magnitude_deg);
  return r;
}

std::string MecanumRollerProblem(double roller_deg) {
  const double g = std::fabs(roller_deg);
  if (std::isfinite(g) && g >= kMinMecanumRollerDeg && g <= 90.0 - kMinMecanumRollerDeg) return {};
  return "found " + Format(roller_deg) +
         " deg, expected a roller angle of magnitude in [5, 85] deg (45 usual): at 0 deg the rollers lie along "
         "the axle and cannot drive, at 90 deg the wheels are plain omni wheels and the robot cannot move "
         "sideways (a singular map)";
}

std::string MecanumHalfSizeProblem(double half_size) {
  if (std::isfinite(half_size) && half_size >= 0.01 && half_size <= kMaxWheelDistance) return {};
  return "found " + Format(half_size) + " m, expected a length in [0.01, 10] m (centre to wheel)";
}

void WheelLayout::MecanumPositions() {
  wheel_angles_deg.clear();
  wheel_distance.clear();
  for (const auto& corner : kMecanumCorners) {
    const double x = corner[0] * half_length, y = corner[1] * half_width;
    wheel_angles_deg.push_back(std::atan2(y, x) * 180.0 / kPi);
    wheel_distance.push_back(std::hypot(x, y));
  }
}

void WheelLayout::SetMecanum(double half_length_m, double half_width_m, std::vector<double> rollers_deg,
                             std::vector<double> diameters, std::vector<double> signs) {
  kinematics = kMecanum;
  half_length = half_length_m;
  half_width = half_width_m;
  roller_angles_deg = std::move(rollers_deg);
  wheel_diameter = std::move(diameters);
  wheel_signs = std::move(signs);
  MecanumPositions();
}

OmniKinematicsParams WheelLayout::KinematicsParams() const {
  OmniKinematicsParams p;
  p.mecanum = IsMecanum();
  for (std::size_t i = 0; i < wheel_angles_deg.size(); ++i) {
    OmniWheel w{wheel_angles_deg[i] * kPi / 180.0, wheel_distance[i], wheel_diameter[i], wheel_signs[i]};
    if (IsMecanum()) {
      w.drive_offset = kPi / 2.0 - w.mount_angle;  // rolls along X
      w.roller_angle = (i < roller_angles_deg.size() ? roller_angles_deg[i] : 0.0) * kPi / 180.0;
    }
    p.wheels.push_back(w);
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
    if (!std::isfinite(w.drive_offset) || !std::isfinite(w.roller_angle)) {
      throw std::invalid_argument(where + "drive_offset and roller_angle must be finite");
    }
    if (std::fabs(std::sin(w.roller_angle)) < kMinRollerSine) {
      throw std::invalid_argument(where + "roller_angle = " + Format(w.roller_angle * 180.0 / kPi) +
                                  " deg: rollers along the axle cannot drive (singular map); expected "
                                  "|roller_angle| between 6 and 174 deg, 45 for mecanum wheels");
    }
    if (mecanum) {
      const std::string problem = MecanumRollerProblem(w.roller_angle * 180.0 / kPi);
      if (!problem.empty()) throw std::invalid_argument(where + "roller_angle: " + problem);
    }
  }
  // The rank test of the constructor, here too, so that readers report it with their location.
  Eigen::MatrixXd jacobian(static_cast<Eigen::Index>(n), 3);
  for (std::size_t i = 0; i < n; ++i) jacobian.row(static_cast<Eigen::Index>(i)) = RimRow(wheels[i]);
  const Eigen::Matrix3d normal = jacobian.transpose() * jacobian;
  if (Eigen::FullPivLU<Eigen::Matrix3d>(normal).rank() < 3) {
    throw std::invalid_argument(mecanum ? kMecanumRankMessage : kRankMessage);
  }
}

OmniKinematics::OmniKinematics(const OmniKinematicsParams& params) : params_(params) {
  params_.Validate();
  const int n = static_cast<int>(params_.wheels.size());
  jacobian_.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    const OmniWheel& w = params_.wheels[static_cast<std::size_t>(i)];
    const double scale = w.sign * 2.0 / w.diameter;
    const Eigen::RowVector3d row = RimRow(w);
    jacobian_(i, 0) = scale * row[0];
    jacobian_(i, 1) = scale * row[1];
    jacobian_(i, 2) = scale * row[2];
  }
  const Eigen::Matrix3d normal = jacobian_.transpose() * jacobian_;
  Eigen::FullPivLU<Eigen::Matrix3d> lu(normal);
  if (lu.rank() < 3) throw std::invalid_argument(params_.mecanum ? kMecanumRankMessage : kRankMessage);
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
