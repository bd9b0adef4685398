// omnitune_ros1_sim: a simulated robot behind ROS 1 topics, in lock step with /clock, so that
// the nodes that drive a robot (omnitune_ros1_node playing a plan or running the controller)
// run against the Bullet plant in CI and on a desk. It is the clock: every encoder period it
// publishes /clock, the encoder reads and the odometry of that instant, then waits for the
// motor voltages of that instant before it steps the plant (a slow node slows the simulation
// down instead of missing samples). Nodes that use it run with /use_sim_time true.
//
// Parameters (private): ~robot (omnitune-robot/1 file; default the built-in 5DPO robot), ~plant
// (bullet | ideal), ~seed, ~step_timeout (wall seconds a step waits for the voltages, then goes on
// with the last ones and counts a late step; default 2), ~duration (simulated seconds, then exit 0;
// 0: until shut down), ~odom_frame (default odom).
// Topics: in  wheel_voltages (std_msgs/Float64MultiArray [V], one per wheel)
//         out /clock, wheel_ticks (std_msgs/Int64MultiArray: encoder ticks of the last period, as
//             the firmware reads them), wheel_speeds (std_msgs/Float64MultiArray [rad/s]: the same
//             reads over the period), odom (nav_msgs/Odometry: the true pose in odom_frame and the
//             body velocity in the robot frame), ~state (std_msgs/String, latched: running, late
//             steps so far).
// Exit codes: 2 for bad parameters (the message names the key), 3 internal.
#include <nav_msgs/Odometry.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_msgs/Int64MultiArray.h>
#include <std_msgs/String.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "omnitune/plant/plant.h"
#include "omnitune/plant/robot.h"

namespace omnitune::ros1 {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

template <typename T>
T Param(ros::NodeHandle& pnh, const std::string& key, T fallback) {
  T value = fallback;
  if (pnh.hasParam(key) && !pnh.getParam(key, value)) {
    throw std::invalid_argument(pnh.getNamespace() + "/" + key + ": found a value of another type");
  }
  return value;
}

class Sim {
 public:
  Sim(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    const std::string robot_file = Param<std::string>(pnh, "robot", "");
    robot_ = robot_file.empty() ? plant::Default5dpoRobot() : plant::LoadRobot(robot_file);
    const std::string kind = Param<std::string>(pnh, "plant", "bullet");
    const auto plant_kind = plant::ParsePlantKind(kind);
    if (!plant_kind) throw std::invalid_argument("~plant: found '" + kind + "', expected bullet or ideal");
    const int seed = Param<int>(pnh, "seed", 1);
    step_timeout_ = Param<double>(pnh, "step_timeout", 2.0);
    duration_ = Param<double>(pnh, "duration", 0.0);
    odom_frame_ = Param<std::string>(pnh, "odom_frame", "odom");
    if (!(step_timeout_ > 0.0)) throw std::invalid_argument("~step_timeout: expected > 0 s");
    if (!(duration_ >= 0.0)) throw std::invalid_argument("~duration: expected >= 0 s (0: until shut down)");
    plant_ = plant::MakePlant(*plant_kind, robot_, static_cast<std::uint64_t>(seed));
    n_ = robot_.wheels.size();
    volts_ = control::WheelVector::Zero(static_cast<int>(n_));
    last_ticks_.assign(n_, 0);
    clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 10);
    ticks_pub_ = nh.advertise<std_msgs::Int64MultiArray>("wheel_ticks", 10);
    speeds_pub_ = nh.advertise<std_msgs::Float64MultiArray>("wheel_speeds", 10);
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("odom", 10);
    state_pub_ = pnh.advertise<std_msgs::String>("state", 1, true);
    voltage_sub_ = nh.subscribe("wheel_voltages", 10, &Sim::OnVoltages, this, ros::TransportHints().tcpNoDelay());
    ROS_INFO("omnitune_ros1_sim: robot '%s', %zu wheels, %s plant, encoder period %.4g s, lock step (%.3g s wall "
             "at most per step)",
             robot_.name.c_str(), n_, kind.c_str(), robot_.sample_period, step_timeout_);
    PublishState("running");
  }

