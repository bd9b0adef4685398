#pragma once
// The plan mode of omnitune_ros1_node (private parameter ~plan given): plays an identification
// plan (omnitune-plan/1, as `omnitune experiment` designs it) on the robot behind the topics, as
// the robot's firmware would: at every encoder read the voltages of the planned step, staircase
// or (with the plan's wheel PI) body-velocity step, and records the logs and the manifest that
// `omnitune check` and `pipeline` read (plant::ExperimentFirmware, plant::FormatLog,
// plant::PlanManifest: the layout `omnitune simulate` writes).
//
// Safety, as in the controller mode: the limits are required parameters (~max_voltage,
// ~max_speed, ~max_angular_speed, ~max_wheel_speed, ~area; the node refuses to start without
// them, exit 2) and the plan is checked against them before anything moves (exit 2 naming the
// experiment and the limit); zero voltages between experiments, on a stop, on an emergency stop
// (estop, std_msgs/Bool true), when the odometry leaves the area (a square of side ~area centred
// on the pose at the start), when a wheel turns faster than 1.5 x ~max_wheel_speed, when the
// encoder reads or the odometry stop arriving for ~timeout wall seconds, and on SIGINT/SIGTERM.
// A stopped plan keeps the logs of the experiments it finished and writes no manifest.
//
// Topics: in  wheel_ticks (std_msgs/Int64MultiArray: encoder ticks of the last period, one per
//             wheel: the sample clock), odom (nav_msgs/Odometry), estop (std_msgs/Bool),
//             vbatt (std_msgs/Float64 [V], optional: else the robot's supply voltage)
//         out wheel_voltages (std_msgs/Float64MultiArray [V]), ~state (std_msgs/String, latched:
//             waiting, playing i/n: ..., done, stopped: why).
// Parameters: ~plan, ~robot (omnitune-robot/1: wheels, encoder, PWM, supply; default the built-in
// 5DPO robot), ~output (folder for the logs and dataset.yaml), the limits above, ~timeout
// (default 0.5 s), ~exit_when_done (default true).

#include <ros/ros.h>

#include <csignal>

namespace omnitune::ros1 {

/// True when the node was started in plan mode (~plan set).
[[nodiscard]] bool PlanModeRequested(ros::NodeHandle& pnh);

/// Plays the plan until it is done (returns 0), stopped (1), or `stop` is set (zero voltages
/// published first). Throws std::invalid_argument for bad or missing parameters, a plan outside
/// its limits, or an output folder it cannot write.
int PlayPlan(ros::NodeHandle& nh, ros::NodeHandle& pnh, const volatile std::sig_atomic_t& stop);

}  // namespace omnitune::ros1
