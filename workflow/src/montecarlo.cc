// validate --samples: Monte-Carlo validation over the identified spread, its document, and its
// kind of sharded job (the shard document and how merge checks it).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>

#include "json_io.h"
#include "sharded_job.h"
#include "omnitune/workflow/montecarlo.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/common/input_check.h"
#include "omnitune/evaluation/monte_carlo.h"
#include "omnitune/evaluation/parallel.h"
#include "omnitune/trajectory/reference.h"

namespace omnitune::workflow {

namespace {

constexpr const char* kFormat = "omnitune-montecarlo/1";
constexpr const char* kShardFormat = "omnitune-montecarlo-shard/1";

// Metrics whose distribution is reported, with their units.
struct MetricName {
  const char* name;
  const char* unit;
};
constexpr MetricName kMetrics[] = {
    {"e_d_avg", "m"},         {"e_d_max", "m"},         {"e_t_avg", "m"},           {"e_t_max", "m"},
    {"e_t_point_avg", "m"},   {"e_t_point_max", "m"},   {"e_theta_avg_deg", "deg"}, {"e_theta_max_deg", "deg"},
    {"e_h", "-"},             {"e_h_paper", "-"},       {"saturated_fraction", "-"}, {"duration", "s"}};

nlohmann::json Number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json SpreadJson(const evaluation::PlantSpread& s) {
  return {{"K", s.K},
          {"tau", s.tau},
          {"L", s.L},
          {"dead_zone", s.dead_zone},
          {"floor_friction", s.floor_friction},
          {"latency", s.latency}};
}


std::string ShortNumber(double v) { return fmt::format("{}", v); }

// The command that replays sample `index` of the run described by `header`.
std::string ReplayCommand(const nlohmann::json& h, std::size_t index) {
  std::vector<std::string> a = {"omnitune", "validate", "--controller", h["controller"].get<std::string>()};
  if (!h["robot_file"].get<std::string>().empty()) {
    a.insert(a.end(), {"--robot", h["robot_file"].get<std::string>()});
  }
  a.insert(a.end(), {"--models", h["models"].get<std::string>()});
  if (!h["deadzone"].get<std::string>().empty()) a.insert(a.end(), {"--deadzone", h["deadzone"].get<std::string>()});
  std::string traj, speeds;
  for (const auto& t : h["trajectories"]) traj += (traj.empty() ? "" : ",") + t.get<std::string>();
  for (const auto& s : h["speeds"]) speeds += (speeds.empty() ? "" : ",") + ShortNumber(s.get<double>());
  a.insert(a.end(), {"--trajectory", traj, "--speeds", speeds, "--plant", h["plant"].get<std::string>()});
  if (!h["feedforward"].get<std::string>().empty()) a.insert(a.end(), {"--feedforward", h["feedforward"].get<std::string>()});
  if (h["horizon"].get<double>() > 0.0) a.insert(a.end(), {"--horizon", ShortNumber(h["horizon"].get<double>())});
  a.insert(a.end(), {"--floor-friction-spread", ShortNumber(h["spread"]["floor_friction"].get<double>()),
                     "--loop-spread", ShortNumber(h["spread"]["latency"].get<double>()), "--samples",
                     std::to_string(h["samples"].get<std::size_t>()), "--seed",
                     std::to_string(h["seed"].get<std::uint64_t>()), "--replay", std::to_string(index)});
  return ShellLine(a);
}

nlohmann::json SampleJson(const evaluation::MonteCarloSample& s, bool passed, const plant::RobotDescription& drawn) {
  const auto& r = s.result;
  const auto& m = r.metrics;
  const auto& d = s.draw;
  return {{"sample", d.index},
          {"seed", d.seed},
          {"case", s.case_index},
          {"M", r.window},
          {"completed", r.completed},
          {"passed", passed},
          {"metrics",
           {{"e_d_avg", Number(m.e_d_avg)}, {"e_d_max", Number(m.e_d_max)}, {"e_t_avg", Number(m.e_t_avg)},
            {"e_t_max", Number(m.e_t_max)}, {"e_t_point_avg", Number(m.e_t_point_avg)},
            {"e_t_point_max", Number(m.e_t_point_max)}, {"e_theta_avg_deg", Number(m.e_theta_avg_deg)},
            {"e_theta_max_deg", Number(m.e_theta_max_deg)}, {"e_h", Number(m.e_h)}, {"e_h_paper", Number(m.e_h_paper)},
            {"saturated_fraction", Number(r.saturated_fraction)}, {"duration", Number(r.duration)}}},
          {"draw",
           {{"K_factor", d.K_factor}, {"tau_factor", d.tau_factor}, {"L_offset", d.L_offset},
            {"dead_zone_factor", d.dead_zone_factor}, {"floor_friction_factor", d.floor_friction_factor},
            {"command_latency_factor", d.loop_factors[0]}, {"pose_latency_factor", d.loop_factors[1]},
            {"reference_lag_factor", d.loop_factors[2]}}},
          {"plant",
           {{"wheel_K", drawn.WheelGain()}, {"floor_friction", drawn.floor_friction},
            {"static_friction", drawn.motor.static_friction}, {"command_latency", drawn.loop.command_latency},
            {"pose_latency", drawn.loop.pose_latency}, {"reference_lag", drawn.loop.reference_lag}}}};
}

bool Passed(const evaluation::ValidationResult& r, double max_distance, double max_e_h) {
  return r.completed && std::isfinite(r.metrics.e_d_max) && r.metrics.e_d_max <= max_distance &&
         (max_e_h <= 0.0 || (std::isfinite(r.metrics.e_h) && r.metrics.e_h <= max_e_h));
}

nlohmann::json DistributionJson(const std::vector<double>& values, const char* unit) {
  nlohmann::json j = {{"unit", unit}, {"n", values.size()}};
  if (values.empty()) return j;
  const common::Distribution d = common::DistributionOf(values);
  j["median"] = d.median;
  j["p95"] = d.p95;
  j["worst"] = d.worst;
  j["mean"] = d.mean;
  return j;
}

}  // namespace

void CheckSpreadFlags(double floor_friction_spread, double loop_spread) {
  if (!(floor_friction_spread >= 0.0 && floor_friction_spread <= 1.0)) {
    throw std::invalid_argument(fmt::format("--floor-friction-spread: {}, expected 0 to 1", floor_friction_spread));
  }
  if (!(loop_spread >= 0.0 && loop_spread <= 1.0)) {
    throw std::invalid_argument(fmt::format("--loop-spread: {}, expected 0 to 1", loop_spread));
  }
}

evaluation::PlantSpread ReadPlantSpread(const std::string& models_path, const std::string& deadzone_path,
                                        double floor_friction_spread, double loop_spread) {
  RequireFile(models_path, "--models");
  const tuning::ModelsInput models = tuning::ReadModels(models_path);
  std::optional<tuning::DeadzoneInput> deadzone;
  if (!deadzone_path.empty()) {
    RequireFile(deadzone_path, "--deadzone");
    deadzone = tuning::ReadDeadzone(deadzone_path, /*require_compensation=*/false);
  }
  return evaluation::SpreadFromInputs(models, deadzone ? &*deadzone : nullptr, floor_friction_spread, loop_spread);
}

void ApplyHorizon(std::vector<evaluation::ValidationCase>& cases, double horizon) {
  if (horizon == 0.0) return;
  if (!(horizon > 0.0) || !std::isfinite(horizon)) {
    throw std::invalid_argument(fmt::format("--horizon: {} s, expected > 0", horizon));
  }
  constexpr double kDt = 0.04;  // the reference's spacing at 1 m/s
  constexpr std::size_t kMinPoses = 10;
  for (auto& c : cases) {
    std::vector<control::Pose> poses = c.reference.empty() ? trajectory::GenerateReferenceTrajectory(c.shape) : c.reference;
    const auto keep = static_cast<std::size_t>(std::floor(horizon * c.speed / kDt)) + 1;
    if (keep < kMinPoses) {
      throw std::invalid_argument(fmt::format("--horizon: {} s at {} m/s keeps {} reference poses, expected at least {}",
                                              horizon, c.speed, keep, kMinPoses));
    }
    if (keep < poses.size()) poses.resize(keep);
    c.reference = poses;
  }
}

namespace {

nlohmann::json MonteCarloDocument(const nlohmann::json& header, const nlohmann::json& runs, std::size_t keep_worst) {
  nlohmann::json doc = header;
  doc["format"] = kFormat;
  doc["runs"] = runs;
  const std::size_t n_cases = header["cases"].size();
  std::size_t passed = 0, completed = 0;
  std::map<std::string, std::vector<double>> values;
  std::vector<std::size_t> case_runs(n_cases, 0), case_passed(n_cases, 0);
  std::vector<std::vector<double>> case_e_h(n_cases), case_e_d(n_cases);
  for (const auto& r : runs) {
    const auto c = r["case"].get<std::size_t>();
    const bool ok = r["passed"].get<bool>();
    passed += ok ? 1U : 0U;
    completed += r["completed"].get<bool>() ? 1U : 0U;
    ++case_runs[c];
    case_passed[c] += ok ? 1U : 0U;
    for (const auto& m : kMetrics) {
      const auto& v = r["metrics"][m.name];
      if (v.is_number()) values[m.name].push_back(v.get<double>());
    }
    if (r["metrics"]["e_h"].is_number()) case_e_h[c].push_back(r["metrics"]["e_h"].get<double>());
    if (r["metrics"]["e_d_max"].is_number()) case_e_d[c].push_back(r["metrics"]["e_d_max"].get<double>());
  }
  const auto share = [](std::size_t a, std::size_t b) { return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : 0.0; };
  nlohmann::json summary = {{"runs", runs.size()},
                            {"passed", passed},
                            {"pass_share", share(passed, runs.size())},
                            {"completed_share", share(completed, runs.size())},
                            {"metrics", nlohmann::json::object()},
                            {"cases", nlohmann::json::array()}};
  for (const auto& m : kMetrics) summary["metrics"][m.name] = DistributionJson(values[m.name], m.unit);
  for (std::size_t c = 0; c < n_cases; ++c) {
    const auto& hc = header["cases"][c];
    summary["cases"].push_back({{"case", c},
                                {"trajectory", hc["trajectory"]},
                                {"speed", hc["speed"]},
                                {"M", hc["M"]},
                                {"runs", case_runs[c]},
                                {"pass_share", share(case_passed[c], case_runs[c])},
                                {"e_h", DistributionJson(case_e_h[c], "-")},
                                {"e_d_max", DistributionJson(case_e_d[c], "m")}});
  }
  doc["summary"] = summary;
  // Worst runs: failed before passed, then by e_h (missing e_h first), then by sample index.
  std::vector<std::size_t> order(runs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const auto e_h = [&](std::size_t i) {
    const auto& v = runs[i]["metrics"]["e_h"];
    return v.is_number() ? v.get<double>() : std::numeric_limits<double>::infinity();
  };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const bool pa = runs[a]["passed"].get<bool>(), pb = runs[b]["passed"].get<bool>();
    if (pa != pb) return !pa;
    return e_h(a) > e_h(b);
  });
  nlohmann::json worst = nlohmann::json::array();
  for (std::size_t k = 0; k < std::min(keep_worst, order.size()); ++k) {
    const auto& r = runs[order[k]];
    const auto c = r["case"].get<std::size_t>();
    worst.push_back({{"sample", r["sample"]},
                     {"seed", r["seed"]},
                     {"trajectory", header["cases"][c]["trajectory"]},
                     {"speed", header["cases"][c]["speed"]},
                     {"passed", r["passed"]},
                     {"e_h", r["metrics"]["e_h"]},
                     {"e_d_max", r["metrics"]["e_d_max"]},
                     {"draw", r["draw"]},
                     {"replay", ReplayCommand(header, r["sample"].get<std::size_t>())}});
  }
  doc["worst"] = worst;
  return doc;
}

}  // namespace


