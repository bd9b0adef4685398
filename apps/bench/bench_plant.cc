// Benchmarks of omnitune::plant.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "omnitune/control/pose_controller.h"
#include "omnitune/control/trajectory.h"
#include "omnitune/control/wheel_pi.h"
#include "omnitune/plant/plan.h"
#include "omnitune/plant/plant.h"

namespace {

using namespace omnitune;

// A circle of radius 1 m at 0.5 m/s with a slowly turning heading, one point every 0.04 s.
control::Trajectory Circle(double seconds) {
  control::Trajectory t;
  t.dt = 0.04;
  const int n = static_cast<int>(seconds / t.dt);
  for (int k = 0; k < n; ++k) {
    const double a = 0.5 * k * t.dt;  // [rad] along the circle (0.5 m/s on r = 1 m)
    t.poses.push_back({std::cos(a) - 1.0, std::sin(a), 0.2 * a});
  }
  return t;
}

// One simulated second of the closed loop in the Bullet plant: the 2 ms physics step, the wheel PI (with
// dead-zone compensation) at 100 Hz on the encoder counts, the pose controller (PD + full
// feed-forward, M = 8, the paper's gains) at 25 Hz following a circle.
void BM_SimulateSecond(benchmark::State& state) {
  const plant::RobotDescription robot = plant::Default5dpoRobot();
  auto sim = plant::MakeBulletPlant(robot, 1);
  std::vector<control::WheelPi> pis;
  for (int i = 0; i < 3; ++i) pis.emplace_back(plant::PaperWheelPi());
  control::PoseControllerParams pp;
  pp.period = 0.04;
  pp.v = {1.0, 0.1212, 5.4176, 0.0745};
  pp.vn = {1.0, 0.1057, 4.7225, 0.0473};
  pp.w = {1.0, 0.0908, 4.0598, 0.0128};
  pp.window = 8;
  pp.kinematics = robot.KinematicsParams();
  control::PoseController pose(pp);
  const control::Trajectory circle = Circle(600.0);
  pose.Start(circle, 0.0);
  const double ticks_to_speed =
      2.0 * control::kPi / robot.TicksPerWheelRev() / robot.sample_period;
  std::array<std::int64_t, control::kMaxWheels> last{};
  control::WheelVector ref = control::WheelVector::Zero(3), volts(3);
  double t = 0.0;
  for (auto _ : state) {
    for (int k = 0; k < 100; ++k) {  // 100 wheel-PI periods of 10 ms
      const plant::PlantState& s = sim->state();
      if (k % 4 == 0) {
        const control::PoseControlCommand cmd =
            pose.Update({s.pose_W.x, s.pose_W.y, s.pose_W.theta}, t);
        ref = cmd.wheel_speeds;
      }
      for (int i = 0; i < 3; ++i) {
        const auto idx = static_cast<std::size_t>(i);
        const double measured =
            static_cast<double>(s.encoder_ticks[idx] - last[idx]) * ticks_to_speed;
        last[idx] = s.encoder_ticks[idx];
        volts[i] = pis[idx].Update(ref[i], measured).voltage;
      }
      sim->Step(volts, robot.sample_period);  // five physics steps of 2 ms
      t += robot.sample_period;
    }
    benchmark::DoNotOptimize(sim->state().pose_W.x);
  }
  state.counters["real_time_factor"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulateSecond)->Unit(benchmark::kMillisecond);

// One physics step of the Bullet plant (moving robot).
void BM_BulletPhysicsStep(benchmark::State& state) {
  const plant::RobotDescription robot = plant::Default5dpoRobot();
  auto sim = plant::MakeBulletPlant(robot, 1);
  control::WheelVector u(3);
  u << 5.0, -4.0, 2.0;
  sim->Step(u, 1.0);
  for (auto _ : state) {
    sim->Step(u, robot.physics_step);
    benchmark::DoNotOptimize(sim->state().pose_W.x);
  }
}
BENCHMARK(BM_BulletPhysicsStep)->Unit(benchmark::kMicrosecond);

}  // namespace
