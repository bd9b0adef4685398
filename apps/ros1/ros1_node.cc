// omnitune_ros1_node: the omnitune::control runtime as a ROS 1 node, supervised
// (control::Supervisor: odometry watchdog, limits, zero on every stop, ticks independent of the
// odometry's phase). docs/control.md has the table of every parameter, topic, limit and fault.
//
// Parameters: the node's private namespace as `rosparam load` fills it from
// `omnitune export --format ros1` (namespace = node name, default omni_controller), mapped by
// control::RuntimeConfigFromTable, plus the node's own options (private, top level; ros1_options.h).
// Topics: in  odom (nav_msgs/Odometry), path (nav_msgs/Path: a new trajectory; empty: cancel),
//             wheel_speeds (std_msgs/Float64MultiArray [rad/s], with ~run_wheel_pi)
//         out wheel_speed_refs (std_msgs/Float64MultiArray [rad/s]), cmd_vel (geometry_msgs/Twist,
//             robot frame: linear.x = v, linear.y = vn, angular.z = w), reference
//             (geometry_msgs/PoseStamped: the reference pose at the tick's time; position.z = 1
//             once the trajectory is finished, else 0), wheel_voltages (std_msgs/Float64MultiArray
//             [V], with ~run_wheel_pi), ~state (std_msgs/String, latched), /diagnostics
//             (diagnostic_msgs/DiagnosticArray, 1 Hz).
// Services: ~cancel (std_srvs/Trigger): stop the trajectory, zero command.
// With ~plan the node plays an identification plan instead (ros1_player.h).
// Exit codes as the omnitune tool: 2 for bad parameters (the message names the key), 3 internal.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>

#include <csignal>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "omnitune/control/runtime_file.h"
#include "omnitune/control/supervisor.h"
#include "omnitune/control/wheel_pi.h"
#include "omnitune/trajectory/reference.h"
#include "ros1_options.h"
#include "ros1_params.h"
#include "ros1_player.h"

namespace omnitune::ros1 {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

double Yaw(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

std::vector<control::Pose> ReadPoses(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": ~trajectory_file: cannot open");
  std::vector<control::Pose> poses;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    for (char& ch : line) ch = ch == ',' ? ' ' : ch;
    std::istringstream s(line);
    control::Pose p;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    if (!(s >> p.x >> p.y >> p.theta)) {
      if (poses.empty() && n == 1) continue;  // a header line
      throw std::invalid_argument(path + ":" + std::to_string(n) + ": found '" + line + "', expected x y theta");
    }
    poses.push_back(p);
  }
  if (poses.empty()) throw std::invalid_argument(path + ": ~trajectory_file: no poses");
  return poses;
}

