// omnitune fleet DATASETS... | --fleet fleet.yaml: ident and deadzone per robot, the fleet's
// spread, robots outside its usual range (robust z on median/MAD), drift against a previous report.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <set>

#include "json_io.h"
#include "sharded_job.h"
#include "omnitune/workflow/fleet.h"
#include "omnitune/common/input_check.h"
#include "omnitune/ident/deadzone.h"
#include "omnitune/ident/fleet.h"
#include "omnitune/ident/models.h"
#include "omnitune/evaluation/monte_carlo.h"
#include "omnitune/evaluation/parallel.h"

namespace omnitune::workflow {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFleetFormat = "omnitune-fleet/1";
constexpr const char* kFleetShardFormat = "omnitune-fleet-shard/1";
constexpr const char* kFleetListFormat = "omnitune-fleet-list/1";

struct RobotEntry {
  std::string name, dataset;
};

std::string Unit(const std::string& parameter) {
  if (parameter == "wheel.K") return "rad/s/V";
  if (parameter.rfind("dead_zone.", 0) == 0) return "V";
  if (parameter.size() > 2 && parameter.substr(parameter.size() - 2) == ".K") return "-";
  return "s";  // tau, L
}

// Deviations smaller than these never flag (one sample period for a dead time, 5 ms for tau).
double AbsoluteFloor(const std::string& parameter) {
  const auto ends = [&](const char* s) {
    const std::string x(s);
    return parameter.size() >= x.size() && parameter.compare(parameter.size() - x.size(), x.size(), x) == 0;
  };
  if (ends(".L")) return 0.01;
  if (ends(".tau")) return 0.005;
  return 0.0;
}

// The robots of a fleet list (omnitune-fleet-list/1): names and dataset manifests.
std::vector<RobotEntry> ReadFleetList(const std::string& path) {
  RequireFile(path, "--fleet");
  const YAML::Node root = common::LoadYamlFile(path, "fleet list");
  const auto where = [&](const YAML::Node& n, const std::string& key) {
    return fmt::format("{}:{}:{}: {}", path, n.Mark().line + 1, n.Mark().column + 1, key);
  };
  if (!root.IsMap()) throw std::invalid_argument(path + ": expected a mapping with format and robots");
  if (!root["format"] || !root["format"].IsScalar() || root["format"].Scalar() != kFleetListFormat) {
    throw std::invalid_argument(where(root, "format") + ": expected " + kFleetListFormat);
  }
  for (const auto& kv : root) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "?";
    if (key != "format" && key != "robots" && key != "name") {
      throw std::invalid_argument(where(kv.first, key) + ": unknown key, expected format, name, robots");
    }
  }
  const YAML::Node robots = root["robots"];
  if (!robots || !robots.IsSequence() || robots.size() == 0) {
    throw std::invalid_argument(where(robots ? robots : root, "robots") + ": expected a non-empty list");
  }
  std::vector<RobotEntry> out;
  const fs::path base = fs::path(path).parent_path();
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const YAML::Node r = robots[i];
    const std::string key = fmt::format("robots[{}]", i);
    if (!r.IsMap()) throw std::invalid_argument(where(r, key) + ": expected {name: ..., dataset: ...}");
    for (const auto& kv : r) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      if (k != "name" && k != "dataset") {
        throw std::invalid_argument(where(kv.first, key + "." + k) + ": unknown key, expected name, dataset");
      }
    }
    for (const char* k : {"name", "dataset"}) {
      if (!r[k]) throw std::invalid_argument(where(r, key + "." + k) + ": missing, expected a non-empty string");
      if (!r[k].IsScalar() || r[k].Scalar().empty()) {
        const char* found = r[k].IsMap() ? "a mapping" : r[k].IsSequence() ? "a list" : "nothing";
        throw std::invalid_argument(where(r[k], key + "." + k) + ": found " + found + ", expected a non-empty string");
      }
    }
    // A name is printed in tables and messages: escape sequences would reach the terminal.
    const std::string& name = r["name"].Scalar();
    if (common::Excerpt(name, name.size() + 1) != name) {
      throw std::invalid_argument(where(r["name"], key + ".name") + ": found '" + common::Excerpt(name, 64) +
                                  "', expected printable text (no control characters, UTF-8)");
    }
    const std::string ds = r["dataset"].Scalar();
    out.push_back({name, fs::path(ds).is_absolute() ? ds : (base / ds).string()});
  }
  return out;
}

