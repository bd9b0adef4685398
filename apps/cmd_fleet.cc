// omnitune fleet DATASETS... | --fleet fleet.yaml: ident and deadzone per robot, the fleet's
// spread, robots outside its usual range (robust z on median/MAD), drift against a previous report.
#include <memory>

#include "common.h"
#include "options.h"
#include "omnitune/workflow/fleet.h"

namespace omnitune::app {

void RegisterFleet(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("fleet", "Identify every robot of a fleet; its spread, outliers and drift");
  auto o = std::make_shared<FleetOptions>();
  sub->add_option("DATASETS", o->datasets, "Dataset manifests, one per robot (named by their folder)");
  sub->add_option("--fleet", o->fleet, "A fleet list (omnitune-fleet-list/1 YAML: robots: [{name, dataset}])");
  sub->add_option("-o,--output", o->output, "Fleet report (omnitune-fleet/1 JSON)");
  sub->add_option("--previous", o->previous, "A previous fleet report: drift of every robot against it");
  sub->add_option("--dead-time", o->dead_time, "ident --dead-time")->check(CLI::IsMember({"fit", "zero"}))->capture_default_str();
  sub->add_option("--z-max", o->z_max, "Outlier: |robust z| above this (z = (x - median) / (1.4826 MAD))")
      ->capture_default_str();
  sub->add_option("--min-relative", o->min_relative, "Outlier: and |x - median| above this share of the median")
      ->capture_default_str();
  sub->add_option("--drift", o->drift, "Drift: |relative change| against --previous above this")->capture_default_str();
  sub->add_option("-j,--jobs", o->jobs, "Robots identified in parallel (0: every core); results do not depend on it")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxJobs));
  AddShardOptions(sub, o->shard);
  reg.Add(sub, [o, &reg]() -> int { return RunFleet(*o, reg.global); });
}

}  // namespace omnitune::app
