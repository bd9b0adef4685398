#pragma once
// omnitune fleet: ident and deadzone per robot, the fleet's spread, robots outside its usual
// range (robust z on median and MAD), and drift against a previous report; sharded like any
// job of shards.h.

#include <string>
#include <vector>

#include "omnitune/workflow/context.h"
#include "omnitune/workflow/shards.h"

namespace omnitune::workflow {

struct FleetOptions {
  std::vector<std::string> datasets;  ///< manifests, one per robot (named by their folder)
  std::string fleet;                  ///< a fleet list (omnitune-fleet-list/1), or ""
  std::string output, previous, dead_time = "fit";
  double z_max = 3.5, min_relative = 0.1, drift = 0.2;
  int jobs = 0;
  ShardOptions shard;
};

/// The fleet report (omnitune-fleet/1), a shard of it, or the Slurm scripts; the exit code.
int RunFleet(const FleetOptions& o, const GlobalOptions& g);

}  // namespace omnitune::workflow