// Ident and deadzone of one robot: its parameters, flat ("wheel.K", "body.v.tau", "dead_zone.w").
nlohmann::json RobotRecord(const RobotEntry& robot, bool fit_dead_time) {
  try {
    const GlobalOptions quiet{false, true, {}};
    // The channels the experiments use, as ident reads them: a manifest's other channels are
    // neither evaluated nor held.
    const LoadedDataset data = LoadDataset(robot.dataset, quiet, ident::LoadOptions{true});
    ident::IdentOptions options;
    options.fit.fit_dead_time = fit_dead_time;
    const ident::IdentReport report = ident::Identify(data.dataset, data.logs, options);
    nlohmann::json p = nlohmann::json::object();
    if (report.wheel_model) {
      p["wheel.K"] = report.wheel_model->K;
      p["wheel.tau"] = report.wheel_model->tau;
      p["wheel.L"] = report.wheel_model->L;
    }
    for (const auto& [motion, m] : report.body_model) {
      p["body." + motion + ".K"] = m.K;
      p["body." + motion + ".tau"] = m.tau;
      p["body." + motion + ".L"] = m.L;
    }
    std::vector<std::pair<std::string, double>> dead_zones;
    std::size_t trials = 0;
    for (std::size_t i = 0; i < data.dataset.experiments.size(); ++i) {
      const auto& x = data.dataset.experiments[i];
      if (x.kind != ident::ExperimentKind::kDeadzone) continue;
      ++trials;
      const ident::DeadzoneTrialResult r = ident::AnalyseDeadzone(data.logs[i], x.input, x.output, {});
      if (r.ok()) dead_zones.emplace_back(ident::DeadzoneGroup(x.has_motion, x.motion), r.dead_zone);
    }
    for (const auto& [motion, s] : ident::SummariseDeadzones(dead_zones)) {
      p["dead_zone." + motion] = s.median;
    }
    return {{"name", robot.name},
            {"dataset", robot.dataset},
            {"segments", report.segments.size()},
            {"valid_segments", report.valid_count()},
            {"deadzone_trials", trials},
            {"valid_deadzone_trials", dead_zones.size()},
            {"parameters", p}};
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("robot '" + robot.name + "': " + e.what());
  }
}

