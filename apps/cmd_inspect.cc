// omnitune inspect DATASET.yaml: what a manifest resolves to.
#include <memory>
#include <string>

#include "common.h"
#include "omnitune/workflow/commands.h"

namespace omnitune::app {

void RegisterInspect(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("inspect", "Show what a dataset manifest resolves to: experiments, rows, "
                                            "time span, sample rate, every channel and its range");
  auto manifest = std::make_shared<std::string>();
  sub->add_option("dataset", *manifest, "Dataset manifest (omnitune-dataset/1 YAML)")->required();
  auto brief = std::make_shared<bool>(false);
  sub->add_flag("-b,--brief", *brief, "One line per experiment (kind, motion, rows, time span, sample rate, file)");
  reg.Add(sub, [manifest, brief, &reg]() { return RunInspect(*manifest, *brief, reg.global); });
}

}  // namespace omnitune::app
