// A robot runtime linking only omnitune::control and omnitune::trajectory: kinematics, the wheel
// PI, the pose controller and a reference shape through the installed package.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "omnitune/control/kinematics.h"
#include "omnitune/control/pose_controller.h"
#include "omnitune/control/runtime_file.h"
#include "omnitune/control/wheel_pi.h"
#include "omnitune/trajectory/reference.h"

int main() {
  namespace oc = omnitune::control;
  const oc::OmniKinematics kin(oc::OmniKinematicsParams::Omni3(0.191367, 0.098566));
  const auto speeds = kin.WheelSpeeds({0.5, 0.0, 0.0});
  const auto body = kin.BodyFromWheels(speeds);
  std::printf("v = %.6f\n", body.v);
  if (std::abs(body.v - 0.5) > 1e-12) return 1;

  // The paper's wheel PI (eq. 5 gains) with the dead-zone compensation of Algorithm 1.
  oc::WheelPiParams pi_params;
  pi_params.Kc = 0.5480;
  pi_params.Ti = 0.2087;
  pi_params.dead_zone = {1.3030, 0.5212};
  oc::WheelPi pi(pi_params);
  const oc::WheelPiCommand cmd = pi.Update(10.0, 0.0);
  // e = 10: I = 0.548 * 0.01 / 0.2087 * 10, V_mot = 5.48 + I, V = V_mot - Vd + V0.
  const double expected = 5.48 + 0.548 * 0.01 / 0.2087 * 10.0 - 0.5212 + 1.3030;
  std::printf("V = %.6f (expected %.6f), pwm = %d\n", cmd.voltage, expected,
              oc::VoltageToPwm(cmd.voltage, 24.0));
  if (std::abs(cmd.voltage - expected) > 1e-9 || cmd.saturated) return 1;

  // A pose controller on a straight line: the feed-forward gives the line's speed.
  oc::PoseControllerParams pose;
  pose.v = {1.0, 0.1212, 5.4176, 0.0745};
  pose.vn = {1.0, 0.1057, 4.7225, 0.0473};
  pose.w = {1.0, 0.0908, 4.0598, 0.0128};
  pose.kinematics = oc::OmniKinematicsParams::Omni3(0.191367, 0.098566);
  oc::PoseController controller(pose);
  oc::Trajectory line;
  for (int k = 0; k < 50; ++k) line.poses.push_back({0.04 * k, 0.0, 0.0});
  controller.Start(line, 0.0);
  const oc::PoseControlCommand c = controller.Update({0.4, 0.0, 0.0}, 0.4);
  std::printf("body v = %.6f\n", c.body.v);
  if (std::abs(c.body.v - 1.0) > 1e-9) return 1;

  // The runtime's own configuration: a ROS 2 parameter file written and loaded back by the
  // installed library, the controllers built through its one mapping.
  oc::RuntimeConfig rc;
  rc.robot.wheel_angles_deg = {-60.0, 60.0, 180.0};
  rc.robot.wheel_distance = {0.191367, 0.191367, 0.191367};
  rc.robot.wheel_diameter = {0.098566, 0.098566, 0.098566};
  rc.robot.wheel_signs = {-1.0, -1.0, -1.0};
  rc.wheel_pi.Kc = 0.5480, rc.wheel_pi.Ti = 0.2087, rc.dead_zone.V0 = 1.3030, rc.dead_zone.Vd = 0.5212, rc.wheel_pi.L = 5e-05;
  rc.pose.axes[0] = {1.0, 0.1212, 5.4176, 0.0745};
  rc.pose.axes[1] = {1.0, 0.1057, 4.7225, 0.0473};
  rc.pose.axes[2] = {1.0, 0.0908, 4.0598, 0.0128};
  rc.feedforward.window_sizes = {{0.5, 5}, {1.0, 10}};
  {
    std::ofstream out("omni_controller.yaml");
    out << oc::WriteRuntimeRos2(rc);
  }
  const oc::RuntimeConfig loaded = oc::LoadRuntimeConfig("omni_controller.yaml");
  if (loaded.wheel_pi.L != 5e-05 || loaded.wheel_pi.Kc != rc.wheel_pi.Kc || oc::WindowForSpeed(loaded, 1.0) != 10) return 1;
  oc::WheelPi loaded_pi(oc::WheelPiParamsFrom(loaded));
  if (loaded_pi.Update(10.0, 0.0).voltage != cmd.voltage) return 1;
  oc::PoseController loaded_pose(oc::PoseParamsFrom(loaded, oc::WindowForSpeed(loaded, 1.0)));
  loaded_pose.Start(line, 0.0);
  std::printf("loaded: body v = %.6f\n", loaded_pose.Update({0.4, 0.0, 0.0}, 0.4).body.v);
  try {
    std::ofstream("bad.yaml") << "omni:\n  wheel_pi:\n    Kc: '0.5'\n";
    (void)oc::LoadRuntimeConfig("bad.yaml");
    return 1;
  } catch (const std::invalid_argument& e) {
    std::printf("bad file: %s\n", e.what());
  }
  const auto square = omnitune::trajectory::GenerateReferenceTrajectory(
      omnitune::trajectory::ParseReferenceShape("square"));
  std::printf("square: %zu poses, last at (%.3f, %.3f)\n", square.size(), square.back().x, square.back().y);
  if (square.size() < 100 || std::abs(square.back().x) > 1e-9 || std::abs(square.back().y) > 1e-9) return 1;
  return 0;
}