int RunMonteCarloValidate(const GlobalOptions& g, const MonteCarloFlags& f, MonteCarloJob job) {
  if (f.models.empty()) throw std::invalid_argument("--samples: needs --models models.json (the identified spread)");
  if (!f.shard.slurm.empty() && (!f.shard.shard.empty() || f.replay >= 0)) {
    throw std::invalid_argument(std::string("--slurm: not with ") + (f.replay >= 0 ? "--replay" : "--shard") +
                                " (the job scripts run every shard themselves)");
  }
  // Every sample's record is kept for the summary (about 1 KB each) and each is a whole run.
  constexpr std::size_t kMaxSamples = 100'000;
  if (f.samples > kMaxSamples) {
    throw std::invalid_argument(fmt::format("--samples: {}, expected at most {} (run a larger study as several jobs "
                                            "with different --seed)",
                                            f.samples, kMaxSamples));
  }
  if (!(f.min_pass_share >= 0.0 && f.min_pass_share <= 1.0)) {
    throw std::invalid_argument(fmt::format("--min-pass-share: {}, expected 0 to 1", f.min_pass_share));
  }
  CheckSpreadFlags(f.floor_friction_spread, f.loop_spread);
  ApplyHorizon(job.cases, f.horizon);
  evaluation::MonteCarloOptions mc;
  mc.samples = f.samples;
  mc.seed = job.seed;
  mc.spread = ReadPlantSpread(f.models, f.deadzone, f.floor_friction_spread, f.loop_spread);
  mc.cases = job.cases;
  mc.validation = job.options;
  mc.threads = job.jobs;
  mc.Validate();

  nlohmann::json header = {{"controller", job.controller_path},
                           {"robot_file", job.robot_path},
                           {"robot", job.robot.name},
                           {"models", f.models},
                           {"deadzone", f.deadzone},
                           {"plant", job.plant},
                           {"feedforward", job.feedforward},
                           {"trajectories", job.trajectories},
                           {"speeds", job.speeds},
                           {"horizon", f.horizon},
                           {"seed", job.seed},
                           {"samples", f.samples},
                           {"spread", SpreadJson(mc.spread)},
                           {"acceptance",
                            {{"max_distance_error", job.max_distance},
                             {"max_e_h", job.max_e_h},
                             {"min_pass_share", f.min_pass_share}}},
                           {"cases", nlohmann::json::array()}};
  for (std::size_t c = 0; c < job.cases.size(); ++c) {
    const auto& vc = job.cases[c];
    header["cases"].push_back({{"case", c},
                               {"trajectory", trajectory::ToString(vc.shape)},
                               {"speed", vc.speed},
                               {"M", vc.window > 0 ? vc.window : evaluation::WindowForSpeed(job.config, vc.speed)},
                               {"feedforward", control::ToString(vc.feedforward)},
                               {"reference_poses", vc.reference.size()}});
  }

  if (f.replay >= 0) {
    const auto i = static_cast<std::size_t>(f.replay);
    if (i >= f.samples) throw std::invalid_argument(fmt::format("--replay: {}, expected 0 to {}", i, f.samples - 1));
    const evaluation::MonteCarloSample s = evaluation::RunMonteCarloSample(job.config, job.robot, mc, i);
    const plant::RobotDescription drawn = evaluation::ApplyDraw(job.robot, s.draw);
    const nlohmann::json rec = SampleJson(s, Passed(s.result, job.max_distance, job.max_e_h), drawn);
    if (!f.write_robot.empty()) {
      WriteFileAtomic(f.write_robot, plant::WriteRobotYaml(drawn));
      Note(g, fmt::format("wrote {} (replay it alone: validate --robot {} --seed {})", f.write_robot, f.write_robot,
                          s.draw.seed));
    }
    nlohmann::json doc = {{"format", "omnitune-montecarlo-replay/1"}, {"header", header}, {"run", rec}};
    EmitDocument(g, DocumentText(doc), job.output, [&]() {
      const auto& m = s.result.metrics;
      const auto& c = header["cases"][s.case_index];
      std::cout << fmt::format("sample {} (seed {}): {} at {} m/s, M = {}: {}\n", i, s.draw.seed,
                               c["trajectory"].get<std::string>(), c["speed"].get<double>(), s.result.window,
                               rec["passed"].get<bool>() ? "passed" : "FAILED");
      std::cout << fmt::format("  draw: K x{:.3f}, tau x{:.3f}, L {:+.4f} s, dead zone x{:.3f}, floor friction x{:.3f}, "
                               "latencies x{:.3f} x{:.3f}, lag x{:.3f}\n",
                               s.draw.K_factor, s.draw.tau_factor, s.draw.L_offset, s.draw.dead_zone_factor,
                               s.draw.floor_friction_factor, s.draw.loop_factors[0], s.draw.loop_factors[1],
                               s.draw.loop_factors[2]);
      std::cout << fmt::format("  e_d avg {:.4f} m, max {:.4f} m; e_t avg {:.4f} m, max {:.4f} m; e_theta avg {:.2f} "
                               "deg, max {:.2f} deg; e_h {:.3f}, e_h_paper {:.3f}; {:.2f} s{}\n",
                               m.e_d_avg, m.e_d_max, m.e_t_avg, m.e_t_max, m.e_theta_avg_deg, m.e_theta_max_deg, m.e_h,
                               m.e_h_paper, s.result.duration, s.result.completed ? "" : " (did not finish)");
    });
    return kExitOk;
  }

  const auto run_range = [&](evaluation::SampleRange range) {
    evaluation::MonteCarloOptions o = mc;
    o.range = range;
    const std::size_t n = range.last - range.first;
    std::size_t step = std::max<std::size_t>(1, n / 20);
    o.progress = [&](std::size_t done, std::size_t total) {
      if (done % step == 0 || done == total) {
        Note(g, fmt::format("validate: {}/{} samples ({:.0f} %)", done, total,
                            100.0 * static_cast<double>(done) / static_cast<double>(total)));
      }
    };
    const std::vector<evaluation::MonteCarloSample> samples = evaluation::RunMonteCarlo(job.config, job.robot, o);
    nlohmann::json runs = nlohmann::json::array();
    for (const auto& s : samples) {
      runs.push_back(SampleJson(s, Passed(s.result, job.max_distance, job.max_e_h), evaluation::ApplyDraw(job.robot, s.draw)));
    }
    return runs;
  };
  ShardedJob sharded;
  sharded.shard_format = kShardFormat;
  sharded.list = "runs";
  sharded.header = header;
  sharded.extra = {{"keep_worst", f.keep_worst}};
  sharded.count = f.samples;
  sharded.run = run_range;
  sharded.on_shard = [&](std::size_t i, std::size_t n, evaluation::SampleRange range, bool local) {
    if (local) {
      Note(g, fmt::format("validate: shard {}/{} (samples {} to {})", i, n, range.first, range.last - 1));
    } else {
      Note(g, fmt::format("validate: shard {}/{}: samples {} to {} on {} worker(s)", i, n, range.first, range.last - 1,
                          common::WorkerCount(job.jobs, range.last - range.first)));
    }
  };
  sharded.on_whole = [&]() {
    Note(g, fmt::format("validate: {} Monte-Carlo samples over {} cases on {} worker(s)", f.samples, job.cases.size(),
                        common::WorkerCount(job.jobs, f.samples)));
  };
  nlohmann::json runs;
  int code = kExitOk;
  if (!RunShards(g, f.shard, sharded, job.output, &runs, &code)) return code;
  const nlohmann::json doc = MonteCarloDocument(header, runs, f.keep_worst);
  const double pass_share = doc["summary"]["pass_share"].get<double>();
  EmitDocument(g, DocumentText(doc), job.output, [&]() {
    const auto& s = doc["summary"];
    std::cout << fmt::format("Monte-Carlo validation: {} samples (seed {}), {} cases, {} plant\n", f.samples, job.seed,
                             job.cases.size(), job.plant);
    std::cout << fmt::format("spread: K {:.1f} %, tau {:.1f} %, L {:.4f} s, dead zone {:.1f} %, floor friction "
                             "{:.1f} %, loop {:.1f} % (log-normal; L normal)\n",
                             100 * mc.spread.K, 100 * mc.spread.tau, mc.spread.L, 100 * mc.spread.dead_zone,
                             100 * mc.spread.floor_friction, 100 * mc.spread.latency);
    std::cout << fmt::format("{:<20} {:>5} {:>10} {:>10} {:>10} {:>10}\n", "metric", "unit", "median", "p95", "worst",
                             "mean");
    for (const auto& m : kMetrics) {
      const auto& d = s["metrics"][m.name];
      if (!d.contains("median")) continue;
      const double scale = std::string(m.name) == "saturated_fraction" ? 100.0 : 1.0;
      std::cout << fmt::format("{:<20} {:>5} {:>10.4f} {:>10.4f} {:>10.4f} {:>10.4f}\n", m.name,
                               scale == 100.0 ? "%" : m.unit, scale * d["median"].get<double>(),
                               scale * d["p95"].get<double>(), scale * d["worst"].get<double>(),
                               scale * d["mean"].get<double>());
    }
    std::cout << fmt::format("\n{:<10} {:>7} {:>3} {:>5} {:>7} {:>9} {:>9} {:>9} {:>11}\n", "trajectory", "speed", "M",
                             "runs", "pass", "e_h med", "e_h p95", "e_h worst", "e_d,max p95");
    std::cout << fmt::format("{:<10} {:>7} {:>3} {:>5} {:>7} {:>9} {:>9} {:>9} {:>11}\n", "", "[m/s]", "", "", "[%]",
                             "[-]", "[-]", "[-]", "[m]");
    for (const auto& c : s["cases"]) {
      if (c["runs"].get<std::size_t>() == 0) continue;
      std::cout << fmt::format("{:<10} {:>7.2f} {:>3} {:>5} {:>7.1f} {:>9.3f} {:>9.3f} {:>9.3f} {:>11.4f}\n",
                               c["trajectory"].get<std::string>(), c["speed"].get<double>(), c["M"].get<int>(),
                               c["runs"].get<std::size_t>(), 100.0 * c["pass_share"].get<double>(),
                               c["e_h"].value("median", 0.0), c["e_h"].value("p95", 0.0), c["e_h"].value("worst", 0.0),
                               c["e_d_max"].value("p95", 0.0));
    }
    std::cout << fmt::format("\npassed: {} of {} runs ({:.1f} %; completed, e_d,max <= {} m{})\n",
                             s["passed"].get<std::size_t>(), s["runs"].get<std::size_t>(), 100.0 * pass_share,
                             job.max_distance, job.max_e_h > 0 ? fmt::format(", e_h <= {}", job.max_e_h) : "");
    if (!doc["worst"].empty()) std::cout << "worst runs (replay with the command):\n";
    for (const auto& w : doc["worst"]) {
      std::cout << fmt::format("  sample {:>5} {:<10} {:.2f} m/s: e_h {}, e_d,max {} m{}\n    {}\n",
                               w["sample"].get<std::size_t>(), w["trajectory"].get<std::string>(),
                               w["speed"].get<double>(), w["e_h"].is_number() ? fmt::format("{:.3f}", w["e_h"].get<double>()) : "-",
                               w["e_d_max"].is_number() ? fmt::format("{:.4f}", w["e_d_max"].get<double>()) : "-",
                               w["passed"].get<bool>() ? "" : " (failed)", w["replay"].get<std::string>());
    }
  });
  if (pass_share < f.min_pass_share) {
    Warn(fmt::format("{:.1f} % of the runs pass, below --min-pass-share {:.1f} %", 100.0 * pass_share,
                     100.0 * f.min_pass_share));
    return kExitRejected;
  }
  return kExitOk;
}



