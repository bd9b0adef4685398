// omnitune inspect DATASET.yaml: what a manifest resolves to.
#include <fmt/format.h>

#include <algorithm>
#include <exception>
#include <iostream>
#include <numeric>

#include "json_io.h"
#include "omnitune/workflow/commands.h"
#include "omnitune/common/parallel.h"

namespace omnitune::workflow {

namespace {

// One experiment's entry: its spec and the span, rate and range of every channel of its log.
nlohmann::json SummariseExperiment(std::size_t i, const ident::ExperimentSpec& x, const ident::TimeSeries& log) {
  const double period = log.MedianPeriod();
  nlohmann::json e = {{"index", i},
                      {"kind", ident::ToString(x.kind)},
                      {"motion", x.has_motion ? control::AxisName(x.motion) : "-"},  // motor-only: none
                      {"file", x.file},
                      {"path", x.path},
                      {"rows", log.size()},
                      {"t_start", log.time().front()},
                      {"t_end", log.time().back()},
                      {"sample_period", period},
                      {"sample_rate", period > 0 ? 1.0 / period : 0.0},
                      {"input", x.input},
                      {"output", x.output}};
  if (x.window) e["window"] = {x.window->first, x.window->second};
  if (x.kind == ident::ExperimentKind::kTrajectoryRun) {
    e["motion"] = "-";
    e["input"] = x.run.command;
    e["output"] = x.run.velocity;
    e["trajectory_run"] = {{"trajectory", x.run.trajectory}, {"speed", x.run.speed}, {"M", x.run.window},
                           {"pose", x.run.pose},           {"reference", x.run.reference},
                           {"command", x.run.command},     {"velocity", x.run.velocity}};
  }
  e["channels"] = nlohmann::json::array();
  for (const auto& name : log.channel_names()) {
    const auto& v = log.Channel(name);
    const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
    const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    e["channels"].push_back({{"name", name}, {"min", *mn}, {"max", *mx}, {"mean", mean}});
  }
  return e;
}

// Every log is summarised as soon as it is read and then dropped: inspect holds one log per core,
// not the whole dataset (10,000 experiments of one small log held 1.1 GB). What the user sees
// is that of reading in order: a note per log up to the first that fails, then its error.
nlohmann::json Summarise(const std::string& manifest, const GlobalOptions& g) {
  const ident::Dataset dataset = ident::LoadManifest(manifest);
  nlohmann::json doc;
  doc["format"] = "omnitune-inspect/1";
  doc["manifest"] = dataset.path;
  doc["name"] = dataset.name;
  if (dataset.robot) {
    const auto& r = *dataset.robot;
    doc["robot"] = {{"kinematics", r.kinematics}, {"wheel_angles", r.wheel_angles_deg},
                    {"wheel_distance", r.wheel_distance}, {"wheel_diameter", r.wheel_diameter},
                    {"wheel_signs", r.wheel_signs}};
    if (r.IsMecanum()) {
      doc["robot"]["half_length"] = r.half_length;
      doc["robot"]["half_width"] = r.half_width;
      doc["robot"]["roller_angles"] = r.roller_angles_deg;
    }
  }
  const std::size_t n = dataset.experiments.size();
  std::vector<nlohmann::json> entries(n);
  std::vector<std::size_t> rows(n, 0);
  std::vector<std::vector<std::string>> notes(n);
  std::vector<std::exception_ptr> errors(n);
  common::ParallelFor(n, 0, [&](std::size_t i) {
    try {
      const ident::TimeSeries log = ident::LoadExperiment(dataset, dataset.experiments[i]);
      rows[i] = log.size();
      notes[i] = log.notes();
      entries[i] = SummariseExperiment(i, dataset.experiments[i], log);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  doc["experiments"] = nlohmann::json::array();
  for (std::size_t i = 0; i < n; ++i) {
    if (errors[i]) std::rethrow_exception(errors[i]);
    Note(g, "loaded " + dataset.experiments[i].file + " (" + std::to_string(rows[i]) + " samples)");
    for (const std::string& note : notes[i]) Note(g, "  " + note);
    doc["experiments"].push_back(std::move(entries[i]));
  }
  return doc;
}

void PrintTable(const nlohmann::json& doc, bool brief) {
  std::cout << fmt::format("dataset '{}' ({})\n", doc["name"].get<std::string>(),
                           doc["manifest"].get<std::string>());
  if (doc.contains("robot")) {
    const auto& r = doc["robot"];
    std::cout << fmt::format("robot: {} with {} wheels, l = {} m, D = {} m, signs {}\n",
                             r["kinematics"].get<std::string>(), r["wheel_angles"].size(),
                             r["wheel_distance"].dump(), r["wheel_diameter"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                             r["wheel_signs"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  }
  if (brief) {
    // One line per experiment: what it is, how long, how fast it was sampled.
    std::cout << fmt::format("{:>3} {:<14} {:<6} {:>7} {:>9} {:>8}  {}\n", "#", "kind", "motion", "rows", "span [s]",
                             "rate [Hz]", "file");
    for (const auto& e : doc["experiments"]) {
      std::cout << fmt::format("{:>3} {:<14} {:<6} {:>7} {:>9.2f} {:>8.1f}  {}\n", e["index"].get<int>(),
                               e["kind"].get<std::string>(), e["motion"].get<std::string>(),
                               e["rows"].get<std::size_t>(), e["t_end"].get<double>() - e["t_start"].get<double>(),
                               e["sample_rate"].get<double>(), e["file"].get<std::string>());
    }
    return;
  }
  for (const auto& e : doc["experiments"]) {
    std::cout << fmt::format(
        "\n[{}] {} ({}) {}\n    {} rows, t = {:.3f} .. {:.3f} s, {:.1f} Hz; input {} -> output {}\n",
        e["index"].get<int>(), e["kind"].get<std::string>(), e["motion"].get<std::string>(),
        e["file"].get<std::string>(), e["rows"].get<std::size_t>(), e["t_start"].get<double>(),
        e["t_end"].get<double>(), e["sample_rate"].get<double>(), e["input"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
        e["output"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
    if (e.contains("trajectory_run")) {
      const auto& r = e["trajectory_run"];
      std::cout << fmt::format("    trajectory {} at {} m/s, M = {}; pose {}, reference {}\n",
                               r["trajectory"].get<std::string>(), r["speed"].get<double>(), r["M"].get<int>(),
                               r["pose"].dump(), r["reference"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
    }
    std::cout << fmt::format("    {:<24} {:>14} {:>14} {:>14}\n", "channel", "min", "max", "mean");
    for (const auto& c : e["channels"]) {
      std::cout << fmt::format("    {:<24} {:>14.6g} {:>14.6g} {:>14.6g}\n", c["name"].get<std::string>(),
                               c["min"].get<double>(), c["max"].get<double>(), c["mean"].get<double>());
    }
  }
}

}  // namespace

int RunInspect(const std::string& manifest, bool brief, const GlobalOptions& g) {
  const nlohmann::json doc = Summarise(manifest, g);
  if (g.json) {
    PrintJson(doc);
  } else {
    PrintTable(doc, brief);
  }
  return kExitOk;
}

}  // namespace omnitune::workflow
