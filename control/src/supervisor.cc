#include "omnitune/control/supervisor.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "check.h"

namespace omnitune::control {
namespace {

using internal::FormatValue;

void RequirePositive(const char* name, double value, const char* unit) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string(name) + ": found " + FormatValue(value) + ", expected a finite number > 0 [" +
                                unit + "]");
  }
}

bool Finite(const Pose& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta); }
bool Finite(const BodyVelocity& b) { return std::isfinite(b.v) && std::isfinite(b.vn) && std::isfinite(b.w); }

}  // namespace

const char* ToString(RunState state) noexcept {
  switch (state) {
    case RunState::kIdle: return "idle";
    case RunState::kRunning: return "running";
    case RunState::kHolding: return "holding";
    case RunState::kFinished: return "finished";
    case RunState::kCancelled: return "cancelled";
    case RunState::kStopped: return "stopped";
  }
  return "?";
}

void SupervisorLimits::Validate(double pose_period) const {
  RequirePositive("odometry_timeout", odometry_timeout, "s");
  if (odometry_timeout < pose_period || odometry_timeout > 10.0) {
    throw std::invalid_argument("odometry_timeout: found " + FormatValue(odometry_timeout) + " s, expected in [" +
                                FormatValue(pose_period) + ", 10] s (at least one pose period)");
  }
  RequirePositive("max_linear_speed", max_linear_speed, "m/s");
  RequirePositive("max_angular_speed", max_angular_speed, "rad/s");
  RequirePositive("max_linear_accel", max_linear_accel, "m/s^2");
  RequirePositive("max_angular_accel", max_angular_accel, "rad/s^2");
  RequirePositive("max_wheel_speed", max_wheel_speed, "rad/s");
}

SupervisorLimits DefaultSupervisorLimits(const RuntimeConfig& config, double speed) {
  SupervisorLimits l;
  l.odometry_timeout = 5.0 * config.pose.period;
  l.max_linear_speed = 1.5 * speed + 0.25;
  l.max_angular_speed = 2.0 * speed + 1.0;
  l.max_linear_accel = 20.0 * speed + 2.0;
  l.max_angular_accel = 5.0 * speed + 5.0;
  const double fastest = config.wheel_pi.K * config.wheel_pi.v_max;
  l.max_wheel_speed = std::isfinite(fastest) && fastest > 0.0 ? fastest : 1000.0;  // no model: no wheel bound
  return l;
}

Supervisor::Supervisor(const PoseControllerParams& params, const SupervisorLimits& limits)
    : controller_(params), limits_(limits), period_(params.period) {
  limits_.Validate(period_);
}

void Supervisor::Load(const Trajectory& trajectory, double speed_scale, int window) {
  trajectory.Validate();
  if (!(std::isfinite(speed_scale) && speed_scale > 0.0)) {
    throw std::invalid_argument("speed scale: found " + FormatValue(speed_scale) + ", expected a finite number > 0");
  }
  if (window != controller_.params().window) controller_.SetWindow(window);
  trajectory_ = trajectory;
  speed_scale_ = speed_scale;
  loaded_ = true;
  zero_pending_ = false;
  if (state_ != RunState::kHolding) state_ = RunState::kIdle;
}

void Supervisor::Cancel() noexcept {
  const bool moving = state_ == RunState::kRunning || state_ == RunState::kHolding || loaded_;
  loaded_ = false;
  controller_.Stop();
  state_ = RunState::kCancelled;
  zero_pending_ = moving || zero_pending_;
}

SupervisorOutput Supervisor::Shutdown() noexcept {
  loaded_ = false;
  controller_.Stop();
  zero_pending_ = false;
  return Zero(RunState::kStopped);
}

bool Supervisor::OnOdometry(const OdometrySample& sample) noexcept {
  if (!Finite(sample.pose) || !Finite(sample.twist) || !std::isfinite(sample.stamp) || !std::isfinite(sample.received) ||
      (has_odometry_ && sample.stamp < odometry_.stamp)) {
    ++counters_.odometry_rejected;
    return false;
  }
  odometry_ = sample;
  has_odometry_ = true;
  ++counters_.odometry;
  return true;
}

bool Supervisor::Stale(double now, double clock) const noexcept {
  if (!has_odometry_) return true;
  return clock - odometry_.received > limits_.odometry_timeout || now - odometry_.stamp > limits_.odometry_timeout;
}

bool Supervisor::ShouldTickAt(double now, double expected) noexcept {
  // Overtaken by a newer tick, or right on the heels of the one that ran (a timer that resets
  // its schedule after a stall fires once more at once): dropped.
  if (expected + period_ <= now || (has_last_run_ && now - last_run_ < 0.25 * period_)) {
    ++counters_.missed;
    return false;
  }
  has_last_run_ = true;
  last_run_ = now;
  return true;
}