nlohmann::json FleetDocument(const nlohmann::json& header, const nlohmann::json& robots) {
  nlohmann::json doc = header;
  doc["format"] = kFleetFormat;
  doc["robots"] = robots;
  ident::OutlierRule rule;
  rule.z_max = header["options"]["z_max"].get<double>();
  rule.min_relative = header["options"]["min_relative"].get<double>();
  std::map<std::string, std::vector<double>> values;
  for (const auto& r : robots) {
    for (const auto& [k, v] : r["parameters"].items()) {
      if (v.is_number()) values[k].push_back(v.get<double>());
    }
  }
  std::map<std::string, ident::RobustSummary> summaries;
  doc["spread"] = nlohmann::json::object();
  for (const auto& [k, v] : values) {
    const ident::RobustSummary s = ident::SummarizeRobust(v);
    summaries[k] = s;
    doc["spread"][k] = {{"unit", Unit(k)}, {"n", s.n},     {"median", s.median},
                        {"mad", s.mad},    {"min", s.min}, {"max", s.max}};
  }
  doc["outliers"] = nlohmann::json::array();
  doc["flagged"] = nlohmann::json::array();
  for (const auto& r : robots) {
    bool flagged = false;
    for (const auto& [k, v] : r["parameters"].items()) {
      if (!v.is_number()) continue;
      const double x = v.get<double>();
      const auto& s = summaries[k];
      if (!ident::IsOutlier(x, s, rule, AbsoluteFloor(k))) continue;
      const double z = ident::RobustZ(x, s);
      doc["outliers"].push_back({{"robot", r["name"]},
                                 {"parameter", k},
                                 {"unit", Unit(k)},
                                 {"value", x},
                                 {"median", s.median},
                                 {"robust_z", std::isfinite(z) ? nlohmann::json(z) : nlohmann::json(z > 0 ? "inf" : "-inf")},
                                 {"relative", s.median != 0.0 ? (x - s.median) / std::abs(s.median) : 0.0}});
      flagged = true;
    }
    if (flagged) doc["flagged"].push_back(r["name"]);
  }
  const std::string previous = header.value("previous", "");
  if (!previous.empty()) {
    RequireFile(previous, "--previous");
    const nlohmann::json old = ReadJsonFile(previous);
    if (!old.is_object() || old.value("format", "") != kFleetFormat || !old.contains("robots") ||
        !old["robots"].is_array()) {
      throw std::invalid_argument(previous + ": format: expected " + kFleetFormat + " with robots");
    }
    const double limit = header["options"]["drift"].get<double>();
    std::map<std::string, const nlohmann::json*> before;
    // Every robot of the previous report is checked as it is read: a broken record, a parameter
    // that is no number, or an absurd value would otherwise give "drift: none" or 300-digit changes.
    for (std::size_t i = 0; i < old["robots"].size(); ++i) {
      const auto& r = old["robots"][i];
      const std::string at = previous + ": robots[" + std::to_string(i) + "]";
      if (!r.is_object() || !r.contains("name") || !r["name"].is_string() || !r.contains("parameters") ||
          !r["parameters"].is_object()) {
        throw std::invalid_argument(at + ": expected a robot record with a name and its parameters");
      }
      if (r["parameters"].empty()) {
        throw std::invalid_argument(at + ".parameters: empty, expected the robot's identified parameters");
      }
      for (const auto& [k, v] : r["parameters"].items()) {
        const bool dead_time = k.size() >= 2 && k.compare(k.size() - 2, 2, ".L") == 0;
        if (!v.is_number()) {
          throw std::invalid_argument(at + ".parameters." + common::Excerpt(k, 80) + ": found " + common::Describe(v) +
                                      ", expected a number");
        }
        const double x = v.get<double>();
        if (!(dead_time ? x >= 0.0 : x >= 1e-9) || !(x <= 1e6)) {
          throw std::invalid_argument(fmt::format("{}.parameters.{}: found {}, expected a value in {}, 1e6]", at,
                                                  common::Excerpt(k, 80), x, dead_time ? "[0" : "[1e-9"));
        }
      }
      if (!before.emplace(r["name"].get<std::string>(), &r).second) {
        throw std::invalid_argument(at + ".name: '" + common::Excerpt(r["name"].get<std::string>(), 80) +
                                    "' again, expected each robot once");
      }
    }
    nlohmann::json drift = nlohmann::json::array(), drifted = nlohmann::json::array(),
                   added = nlohmann::json::array(), gone = nlohmann::json::array();
    std::set<std::string> now;
    for (const auto& r : robots) {
      const std::string name = r["name"].get<std::string>();
      now.insert(name);
      const auto it = before.find(name);
      if (it == before.end()) {
        added.push_back(name);
        continue;
      }
      bool any = false;
      for (const auto& [k, v] : r["parameters"].items()) {
        const auto& op = (*it->second)["parameters"];
        if (!v.is_number() || !op.contains(k) || !op[k].is_number()) continue;
        const double a = op[k].get<double>(), b = v.get<double>();
        if (std::abs(b - a) <= AbsoluteFloor(k) || a == 0.0) continue;
        const double change = (b - a) / std::abs(a);
        if (std::abs(change) <= limit) continue;
        drift.push_back({{"robot", name}, {"parameter", k}, {"unit", Unit(k)}, {"previous", a}, {"current", b},
                         {"change", change}});
        any = true;
      }
      if (any) drifted.push_back(name);
    }
    for (const auto& [name, r] : before) {
      if (now.count(name) == 0) gone.push_back(name);
    }
    doc["drift"] = {{"previous", previous}, {"changes", drift}, {"drifted", drifted}, {"new", added}, {"missing", gone}};
  }
  return doc;
}

void CheckFleetHeader(const ShardShape& x, const nlohmann::json& h) {
  using K = ShardShape::Kind;
  const auto& options = x.Need(h, "header", "options", K::kObject);
  for (const char* key : {"z_max", "min_relative", "drift"}) x.Need(options, "header.options", key, K::kNumber);
  const auto& datasets = x.Need(h, "header", "datasets", K::kArray);
  for (std::size_t i = 0; i < datasets.size(); ++i) {
    x.Need(datasets[i], "header.datasets[" + std::to_string(i) + "]", "name", K::kString);
  }
  if (h.contains("previous")) x.Need(h, "header", "previous", K::kString);
}

void CheckFleetRobot(const ShardShape& x, const nlohmann::json& r, std::size_t k) {
  using K = ShardShape::Kind;
  const std::string at = "robots[" + std::to_string(k) + "]";
  if (!r.is_object()) x.Fail(at, "found " + common::Describe(r) + ", expected a robot record (object)");
  x.Need(r, at, "name", K::kString);
  x.Need(r, at, "parameters", K::kObject);
}


}  // namespace


