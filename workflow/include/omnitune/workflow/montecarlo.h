#pragma once
// validate --samples: Monte-Carlo validation over the identified spread, whole, in shards or
// on Slurm (shards.h), and the replay of one sample.

#include <cstdint>
#include <string>
#include <vector>

#include "omnitune/evaluation/monte_carlo.h"
#include "omnitune/evaluation/validation.h"
#include "omnitune/plant/robot.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/workflow/context.h"
#include "omnitune/workflow/shards.h"

namespace omnitune::workflow {

/// The options of validate --samples.
struct MonteCarloFlags {
  std::size_t samples = 0;
  std::string models, deadzone;
  double floor_friction_spread = 0.1;
  double loop_spread = 0.2;
  double horizon = 0.0;
  double min_pass_share = 0.95;
  std::size_t keep_worst = 5;
  long replay = -1;
  std::string write_robot;
  ShardOptions shard;
};

/// What validate already loaded.
struct MonteCarloJob {
  std::string controller_path, robot_path, plant, feedforward, output;
  std::vector<std::string> trajectories;
  std::vector<double> speeds;
  std::uint64_t seed = 1;
  int jobs = 0;
  double max_distance = 0.25, max_e_h = 0.0;
  tuning::ControllerConfig config;
  plant::RobotDescription robot;
  std::vector<evaluation::ValidationCase> cases;
  evaluation::ValidationOptions options;
};

/// validate --samples N: the whole run, a shard, a replay, or the Slurm scripts; the exit code.
int RunMonteCarloValidate(const GlobalOptions& g, const MonteCarloFlags& flags, MonteCarloJob job);

/// Cuts every case's reference to the first `horizon` seconds at its speed (0: whole).
void ApplyHorizon(std::vector<evaluation::ValidationCase>& cases, double horizon);

/// The spread flags of a Monte-Carlo draw (validate --samples, autotune --draws): exit 2 for
/// --floor-friction-spread or --loop-spread outside [0, 1].
void CheckSpreadFlags(double floor_friction_spread, double loop_spread);
/// The plant spread from ident's models (and deadzone's document when `deadzone` is not empty),
/// each file checked and named.
[[nodiscard]] evaluation::PlantSpread ReadPlantSpread(const std::string& models, const std::string& deadzone,
                                                      double floor_friction_spread, double loop_spread);

}  // namespace omnitune::workflow