bool Supervisor::ShouldTickOnOdometry(double stamp) noexcept {
  if (!has_grid_) {
    has_grid_ = true;
    next_tick_ = stamp + period_;
    return true;
  }
  if (stamp < next_tick_ - 0.25 * period_) return false;
  if (stamp < next_tick_ + 0.5 * period_) {
    next_tick_ += period_;  // on the grid, within jitter
  } else {
    const double periods = std::floor((stamp - next_tick_) / period_ + 0.5);
    counters_.missed += static_cast<std::uint64_t>(std::clamp(periods, 0.0, 1e9));
    next_tick_ = stamp + period_;  // after a gap: re-anchored, one tick now and none in a burst
  }
  return true;
}

SupervisorOutput Supervisor::Zero(RunState state) noexcept {
  SupervisorOutput out;
  out.publish = true;
  out.wheel_speeds.setZero(controller_.kinematics().num_wheels());
  out.state = state;
  out.finished = state == RunState::kFinished;
  out.reference = has_odometry_ ? odometry_.pose : Pose{};
  out.pose = out.reference;
  previous_ = BodyVelocity{};
  state_ = state;
  return out;
}

void Supervisor::Hold() noexcept {
  paused_at_ = last_trajectory_time_;
  ++counters_.watchdog_trips;
}

void Supervisor::Limit(BodyVelocity* body, bool* limited) const noexcept {
  const double linear = std::hypot(body->v, body->vn);
  if (linear > limits_.max_linear_speed) {
    const double k = limits_.max_linear_speed / linear;
    body->v *= k;
    body->vn *= k;
    *limited = true;
  }
  if (std::abs(body->w) > limits_.max_angular_speed) {
    body->w = std::copysign(limits_.max_angular_speed, body->w);
    *limited = true;
  }
  const WheelVector wheels = controller_.kinematics().WheelSpeeds(*body);
  const double fastest = wheels.size() > 0 ? wheels.cwiseAbs().maxCoeff() : 0.0;
  if (fastest > limits_.max_wheel_speed) {
    const double k = limits_.max_wheel_speed / fastest;
    body->v *= k;
    body->vn *= k;
    body->w *= k;
    *limited = true;
  }
  const double dv = body->v - previous_.v, dvn = body->vn - previous_.vn;
  const double step = std::hypot(dv, dvn), max_step = limits_.max_linear_accel * period_;
  if (step > max_step) {
    body->v = previous_.v + dv * max_step / step;
    body->vn = previous_.vn + dvn * max_step / step;
    *limited = true;
  }
  const double dw = body->w - previous_.w, max_dw = limits_.max_angular_accel * period_;
  if (std::abs(dw) > max_dw) {
    body->w = previous_.w + std::copysign(max_dw, dw);
    *limited = true;
  }
}

SupervisorOutput Supervisor::Watch(double clock) noexcept {
  SupervisorOutput none;
  none.state = state_;
  if (state_ == RunState::kRunning && has_odometry_ && clock - odometry_.received > limits_.odometry_timeout) {
    Hold();
    return Zero(RunState::kHolding);
  }
  if (state_ == RunState::kHolding) return Zero(RunState::kHolding);
  return none;
}

SupervisorOutput Supervisor::Tick(double now, double clock) noexcept {
  SupervisorOutput none;
  none.state = state_;
  none.wheel_speeds.setZero(controller_.kinematics().num_wheels());
  if (zero_pending_) {
    zero_pending_ = false;
    return Zero(state_);
  }
  const bool running = state_ == RunState::kRunning || state_ == RunState::kHolding;
  if (!running && !loaded_) return none;  // idle, finished, cancelled or stopped: nothing to send
  if (Stale(now, clock)) {
    if (state_ == RunState::kRunning) {
      Hold();
      return Zero(RunState::kHolding);
    }
    if (state_ == RunState::kHolding) return Zero(RunState::kHolding);
    return none;  // loaded, waiting for odometry
  }
  if (loaded_) {  // start the new trajectory on this tick
    loaded_ = false;
    controller_.Start(trajectory_, 0.0, speed_scale_);
    clock_offset_ = now;
    last_trajectory_time_ = 0.0;
    previous_ = BodyVelocity{};
    state_ = RunState::kRunning;
  } else if (state_ == RunState::kHolding) {  // fresh odometry again: resume where it paused
    clock_offset_ = now - paused_at_;
    controller_.Reset();
    state_ = RunState::kRunning;
  }

  SupervisorOutput out;
  out.state = state_;
  out.publish = true;
  out.pose_age = now - odometry_.stamp;
  const double age = limits_.extrapolate ? std::clamp(out.pose_age, 0.0, limits_.odometry_timeout) : 0.0;
  const Pose& p = odometry_.pose;
  const BodyVelocity& b = odometry_.twist;
  const double mid = p.theta + 0.5 * b.w * age;
  out.pose = {p.x + (b.v * std::cos(mid) - b.vn * std::sin(mid)) * age,
              p.y + (b.v * std::sin(mid) + b.vn * std::cos(mid)) * age, p.theta + b.w * age};
  // Samples count from 1 and a tick needs one, so the first tick is never "reused".
  out.reused = last_tick_odometry_ == counters_.odometry;
  last_tick_odometry_ = counters_.odometry;

  const double t = now - clock_offset_;
  last_trajectory_time_ = t;
  const PoseControlCommand cmd = controller_.Update(out.pose, t);
  out.reference = cmd.reference;
  distance_error_ = std::hypot(cmd.error_R.x, cmd.error_R.y);
  heading_error_ = cmd.error_R.theta;
  ++counters_.ticks;
  if (out.reused) ++counters_.reused;
  counters_.max_pose_age = std::max(counters_.max_pose_age, out.pose_age);
  if (cmd.finished) {
    SupervisorOutput done = Zero(RunState::kFinished);
    done.reference = cmd.reference;
    done.pose = out.pose;
    done.pose_age = out.pose_age;
    done.reused = out.reused;
    controller_.Stop();
    return done;
  }
  out.body = cmd.body;
  Limit(&out.body, &out.limited);
  if (out.limited) ++counters_.limited;
  out.wheel_speeds = out.limited ? controller_.kinematics().WheelSpeeds(out.body) : cmd.wheel_speeds;
  previous_ = out.body;
  return out;
}

