// omnitune ident DATASET.yaml [-o models.json]: first-order step-response identification.
#include <iostream>

#include "common.h"
#include "omnitune/ident/models.h"
#include "omnitune/ident/plot.h"

namespace omnitune::app {

void RegisterIdent(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("ident", "Fit first-order models (K, tau, L) to the step responses of a dataset");
  struct Opts {
    std::string manifest, output = "models.json", dead_time = "fit", wheel_rule = "paper",
                          body_rule = "paper", plots, glitches = "auto";
    double input_limit = 0.0;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("dataset", o->manifest, "Dataset manifest (omnitune-dataset/1 YAML)")->required();
  sub->add_option("-o,--output", o->output, "Output models file (omnitune-models/1 JSON)");
  sub->add_option("--dead-time", o->dead_time, "Fit the dead time L, or fix it to zero (the paper's model)")
      ->check(CLI::IsMember({"fit", "zero"}));
  sub->add_option("--wheel-rule", o->wheel_rule,
                  "Wheel model: paper (mean over motions of per-motion means), mean or median (pooled)")
      ->check(CLI::IsMember({"paper", "mean", "median"}));
  sub->add_option("--body-rule", o->body_rule, "Body model per motion: paper (median), mean or median")
      ->check(CLI::IsMember({"paper", "mean", "median"}));
  sub->add_option("--input-limit", o->input_limit,
                  "Input magnitude at which a step counts as saturated (0: no check)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--glitches", o->glitches,
                  "Dropped/doubled encoder samples: conserve (late reads, counts add up: keep all), "
                  "reject (excess reads: drop samples off the model), auto (decide per segment)")
      ->check(CLI::IsMember({"auto", "conserve", "reject"}));
  sub->add_option("--plots", o->plots, "Folder for one plot per segment and an overview (PNG)");
  reg.Add(sub, [o, &reg]() -> int {
    if (!o->plots.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(o->plots, ec);
      if (ec || !std::filesystem::is_directory(o->plots)) {
        throw std::invalid_argument("--plots: cannot create folder '" + o->plots + "': " + ec.message());
      }
    }
    const LoadedDataset data = LoadDataset(o->manifest, reg.global);
    ident::IdentOptions options;
    options.fit.fit_dead_time = o->dead_time == "fit";
    options.wheel_rule = *ident::ParseModelRule(o->wheel_rule);
    options.body_rule = *ident::ParseModelRule(o->body_rule);
    options.segment.input_limit = o->input_limit;
    options.fit.glitches = *ident::ParseGlitchModel(o->glitches);
    const ident::IdentReport report = ident::Identify(data.dataset, data.logs, options);
    for (const auto& note : report.notes) Note(reg.global, note);
    const std::string doc = ident::ModelsJson(report, data.dataset);
    if (reg.global.json) {
      std::cout << doc;
    } else {
      std::cout << ident::ModelsTable(report);
    }
    if (!o->plots.empty()) {
      const auto files = ident::PlotSegments(report, o->plots);
      Note(reg.global, "wrote " + std::to_string(files.size()) + " plots to " + o->plots);
    }
    if (report.segments.empty()) {
      std::cerr << "omnitune ident: no step found in the input channels of " << o->manifest << '\n';
      return kExitRejected;
    }
    if (report.valid_count() == 0) {
      std::cerr << "omnitune ident: no valid step segment (" << report.segments.size()
                << " found, none valid); " << o->output << " not written\n";
      return kExitRejected;
    }
    WriteFileAtomic(o->output, doc);
    Note(reg.global, "wrote " + o->output + " (" + std::to_string(report.valid_count()) + " of " +
                         std::to_string(report.segments.size()) + " segments valid)");
    return kExitOk;
  });
}

}  // namespace omnitune::app
