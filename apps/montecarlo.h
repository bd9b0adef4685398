#pragma once
// validate --samples (Monte-Carlo), its shards, the Slurm job scripts and `omnitune merge`.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "common.h"
#include "omnitune/plant/robot.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/evaluation/validation.h"

namespace omnitune::app {

/// Options of a job that can be split into shards and sent to Slurm.
struct ShardOptions {
  std::string shard;        ///< "i/n": run shard i of n, write a shard document
  std::string slurm;        ///< folder for the job scripts and shards (--slurm)
  std::size_t shards = 0;   ///< number of shards (array tasks) with --slurm / --local-shards
  bool submit = false;      ///< submit with sbatch (else print the commands)
  bool local = false;       ///< run the shards here, one after the other, then merge
  int slurm_cpus = 1;       ///< --cpus-per-task of each array task
  std::vector<std::string> sbatch_options;  ///< extra "#SBATCH --<option>" lines
  std::vector<std::string> prologue;        ///< shell lines before the task (module load ...)
};
void AddShardOptions(CLI::App* sub, ShardOptions& o);

/// Parses "i/n" (0 <= i < n); throws std::invalid_argument naming --shard.
void ParseShard(const std::string& text, std::size_t* index, std::size_t* count);

/// Writes the Slurm array and merge scripts for `command` (argv of the whole job, without
/// the shard options) into o.slurm, and submits them or prints how to. Returns the exit code.
int WriteSlurmJob(const GlobalOptions& g, const ShardOptions& o, std::size_t shards,
                  const std::vector<std::string>& command, const std::string& output);

/// argv without the options that select shards, Slurm, workers and the output.
[[nodiscard]] std::vector<std::string> JobCommand(const std::vector<std::string>& argv);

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
void AddMonteCarloOptions(CLI::App* sub, MonteCarloFlags& o);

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

/// validate --samples N: the whole run, a shard, a replay, or the Slurm scripts.
int RunMonteCarloValidate(const Registry& reg, const MonteCarloFlags& flags, MonteCarloJob job);

/// Cuts every case's reference to the first `horizon` seconds at its speed (0: whole).
void ApplyHorizon(std::vector<evaluation::ValidationCase>& cases, double horizon);

/// The Monte-Carlo document from its header and its runs (the records of every sample in
/// order); the same function serves the single run and `merge`.
[[nodiscard]] nlohmann::json MonteCarloDocument(const nlohmann::json& header, const nlohmann::json& runs,
                                                std::size_t keep_worst);

/// Fleet: the document from its header and its robots (the same for a whole run and merge).
[[nodiscard]] nlohmann::json FleetDocument(const nlohmann::json& header, const nlohmann::json& robots);

}  // namespace omnitune::app