class Node {
 public:
  Node(ros::NodeHandle& nh, ros::NodeHandle& pnh) : pnh_(pnh) {
    XmlRpc::XmlRpcValue all;
    if (!pnh.getParam(pnh.getNamespace(), all) || all.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
      throw std::invalid_argument("parameters under " + pnh.getNamespace() +
                                  ": missing (rosparam load the omnitune export --format ros1 file into this namespace)");
    }
    control::ConfigTable table;
    Flatten(all, "", &table, NodeOptionNames(all));
    config_ = control::RuntimeConfigFromTable(table, "parameters under " + pnh.getNamespace());
    options_ = ReadNodeOptions(all, pnh.getNamespace(), config_);
    const int window = control::WindowForSpeed(config_, options_.speed);
    supervisor_ = std::make_unique<control::Supervisor>(control::PoseParamsFrom(config_, window), options_.limits);
    const control::WheelPiParams pi = control::WheelPiParamsFrom(config_);
    for (std::size_t i = 0; i < config_.robot.size(); ++i) pis_.emplace_back(pi);

    control::Trajectory trajectory;
    trajectory.dt = config_.settings.trajectory_dt;
    if (!options_.trajectory_file.empty()) {
      trajectory.poses = ReadPoses(options_.trajectory_file);
    } else if (!options_.trajectory.empty()) {
      trajectory::SpeedProfile profile;  // points one trajectory.dt apart, as the file says
      profile.dt = config_.settings.trajectory_dt;
      trajectory.poses = trajectory::GenerateReferenceTrajectory(trajectory::ParseReferenceShape(options_.trajectory), profile);
    }
    if (!trajectory.poses.empty()) supervisor_->Load(trajectory, options_.speed, window);  // none: wait for a path

    refs_pub_ = nh.advertise<std_msgs::Float64MultiArray>("wheel_speed_refs", 10);
    twist_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    reference_pub_ = nh.advertise<geometry_msgs::PoseStamped>("reference", 10);
    state_pub_ = pnh.advertise<std_msgs::String>("state", 1, true);
    diagnostics_pub_ = nh.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10);
    if (options_.run_wheel_pi) {
      voltage_pub_ = nh.advertise<std_msgs::Float64MultiArray>("wheel_voltages", 10);
      wheel_sub_ = nh.subscribe("wheel_speeds", 10, &Node::OnWheelSpeeds, this, ros::TransportHints().tcpNoDelay());
    }
    odom_sub_ = nh.subscribe("odom", 10, &Node::OnOdometry, this, ros::TransportHints().tcpNoDelay());
    path_sub_ = nh.subscribe("path", 1, &Node::OnPath, this);
    cancel_srv_ = pnh.advertiseService("cancel", &Node::OnCancel, this);
    if (options_.on_odometry) {
      watchdog_ = nh.createWallTimer(ros::WallDuration(config_.pose.period), &Node::OnWatchdog, this);
    } else {
      timer_ = nh.createTimer(ros::Duration(config_.pose.period), &Node::OnTimer, this);
    }
    diagnostics_timer_ = nh.createWallTimer(ros::WallDuration(1.0), &Node::OnDiagnostics, this);
    refs_.data.assign(pis_.size(), 0.0);
    voltages_.data.assign(pis_.size(), 0.0);
    PublishState();
    const control::SupervisorLimits& l = options_.limits;
    ROS_INFO("omnitune_ros1_node: %zu wheels, M = %d at speed %.3g, pose period %.3g s, trigger %s%s; odometry "
             "timeout %.3g s, limits %.3g m/s, %.3g rad/s, %.3g m/s^2, %.3g rad/s^2, wheels %.3g rad/s",
             pis_.size(), window, options_.speed, config_.pose.period, options_.on_odometry ? "odometry" : "timer",
             options_.run_wheel_pi ? ", wheel PI" : "", l.odometry_timeout, l.max_linear_speed, l.max_angular_speed,
             l.max_linear_accel, l.max_angular_accel, l.max_wheel_speed);
  }

  // Zero command on the way out (SIGINT, SIGTERM, ros::shutdown).
  void Shutdown() {
    Publish(supervisor_->Shutdown(), ros::Time::now());
    if (options_.run_wheel_pi) {
      for (double& v : voltages_.data) v = 0.0;
      voltage_pub_.publish(voltages_);
    }
  }

 private:
  // Times handed to the supervisor: seconds since the first ROS time the node saw (an exact
  // nanosecond difference, so lock-stepped stamps give exact multiples of the period), and the
  // arrival clock: the same ROS time with the timer trigger, the wall clock with the odometry one
  // (a stamp-driven simulator's time may stop; the watchdog's must not).
  double Sec(const ros::Time& t) {
    if (origin_.isZero()) origin_ = t;
    return (t - origin_).toSec();
  }
  double Clock() {
    return options_.on_odometry ? (ros::WallTime::now() - wall_origin_).toSec() : Sec(ros::Time::now());
  }

  void OnOdometry(const nav_msgs::Odometry& m) {
    control::OdometrySample s;
    s.stamp = Sec(m.header.stamp);
    s.received = Clock();
    s.pose = {m.pose.pose.position.x, m.pose.pose.position.y, Yaw(m.pose.pose.orientation)};
    s.twist = {m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.angular.z};
    if (!supervisor_->OnOdometry(s)) {
      ROS_WARN_THROTTLE(1.0, "odom: refused a sample (not finite, or stamped before the newest)");
      return;
    }
    odom_frame_ = m.header.frame_id;
    if (options_.on_odometry && supervisor_->ShouldTickOnOdometry(s.stamp)) {
      Publish(supervisor_->Tick(s.stamp, s.received), m.header.stamp);
    }
  }

  void OnTimer(const ros::TimerEvent& e) {
    const ros::Time now = ros::Time::now();
    if (supervisor_->ShouldTickAt(Sec(now), Sec(e.current_expected))) Publish(supervisor_->Tick(Sec(now)), now);
  }

  void OnWatchdog(const ros::WallTimerEvent&) { Publish(supervisor_->Watch(Clock()), ros::Time::now()); }

  void Cancel(const std::string& why) {
    supervisor_->Cancel();
    Publish(supervisor_->Tick(Clock(), Clock()), ros::Time::now());  // the zero command, now
    ROS_WARN("%s", why.c_str());
    last_event_ = why;
  }

  bool OnCancel(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    const control::RunState before = supervisor_->state();
    Cancel("cancelled by ~cancel");
    res.success = true;
    res.message = std::string("cancelled (was ") + control::ToString(before) + ")";
    return true;
  }

  void OnPath(const nav_msgs::Path& m) {
    if (m.poses.empty()) {
      Cancel("path: empty: cancelled, zero command");
      return;
    }
    const std::string frame = odom_frame_.empty() ? options_.odom_frame : odom_frame_;
    if (!m.header.frame_id.empty() && m.header.frame_id != frame) {
      Cancel("path: frame '" + m.header.frame_id + "' is not the odometry's frame '" + frame +
             "' (no transform is applied): refused, stopped");
      return;
    }
    control::PathInput input;
    int stamped = 0;
    for (const auto& p : m.poses) {
      input.poses.push_back({p.pose.position.x, p.pose.position.y, Yaw(p.pose.orientation)});
      input.times.push_back(p.header.stamp.toSec());
      stamped += p.header.stamp.isZero() ? 0 : 1;
      if (!p.header.frame_id.empty() && p.header.frame_id != frame) {
        Cancel("path: pose " + std::to_string(input.poses.size() - 1) + " is in frame '" + p.header.frame_id +
               "', not the odometry's frame '" + frame + "': refused, stopped");
        return;
      }
    }
    if (stamped == 0) input.times.clear();
    try {
      if (stamped != 0 && stamped != static_cast<int>(m.poses.size())) {
        throw std::invalid_argument(std::to_string(stamped) + " of " + std::to_string(m.poses.size()) +
                                    " poses stamped, expected all (a timed path) or none (played at ~speed)");
      }
      const control::PathTrajectory p = control::TrajectoryFromPath(
          input, options_.speed, config_.settings.trajectory_dt, config_.feedforward.point_spacing,
          options_.path_rotation_radius);
      const int window = control::WindowForSpeed(config_, p.speed > 0.0 ? p.speed : options_.speed);
      supervisor_->Load(p.trajectory, p.speed_scale, window);
      last_event_ = "path: " + std::to_string(p.trajectory.poses.size()) + " points, " +
                    (stamped ? "timed" : "at ~speed") + ", M = " + std::to_string(window);
      ROS_INFO("%s", last_event_.c_str());
    } catch (const std::invalid_argument& e) {
      Cancel(std::string("path: ") + e.what() + ": refused, stopped");
    }
  }

  void Publish(const control::SupervisorOutput& out, const ros::Time& stamp) {
    if (out.publish) {
      for (int i = 0; i < out.wheel_speeds.size(); ++i) refs_.data[static_cast<std::size_t>(i)] = out.wheel_speeds[i];
      refs_pub_.publish(refs_);
      geometry_msgs::Twist twist;
      twist.linear.x = out.body.v;
      twist.linear.y = out.body.vn;
      twist.angular.z = out.body.w;
      twist_pub_.publish(twist);
      if (out.state == control::RunState::kRunning || out.state == control::RunState::kFinished) {
        geometry_msgs::PoseStamped ref;
        ref.header.stamp = stamp;
        ref.header.frame_id = odom_frame_.empty() ? options_.odom_frame : odom_frame_;
        ref.pose.position.x = out.reference.x;
        ref.pose.position.y = out.reference.y;
        ref.pose.position.z = out.finished ? 1.0 : 0.0;
        ref.pose.orientation.z = std::sin(out.reference.theta / 2.0);
        ref.pose.orientation.w = std::cos(out.reference.theta / 2.0);
        reference_pub_.publish(ref);
        ++ticks_in_window_;
      }
    }
    if (supervisor_->state() != published_state_) PublishState();
  }

  void PublishState() {
    published_state_ = supervisor_->state();
    std_msgs::String s;
    s.data = control::ToString(published_state_);
    state_pub_.publish(s);
    if (published_state_ == control::RunState::kHolding) {
      ROS_WARN("odometry stale (older than %.3g s): holding with zero command", options_.limits.odometry_timeout);
    } else {
      ROS_INFO("state: %s", s.data.c_str());
    }
  }

  void OnDiagnostics(const ros::WallTimerEvent&) {
    const control::SupervisorCounters& c = supervisor_->counters();
    const double clock = Clock();
    const double now = Sec(ros::Time::now());
    diagnostic_msgs::DiagnosticStatus st;
    st.name = "omnitune_ros1_node: " + pnh_.getNamespace();
    st.hardware_id = "omnitune";
    const control::RunState state = supervisor_->state();
    std::string message = control::ToString(state);
    st.level = diagnostic_msgs::DiagnosticStatus::OK;
    const std::uint64_t missed = c.missed - last_.missed, reused = c.reused - last_.reused,
                        limited = c.limited - last_.limited;
    if (state == control::RunState::kHolding) {
      st.level = diagnostic_msgs::DiagnosticStatus::ERROR;
      message += ": odometry stale, zero command";
    }
    if (missed || reused || limited) {
      if (st.level == diagnostic_msgs::DiagnosticStatus::OK) st.level = diagnostic_msgs::DiagnosticStatus::WARN;
      message += "; in the last second " + std::to_string(missed) + " missed ticks, " + std::to_string(reused) +
                 " ticks on a reused pose, " + std::to_string(limited) + " limited commands";
    }
    st.message = message;
    const auto add = [&](const std::string& key, const std::string& value) {
      diagnostic_msgs::KeyValue kv;
      kv.key = key;
      kv.value = value;
      st.values.push_back(kv);
    };
    const auto num = [](double x) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.6g", x);
      return std::string(buf);
    };
    const double elapsed = last_clock_ > 0.0 ? clock - last_clock_ : 0.0;
    add("state", control::ToString(state));
    add("tick rate [Hz]", num(elapsed > 0.0 ? ticks_in_window_ / elapsed : 0.0));
    const bool odom = supervisor_->has_odometry();
    add("odometry age at arrival clock [s]", odom ? num(clock - supervisor_->odometry().received) : "none");
    add("pose age [s]", odom ? num(now - supervisor_->odometry().stamp) : "none");
    add("oldest pose used [s]", num(c.max_pose_age));
    add("ticks", std::to_string(c.ticks));
    add("missed ticks", std::to_string(c.missed));
    add("ticks on a reused pose", std::to_string(c.reused));
    add("limited commands", std::to_string(c.limited));
    add("watchdog trips", std::to_string(c.watchdog_trips));
    add("odometry refused", std::to_string(c.odometry_rejected));
    add("distance error [m]", num(supervisor_->distance_error()));
    add("heading error [deg]", num(supervisor_->heading_error() * 180.0 / control::kPi));
    add("last event", last_event_.empty() ? "none" : last_event_);
    diagnostic_msgs::DiagnosticArray a;
    a.header.stamp = ros::Time::now();
    a.status.push_back(st);
    diagnostics_pub_.publish(a);
    last_ = c;
    last_clock_ = clock;
    ticks_in_window_ = 0;
  }

  void OnWheelSpeeds(const std_msgs::Float64MultiArray& m) {
    if (m.data.size() != pis_.size()) {
      ROS_ERROR_THROTTLE(1.0, "wheel_speeds: found %zu values, expected %zu", m.data.size(), pis_.size());
      return;
    }
    for (std::size_t i = 0; i < pis_.size(); ++i) voltages_.data[i] = pis_[i].Update(refs_.data[i], m.data[i]).voltage;
    voltage_pub_.publish(voltages_);
  }

  ros::NodeHandle pnh_;
  control::RuntimeConfig config_;
  NodeOptions options_;
  std::unique_ptr<control::Supervisor> supervisor_;
  std::vector<control::WheelPi> pis_;
  std::string odom_frame_, last_event_;
  control::RunState published_state_ = control::RunState::kIdle;
  control::SupervisorCounters last_;
  double last_clock_ = 0.0;
  ros::Time origin_;
  ros::WallTime wall_origin_ = ros::WallTime::now();
  int ticks_in_window_ = 0;
  std_msgs::Float64MultiArray refs_, voltages_;
  ros::Publisher refs_pub_, twist_pub_, reference_pub_, voltage_pub_, state_pub_, diagnostics_pub_;
  ros::Subscriber odom_sub_, path_sub_, wheel_sub_;
  ros::ServiceServer cancel_srv_;
  ros::Timer timer_;
  ros::WallTimer watchdog_, diagnostics_timer_;
};

}  // namespace
}  // namespace omnitune::ros1

int main(int argc, char** argv) {
  ros::init(argc, argv, "omni_controller", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, omnitune::ros1::OnSignal);
  std::signal(SIGTERM, omnitune::ros1::OnSignal);
  try {
    ros::NodeHandle nh, pnh("~");
    // Plan mode (~plan): play identification experiments instead of the controller.
    if (omnitune::ros1::PlanModeRequested(pnh)) {
      const int code = omnitune::ros1::PlayPlan(nh, pnh, omnitune::ros1::g_stop);
      ros::shutdown();
      return code;
    }
    omnitune::ros1::Node node(nh, pnh);
    while (ros::ok() && !omnitune::ros1::g_stop) ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.002));
    // Stop the robot before leaving: the zero command, then time for it to be sent.
    node.Shutdown();
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(0.3);
    while (ros::WallTime::now() < until) ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.01));
    ros::shutdown();
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "omnitune_ros1_node: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "omnitune_ros1_node: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
