// Cost of one Monte-Carlo validation sample: the draw, its robot, and the whole closed-loop run
// in the Bullet plant (what validate --samples runs N times, and each Slurm array task runs
// N / shards times).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "omnitune/plant/robot.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/evaluation/monte_carlo.h"
#include "omnitune/trajectory/reference.h"

namespace omnitune {
namespace {

// The controller of the interface contract's example (the paper's gains).
tuning::ControllerConfig PaperController() {
  const auto path = std::filesystem::temp_directory_path() / "omnitune_bench_mc_controller.yaml";
  {
    std::ofstream f(path);
    f << "format: omnitune-controller/1\n"
         "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n"
         "wheel_pi: {K: 2.7374, tau: 0.2087, L: 0.0, tau_cl: 0.1392, Kc: 0.5480, Ti: 0.2087, period: 0.01, v_max: 24.0}\n"
         "dead_zone: {V0: 1.3030, Vd: 0.5212}\n"
         "pose:\n  period: 0.04\n  settling_time: 0.7\n"
         "  v: {K: 1.0, tau: 0.1212, Kc: 5.4176, Td: 0.0745}\n"
         "  vn: {K: 1.0, tau: 0.1057, Kc: 4.7225, Td: 0.0473}\n"
         "  w: {K: 1.0, tau: 0.0908, Kc: 4.0598, Td: 0.0128}\n"
         "feedforward: {mode: full, time_window: 0.40}\n";
  }
  tuning::ControllerConfig c = tuning::ReadControllerConfig(path.string());
  std::filesystem::remove(path);
  return c;
}

// Arg 0: the square at 1 m/s, whole (about 10 s of robot time); arg 1: its first 1.0 s (the
// Slurm CI test's runs).
void BM_MonteCarloSample(benchmark::State& state) {
  const tuning::ControllerConfig config = PaperController();
  const plant::RobotDescription robot = plant::Default5dpoRobot();
  evaluation::MonteCarloOptions o;
  o.samples = 1u << 30;
  o.spread.K = 0.02;
  o.spread.tau = 0.05;
  o.spread.L = 0.003;
  o.spread.dead_zone = 0.04;
  o.spread.floor_friction = 0.1;
  o.spread.latency = 0.2;
  evaluation::ValidationCase c;
  c.shape = trajectory::ReferenceShape::kSquare;
  c.speed = 1.0;
  if (state.range(0) == 1) {
    c.reference = trajectory::GenerateReferenceTrajectory(c.shape);
    c.reference.resize(26);  // 1.0 s at 1 m/s, a pose every 0.04 m
  }
  o.cases = {c};
  std::size_t i = 0;
  double simulated = 0.0;
  for (auto _ : state) {
    const evaluation::MonteCarloSample s = evaluation::RunMonteCarloSample(config, robot, o, i++);
    simulated += s.result.duration;
    benchmark::DoNotOptimize(s.result.metrics.e_h);
  }
  state.counters["robot_s_per_run"] = simulated / static_cast<double>(state.iterations());
}
BENCHMARK(BM_MonteCarloSample)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace omnitune
