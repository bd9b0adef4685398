// The plan mode of omnitune_ros1_node: see ros1_player.h.
#include "ros1_player.h"

#include <nav_msgs/Odometry.h>
#include <ros/callback_queue.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_msgs/Int64MultiArray.h>
#include <std_msgs/String.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "omnitune/common/output.h"
#include "omnitune/control/kinematics.h"
#include "omnitune/control/wheel_pi.h"
#include "omnitune/plant/plan.h"
#include "omnitune/plant/robot.h"
#include "omnitune/plant/simulate.h"

namespace omnitune::ros1 {

namespace {

double Yaw(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

// A required number > 0 under the node's private namespace.
double RequiredLimit(ros::NodeHandle& pnh, const std::string& key, std::vector<std::string>& missing) {
  double v = 0.0;
  if (!pnh.hasParam(key)) {
    missing.push_back("~" + key);
    return 0.0;
  }
  if (!pnh.getParam(key, v)) {
    int i = 0;
    if (!pnh.getParam(key, i)) throw std::invalid_argument("~" + key + ": found a value that is not a number");
    v = i;
  }
  return v;
}

class Player {
 public:
  Player(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    std::string plan_file, robot_file;
    pnh.getParam("plan", plan_file);
    pnh.getParam("robot", robot_file);
    pnh.getParam("output", output_);
    if (output_.empty()) throw std::invalid_argument("~output: missing, expected the folder for the recorded logs");
    // The limits first: a plan is never played without them.
    std::vector<std::string> missing;
    limits_.max_voltage = RequiredLimit(pnh, "max_voltage", missing);
    limits_.max_speed = RequiredLimit(pnh, "max_speed", missing);
    limits_.max_angular_speed = RequiredLimit(pnh, "max_angular_speed", missing);
    limits_.max_wheel_speed = RequiredLimit(pnh, "max_wheel_speed", missing);
    limits_.area = RequiredLimit(pnh, "area", missing);
    if (!missing.empty()) {
      std::string list;
      for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
      throw std::invalid_argument("plan mode: missing the limits " + list +
                                  "; a plan is not played on a robot without its limits (voltage [V], body speeds "
                                  "[m/s, rad/s], wheel speed [rad/s], the side of the floor area [m])");
    }
    robot_ = robot_file.empty() ? plant::Default5dpoRobot() : plant::LoadRobot(robot_file);
    robot_label_ = robot_file.empty() ? "the built-in 5DPO robot" : robot_file;
    plan_ = plant::LoadPlan(plan_file);
    plan_label_ = plan_file;
    plant::CheckPlanLimits(robot_, plan_, limits_);
    pnh.param("timeout", timeout_, 0.5);
    pnh.param("exit_when_done", exit_when_done_, true);
    if (!(timeout_ > 0.0)) throw std::invalid_argument("~timeout: expected > 0 s");
    std::error_code ec;
    std::filesystem::create_directories(output_, ec);
    if (!std::filesystem::is_directory(output_)) {
      throw std::invalid_argument("~output: '" + output_ + "' is not a folder and cannot be created");
    }
    for (std::size_t i = 0; i < plan_.experiments.size(); ++i) {
      for (int trial = 1; trial <= plan_.experiments[i].repeat; ++trial) trials_.push_back({i, trial});
    }
    n_ = robot_.wheels.size();
    voltages_.data.assign(n_, 0.0);
    // The return to the start between experiments runs the wheel PI of the plan's body steps
    // (the paper's without one), within the voltage limit.
    kinematics_ = std::make_unique<control::OmniKinematics>(robot_.KinematicsParams());
    control::WheelPiParams pi = plant::PaperWheelPi();
    for (const auto& e : plan_.experiments) {
      if (e.kind == plant::PlanKind::kBodyStep) {
        pi = e.pi;
        break;
      }
    }
    pi.period = robot_.sample_period;
    pi.v_max = std::min(pi.v_max, limits_.max_voltage);
    pi.dead_zone.V0 = std::min(pi.dead_zone.V0, 0.5 * pi.v_max);
    pi.dead_zone.Vd = std::min(pi.dead_zone.Vd, pi.dead_zone.V0);
    for (std::size_t i = 0; i < n_; ++i) return_pis_.emplace_back(pi);
    voltage_pub_ = nh.advertise<std_msgs::Float64MultiArray>("wheel_voltages", 10);
    state_pub_ = pnh.advertise<std_msgs::String>("state", 1, true);
    ticks_sub_ = nh.subscribe("wheel_ticks", 10, &Player::OnTicks, this, ros::TransportHints().tcpNoDelay());
    odom_sub_ = nh.subscribe("odom", 10, &Player::OnOdometry, this, ros::TransportHints().tcpNoDelay());
    estop_sub_ = nh.subscribe("estop", 10, &Player::OnEstop, this);
    vbatt_sub_ = nh.subscribe("vbatt", 10, &Player::OnVbatt, this);
    watchdog_ = nh.createWallTimer(ros::WallDuration(0.05), &Player::OnWatchdog, this);
    ROS_INFO("omnitune_ros1_node (plan): %zu trials of %s on %s; limits |V| <= %.3g V, %.3g m/s, %.3g rad/s, "
             "wheels %.3g rad/s, a %.3g m square; logs to %s",
             trials_.size(), plan_label_.c_str(), robot_label_.c_str(), limits_.max_voltage, limits_.max_speed,
             limits_.max_angular_speed, limits_.max_wheel_speed, limits_.area, output_.c_str());
    State("waiting for the encoder reads and the odometry");
  }

  [[nodiscard]] bool over() const { return done_ || !stopped_.empty(); }
  [[nodiscard]] bool stopped() const { return !stopped_.empty(); }
  [[nodiscard]] bool exit_when_done() const { return exit_when_done_; }
  [[nodiscard]] const std::string& error() const { return error_; }

  // Zero voltages, for every way out.
  void Zero() {
    for (double& v : voltages_.data) v = 0.0;
    voltage_pub_.publish(voltages_);
  }

  void Stop(const std::string& why) {
    if (over()) return;
    stopped_ = why;
    firmware_.reset();
    Zero();
    State("stopped: " + why);
    ROS_ERROR("plan stopped: %s (zero voltages; the logs of the finished experiments are kept, no manifest)",
              why.c_str());
  }

 private:
  void State(const std::string& text) {
    std_msgs::String s;
    s.data = text;
    state_pub_.publish(s);
    ROS_INFO("state: %s", text.c_str());
  }

  void OnOdometry(const nav_msgs::Odometry& m) {
    const double x = m.pose.pose.position.x, y = m.pose.pose.position.y;
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    if (!start_) start_ = std::array<double, 3>{x, y, Yaw(m.pose.pose.orientation)};
    pose_ = {x, y};
    heading_ = Yaw(m.pose.pose.orientation);
    last_odom_ = ros::WallTime::now();
    // The area: a square of side ~area centred on the start, axes along the start heading.
    const double c = std::cos((*start_)[2]), s = std::sin((*start_)[2]);
    const double dx = x - (*start_)[0], dy = y - (*start_)[1];
    const double along = c * dx + s * dy, across = -s * dx + c * dy;
    const double half = 0.5 * limits_.area;
    if (std::abs(along) > half || std::abs(across) > half) {
      Stop("the odometry left the area (" + std::to_string(along) + ", " + std::to_string(across) +
           ") m from the start, beyond the half side of " + std::to_string(half) + " m (~area)");
    }
  }

  void OnEstop(const std_msgs::Bool& m) {
    if (m.data) Stop("emergency stop (estop)");
  }

  void OnVbatt(const std_msgs::Float64& m) {
    if (std::isfinite(m.data) && m.data > 0.0) vbatt_ = m.data;
  }

  void OnWatchdog(const ros::WallTimerEvent&) {
    if (over() || !firmware_) return;
    const ros::WallTime now = ros::WallTime::now();
    if ((now - last_ticks_).toSec() > timeout_) {
      Stop("no encoder reads for " + std::to_string((now - last_ticks_).toSec()) + " s (~timeout)");
    } else if ((now - last_odom_).toSec() > timeout_) {
      Stop("no odometry for " + std::to_string((now - last_odom_).toSec()) + " s (~timeout)");
    }
  }

  // One encoder read: the sample clock of the firmware.
  void OnTicks(const std_msgs::Int64MultiArray& m) {
    last_ticks_ = ros::WallTime::now();
    if (over()) {
      Zero();
      return;
    }
    if (m.data.size() != n_) {
      Stop("wheel_ticks: found " + std::to_string(m.data.size()) + " values, expected one per wheel (" +
           std::to_string(n_) + ")");
      return;
    }
    std::vector<std::int64_t> counts(m.data.begin(), m.data.end());
    const double to_speed = 2.0 * control::kPi / robot_.TicksPerWheelRev() / robot_.sample_period;
    // A wheel beyond 1.5 x its limit on three reads in a row (one doubled read of a glitching
    // encoder is not a runaway).
    bool fast = false;
    for (std::size_t i = 0; i < n_; ++i) {
      const double w = static_cast<double>(counts[i]) * to_speed;
      if (std::abs(w) > 1.5 * limits_.max_wheel_speed) {
        fast = true;
        if (++fast_reads_ >= 3) {
          Stop("wheel " + std::to_string(i + 1) + " turns at " + std::to_string(w) + " rad/s, beyond 1.5 x "
               "~max_wheel_speed on 3 reads in a row");
          return;
        }
      }
    }
    if (!fast) fast_reads_ = 0;
    if (!start_) {
      Zero();  // no odometry yet: nothing moves before the area is known
      return;
    }
    // Between experiments: back to the start pose (the experiments drive the robot), then rest.
    if (!firmware_ && next_ > 0 && Return(counts)) return;
    if (!firmware_) {
      if (next_ >= trials_.size()) return;
      const auto [index, trial] = trials_[next_];
      const plant::PlannedExperiment& e = plan_.experiments[index];
      firmware_ = std::make_unique<plant::ExperimentFirmware>(robot_, e, trial,
                                                              plant::TrialSeed(plan_.seed, index, trial));
      State("playing " + std::to_string(next_ + 1) + "/" + std::to_string(trials_.size()) + ": " +
            plant::ToString(e.kind) + " " + control::AxisName(e.motion) + " trial " + std::to_string(trial) + " (" +
            firmware_->log().file + ", " + std::to_string(firmware_->samples()) + " samples)");
    }
    const control::WheelVector volts = firmware_->Step(counts, vbatt_ > 0.0 ? vbatt_ : robot_.supply_voltage);
    for (std::size_t i = 0; i < n_; ++i) {
      voltages_.data[i] = std::max(-limits_.max_voltage, std::min(limits_.max_voltage, volts[static_cast<int>(i)]));
    }
    voltage_pub_.publish(voltages_);
    if (!firmware_->finished()) return;
    try {
      Finish();
    } catch (const std::exception& e) {
      // A log that cannot be written stops the plan (zero voltages first), exit 2 with the reason.
      error_ = e.what();
      Stop(std::string("cannot write the log: ") + e.what());
    }
  }

  // One sample of the return to the start pose between experiments: a proportional body-velocity
  // command towards it (at most half the speed limits, 0.3 m/s), through the kinematics and the
  // wheel PIs, then `rest` samples at 0 V. True while returning or resting.
  bool Return(const std::vector<std::int64_t>& counts) {
    if (rest_left_ > 0) {
      --rest_left_;
      Zero();
      return true;
    }
    if (!returning_) return false;
    const double c = std::cos(heading_), s = std::sin(heading_);
    const double ex = (*start_)[0] - pose_[0], ey = (*start_)[1] - pose_[1];
    const double along = c * ex + s * ey, across = -s * ex + c * ey;
    const double eth = std::remainder((*start_)[2] - heading_, 2.0 * control::kPi);
    if (std::hypot(along, across) < 0.03 && std::abs(eth) < 0.05) {
      returning_ = false;
      rest_left_ = static_cast<int>(std::lround(0.5 / robot_.sample_period));
      for (auto& pi : return_pis_) pi.Reset();
      Zero();
      return true;
    }
    if (++return_samples_ > static_cast<int>(std::lround(60.0 / robot_.sample_period))) {
      Stop("could not return to the start pose within 60 s between experiments");
      return true;
    }
    const double v_max = std::min(0.3, 0.5 * limits_.max_speed), w_max = 0.5 * limits_.max_angular_speed;
    control::BodyVelocity b;
    b.v = std::clamp(1.5 * along, -v_max, v_max);
    b.vn = std::clamp(1.5 * across, -v_max, v_max);
    b.w = std::clamp(2.0 * eth, -w_max, w_max);
    const control::WheelVector ref = kinematics_->WheelSpeeds(b);
    const double to_speed = 2.0 * control::kPi / robot_.TicksPerWheelRev() / robot_.sample_period;
    for (std::size_t i = 0; i < n_; ++i) {
      const double v = return_pis_[i].Update(ref[static_cast<int>(i)], static_cast<double>(counts[i]) * to_speed).voltage;
      voltages_.data[i] = std::clamp(v, -limits_.max_voltage, limits_.max_voltage);
    }
    voltage_pub_.publish(voltages_);
    return true;
  }

  // The trial's log to its file (the experiment's last sample already 0 V), then the next one.
  void Finish() {
    const plant::ExperimentLog& log = firmware_->log();
    const std::filesystem::path file = std::filesystem::path(output_) / log.file;
    std::error_code ec;
    std::filesystem::create_directories(file.parent_path(), ec);
    common::WriteFilesAtomic({{(std::filesystem::path(output_) / log.file).string(), plant::FormatLog(robot_, log)}},
                             common::LinkAtTarget::kReplace);
    logs_.push_back(log);
    firmware_.reset();
    ++next_;
    if (next_ < trials_.size()) {
      returning_ = true;
      return_samples_ = 0;
      State("returning to the start pose");
      return;
    }
    common::WriteFilesAtomic(
        {{(std::filesystem::path(output_) / "dataset.yaml").string(),
          plant::PlanManifest(robot_, plan_, logs_, robot_label_, plan_label_,
                              "Recorded on ROS 1 by omnitune_ros1_node in plan mode")}},  // a real robot: no simulated_robot
        common::LinkAtTarget::kReplace);
    done_ = true;
    Zero();
    State("done: " + std::to_string(logs_.size()) + " logs and dataset.yaml in " + output_);
  }

  plant::RobotDescription robot_;
  plant::Plan plan_;
  plant::PlanLimits limits_;
  std::string output_, robot_label_, plan_label_, stopped_, error_;
  double timeout_ = 0.5, vbatt_ = 0.0;
  bool exit_when_done_ = true, done_ = false;
  std::size_t n_ = 0, next_ = 0;
  int fast_reads_ = 0;
  std::vector<std::pair<std::size_t, int>> trials_;
  std::unique_ptr<plant::ExperimentFirmware> firmware_;
  std::vector<plant::ExperimentLog> logs_;
  std::optional<std::array<double, 3>> start_;
  std::array<double, 2> pose_{};
  double heading_ = 0.0;
  bool returning_ = false;
  int rest_left_ = 0, return_samples_ = 0;
  std::unique_ptr<control::OmniKinematics> kinematics_;
  std::vector<control::WheelPi> return_pis_;
  ros::WallTime last_ticks_ = ros::WallTime::now(), last_odom_ = ros::WallTime::now();
  std_msgs::Float64MultiArray voltages_;
  ros::Publisher voltage_pub_, state_pub_;
  ros::Subscriber ticks_sub_, odom_sub_, estop_sub_, vbatt_sub_;
  ros::WallTimer watchdog_;
};

}  // namespace

bool PlanModeRequested(ros::NodeHandle& pnh) { return pnh.hasParam("plan"); }

int PlayPlan(ros::NodeHandle& nh, ros::NodeHandle& pnh, const volatile std::sig_atomic_t& stop) {
  Player player(nh, pnh);
  while (ros::ok() && !stop && !(player.over() && player.exit_when_done())) {
    ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.002));
  }
  if (!player.over()) player.Stop("shut down (SIGINT, SIGTERM or ros::shutdown)");
  player.Zero();
  // Time for the zero voltages to be sent.
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(0.3);
  while (ros::WallTime::now() < until) ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.01));
  if (!player.error().empty()) throw std::invalid_argument(player.error());
  return player.stopped() ? 1 : 0;
}

}  // namespace omnitune::ros1
