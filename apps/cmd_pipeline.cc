// omnitune pipeline DATASET.yaml -o OUTDIR: ident, deadzone, tune, validate, export, report.
#include "common.h"

namespace omnitune::app {

void RegisterPipeline(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("pipeline", "Run ident, deadzone, tune, validate and export in one go");
  struct Opts {
    std::string manifest, output;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("dataset", o->manifest, "Dataset manifest (omnitune-dataset/1 YAML)")->required();
  sub->add_option("-o,--output", o->output, "Output folder")->required();
  reg.Add(sub, [o, &reg]() -> int {
    (void)LoadDataset(o->manifest, reg.global);
    throw NotBuiltError("the pipeline needs ident, tuning and the plant, which are not built yet");
  });
}

}  // namespace omnitune::app