namespace {

void CheckMonteCarloHeader(const ShardShape& x, const nlohmann::json& h) {
  using K = ShardShape::Kind;
  for (const char* key : {"controller", "robot_file", "models", "deadzone", "plant", "feedforward"}) {
    x.Need(h, "header", key, K::kString);
  }
  for (const auto& t : x.Need(h, "header", "trajectories", K::kArray)) {
    if (!t.is_string()) x.Fail("header.trajectories", "expected a list of names");
  }
  for (const auto& v : x.Need(h, "header", "speeds", K::kArray)) {
    if (!v.is_number()) x.Fail("header.speeds", "expected a list of numbers");
  }
  x.Need(h, "header", "horizon", K::kNumber);
  const auto& spread = x.Need(h, "header", "spread", K::kObject);
  x.Need(spread, "header.spread", "floor_friction", K::kNumber);
  x.Need(spread, "header.spread", "latency", K::kNumber);
  x.Need(h, "header", "samples", K::kUnsigned);
  x.Need(h, "header", "seed", K::kUnsigned);
  const auto& acceptance = x.Need(h, "header", "acceptance", K::kObject);
  x.Need(acceptance, "header.acceptance", "max_distance_error", K::kNumber);
  x.Need(acceptance, "header.acceptance", "max_e_h", K::kNumber);
  const auto& cases = x.Need(h, "header", "cases", K::kArray);
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const std::string at = "header.cases[" + std::to_string(c) + "]";
    for (const char* key : {"trajectory", "speed", "M"}) x.Need(cases[c], at, key, K::kAny);
  }
}