namespace {

double Distance(const Pose& a, const Pose& b) { return std::hypot(b.x - a.x, b.y - a.y); }

Pose Lerp(const Pose& a, const Pose& b, double f) {
  return {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.theta + f * WrapAngle(b.theta - a.theta)};
}

std::string At(std::size_t i) { return "path pose " + std::to_string(i) + ": "; }

}  // namespace

PathTrajectory TrajectoryFromPath(const PathInput& path, double speed, double dt, double point_spacing,
                                  double rotation_radius, std::size_t max_points) {
  RequirePositive("path speed", speed, "m/s");
  RequirePositive("trajectory dt", dt, "s");
  RequirePositive("point spacing", point_spacing, "m");
  if (path.poses.empty()) throw std::invalid_argument("path: no poses");
  if (!path.times.empty() && path.times.size() != path.poses.size()) {
    throw std::invalid_argument("path: " + std::to_string(path.times.size()) + " times for " +
                                std::to_string(path.poses.size()) + " poses");
  }
  for (std::size_t i = 0; i < path.poses.size(); ++i) {
    if (!Finite(path.poses[i])) throw std::invalid_argument(At(i) + "not finite");
    if (!path.times.empty()) {
      if (!std::isfinite(path.times[i])) throw std::invalid_argument(At(i) + "time not finite");
      if (i > 0 && path.times[i] < path.times[i - 1]) {
        throw std::invalid_argument(At(i) + "time " + FormatValue(path.times[i] - path.times[0]) +
                                    " s goes back (previous " + FormatValue(path.times[i - 1] - path.times[0]) + " s)");
      }
    }
  }
  // Unwrapped headings along the shortest turn, and the cumulative "length" of each pose.
  std::vector<Pose> poses = path.poses;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    poses[i].theta = poses[i - 1].theta + WrapAngle(path.poses[i].theta - poses[i - 1].theta);
  }
  std::vector<double> along(poses.size(), 0.0);
  for (std::size_t i = 1; i < poses.size(); ++i) {
    along[i] = along[i - 1] + std::max(Distance(poses[i - 1], poses[i]),
                                       std::abs(poses[i].theta - poses[i - 1].theta) * rotation_radius);
  }
  const double length = along.back();
  const std::vector<double>& axis = path.times.empty() ? along : path.times;
  const double span = axis.back() - axis.front();
  PathTrajectory out;
  out.trajectory.dt = dt;
  double step = 0.0;  // sample spacing on `axis`
  if (path.times.empty()) {
    out.speed = speed;
    out.speed_scale = speed * dt / point_spacing;
    step = point_spacing;
  } else {
    if (!(span > 0.0) && poses.size() > 1) throw std::invalid_argument("path: stamped poses of zero duration");
    out.speed = span > 0.0 ? length / span : 0.0;
    out.speed_scale = out.speed > 0.0 ? out.speed * dt / point_spacing : 1.0;
    step = dt / out.speed_scale;
  }
  if (poses.size() == 1 || !(span > 0.0)) {
    out.trajectory.poses = {poses.back()};
    return out;
  }
  const double count = std::ceil(span / step - 1e-9) + 1.0;
  if (count > static_cast<double>(max_points)) {
    throw std::invalid_argument("path: " + FormatValue(count) + " points at the trajectory's spacing, expected at most " +
                                std::to_string(max_points));
  }
  const std::size_t n = static_cast<std::size_t>(count);
  out.trajectory.poses.reserve(n);
  std::size_t seg = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double a = std::min(axis.front() + static_cast<double>(k) * step, axis.back());
    while (seg + 2 < axis.size() && axis[seg + 1] < a) ++seg;
    const double width = axis[seg + 1] - axis[seg];
    const double f = width > 0.0 ? std::clamp((a - axis[seg]) / width, 0.0, 1.0) : 1.0;
    out.trajectory.poses.push_back(Lerp(poses[seg], poses[seg + 1], f));
  }
  return out;
}

}  // namespace omnitune::control
