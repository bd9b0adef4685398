// omnitune deadzone DATASET.yaml [-o deadzone.json]: dead-zone analysis of staircase logs.
#include "common.h"

namespace omnitune::app {

void RegisterDeadzone(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("deadzone", "Dead-zone statistics and compensation parameters from staircase experiments");
  struct Opts {
    std::string manifest, output = "deadzone.json";
    double v0_ratio = 0.8, reduction = 0.6;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("dataset", o->manifest, "Dataset manifest (omnitune-dataset/1 YAML)")->required();
  sub->add_option("-o,--output", o->output, "Output file (omnitune-deadzone/1 JSON)");
  sub->add_option("--v0-ratio", o->v0_ratio, "V0 = ratio x the smallest per-motion median dead zone");
  sub->add_option("--reduction", o->reduction, "Vd = V0 x (1 - reduction)");
  reg.Add(sub, [o, &reg]() -> int {
    (void)LoadDataset(o->manifest, reg.global);
    throw NotBuiltError("dead-zone analysis is not built yet (issue 4)");
  });
}

}  // namespace omnitune::app
