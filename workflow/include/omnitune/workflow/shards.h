#pragma once
// Jobs split into shards: one shard run here (--shard i/n), all of them as a Slurm job array with
// a dependent merge job (--slurm), or all of them here one after the other (--local-shards); and
// `omnitune merge`, which joins the shard documents of any kind of sharded job (validate
// --samples, fleet) into the document the whole job would have written.

#include <cstddef>
#include <string>
#include <vector>

#include "omnitune/workflow/context.h"

namespace omnitune::workflow {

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

/// Parses "i/n" (0 <= i < n); throws std::invalid_argument naming --shard.
void ParseShard(const std::string& text, std::size_t* index, std::size_t* count);

/// Writes the Slurm array and merge scripts for `command` (argv of the whole job, without
/// the shard options) into o.slurm, and submits them or prints how to. Returns the exit code.
int WriteSlurmJob(const GlobalOptions& g, const ShardOptions& o, std::size_t shards,
                  const std::vector<std::string>& command, const std::string& output);

/// argv without the options that select shards, Slurm, workers and the output.
[[nodiscard]] std::vector<std::string> JobCommand(const std::vector<std::string>& argv);

/// omnitune merge: checks the shard documents (one kind, one job, every shard once, every item
/// well formed) and writes the whole job's document to `output` (when given). Returns 0.
int RunMerge(const std::vector<std::string>& shards, const std::string& output, const GlobalOptions& g);

}  // namespace omnitune::workflow
