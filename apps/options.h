#pragma once
// The options of the steps as CLI11 definitions (options.cc), shared by the subcommands and by
// the pipeline's --tune-args and --validate-args.

#include <CLI/CLI.hpp>

#include "common.h"
#include "omnitune/workflow/montecarlo.h"
#include "omnitune/workflow/shards.h"
#include "omnitune/workflow/steps.h"

namespace omnitune::app {

/// The options of `tune` except --models, --deadzone and -o; the caller sets
/// wheel_period_given from the returned option after parsing.
CLI::Option* AddTuneOptions(CLI::App* sub, TuneStepOptions& o);
/// The options of RunOptions except --controller and --robot (`with_files` adds them).
void AddRunOptions(CLI::App* sub, RunOptions& o, bool with_files = true);
/// The options of `validate` without the Monte-Carlo ones and without -o.
void AddValidateOptions(CLI::App* sub, ValidateStepOptions& o);
/// --shard, --slurm and their companions.
void AddShardOptions(CLI::App* sub, ShardOptions& o);
/// The options of validate --samples (with the shard options).
void AddMonteCarloOptions(CLI::App* sub, MonteCarloFlags& o);
/// The dataset, controller, robot, plant and workers of calibrate and predict.
void AddReplayOptions(CLI::App* sub, ReplayCli& o);

}  // namespace omnitune::app
