// omnitune ident DATASET.yaml [-o models.json]: first-order step-response identification.
#include "common.h"

namespace omnitune::app {

void RegisterIdent(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("ident", "Fit first-order models (K, tau, L) to the step responses of a dataset");
  struct Opts {
    std::string manifest, output = "models.json", dead_time = "fit", wheel_rule = "paper",
                          body_rule = "paper";
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("dataset", o->manifest, "Dataset manifest (omnitune-dataset/1 YAML)")->required();
  sub->add_option("-o,--output", o->output, "Output models file (omnitune-models/1 JSON)");
  sub->add_option("--dead-time", o->dead_time, "Fit the dead time L, or fix it to zero (the paper's model)")
      ->check(CLI::IsMember({"fit", "zero"}));
  sub->add_option("--wheel-rule", o->wheel_rule, "Wheel model from the statistics")
      ->check(CLI::IsMember({"paper", "mean", "median"}));
  sub->add_option("--body-rule", o->body_rule, "Body model from the statistics")
      ->check(CLI::IsMember({"paper", "mean", "median"}));
  reg.Add(sub, [o, &reg]() -> int {
    (void)LoadDataset(o->manifest, reg.global);
    throw NotBuiltError("step-response identification is not built yet (issue 3)");
  });
}

}  // namespace omnitune::app
