// omnitune ident DATASET.yaml [-o models.json]: first-order step-response identification.
#include <cmath>
#include <memory>
#include <string>

#include "common.h"
#include "omnitune/workflow/steps.h"

namespace omnitune::app {

void RegisterIdent(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("ident", "Fit first-order models (K, tau, L) to the step responses of a dataset");
  struct Opts : IdentStepOptions {
    std::string output = "models.json";
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("dataset", o->manifest, "Dataset manifest (omnitune-dataset/1 YAML)")->required();
  auto* output = sub->add_option("-o,--output", o->output,
                                 "Output models file (omnitune-models/1 JSON); without -o an existing models.json is "
                                 "not replaced");
  sub->add_option("--dead-time", o->dead_time, "Fit the dead time L, or fix it to zero (the paper's model)")
      ->check(CLI::IsMember({"fit", "zero"}));
  sub->add_option("--wheel-rule", o->wheel_rule,
                  "Wheel model: paper (mean over motions of per-motion means), mean or median (pooled)")
      ->check(CLI::IsMember({"paper", "mean", "median"}));
  sub->add_option("--body-rule", o->body_rule, "Body model per motion: paper (median), mean or median")
      ->check(CLI::IsMember({"paper", "mean", "median"}));
  sub->add_option("--input-limit", o->input_limit,
                  "Input magnitude at which a step counts as saturated, in the input channel's unit (V, or PWM "
                  "counts; 0: no check)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            double v = -1.0;
            try {
              std::size_t used = 0;
              v = std::stod(text, &used);
              if (used != text.size()) v = -1.0;
            } catch (const std::exception&) {
              v = -1.0;
            }
            return std::isfinite(v) && v >= 0.0 ? "" : "found '" + text + "', expected a number >= 0";
          },
          "NUMBER >= 0"));
  sub->add_option("--glitches", o->glitches,
                  "Dropped/doubled encoder samples: conserve (late reads, counts add up: keep all), "
                  "reject (excess reads: drop samples off the model), auto (decide per segment)")
      ->check(CLI::IsMember({"auto", "conserve", "reject"}));
  sub->add_option("--plots", o->plots, "Folder for the overview pages of the step segments (PNG, 11 segments a page)");
  sub->add_flag("--plots-segments", o->plot_segments,
                "With --plots: also one larger page per segment (segment_NNN.png)");
  reg.Add(sub, [o, &reg, output]() -> int {
    RefuseImplicitOverwrite(*output, o->output);
    RefuseOutputOverInput(o->output, {{"dataset", o->manifest}});
    const IdentStepResult r = RunIdentStep(*o, reg.global);
    PrintIdent(r, reg.global);
    return FinishIdent(r, o->manifest, o->output, reg.global);
  });
}

}  // namespace omnitune::app
