// Benchmarks of omnitune::control: one pose-control tick and one wheel-PI update.
#include <benchmark/benchmark.h>

#include <cmath>

#include "omnitune/control/pose_controller.h"
#include "omnitune/control/runtime_file.h"
#include "omnitune/control/wheel_pi.h"

namespace {

using omnitune::control::FeedForwardMode;
using omnitune::control::OmniKinematicsParams;
using omnitune::control::Pose;
using omnitune::control::ParseRuntimeConfig;
using omnitune::control::RuntimeConfig;
using omnitune::control::WriteRuntimeHeader;
using omnitune::control::WriteRuntimeJson;
using omnitune::control::WriteRuntimeRos2;
using omnitune::control::PoseControlCommand;
using omnitune::control::PoseController;
using omnitune::control::PoseControllerParams;
using omnitune::control::Trajectory;
using omnitune::control::WheelPi;
using omnitune::control::WheelPiCommand;
using omnitune::control::WheelPiParams;
using omnitune::control::WrapAngle;

// A 2 x 2 m square traversed at 0.04 m per point, heading varying: 200 points per lap, 5 laps.
Trajectory BenchTrajectory() {
  Trajectory t;
  for (int k = 0; k < 1000; ++k) {
    const int side = (k / 50) % 4;
    const double s = 0.04 * (k % 50);
    const double corners[4][2] = {{0.0, 0.0}, {2.0, 0.0}, {2.0, 2.0}, {0.0, 2.0}};
    const double dirs[4][2] = {{1.0, 0.0}, {0.0, 1.0}, {-1.0, 0.0}, {0.0, -1.0}};
    t.poses.push_back({corners[side][0] + s * dirs[side][0], corners[side][1] + s * dirs[side][1],
                       WrapAngle(0.5 * std::sin(0.02 * k))});
  }
  return t;
}

PoseControllerParams BenchParams(FeedForwardMode mode, int window) {
  PoseControllerParams p;
  p.period = 0.04;
  p.v = {1.019650, 0.121203, 5.31322, 0.0745};
  p.vn = {1.031418, 0.105652, 4.57866, 0.0473};
  p.w = {0.978735, 0.090826, 4.14804, 0.0128};
  p.feedforward = mode;
  p.window = window;
  p.kinematics = OmniKinematicsParams::Omni3(0.191367, 0.098566, -Eigen::Vector3d::Ones());
  return p;
}

// One full tick: reference interpolation, robot-frame error, PD, window derivatives over M
// points, feed-forward and kinematics. The time walks through the trajectory (and wraps) so the
// window, padding included, changes every tick.
void RunPoseBench(benchmark::State& state, FeedForwardMode mode) {
  const int window = static_cast<int>(state.range(0));
  PoseController pc(BenchParams(mode, window));
  const Trajectory trajectory = BenchTrajectory();
  pc.Start(trajectory, 0.0, 1.0);
  int k = 0;
  for (auto _ : state) {
    const double t = 0.04 * k;
    const Pose measured{0.001 * (k % 2000), 0.0005 * (k % 400), 0.001 * (k % 100)};
    PoseControlCommand c = pc.Update(measured, t);
    benchmark::DoNotOptimize(c);
    k = (k + 1) % 1100;  // 100 ticks past the end
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_PoseControllerUpdate(benchmark::State& state) {
  RunPoseBench(state, FeedForwardMode::kFull);
}
BENCHMARK(BM_PoseControllerUpdate)->Arg(3)->Arg(8)->Arg(16)->Arg(24);

void BM_PoseControllerUpdatePaper(benchmark::State& state) {
  RunPoseBench(state, FeedForwardMode::kPaper);
}
BENCHMARK(BM_PoseControllerUpdatePaper)->Arg(3)->Arg(8)->Arg(16)->Arg(24);

void BM_PoseControllerUpdateNoFeedForward(benchmark::State& state) {
  RunPoseBench(state, FeedForwardMode::kNone);
}
BENCHMARK(BM_PoseControllerUpdateNoFeedForward)->Arg(3);

// One wheel PI update: PI, dead-zone compensation, anti-windup, saturation and PWM conversion.
void BM_WheelPiUpdate(benchmark::State& state) {
  WheelPiParams p;
  p.Kc = 0.547957;
  p.Ti = 0.208736;
  p.period = 0.01;
  p.v_max = 24.0;
  p.dead_zone = {1.3030, 0.5212};
  WheelPi pi(p);
  int k = 0;
  for (auto _ : state) {
    const double reference = (k % 64 == 0) ? 0.0 : 20.0 * ((k / 8) % 5 - 2);
    const double measured = 0.05 * (k % 300) - 7.0;
    const WheelPiCommand c = pi.Update(reference, measured);
    int pwm = omnitune::control::VoltageToPwm(c.voltage, 24.5);
    benchmark::DoNotOptimize(pwm);
    benchmark::DoNotOptimize(c);
    k = (k + 1) % 4096;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_WheelPiUpdate);

// Start-up, not a tick: parsing an exported runtime file (0 ROS 2 YAML, 1 JSON, 2 C header) and
// building the controllers from it, as a robot does once.
void BM_LoadRuntimeConfig(benchmark::State& state) {
  RuntimeConfig c;
  c.robot.wheel_angles_deg = {-60.0, 60.0, 180.0};
  c.robot.wheel_distance = {0.191367, 0.191367, 0.191367};
  c.robot.wheel_diameter = {0.098566, 0.098566, 0.098566};
  c.robot.wheel_signs = {-1.0, -1.0, -1.0};
  c.wheel_pi.Kc = 0.5479568151580928, c.wheel_pi.Ti = 0.208736, c.dead_zone.V0 = 1.30304, c.dead_zone.Vd = 0.521216;
  c.pose.axes[0] = {1.0, 0.121203, 5.417627914340817, 0.07448476462029216};
  c.pose.axes[1] = {1.0, 0.105652, 4.722516970751021, 0.04731590407910485};
  c.pose.axes[2] = {1.0, 0.090826, 4.059812652722449, 0.01275060807677594};
  c.feedforward.window_sizes = {{0.5, 5}, {0.75, 8}, {1.0, 10}};
  const std::string text = state.range(0) == 0 ? WriteRuntimeRos2(c) : state.range(0) == 1 ? WriteRuntimeJson(c)
                                                                                             : WriteRuntimeHeader(c);
  const char* name = state.range(0) == 0 ? "p.yaml" : state.range(0) == 1 ? "p.json" : "p.h";
  for (auto _ : state) {
    RuntimeConfig loaded = ParseRuntimeConfig(text, name);
    PoseController pose(PoseParamsFrom(loaded, WindowForSpeed(loaded, 1.0)));
    WheelPi pi(WheelPiParamsFrom(loaded));
    benchmark::DoNotOptimize(pose.params().window);
    benchmark::DoNotOptimize(pi.params().Kc);
    benchmark::DoNotOptimize(loaded);
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(text.size()));
}
BENCHMARK(BM_LoadRuntimeConfig)->Arg(0)->Arg(1)->Arg(2);

}  // namespace
