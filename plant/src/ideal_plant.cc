// The ideal plant: no slip, no dry friction. With q = (v, vn, w) in the robot frame and the wheel
// speeds phi_dot = G q (G the kinematic Jacobian of eq. 3-4, measured convention), the wheel
// torques tau act on the body through G^T and the axle inertias J0 add J0 G^T G:
//
//   (M + J0 G^T G) q_dot = G^T tau - M c(q),   M = diag(m, m, I),   c = (-w vn, w v, 0)
//   tau_i = N Kt (V_i - Ke N phi_dot_i) / R - N^2 b phi_dot_i
//
// integrated with semi-implicit Euler at the physics step.
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "omnitune/plant/plant.h"

namespace omnitune::plant {

namespace {

class IdealPlant final : public Plant {
 public:
  explicit IdealPlant(const RobotDescription& robot)
      : robot_(robot), kinematics_(robot.KinematicsParams()) {
    robot_.Validate();
    const auto& G = kinematics_.jacobian();
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    M(0, 0) = M(1, 1) = robot_.TotalMass();
    M(2, 2) = robot_.TotalYawInertia();
    mass_ = M;
    const Eigen::Matrix3d Meff = M + robot_.AxleInertia() * G.transpose() * G;
    inv_mass_ = Meff.inverse();
    ticks_per_rad_ = robot_.TicksPerWheelRev() / (2.0 * control::kPi);
    diverged_ = robot_.DivergedWheelSpeed();
    Reset(Pose2{});
  }

  void Reset(const Pose2& pose) override {
    state_ = PlantState{};
    state_.pose_W = pose;
    state_.wheel_speed = control::WheelVector::Zero(num_wheels());
    state_.wheel_angle = control::WheelVector::Zero(num_wheels());
    state_.voltage = control::WheelVector::Zero(num_wheels());
    state_.height = robot_.com_height;
    q_.setZero();
  }

  void Step(const control::WheelVector& voltages, double duration) override {
    const int steps = std::max(1, static_cast<int>(std::lround(duration / robot_.physics_step)));
    const double dt = robot_.physics_step;
    const MotorParams& m = robot_.motor;
    const double N = robot_.gear_ratio;
    const auto& G = kinematics_.jacobian();
    control::WheelVector v = voltages.head(num_wheels());
    for (int i = 0; i < v.size(); ++i)
      v[i] = std::clamp(v[i], -robot_.supply_voltage, robot_.supply_voltage);
    control::WheelVector tau(num_wheels());
    for (int k = 0; k < steps; ++k) {
      const control::WheelVector phi = G * q_;
      for (int i = 0; i < tau.size(); ++i) {
        tau[i] = N * m.torque_constant * (v[i] - m.back_emf_constant * N * phi[i]) / m.resistance -
                 N * N * m.viscous_friction * phi[i];
      }
      const Eigen::Vector3d coriolis(-q_[2] * q_[1], q_[2] * q_[0], 0.0);
      q_ += dt * inv_mass_ * (G.transpose() * tau - mass_ * coriolis);
      // Pose in the world frame with the new velocity (midpoint heading).
      const double th = state_.pose_W.theta + 0.5 * dt * q_[2];
      state_.pose_W.x += dt * (std::cos(th) * q_[0] - std::sin(th) * q_[1]);
      state_.pose_W.y += dt * (std::sin(th) * q_[0] + std::cos(th) * q_[1]);
      state_.pose_W.theta += dt * q_[2];
      state_.wheel_speed = G * q_;
      for (int i = 0; i < num_wheels(); ++i) {
        if (!(std::fabs(state_.wheel_speed[i]) <= diverged_)) ThrowDiverged(robot_, state_.t, i, state_.wheel_speed[i]);
      }
      state_.wheel_angle += dt * state_.wheel_speed;
      for (int i = 0; i < num_wheels(); ++i) {
        state_.encoder_ticks[static_cast<std::size_t>(i)] =
            static_cast<std::int64_t>(std::floor(state_.wheel_angle[i] * ticks_per_rad_));
      }
      state_.velocity_R = {q_[0], q_[1], q_[2]};
      state_.voltage = v;
      state_.t += dt;
    }
  }

  const PlantState& state() const override { return state_; }
  const RobotDescription& robot() const override { return robot_; }

 private:
  RobotDescription robot_;
  control::OmniKinematics kinematics_;
  Eigen::Matrix3d mass_, inv_mass_;
  Eigen::Vector3d q_ = Eigen::Vector3d::Zero();
  double ticks_per_rad_ = 0.0;
  double diverged_ = 0.0;  // RobotDescription::DivergedWheelSpeed [rad/s]
  PlantState state_;
};

}  // namespace

std::unique_ptr<Plant> MakeIdealPlant(const RobotDescription& robot, std::uint64_t /*seed*/) {
  return std::make_unique<IdealPlant>(robot);
}

}  // namespace omnitune::plant
