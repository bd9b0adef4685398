#pragma once
/// Omnidirectional-wheel kinematics (paper eq. 3-4, generalised to N wheels).
///
/// Wheel i sits at distance l_i [m] from the robot centre, at mounting angle alpha_i [rad]
/// measured from the robot's X axis (the direction of v). Its positive rolling direction is the
/// clockwise tangent (sin alpha_i, -cos alpha_i), which is the convention of the paper's eq. 3:
///
///   v_i     = sin(alpha_i) v - cos(alpha_i) vn - l_i w                      [m/s]
///   phi_i   = s_i * 2 / D_i * v_i                                           [rad/s]   (eq. 4)
///
/// with v, vn [m/s] the body velocity along X^R and Y^R, w [rad/s] the yaw rate, D_i [m] the
/// wheel diameter and s_i = +/-1 the direction sign of the measured wheel speed. The paper's
/// three-wheeled robot has alpha = (-60, 60, 180) degrees; the 5DPO robot logs s_i = -1.
/// The inverse (body velocity from wheel speeds) is the least-squares solution for N > 3.
///
/// Sousa, Costa, Sobreira, Moreira, "A Feed Forward Trajectory Control Algorithm for
/// Omnidirectional Robots", eq. 3-4.

#include <Eigen/Core>

#include "omnitune/control/axis.h"
#include <string>
#include <vector>

namespace omnitune::control {

/// Largest number of wheels supported; fixed so per-tick vectors never touch the heap.
inline constexpr int kMaxWheels = 8;
/// Largest wheel distance from the centre and wheel diameter accepted [m].
inline constexpr double kMaxWheelDistance = 10.0;
inline constexpr double kMaxWheelDiameter = 2.0;

/// Wheel-speed vector [rad/s], one entry per wheel, stored inline.
using WheelVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxWheels, 1>;

/// Body velocity in the robot frame: v [m/s] along X^R, vn [m/s] along Y^R, w [rad/s].
struct BodyVelocity {
  double v = 0.0;
  double vn = 0.0;
  double w = 0.0;
};

/// One omni wheel.
struct OmniWheel {
  /// Mounting angle alpha [rad] of the wheel's position, from the robot X axis.
  double mount_angle = 0.0;
  /// Distance l [m] from the robot centre to the wheel contact, > 0.
  double distance = 0.0;
  /// Wheel diameter D [m], > 0.
  double diameter = 0.0;
  /// Direction sign s of the measured wheel speed, +1 or -1.
  double sign = 1.0;
};

struct OmniKinematicsParams {
  /// Between 3 and kMaxWheels wheels; their rolling directions must span the plane motion.
  std::vector<OmniWheel> wheels;

  /// The paper's three-wheeled layout (alpha = -60, 60, 180 deg), common l and D, given signs.
  [[nodiscard]] static OmniKinematicsParams Omni3(
      double wheel_distance, double wheel_diameter,
      const Eigen::Vector3d& signs = Eigen::Vector3d::Ones());

  /// Throws std::invalid_argument naming the wheel and field at fault.
  void Validate() const;
};

/// A robot's wheel layout as its documents give it, angles in degrees: the one type of the
/// dataset's `robot:` section, the models and controller documents' `robot` block, the runtime
/// file's `robot.*` keys and the robot description's `wheels:` section. Entry i of every list
/// is wheel i.
/// The kinematics name of a controller of the motors alone (no body geometry): its layout has a
/// sign per motor and no angles, distances or diameters.
inline constexpr const char* kMotorsOnly = "motors";

struct WheelLayout {
  /// "omni3": the paper's three wheels at -60, 60 and 180 deg (kOmni3AnglesDeg); "omni": N omni
  /// wheels at the angles given; "motors" (kMotorsOnly): N motors without geometry (wheel loops
  /// only; wheel_signs holds one entry per motor).
  std::string kinematics = "omni3";
  std::vector<double> wheel_angles_deg;  ///< mounting angles alpha [deg]
  std::vector<double> wheel_distance;    ///< l [m]
  std::vector<double> wheel_diameter;    ///< D [m]
  std::vector<double> wheel_signs;       ///< +1 / -1

  /// Wheels (motors with kinematics "motors").
  [[nodiscard]] std::size_t size() const noexcept {
    return kinematics == kMotorsOnly ? wheel_signs.size() : wheel_angles_deg.size();
  }
  /// Appends a wheel to every list.
  void Add(double angle_deg, double distance, double diameter, double sign);
  /// The kinematics parameters (degrees to radians, alpha * pi / 180). The lists must have one
  /// entry per wheel each.
  [[nodiscard]] OmniKinematicsParams KinematicsParams() const;
};

/// The mounting angles [deg] of kinematics "omni3".
inline constexpr double kOmni3AnglesDeg[3] = {-60.0, 60.0, 180.0};

/// Forward and inverse omni kinematics. Construction allocates; the conversions never do.
class OmniKinematics {
 public:
  explicit OmniKinematics(const OmniKinematicsParams& params);

  [[nodiscard]] int num_wheels() const noexcept { return static_cast<int>(jacobian_.rows()); }
  [[nodiscard]] const OmniKinematicsParams& params() const noexcept { return params_; }

  /// Wheel speeds [rad/s] that produce the body velocity (eq. 3-4 with signs).
  [[nodiscard]] WheelVector WheelSpeeds(const BodyVelocity& body) const noexcept;

  /// Body velocity from measured wheel speeds [rad/s] (least squares for N > 3).
  [[nodiscard]] BodyVelocity BodyFromWheels(const WheelVector& wheel_speeds) const noexcept;

  /// The N x 3 map from (v, vn, w) to wheel speeds.
  using Jacobian = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxWheels, 3>;
  [[nodiscard]] const Jacobian& jacobian() const noexcept { return jacobian_; }

 private:
  OmniKinematicsParams params_;
  Jacobian jacobian_;
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxWheels> pseudo_inverse_;
};

}  // namespace omnitune::control