void CheckMonteCarloRun(const ShardShape& x, const nlohmann::json& r, std::size_t k, std::size_t n_cases,
                        const nlohmann::json& acceptance) {
  using K = ShardShape::Kind;
  const std::string at = "runs[" + std::to_string(k) + "]";
  if (!r.is_object()) x.Fail(at, "found " + common::Describe(r) + ", expected a run record (object)");
  x.Need(r, at, "sample", K::kUnsigned);
  x.Need(r, at, "seed", K::kAny);
  x.Need(r, at, "draw", K::kAny);
  x.Need(r, at, "passed", K::kBool);
  x.Need(r, at, "completed", K::kBool);
  const auto& metrics = x.Need(r, at, "metrics", K::kObject);
  // Every metric is read with operator[] on a const document: a missing key there is undefined
  // behaviour (a swapped line wrote `"e_h": ,` into the merged document).
  for (const auto& m : kMetrics) {
    const auto& v = x.Need(metrics, at + ".metrics", m.name, K::kAny);
    if (!v.is_number() && !v.is_null()) {
      x.Fail(at + ".metrics." + m.name, "found " + common::Describe(v) + ", expected a number or null");
    }
    // Errors, times and shares are never negative.
    if (v.is_number() && !(v.get<double>() >= 0.0)) {
      x.Fail(at + ".metrics." + m.name, fmt::format("found {}, expected a value >= 0", v.get<double>()));
    }
  }
  // The verdict is the metrics' under the header's acceptance, as the run gave it: a shard whose
  // flag says otherwise was edited or is corrupt, and its counts would be wrong.
  const double max_distance = acceptance["max_distance_error"].get<double>();
  const double max_e_h = acceptance["max_e_h"].get<double>();
  const auto& e_d_max = metrics["e_d_max"];
  const auto& e_h = metrics["e_h"];
  const bool expected = r["completed"].get<bool>() && e_d_max.is_number() && e_d_max.get<double>() <= max_distance &&
                        (max_e_h <= 0.0 || (e_h.is_number() && e_h.get<double>() <= max_e_h));
  if (r["passed"].get<bool>() != expected) {
    x.Fail(at + ".passed", fmt::format("found {}, but its metrics give {} under the header's acceptance (e_d,max {} "
                                       "m, at most {} m); an edited or corrupt shard",
                                       r["passed"].get<bool>(), expected,
                                       e_d_max.is_number() ? fmt::format("{}", e_d_max.get<double>()) : "null",
                                       max_distance));
  }
  const auto c = x.Need(r, at, "case", K::kUnsigned).get<std::uint64_t>();
  if (c >= n_cases) {
    x.Fail(at + ".case", fmt::format("found {}, expected below the header's {} cases", c, n_cases));
  }
}

}  // namespace

