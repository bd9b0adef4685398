// omnitune deadzone [DATASET.yaml] [--table trials.csv] [-o deadzone.json]: dead-zone trials,
// their statistics per motion (paper Table 2) and the compensation block's V0 and Vd.
#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>

#include "omnitune/workflow/context.h"
#include "omnitune/workflow/steps.h"
#include "omnitune/ident/deadzone.h"
#include "omnitune/ident/deadzone_json.h"
#include "json_io.h"
#include "omnitune/ident/deadzone_plot.h"
#include "omnitune/ident/deadzone_table.h"

namespace omnitune::workflow {

namespace {

// Runs a Validate() and names the command-line option in its message.
template <typename T>
void ValidateOption(const T& options, const std::string& what) {
  try {
    options.Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(what + ": " + e.what());
  }
}

void PrintTables(const nlohmann::json& doc) {
  std::cout << "dead-zone trials [V]\n";
  std::cout << fmt::format("  {:>3} {:<6} {:<40} {:<8} {:>10} {:>10}  {}\n", "#", "motion", "file",
                           "channel", "dead zone", "breakaway", "notes");
  std::size_t row = 0;
  for (const auto& t : doc["trials"]) {
    const std::string dz =
        t["dead_zone"].is_number() ? fmt::format("{:.4f}", t["dead_zone"].get<double>()) : "-";
    const std::string ba =
        t["breakaway"].is_number() ? fmt::format("{:.4f}", t["breakaway"].get<double>()) : "-";
    std::string notes;
    if (!t["valid"].get<bool>()) {
      notes = "INVALID: " + t["reason"].get<std::string>();
    } else if (t.contains("notes")) {
      notes = t["notes"].get<std::string>();
    }
    std::string file = t["file"].get<std::string>();
    if (t["source"] == "table") file += ":" + std::to_string(t["line"].get<std::size_t>());
    if (file.size() > 40) file = "..." + file.substr(file.size() - 37);
    std::cout << fmt::format("  {:>3} {:<6} {:<40} {:<8} {:>10} {:>10}  {}\n", row++,
                             t["motion"].get<std::string>(), file, t["channel"].get<std::string>(),
                             dz, ba, notes);
  }
  std::cout << "\nstatistics per motion [V] (paper Table 2)\n";
  std::cout << fmt::format("  {:<6} {:>3} {:>8} {:>8} {:>8} {:>8} {:>8}\n", "motion", "n", "mean",
                           "std", "median", "min", "max");
  for (const auto& [motion, s] : doc["statistics"].items()) {
    std::cout << fmt::format("  {:<6} {:>3} {:>8.4f} {:>8.4f} {:>8.4f} {:>8.4f} {:>8.4f}\n", motion,
                             s["n"].get<std::size_t>(), s["mean"].get<double>(),
                             s["std"].get<double>(), s["median"].get<double>(),
                             s["min"].get<double>(), s["max"].get<double>());
  }
  if (doc.contains("compensation")) {
    const auto& c = doc["compensation"];
    std::cout << fmt::format(
        "\ncompensation (paper Algorithm 1)\n  V0 = {} x {:.4f} V (median of {}) = {:.4f} V\n"
        "  Vd = V0 x (1 - {}) = {:.4f} V\n",
        c["v0_ratio"].get<double>(), c["median"].get<double>(), c["from_motion"].get<std::string>(),
        c["V0"].get<double>(), c["reduction"].get<double>(), c["Vd"].get<double>());
  }
}

}  // namespace

DeadzoneStepResult RunDeadzoneStep(const DeadzoneStepOptions& o, const GlobalOptions& g) {
  ValidateOption(o.compensation, "--v0-ratio/--reduction");
  ValidateOption(o.analysis, "--settle-time/--min-hold/--level-tolerance/--noise-sigmas");
  if (o.manifest.empty() && o.table.empty()) {
    throw std::invalid_argument("give a dataset manifest, a --table of hand-read trials, or both");
  }
  DeadzoneStepResult out;
  ident::DeadzoneDocument& document = out.document;
  document.compensation_options = o.compensation;
  std::vector<std::pair<std::string, double>> dead_zones;
  std::vector<std::string>& failures = out.failures;

  if (!o.manifest.empty()) {
    const ident::Dataset dataset = ident::LoadManifest(o.manifest);
    if (!o.plots.empty()) MakePlotsFolder(o.plots);
    std::size_t n = 0;
    std::vector<evaluation::FigureFile>& plots = out.figures;
    for (const auto& x : dataset.experiments) {
      if (x.kind != ident::ExperimentKind::kDeadzone) continue;
      ++n;
      const ident::TimeSeries log = ident::LoadExperiment(dataset, x);
      Note(g, "loaded " + x.file + " (" + std::to_string(log.size()) + " samples)");
      const ident::DeadzoneTrialResult r =
          ident::AnalyseDeadzone(log, x.input, x.output, o.analysis);
      const std::string group = ident::DeadzoneGroup(x.has_motion, x.motion);
      document.logged.push_back({x, r});
      if (!o.plots.empty()) {
        // Numbered as the rows of the trials table (the trial's place among the dead-zone trials).
        const std::size_t row = n - 1;
        const std::string stem = std::filesystem::path(x.file).stem().string();
        const std::string png =
            (std::filesystem::path(o.plots) /
             fmt::format("deadzone_{:02}_{}_{}.png", row, group, stem))
                .string();
        const std::string title = fmt::format("trial {}: {} staircase, {}", row, group, x.file);
        ident::WriteDeadzonePlot(png, title, log, x.input, x.output, r);
        plots.push_back(
            {png, r.ok() ? fmt::format("Dead-zone trial {} ({} staircase, {}): top, the input voltages with the dead "
                                       "zone ({:.3f} V) and breakaway ({:.3f} V) read from {} for both signs; bottom, "
                                       "the wheel speeds with the at-rest band and each hold's verdict.",
                                       row, group, x.file, r.dead_zone, r.breakaway, r.channel)
                         : fmt::format("Dead-zone trial {} ({} staircase, {}): no dead zone read ({}).", row,
                                       group, x.file, r.message),
             ident::DeadzonePlots(title, log, x.input, x.output, r)});
      }
      if (r.ok()) {
        dead_zones.emplace_back(group, r.dead_zone);
      } else {
        failures.push_back(fmt::format("experiment {} ({}): {} [{}]", x.index, x.where, r.message,
                                       ident::ToString(r.status)));
      }
    }
    if (!plots.empty()) RecordFigures(g, plots, o.plots);
    if (n == 0 && o.table.empty()) {
      throw std::invalid_argument(
          o.manifest +
          ": experiments: no experiment of kind deadzone, expected at least one "
          "(or give --table)");
    }
  }
  if (!o.table.empty()) {
    RequireFile(o.table, "--table");
    document.table_file = o.table;
    document.table = ident::ReadDeadzoneTable(o.table);
    for (const auto& row : document.table) {
      dead_zones.emplace_back(control::AxisName(row.motion), row.voltage);
    }
  }

  document.statistics = ident::SummariseDeadzones(dead_zones);
  document.compensation = ident::ComputeCompensation(document.statistics, o.compensation);
  out.text = ident::DeadzoneJson(document);
  out.used = dead_zones.size();
  return out;
}

int FinishDeadzone(const DeadzoneStepResult& r, bool strict, const std::string& output, const GlobalOptions& g) {
  const ident::CompensationResult& comp = r.document.compensation;
  const std::vector<std::string>& failures = r.failures;
  const nlohmann::json doc = nlohmann::json::parse(r.text);
  if (g.json) {
    PrintJson(doc);
  } else {
    PrintTables(doc);
  }
  if (!failures.empty() && strict) {
    for (const auto& f : failures) std::cerr << "omnitune deadzone: " << f << '\n';
    std::cerr << "omnitune deadzone: " << failures.size() << " trial(s) gave no dead zone; " << Displayed(output)
              << " not written (without --strict they are left out of the statistics)\n";
    return kExitRejected;
  }
  // A degenerate trial (never at rest, never moving, no staircase) says nothing about the
  // dead zone: it is left out, named, and the others decide.
  for (const auto& f : failures) Warn("deadzone: trial left out: " + f);
  if (comp.status == ident::CompensationStatus::kNoTrials) {
    std::cerr << "omnitune deadzone: " << comp.message << "; " << Displayed(output) << " not written\n";
    return kExitRejected;
  }
  if (!failures.empty()) {
    Warn(fmt::format("deadzone: {} invalid trial(s) left out of the statistics, {} used", failures.size(), r.used));
  }
  if (comp.status == ident::CompensationStatus::kV0NotBelowAll) Warn(comp.message);
  WriteFileAtomic(output, r.text);
  Note(g, "wrote " + output);
  return kExitOk;
}

tuning::DeadzoneInput DeadzoneInputOf(const DeadzoneStepResult& r, const std::string& name) {
  tuning::DeadzoneInput in;
  in.path = name;
  in.V0 = r.document.compensation.V0;
  in.Vd = r.document.compensation.Vd;
  return in;
}


}  // namespace omnitune::workflow
