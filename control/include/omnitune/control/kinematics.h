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
/// Mecanum wheels (and any wheel whose rolling direction is not the tangent) are the general
/// case: wheel i at p_i = l_i (cos alpha_i, sin alpha_i) rolls the robot along u_i at positive
/// speed; the roller touching the floor has its axis a_i at the roller angle gamma_i from the
/// axle (u_i turned by +90 deg), counter-clockwise seen from above. The roller turns freely
/// across its axis and does not slide along it, so the contact point's velocity and the rim's
/// agree along a_i:
///
///   v_i = a_i . (v - w p_i,y, vn + w p_i,x) / (a_i . u_i),   a_i . u_i = -sin(gamma_i)
///
/// An omni wheel is gamma = 90 deg (rollers along u) with u the clockwise tangent, which gives
/// eq. 3 again; gamma = 0 (rollers along the axle) cannot drive at all.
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
  /// Angle [rad] from the clockwise tangent (sin alpha, -cos alpha) to the rolling direction u;
  /// 0 for omni wheels. A mecanum wheel rolls along the robot's X axis: pi/2 - alpha.
  double drive_offset = 0.0;
  /// Roller angle gamma [rad] from the axle to the floor roller's axis; pi/2 for omni wheels,
  /// +-pi/4 for mecanum wheels. Its sine must not vanish.
  double roller_angle = kPi / 2.0;

  /// The rolling direction u [rad from X] and whether the wheel is a plain omni wheel.
  [[nodiscard]] double DriveAngle() const noexcept { return mount_angle - kPi / 2.0 + drive_offset; }
  [[nodiscard]] bool IsOmni() const noexcept { return drive_offset == 0.0 && roller_angle == kPi / 2.0; }
};

struct OmniKinematicsParams {
  /// Between 3 and kMaxWheels wheels; their rolling directions must span the plane motion.
  std::vector<OmniWheel> wheels;
  /// The wheels are a mecanum robot's (for the messages only).
  bool mecanum = false;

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
/// The kinematics name of a four-wheeled mecanum robot.
inline constexpr const char* kMecanum = "mecanum";

struct WheelLayout {
  /// "omni3": the paper's three wheels at -60, 60 and 180 deg (kOmni3AnglesDeg); "omni": N omni
  /// wheels at the angles given; "motors" (kMotorsOnly): N motors without geometry (wheel loops
  /// only; wheel_signs holds one entry per motor).
  /// "mecanum" (kMecanum): four mecanum wheels, front-left, front-right, rear-left, rear-right,
  /// at (+-half_length, +-half_width), rolling along X, with roller_angles_deg; wheel_angles_deg
  /// and wheel_distance then hold the wheels' positions in polar form (MecanumPositions).
  std::string kinematics = "omni3";
  std::vector<double> wheel_angles_deg;  ///< mounting angles alpha [deg]
  std::vector<double> wheel_distance;    ///< l [m]
  std::vector<double> wheel_diameter;    ///< D [m]
  std::vector<double> wheel_signs;       ///< +1 / -1
  double half_length = 0.0;                ///< mecanum: centre to axle line, along X [m]
  double half_width = 0.0;                 ///< mecanum: centre to wheel plane, along Y [m]
  std::vector<double> roller_angles_deg;   ///< mecanum: gamma per wheel [deg] (kMecanumRollersDeg)

  [[nodiscard]] bool IsMecanum() const noexcept { return kinematics == kMecanum; }
  /// Mecanum: fills wheel_angles_deg and wheel_distance from half_length and half_width.
  void MecanumPositions();
  /// Makes this a mecanum layout (four wheels, lists in kMecanumWheelNames order).
  void SetMecanum(double half_length_m, double half_width_m, std::vector<double> rollers_deg,
                  std::vector<double> diameters, std::vector<double> signs);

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
/// The usual mecanum rollers (front-left, front-right, rear-left, rear-right) [deg]: seen from
/// above the floor rollers' axes form a diamond (each across its diagonal; the top rollers then
/// form an X), and the robot turns and strafes. A single roller angle
/// given as a magnitude gets these signs.
inline constexpr double kMecanumRollersDeg[4] = {45.0, -45.0, -45.0, 45.0};
/// Signs x, y of the mecanum wheels' positions, in the order above.
inline constexpr double kMecanumCorners[4][2] = {{1, 1}, {1, -1}, {-1, 1}, {-1, -1}};
/// The mecanum names of the wheels, in that order.
inline constexpr const char* kMecanumWheelNames[4] = {"front-left", "front-right", "rear-left", "rear-right"};

/// The four roller angles [deg] of a single roller angle given as a magnitude: the signs of
/// kMecanumRollersDeg times it.
[[nodiscard]] std::vector<double> MecanumRollers(double magnitude_deg);
/// What is wrong with a mecanum roller angle [deg] (empty when nothing): its magnitude must lie
/// in [5, 85] deg; 0 (rollers along the axle) and 90 (plain omni wheels) make the map singular.
[[nodiscard]] std::string MecanumRollerProblem(double roller_deg);
/// What is wrong with a mecanum half length or half width [m] (empty when nothing).
[[nodiscard]] std::string MecanumHalfSizeProblem(double half_size);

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