ShardKind MonteCarloShardKind() {
  ShardKind k;
  k.shard_format = kShardFormat;
  k.list = "runs";
  k.check_header = [](const ShardShape& x, const nlohmann::json& first) {
    CheckMonteCarloHeader(x, first["header"]);
    if (first.contains("keep_worst")) (void)x.Need(first, "", "keep_worst", ShardShape::Kind::kUnsigned);
  };
  k.check_item = [](const ShardShape& x, const nlohmann::json& r, std::size_t index, const nlohmann::json& first) {
    CheckMonteCarloRun(x, r, index, first["header"]["cases"].size(), first["header"]["acceptance"]);
  };
  k.document = [](const nlohmann::json& first, const nlohmann::json& items, const std::vector<std::string>& origin) {
    const auto& h = first["header"];
    if (!h.contains("samples") || items.size() != h["samples"].get<std::size_t>()) {
      throw std::invalid_argument(fmt::format("SHARDS: {} runs in all, expected {} samples", items.size(),
                                              h.value("samples", nlohmann::json()).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)));
    }
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (items[i].value("sample", nlohmann::json()) != nlohmann::json(i)) {
        throw std::invalid_argument(fmt::format("{}: run {} of the merge is sample {}, expected {}", origin[i], i,
                                                items[i].value("sample", nlohmann::json()).dump(), i));
      }
    }
    return MonteCarloDocument(h, items, first.value("keep_worst", std::size_t{5}));
  };
  return k;
}

}  // namespace omnitune::workflow
