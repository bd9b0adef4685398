// omnitune_ros1_node: the omnitune::control runtime as a ROS 1 node.
//
// Parameters: the node's private namespace as `rosparam load` fills it from
// `omnitune export --format ros1` (namespace = node name, default omni_controller), mapped by
// control::RuntimeConfigFromTable, plus the node's own options (private, top level):
//   ~trajectory       square | square-th | eight (the paper's reference trajectories), or
//   ~trajectory_file  a text file of poses, one "x y theta" (or "x,y,theta") line each [m, m, rad]
//   ~speed            speed scale [m/s at the nominal 1 m/s] (default 1.0); M from the window rule
//   ~trigger          timer (default: a pose tick every pose.period of ROS time, on the latest
//                     odometry) | odometry (a tick on each odometry whose stamp reaches the next
//                     period: for a simulator in lock-step)
//   ~run_wheel_pi     false (default) | true: also run the wheel PIs (wheel speeds in, voltages out)
// Topics: in  odom (nav_msgs/Odometry), path (nav_msgs/Path: a new trajectory, played from its
//             arrival), wheel_speeds (std_msgs/Float64MultiArray [rad/s], with ~run_wheel_pi)
//         out wheel_speed_refs (std_msgs/Float64MultiArray [rad/s]), cmd_vel (geometry_msgs/Twist,
//             robot frame: linear.x = v, linear.y = vn, angular.z = w), reference
//             (geometry_msgs/PoseStamped: the reference pose, stamped with the odometry used;
//             position.z = 1 once the trajectory is finished, else 0), wheel_voltages
//             (std_msgs/Float64MultiArray [V], with ~run_wheel_pi).
// Exit codes as the omnitune tool: 2 for bad parameters (the message names the key), 3 internal.
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "omnitune/control/pose_controller.h"
#include "omnitune/control/runtime_file.h"
#include "omnitune/control/wheel_pi.h"
#include "omnitune/trajectory/reference.h"
#include "ros1_params.h"

namespace omnitune::ros1 {
namespace {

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
  Node(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    XmlRpc::XmlRpcValue all;
    if (!pnh.getParam(pnh.getNamespace(), all) || all.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
      throw std::invalid_argument("parameters under " + pnh.getNamespace() +
                                  ": missing (rosparam load the omnitune export --format ros1 file into this namespace)");
    }
    control::ConfigTable table;
    Flatten(all, "", &table, {"trajectory", "trajectory_file", "speed", "trigger", "run_wheel_pi"});
    config_ = control::RuntimeConfigFromTable(table, "parameters under " + pnh.getNamespace());
    pnh.param("speed", speed_, 1.0);
    if (!(speed_ > 0.0) || !std::isfinite(speed_)) {
      throw std::invalid_argument(pnh.getNamespace() + "/speed: found " + std::to_string(speed_) + ", expected > 0");
    }
    std::string trigger;
    pnh.param<std::string>("trigger", trigger, "timer");
    if (trigger != "timer" && trigger != "odometry") {
      throw std::invalid_argument(pnh.getNamespace() + "/trigger: found '" + trigger + "', expected timer or odometry");
    }
    on_odometry_ = trigger == "odometry";
    pnh.param("run_wheel_pi", run_wheel_pi_, false);
    pose_ = std::make_unique<control::PoseController>(
        control::PoseParamsFrom(config_, control::WindowForSpeed(config_, speed_)));
    const control::WheelPiParams pi = control::WheelPiParamsFrom(config_);
    for (std::size_t i = 0; i < config_.robot.wheel_angles_deg.size(); ++i) pis_.emplace_back(pi);

    std::string shape, file;
    pnh.param<std::string>("trajectory", shape, "");
    pnh.param<std::string>("trajectory_file", file, "");
    trajectory_.dt = config_.settings.trajectory_dt;
    if (!file.empty()) {
      trajectory_.poses = ReadPoses(file);
    } else if (!shape.empty()) {
      trajectory::SpeedProfile profile;  // points one trajectory.dt apart, as the file says
      profile.dt = config_.settings.trajectory_dt;
      trajectory_.poses = trajectory::GenerateReferenceTrajectory(trajectory::ParseReferenceShape(shape), profile);
    }
    if (!trajectory_.poses.empty()) trajectory_.Validate();  // none: wait for a path message

    refs_pub_ = nh.advertise<std_msgs::Float64MultiArray>("wheel_speed_refs", 10);
    twist_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    reference_pub_ = nh.advertise<geometry_msgs::PoseStamped>("reference", 10);
    if (run_wheel_pi_) {
      voltage_pub_ = nh.advertise<std_msgs::Float64MultiArray>("wheel_voltages", 10);
      wheel_sub_ = nh.subscribe("wheel_speeds", 10, &Node::OnWheelSpeeds, this, ros::TransportHints().tcpNoDelay());
    }
    odom_sub_ = nh.subscribe("odom", 10, &Node::OnOdometry, this, ros::TransportHints().tcpNoDelay());
    path_sub_ = nh.subscribe("path", 1, &Node::OnPath, this);
    if (!on_odometry_) timer_ = nh.createTimer(ros::Duration(config_.pose.period), &Node::OnTimer, this);
    refs_.data.assign(pis_.size(), 0.0);
    voltages_.data.assign(pis_.size(), 0.0);
    ROS_INFO("omnitune_ros1_node: %zu wheels, M = %d at speed %.3g, pose period %.3g s, trigger %s%s", pis_.size(),
             pose_->params().window, speed_, config_.pose.period, trigger.c_str(), run_wheel_pi_ ? ", wheel PI" : "");
  }