int RunFleet(const FleetOptions& o, const GlobalOptions& g) {
  std::vector<RobotEntry> robots;
  if (!o.fleet.empty()) robots = ReadFleetList(o.fleet);
  for (const auto& d : o.datasets) {
    RequireFile(d, "DATASETS");
    std::string name = fs::path(d).parent_path().filename().string();
    if (name.empty() || name == ".") name = fs::path(d).stem().string();
    robots.push_back({name, d});
  }
  if (robots.empty()) throw std::invalid_argument("fleet: no robot, expected DATASETS or --fleet");
  std::set<std::string> names;
  for (const auto& r : robots) {
    if (!names.insert(r.name).second) {
      throw std::invalid_argument("fleet: robot name '" + common::Excerpt(r.name) +
                                  "' twice (datasets are named by their folder; use --fleet to name them)");
    }
  }
  ident::OutlierRule rule{o.z_max, o.min_relative};
  rule.Validate();
  if (!(o.drift > 0.0)) throw std::invalid_argument(fmt::format("--drift: {}, expected > 0", o.drift));
  if (!o.previous.empty()) RequireFile(o.previous, "--previous");
  nlohmann::json header = {{"robots_in_fleet", robots.size()},
                           {"previous", o.previous},
                           {"options",
                            {{"z_max", o.z_max},
                             {"min_relative", o.min_relative},
                             {"drift", o.drift},
                             {"dead_time", o.dead_time},
                             {"rule", "outlier: |x - median| / (1.4826 MAD) > z_max and |x - median| > "
                                      "max(min_relative |median|, floor); floor 0.01 s for L, 0.005 s for tau"}}},
                           {"datasets", nlohmann::json::array()}};
  for (const auto& r : robots) header["datasets"].push_back({{"name", r.name}, {"dataset", r.dataset}});

  const auto run = [&](evaluation::SampleRange range) {
    const std::size_t n = range.last - range.first;
    std::vector<nlohmann::json> records(n);
    std::mutex m;
    std::size_t done = 0;
    common::ParallelFor(n, o.jobs, [&](std::size_t i) {
      records[i] = RobotRecord(robots[range.first + i], o.dead_time == "fit");
      const std::lock_guard<std::mutex> lock(m);
      Note(g, fmt::format("fleet: {}/{} robots ({})", ++done, n, robots[range.first + i].name));
    });
    nlohmann::json out = nlohmann::json::array();
    for (auto& r : records) out.push_back(std::move(r));
    return out;
  };
  const auto& so = o.shard;
  if (!so.slurm.empty() && !so.shard.empty()) {
    throw std::invalid_argument("--slurm: not with --shard (the job scripts run every shard themselves)");
  }
  ShardedJob sharded;
  sharded.shard_format = kFleetShardFormat;
  sharded.list = "robots";
  sharded.header = header;
  sharded.count = robots.size();
  sharded.run = run;
  sharded.on_whole = [&]() {
    Note(g, fmt::format("fleet: {} robots on {} worker(s)", robots.size(), common::WorkerCount(o.jobs, robots.size())));
  };
  // The merge job writes -o later: it must not be one of the datasets this job reads.
  sharded.before_slurm = [&]() {
    std::vector<std::pair<std::string, std::string>> inputs;
    for (const RobotEntry& r : robots) inputs.emplace_back("dataset of robot " + r.name, r.dataset);
    RefuseOutputOverInput(o.output, inputs);
  };
  sharded.no_local_shards = "fleet: --local-shards is for validate; run fleet with -j instead";
  nlohmann::json records;
  int code = kExitOk;
  if (!RunShards(g, so, sharded, o.output, &records, &code)) return code;
  const nlohmann::json doc = FleetDocument(header, records);
  EmitDocument(g, DocumentText(doc), o.output, [&]() {
    const char* cols[] = {"wheel.K", "wheel.tau", "wheel.L", "body.v.tau", "body.vn.tau", "body.w.tau",
                          "dead_zone.v", "dead_zone.vn", "dead_zone.w"};
    std::set<std::string> flagged;
    for (const auto& f : doc["flagged"]) flagged.insert(f.get<std::string>());
    std::cout << fmt::format("{:<14}", "robot");
    for (const char* c : cols) std::cout << fmt::format(" {:>12}", c);
    std::cout << "\n" << fmt::format("{:<14}", "");
    for (const char* c : cols) std::cout << fmt::format(" {:>12}", "[" + Unit(c) + "]");
    std::cout << "\n";
    for (const auto& r : doc["robots"]) {
      const std::string name = r["name"].get<std::string>();
      std::cout << fmt::format("{:<14}", name.size() > 14 ? name.substr(0, 13) + "~" : name);
      for (const char* c : cols) {
        const auto& p = r["parameters"];
        std::cout << (p.contains(c) ? fmt::format(" {:>12.4f}", p[c].get<double>()) : fmt::format(" {:>12}", "-"));
      }
      std::cout << (flagged.count(name) ? "  OUTSIDE\n" : "\n");
    }
    std::cout << fmt::format("\nfleet spread ({} robots)\n{:<14} {:>8} {:>10} {:>10} {:>10} {:>10}\n",
                             doc["robots"].size(), "parameter", "unit", "median", "MAD", "min", "max");
    for (const auto& [k, s] : doc["spread"].items()) {
      std::cout << fmt::format("{:<14} {:>8} {:>10.4f} {:>10.4f} {:>10.4f} {:>10.4f}\n", k, s["unit"].get<std::string>(),
                               s["median"].get<double>(), s["mad"].get<double>(), s["min"].get<double>(),
                               s["max"].get<double>());
    }
    std::cout << fmt::format("\noutside the fleet's usual range (|robust z| > {}, deviation > {:.0f} % of the "
                             "median): {}\n",
                             o.z_max, 100 * o.min_relative, doc["flagged"].empty() ? "none" : "");
    for (const auto& x : doc["outliers"]) {
      std::cout << fmt::format("  {:<14} {:<14} {:.4f} {} (fleet median {:.4f}, {:+.1f} %, z {})\n",
                               x["robot"].get<std::string>(), x["parameter"].get<std::string>(),
                               x["value"].get<double>(), x["unit"].get<std::string>(), x["median"].get<double>(),
                               100 * x["relative"].get<double>(),
                               x["robust_z"].is_number() ? fmt::format("{:.1f}", x["robust_z"].get<double>())
                                                         : x["robust_z"].get<std::string>());
    }
    if (doc.contains("drift")) {
      const auto& d = doc["drift"];
      std::cout << fmt::format("\ndrift against {} (|change| > {:.0f} %): {}\n", o.previous, 100 * o.drift,
                               d["changes"].empty() ? "none" : "");
      for (const auto& c : d["changes"]) {
        std::cout << fmt::format("  {:<14} {:<14} {:.4f} -> {:.4f} {} ({:+.1f} %)\n", c["robot"].get<std::string>(),
                                 c["parameter"].get<std::string>(), c["previous"].get<double>(),
                                 c["current"].get<double>(), c["unit"].get<std::string>(),
                                 100 * c["change"].get<double>());
      }
      if (!d["new"].empty()) std::cout << "  new robots: " << d["new"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
      if (!d["missing"].empty()) std::cout << "  missing robots: " << d["missing"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    }
  });
  return kExitOk;
  return kExitOk;
}

ShardKind FleetShardKind() {
  ShardKind k;
  k.shard_format = kFleetShardFormat;
  k.list = "robots";
  k.check_header = [](const ShardShape& x, const nlohmann::json& first) { CheckFleetHeader(x, first["header"]); };
  k.check_item = [](const ShardShape& x, const nlohmann::json& r, std::size_t index, const nlohmann::json&) {
    CheckFleetRobot(x, r, index);
  };
  k.document = [](const nlohmann::json& first, const nlohmann::json& items, const std::vector<std::string>& origin) {
    const auto& h = first["header"];
    const auto& datasets = h.value("datasets", nlohmann::json::array());
    if (items.size() != datasets.size()) {
      throw std::invalid_argument(fmt::format("SHARDS: {} robots in all, expected {}", items.size(), datasets.size()));
    }
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (items[i].value("name", nlohmann::json()) != datasets[i].value("name", nlohmann::json())) {
        throw std::invalid_argument(fmt::format("{}: robot {} of the merge is {}, expected {}", origin[i], i,
                                                items[i].value("name", nlohmann::json()).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                                                datasets[i].value("name", nlohmann::json()).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)));
      }
    }
    return FleetDocument(h, items);
  };
  return k;
}

}  // namespace omnitune::workflow
