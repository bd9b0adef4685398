// omnitune check DATASET.yaml: whether the data can determine the models the chain needs.
#include <memory>

#include "common.h"
#include "omnitune/workflow/commands.h"

namespace omnitune::app {

void RegisterCheck(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("check", "Whether a dataset can determine the models the chain needs, per experiment "
                                          "and parameter, and what to record instead (exit 1 when it cannot)");
  auto o = std::make_shared<CheckOptions>();
  sub->add_option("dataset", o->manifest, "Dataset manifest (omnitune-dataset/1 YAML)")->required();
  sub->add_option("-o,--output", o->output, "The findings (omnitune-check/1 JSON)");
  sub->add_option("--min-snr", o->min_snr, "A step's size over the noise of its holds, at least")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e6));
  sub->add_option("--min-hold-taus", o->min_hold_taus, "A hold's length in time constants, at least")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 100.0));
  reg.Add(sub, [o, &reg]() -> int { return RunCheck(*o, reg.global); });
}

}  // namespace omnitune::app