 private:
  void OnOdometry(const nav_msgs::Odometry& m) {
    measured_ = {m.pose.pose.position.x, m.pose.pose.position.y, Yaw(m.pose.pose.orientation)};
    stamp_ = m.header.stamp;
    have_pose_ = true;
    if (!on_odometry_) return;
    if (!started_ || (stamp_ - next_tick_).toSec() >= -1e-6) {
      Tick(stamp_);
      next_tick_ = next_tick_ + ros::Duration(config_.pose.period);
    }
  }

  void OnTimer(const ros::TimerEvent& e) {
    (void)e;
    if (have_pose_) Tick(ros::Time::now());
  }

  void OnPath(const nav_msgs::Path& m) {
    control::Trajectory t;
    t.dt = config_.settings.trajectory_dt;
    for (const auto& p : m.poses) t.poses.push_back({p.pose.position.x, p.pose.position.y, Yaw(p.pose.orientation)});
    try {
      t.Validate();
    } catch (const std::invalid_argument& e) {
      ROS_ERROR("path: %s", e.what());
      return;
    }
    trajectory_ = t;
    started_ = false;  // played from the next tick
  }

  void Tick(const ros::Time& now) {
    if (!started_ && !trajectory_.poses.empty()) {
      t0_ = now;
      next_tick_ = now;
      pose_->Start(trajectory_, 0.0, speed_);
      started_ = true;
    }
    const control::PoseControlCommand cmd = pose_->Update(measured_, (now - t0_).toSec());
    for (int i = 0; i < cmd.wheel_speeds.size(); ++i) refs_.data[static_cast<std::size_t>(i)] = cmd.wheel_speeds[i];
    refs_pub_.publish(refs_);
    geometry_msgs::Twist twist;
    twist.linear.x = cmd.body.v;
    twist.linear.y = cmd.body.vn;
    twist.angular.z = cmd.body.w;
    twist_pub_.publish(twist);
    geometry_msgs::PoseStamped ref;
    ref.header.stamp = stamp_;
    ref.header.frame_id = "odom";
    ref.pose.position.x = cmd.reference.x;
    ref.pose.position.y = cmd.reference.y;
    ref.pose.position.z = cmd.finished ? 1.0 : 0.0;
    ref.pose.orientation.z = std::sin(cmd.reference.theta / 2.0);
    ref.pose.orientation.w = std::cos(cmd.reference.theta / 2.0);
    reference_pub_.publish(ref);
  }

  void OnWheelSpeeds(const std_msgs::Float64MultiArray& m) {
    if (m.data.size() != pis_.size()) {
      ROS_ERROR_THROTTLE(1.0, "wheel_speeds: found %zu values, expected %zu", m.data.size(), pis_.size());
      return;
    }
    for (std::size_t i = 0; i < pis_.size(); ++i) voltages_.data[i] = pis_[i].Update(refs_.data[i], m.data[i]).voltage;
    voltage_pub_.publish(voltages_);
  }

  control::RuntimeConfig config_;
  double speed_ = 1.0;
  bool on_odometry_ = false, run_wheel_pi_ = false;
  std::unique_ptr<control::PoseController> pose_;
  std::vector<control::WheelPi> pis_;
  control::Trajectory trajectory_;
  control::Pose measured_;
  ros::Time stamp_, t0_, next_tick_;
  bool have_pose_ = false, started_ = false;
  std_msgs::Float64MultiArray refs_, voltages_;
  ros::Publisher refs_pub_, twist_pub_, reference_pub_, voltage_pub_;
  ros::Subscriber odom_sub_, path_sub_, wheel_sub_;
  ros::Timer timer_;
};

}  // namespace
}  // namespace omnitune::ros1

int main(int argc, char** argv) {
  ros::init(argc, argv, "omni_controller");
  try {
    ros::NodeHandle nh, pnh("~");
    omnitune::ros1::Node node(nh, pnh);
    ros::spin();
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "omnitune_ros1_node: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "omnitune_ros1_node: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
