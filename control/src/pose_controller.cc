#include "omnitune/control/pose_controller.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "check.h"

namespace omnitune::control {

using internal::RequireNonNegative;
using internal::RequirePositive;
using internal::ThrowInvalid;

const char* ToString(FeedForwardMode mode) noexcept {
  switch (mode) {
    case FeedForwardMode::kFull:
      return "full";
    case FeedForwardMode::kVelocity:
      return "velocity";
    case FeedForwardMode::kNone:
      return "none";
    case FeedForwardMode::kPaper:
      return "paper";
  }
  return "unknown";
}

bool ParseFeedForwardMode(const char* text, FeedForwardMode* mode) noexcept {
  if (text == nullptr || mode == nullptr) return false;
  for (FeedForwardMode m : {FeedForwardMode::kFull, FeedForwardMode::kVelocity,
                            FeedForwardMode::kNone, FeedForwardMode::kPaper}) {
    if (std::strcmp(text, ToString(m)) == 0) {
      *mode = m;
      return true;
    }
  }
  return false;
}

void PoseControllerParams::Validate() const {
  RequirePositive("pose", "period", period);
  const auto& names = kAxisNames;
  const PoseAxisParams* axes[3] = {&v, &vn, &w};
  for (int i = 0; i < 3; ++i) {
    const std::string where = std::string("pose: ") + names[i];
    RequirePositive(where, "K", axes[i]->K);
    RequireNonNegative(where, "tau", axes[i]->tau);
    RequireNonNegative(where, "Kc", axes[i]->Kc);
    RequireNonNegative(where, "Td", axes[i]->Td);
  }
  if (ToString(feedforward) == std::string("unknown")) {
    ThrowInvalid("feedforward", "mode", static_cast<double>(feedforward),
                 "one of full, velocity, none, paper");
  }
  if (paper_acceleration_scale != PaperAccelerationScale::kTimeScaleSquaredOver25 &&
      paper_acceleration_scale != PaperAccelerationScale::kTimeScale) {
    ThrowInvalid("feedforward", "paper_acceleration_scale",
                 static_cast<double>(paper_acceleration_scale),
                 "kTimeScaleSquaredOver25 or kTimeScale");
  }
  if (window < kMinWindow || window > kMaxWindow) {
    ThrowInvalid(
        "feedforward", "window", static_cast<double>(window),
        "an integer in [" + std::to_string(kMinWindow) + ", " + std::to_string(kMaxWindow) + "]");
  }
  RequireNonNegative("pose", "derivative_filter_tau", derivative_filter_tau);
  if (!(feedforward_lead >= 0.0 && feedforward_lead <= 1.0)) {
    ThrowInvalid("feedforward", "lead", feedforward_lead, "in [0, 1] s");
  }
  kinematics.Validate();
}

namespace {
const PoseControllerParams& Validated(const PoseControllerParams& params) {
  params.Validate();
  return params;
}

WindowEstimator EstimatorFor(FeedForwardMode mode) {
  return mode == FeedForwardMode::kPaper ? WindowEstimator::kPaper : WindowEstimator::kQuadratic;
}
}  // namespace

PoseController::PoseController(const PoseControllerParams& params)
    : params_(Validated(params)),
      kinematics_(params_.kinematics),
      diff_(params_.window, EstimatorFor(params_.feedforward)) {
  const double tf = params_.derivative_filter_tau;
  filter_alpha_ = tf / (tf + params_.period);
}

void PoseController::Start(const Trajectory& trajectory, double t_start, double speed_scale) {
  trajectory.Validate();
  if (!std::isfinite(t_start)) ThrowInvalid("pose", "t_start", t_start, "a finite time");
  RequirePositive("pose", "speed_scale", speed_scale);
  poses_.assign(trajectory.poses.begin(), trajectory.poses.end());
  t_start_ = t_start;
  k_t_ = speed_scale / trajectory.dt;
  active_ = true;
  Reset();
}

void PoseController::Stop() noexcept {
  active_ = false;
  k_t_ = 0.0;
  Reset();
}

void PoseController::Reset() noexcept {
  has_previous_ = false;
  previous_error_.setZero();
  derivative_.setZero();
}

void PoseController::SetWindow(int window) {
  diff_ = WindowDifferentiator(window, EstimatorFor(params_.feedforward));
  params_.window = window;
}

PoseControlCommand PoseController::Update(const Pose& measured, double t) noexcept {
  PoseControlCommand out;
  out.wheel_speeds.setZero(kinematics_.num_wheels());
  out.active = active_;
  if (!active_ || !std::isfinite(measured.x) || !std::isfinite(measured.y) ||
      !std::isfinite(measured.theta) || !std::isfinite(t)) {
    return out;  // zero command; a bad sample leaves the state untouched
  }

  // Trajectory index and interpolated reference.
  const int count = static_cast<int>(poses_.size());
  const double last = static_cast<double>(count - 1);
  const double u = std::clamp(k_t_ * (t - t_start_), 0.0, last);
  const int index = std::min(static_cast<int>(u), count - 1);
  const double frac = u - static_cast<double>(index);
  const Pose& p0 = poses_[static_cast<std::size_t>(index)];
  const Pose& p1 = poses_[static_cast<std::size_t>(std::min(index + 1, count - 1))];
  out.reference.x = p0.x + frac * (p1.x - p0.x);
  out.reference.y = p0.y + frac * (p1.y - p0.y);
  out.reference.theta = WrapAngle(p0.theta + frac * WrapAngle(p1.theta - p0.theta));
  out.index = u;
  out.finished = u >= last;

  // Error in the robot frame, eq. 2.
  const double c = std::cos(measured.theta);
  const double s = std::sin(measured.theta);
  const double dx = out.reference.x - measured.x;
  const double dy = out.reference.y - measured.y;
  const Eigen::Vector3d error(c * dx + s * dy, -s * dx + c * dy,
                              WrapAngle(out.reference.theta - measured.theta));
  out.error_R = {error[0], error[1], error[2]};

  // Derivative of the error: zero at the first sample (no kick), then a filtered difference.
  if (has_previous_) {
    Eigen::Vector3d delta = error - previous_error_;
    delta[2] = WrapAngle(delta[2]);
    derivative_ = filter_alpha_ * derivative_ + (1.0 - filter_alpha_) * (delta / params_.period);
  } else {
    derivative_.setZero();
    has_previous_ = true;
  }
  previous_error_ = error;

  const PoseAxisParams* axes[3] = {&params_.v, &params_.vn, &params_.w};
  Eigen::Vector3d pd;
  for (int i = 0; i < 3; ++i) pd[i] = axes[i]->Kc * (error[i] + axes[i]->Td * derivative_[i]);

  // Feed-forward, eq. 9, from the window derivatives (eqs. 10-15).
  Eigen::Vector3d ff = Eigen::Vector3d::Zero();
  if (params_.feedforward != FeedForwardMode::kNone) {
    int ff_index = index;
    double ff_frac = frac;
    if (params_.feedforward_lead > 0.0) {
      const double u_ff = std::clamp(u + k_t_ * params_.feedforward_lead, 0.0, last);
      ff_index = std::min(static_cast<int>(u_ff), count - 1);
      ff_frac = u_ff - static_cast<double>(ff_index);
    }
    const WindowDerivatives d = diff_.Compute(poses_.data(), count, ff_index, ff_frac);
    const Eigen::Vector3d vel_W = k_t_ * d.velocity;
    Eigen::Vector3d acc_W = Eigen::Vector3d::Zero();
    if (params_.feedforward == FeedForwardMode::kFull) {
      acc_W = (k_t_ * k_t_) * d.acceleration;
    } else if (params_.feedforward == FeedForwardMode::kPaper) {
      const double scale = params_.paper_acceleration_scale == PaperAccelerationScale::kTimeScale
                               ? k_t_
                               : k_t_ * k_t_ / kPaperAccelerationDivisor;
      acc_W = scale * d.acceleration;
    }
    const Eigen::Vector3d vel_R(c * vel_W[0] + s * vel_W[1], -s * vel_W[0] + c * vel_W[1],
                                vel_W[2]);
    Eigen::Vector3d acc_R(c * acc_W[0] + s * acc_W[1], -s * acc_W[0] + c * acc_W[1], acc_W[2]);
    if (params_.feedforward == FeedForwardMode::kFull && params_.frame_rotation_term) {
      // d/dt (R^-1 v_W) = R^-1 a_W - w J v_R: the robot frame turns at the reference yaw rate.
      acc_R[0] += vel_W[2] * vel_R[1];
      acc_R[1] -= vel_W[2] * vel_R[0];
    }
    for (int i = 0; i < 3; ++i) ff[i] = (vel_R[i] + axes[i]->tau * acc_R[i]) / axes[i]->K;
  }

  const Eigen::Vector3d body = pd + ff;
  out.body = {body[0], body[1], body[2]};
  out.feedforward = {ff[0], ff[1], ff[2]};
  out.wheel_speeds = kinematics_.WheelSpeeds(out.body);
  return out;
}

}  // namespace omnitune::control