  // One encoder period: the reads of now out, the voltages of now in, the plant one period on.
  // False once ~duration is reached.
  bool Step() {
    const double T = robot_.sample_period;
    const plant::PlantState& s = plant_->state();
    // From 1 s: a ROS time of 0 means "no clock yet" to the nodes on simulated time.
    const ros::Time now = ros::Time(1.0) + ros::Duration(static_cast<double>(k_) * T);
    rosgraph_msgs::Clock clock;
    clock.clock = now;
    clock_pub_.publish(clock);
    std_msgs::Int64MultiArray ticks;
    std_msgs::Float64MultiArray speeds;
    const double to_speed = 2.0 * control::kPi / robot_.TicksPerWheelRev() / T;
    for (std::size_t i = 0; i < n_; ++i) {
      const std::int64_t delta = s.encoder_ticks[i] - last_ticks_[i];
      last_ticks_[i] = s.encoder_ticks[i];
      ticks.data.push_back(delta);
      speeds.data.push_back(static_cast<double>(delta) * to_speed);
    }
    nav_msgs::Odometry odom;
    odom.header.stamp = now;
    odom.header.frame_id = odom_frame_;
    odom.child_frame_id = "base_link";
    odom.pose.pose.position.x = s.pose_W.x;
    odom.pose.pose.position.y = s.pose_W.y;
    odom.pose.pose.orientation.z = std::sin(0.5 * s.pose_W.theta);
    odom.pose.pose.orientation.w = std::cos(0.5 * s.pose_W.theta);
    odom.twist.twist.linear.x = s.velocity_R.v;
    odom.twist.twist.linear.y = s.velocity_R.vn;
    odom.twist.twist.angular.z = s.velocity_R.w;
    const std::uint64_t before = received_;
    ticks_pub_.publish(ticks);
    speeds_pub_.publish(speeds);
    odom_pub_.publish(odom);
    // Lock step: the voltages answering these reads, or the last ones after the time-out.
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(step_timeout_);
    while (received_ == before && !g_stop && ros::ok() && ros::WallTime::now() < until) {
      ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.0005));
    }
    if (received_ == before) {
      ++late_;
      if (late_ == 1 || late_ % 100 == 0) {
        PublishState("running; " + std::to_string(late_) + " steps went on without new voltages");
      }
    }
    plant_->Step(volts_, T);
    ++k_;
    return duration_ <= 0.0 || static_cast<double>(k_) * T < duration_;
  }

 private:
  void OnVoltages(const std_msgs::Float64MultiArray& m) {
    if (m.data.size() != n_) {
      ROS_ERROR_THROTTLE(1.0, "wheel_voltages: found %zu values, expected %zu (one per wheel)", m.data.size(), n_);
      return;
    }
    for (std::size_t i = 0; i < n_; ++i) {
      const double v = m.data[i];
      // The motor driver applies at most the supply; a non-finite command is a zero one.
      volts_[static_cast<int>(i)] =
          std::isfinite(v) ? std::max(-robot_.supply_voltage, std::min(robot_.supply_voltage, v)) : 0.0;
    }
    ++received_;
  }

  void PublishState(const std::string& text) {
    std_msgs::String s;
    s.data = text;
    state_pub_.publish(s);
  }

  plant::RobotDescription robot_;
  std::unique_ptr<plant::Plant> plant_;
  std::size_t n_ = 0;
  control::WheelVector volts_;
  std::vector<std::int64_t> last_ticks_;
  std::uint64_t k_ = 0, received_ = 0, late_ = 0;
  double step_timeout_ = 2.0, duration_ = 0.0;
  std::string odom_frame_;
  ros::Publisher clock_pub_, ticks_pub_, speeds_pub_, odom_pub_, state_pub_;
  ros::Subscriber voltage_sub_;
};

}  // namespace
}  // namespace omnitune::ros1

int main(int argc, char** argv) {
  ros::init(argc, argv, "omnitune_sim", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, omnitune::ros1::OnSignal);
  std::signal(SIGTERM, omnitune::ros1::OnSignal);
  try {
    ros::NodeHandle nh, pnh("~");
    omnitune::ros1::Sim sim(nh, pnh);
    while (ros::ok() && !omnitune::ros1::g_stop && sim.Step()) {
    }
    ros::shutdown();
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "omnitune_ros1_sim: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "omnitune_ros1_sim: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
