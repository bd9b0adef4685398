// validate --samples: Monte-Carlo validation over the identified spread; shards, Slurm, merge.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <sys/wait.h>
#include <unistd.h>

#include "montecarlo.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/common/input_check.h"
#include "omnitune/evaluation/monte_carlo.h"
#include "omnitune/evaluation/parallel.h"
#include "omnitune/trajectory/reference.h"

namespace omnitune::app {

namespace fs = std::filesystem;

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

std::string Shell(const std::string& arg) {
  if (!arg.empty() && arg.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=,:+@%") ==
                          std::string::npos) {
    return arg;
  }
  std::string out = "'";
  for (char c : arg) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string JoinShell(const std::vector<std::string>& args) {
  std::string out;
  for (const auto& a : args) out += (out.empty() ? "" : " ") + Shell(a);
  return out;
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
  return JoinShell(a);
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

void AddShardOptions(CLI::App* sub, ShardOptions& o) {
  sub->add_option("--shard", o.shard, "Run shard i of n (i/n, 0-based) and write a shard document for 'omnitune merge'");
  sub->add_option("--slurm", o.slurm,
                  "Write a Slurm job array (one task per shard) and a dependent merge job into this folder");
  sub->add_option("--shards", o.shards, "Number of shards (array tasks) with --slurm or --local-shards");
  sub->add_flag("--submit", o.submit, "With --slurm: submit the jobs with sbatch (otherwise print the commands)");
  sub->add_flag("--local-shards", o.local,
                "With --slurm: run the shards on this machine (every core), one after the other, then merge");
  sub->add_option("--slurm-cpus", o.slurm_cpus, "With --slurm: CPUs per array task (the shard's -j)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  sub->add_option("--sbatch-option", o.sbatch_options,
                  "With --slurm: an extra '#SBATCH --OPTION' line, e.g. partition=short or time=00:10:00 (repeatable)");
  sub->add_option("--slurm-prologue", o.prologue,
                  "With --slurm: a shell line run before each job's command, e.g. 'module load bullet' (repeatable)");
}

void ParseShard(const std::string& text, std::size_t* index, std::size_t* count) {
  const auto slash = text.find('/');
  std::size_t i = 0, n = 0;
  bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size();
  if (ok) {
    try {
      std::size_t a = 0, b = 0;
      const std::string left = text.substr(0, slash), right = text.substr(slash + 1);
      ok = left.find_first_not_of("0123456789") == std::string::npos &&
           right.find_first_not_of("0123456789") == std::string::npos;
      if (ok) {
        i = std::stoul(left, &a);
        n = std::stoul(right, &b);
      }
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok || n == 0 || i >= n) {
    throw std::invalid_argument("--shard: '" + common::Excerpt(text) + "', expected i/n with 0 <= i < n");
  }
  *index = i;
  *count = n;
}

std::vector<std::string> JobCommand(const std::vector<std::string>& argv) {
  static const std::vector<std::string> kWithValue = {"--shard",  "--slurm", "--shards", "--slurm-cpus",
                                                      "--sbatch-option", "--slurm-prologue", "-o", "--output",
                                                      "-j",       "--jobs"};
  static const std::vector<std::string> kFlags = {"--submit", "--local-shards", "--json"};
  std::vector<std::string> out;
  for (std::size_t i = 1; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (std::find(kFlags.begin(), kFlags.end(), a) != kFlags.end()) continue;
    if (std::find(kWithValue.begin(), kWithValue.end(), a) != kWithValue.end()) {
      ++i;
      continue;
    }
    bool joined = false;
    for (const auto& w : kWithValue) {
      if (w.size() > 2 && a.rfind(w + "=", 0) == 0) joined = true;
    }
    if (a.size() > 2 && (a.rfind("-o", 0) == 0 || a.rfind("-j", 0) == 0) && a[1] != '-') joined = true;
    if (!joined) out.push_back(a);
  }
  return out;
}

namespace {

std::string SelfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("omnitune") : p.string();
}

// Runs a shell command, returns its exit status and its stdout.
int RunCapture(const std::string& command, std::string* out) {
  FILE* p = ::popen(command.c_str(), "r");
  if (p == nullptr) return -1;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) *out += buf;
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

int WriteSlurmJob(const GlobalOptions& g, const ShardOptions& o, std::size_t shards,
                  const std::vector<std::string>& command, const std::string& output) {
  if (output.empty()) throw std::invalid_argument("--slurm: needs -o (the merged document's path)");
  RefuseWritingOverAnInput(output);  // the merge job would replace an input of this run
  if (shards == 0) throw std::invalid_argument("--slurm: needs --shards N (N >= 1 array tasks)");
  const std::string dir = fs::absolute(o.slurm).lexically_normal().string();
  const std::string cwd = fs::current_path().string();
  const std::string exe = SelfExe();
  const std::string out_abs = fs::absolute(output).lexically_normal().string();
  // A job script is lines of shell: a path with a line break would end a comment or a command
  // there and run the rest.
  for (const auto& [what, path] : {std::pair<const char*, const std::string&>{"--slurm", dir}, {"the working folder", cwd},
                                   {"-o", out_abs}, {"the omnitune executable", exe}}) {
    if (path.find_first_of("\n\r") != std::string::npos) {
      throw std::invalid_argument(std::string(what) + ": '" + common::Excerpt(path, 200) +
                                  "' holds a line break, which a job script cannot carry; expected a path without one");
    }
  }
  std::error_code ec;
  fs::create_directories(o.slurm, ec);
  if (ec || !fs::is_directory(o.slurm)) throw std::invalid_argument("--slurm: cannot create folder '" + o.slurm + "'");
  std::string extra;
  for (const auto& opt : o.sbatch_options) {
    if (opt.empty() || opt.find('\n') != std::string::npos) {
      throw std::invalid_argument("--sbatch-option: '" + common::Excerpt(opt) + "', expected one line");
    }
    extra += "#SBATCH --" + (opt.rfind("--", 0) == 0 ? opt.substr(2) : opt) + "\n";
  }
  std::string prologue;
  for (const auto& line : o.prologue) {
    if (line.find('\n') != std::string::npos) {
      throw std::invalid_argument("--slurm-prologue: '" + common::Excerpt(line) + "', expected one line");
    }
    prologue += line + "\n";
  }
  std::vector<std::string> task = {exe};
  task.insert(task.end(), command.begin(), command.end());
  const std::string array = fmt::format(
      "#!/bin/sh\n"
      "# omnitune: {} shards of one job; each array task runs one shard.\n"
      "#SBATCH --job-name=omnitune-shards\n"
      "#SBATCH --array=0-{}\n"
      "#SBATCH --cpus-per-task={}\n"
      "#SBATCH --chdir={}\n"
      "#SBATCH --output={}/task_%a.log\n"
      "{}"
      "set -e\n"
      "{}"
      "exec {} --shard \"$SLURM_ARRAY_TASK_ID/{}\" -j \"${{SLURM_CPUS_PER_TASK:-{}}}\" -o {}/shard_$SLURM_ARRAY_TASK_ID.json\n",
      shards, shards - 1, o.slurm_cpus, Shell(cwd), Shell(dir), extra, prologue, JoinShell(task), shards, o.slurm_cpus,
      Shell(dir));
  std::vector<std::string> merge_cmd = {exe, "merge", "-o", out_abs};
  std::string merge_line = JoinShell(merge_cmd);
  merge_line += fmt::format(" {}/shard_*.json", Shell(dir));
  const std::string merge = fmt::format(
      "#!/bin/sh\n"
      "# omnitune: merges the {} shards into {}.\n"
      "#SBATCH --job-name=omnitune-merge\n"
      "#SBATCH --cpus-per-task=1\n"
      "#SBATCH --chdir={}\n"
      "#SBATCH --output={}/merge.log\n"
      "{}"
      "set -e\n"
      "{}"
      "exec {}\n",
      shards, out_abs, Shell(cwd), Shell(dir), extra, prologue, merge_line);
  const std::string array_path = (fs::path(dir) / "array.sbatch").string();
  const std::string merge_path = (fs::path(dir) / "merge.sbatch").string();
  WriteFileAtomic(array_path, array);
  WriteFileAtomic(merge_path, merge);
  Note(g, fmt::format("wrote {} and {}", array_path, merge_path));
  if (!o.submit) {
    std::cout << fmt::format("# submit with:\njob=$(sbatch --parsable {})\nsbatch --dependency=afterok:$job {}\n",
                             Shell(array_path), Shell(merge_path));
    return kExitOk;
  }
  // sbatch --parsable prints "<job id>[;<cluster>]"; anything else is refused before it could reach
  // the next command line, and sbatch's own reason (stderr too) is in the message.
  const auto submit = [&](const std::string& args, const std::string& script) {
    std::string printed;
    const int status = RunCapture("sbatch --parsable " + args + Shell(script) + " 2>&1", &printed);
    const std::string reason = common::Excerpt(printed.substr(0, printed.find_last_not_of(" \n") + 1), 400);
    if (status != 0) {
      throw std::invalid_argument("--submit: sbatch " + (status == 127 ? std::string("not found") : "refused " + script) +
                                  " (exit " + std::to_string(status) + "): " + reason);
    }
    const std::string id = printed.substr(0, printed.find_first_of(";\n"));
    if (id.empty() || id.size() > 20 || id.find_first_not_of("0123456789") != std::string::npos) {
      throw std::invalid_argument("--submit: sbatch printed '" + reason + "' for " + script +
                                  ", expected a job id (digits); nothing more submitted");
    }
    return id;
  };
  const std::string id = submit("", array_path);
  const std::string merge_id = submit("--dependency=afterok:" + id + " ", merge_path);
  std::cout << fmt::format("submitted array job {} ({} tasks) and merge job {} (after it) -> {}\n", id, shards,
                           merge_id, out_abs);
  return kExitOk;
}

void AddMonteCarloOptions(CLI::App* sub, MonteCarloFlags& o) {
  sub->add_option("--samples", o.samples,
                  "Monte-Carlo: run N plants drawn from the identified spread (needs --models); sample i plays case "
                  "i mod (trajectories x speeds)");
  sub->add_option("--models", o.models, "With --samples: ident's models.json (K, tau, L spread)");
  sub->add_option("--deadzone", o.deadzone, "With --samples: deadzone.json (dead-zone spread)");
  sub->add_option("--floor-friction-spread", o.floor_friction_spread,
                  "With --samples: relative std of the floor friction (log-normal)")
      ->capture_default_str();
  sub->add_option("--loop-spread", o.loop_spread,
                  "With --samples: relative std of each loop latency and of the reference lag (log-normal)")
      ->capture_default_str();
  sub->add_option("--horizon", o.horizon, "Play only the first S seconds of each trajectory [s] (0: all)")
      ->capture_default_str();
  sub->add_option("--min-pass-share", o.min_pass_share,
                  "With --samples: acceptance, the smallest share of runs that pass, in [0, 1]")
      ->capture_default_str();
  sub->add_option("--keep-worst", o.keep_worst, "With --samples: worst runs kept for replay")->capture_default_str();
  sub->add_option("--replay", o.replay, "With --samples: run sample I alone (a worst run's replay)");
  sub->add_option("--write-robot", o.write_robot, "With --replay: write the drawn robot description (YAML)");
  AddShardOptions(sub, o.shard);
}

int RunMonteCarloValidate(const Registry& reg, const MonteCarloFlags& f, MonteCarloJob job) {
  const GlobalOptions& g = reg.global;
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
  if (!(f.floor_friction_spread >= 0.0 && f.floor_friction_spread <= 1.0)) {
    throw std::invalid_argument(fmt::format("--floor-friction-spread: {}, expected 0 to 1", f.floor_friction_spread));
  }
  if (!(f.loop_spread >= 0.0 && f.loop_spread <= 1.0)) {
    throw std::invalid_argument(fmt::format("--loop-spread: {}, expected 0 to 1", f.loop_spread));
  }
  ApplyHorizon(job.cases, f.horizon);
  evaluation::MonteCarloOptions mc;
  mc.samples = f.samples;
  mc.seed = job.seed;
  RequireFile(f.models, "--models");
  const tuning::ModelsInput models = tuning::ReadModels(f.models);
  std::optional<tuning::DeadzoneInput> deadzone;
  if (!f.deadzone.empty()) {
    RequireFile(f.deadzone, "--deadzone");
    deadzone = tuning::ReadDeadzone(f.deadzone, /*require_compensation=*/false);
  }
  mc.spread = evaluation::SpreadFromInputs(models, deadzone ? &*deadzone : nullptr, f.floor_friction_spread, f.loop_spread);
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
    EmitDocument(g, doc, job.output, [&]() {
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
  const auto shard_doc = [&](std::size_t i, std::size_t n, evaluation::SampleRange range, const nlohmann::json& runs) {
    return nlohmann::json{{"format", kShardFormat},
                          {"header", header},
                          {"keep_worst", f.keep_worst},
                          {"shard", {{"index", i}, {"count", n}, {"first", range.first}, {"last", range.last}}},
                          {"runs", runs}};
  };

  const ShardOptions& so = f.shard;
  if (!so.shard.empty()) {
    std::size_t i = 0, n = 0;
    ParseShard(so.shard, &i, &n);
    const evaluation::SampleRange range = evaluation::ShardRange(f.samples, i, n);
    if (job.output.empty()) throw std::invalid_argument("--shard: needs -o (the shard document)");
    Note(g, fmt::format("validate: shard {}/{}: samples {} to {} on {} worker(s)", i, n, range.first, range.last - 1,
                        common::WorkerCount(job.jobs, range.last - range.first)));
    const nlohmann::json doc = shard_doc(i, n, range, run_range(range));
    WriteFileAtomic(job.output, common::DumpJson(doc) + "\n");
    Note(g, "wrote " + job.output);
    return kExitOk;
  }
  if (!so.slurm.empty() && !so.local) {
    (void)evaluation::ShardRange(f.samples, 0, so.shards == 0 ? 1 : so.shards);
    return WriteSlurmJob(g, so, so.shards, JobCommand(g.argv), job.output);
  }

  nlohmann::json runs = nlohmann::json::array();
  if (so.local) {
    // The shards of the Slurm job, here: each on every core, written, read back and merged.
    if (so.slurm.empty() || so.shards == 0) throw std::invalid_argument("--local-shards: needs --slurm DIR and --shards N");
    (void)evaluation::ShardRange(f.samples, 0, so.shards);
    std::error_code ec;
    fs::create_directories(so.slurm, ec);
    if (ec || !fs::is_directory(so.slurm)) throw std::invalid_argument("--slurm: cannot create folder '" + so.slurm + "'");
    for (std::size_t i = 0; i < so.shards; ++i) {
      const evaluation::SampleRange range = evaluation::ShardRange(f.samples, i, so.shards);
      Note(g, fmt::format("validate: shard {}/{} (samples {} to {})", i, so.shards, range.first, range.last - 1));
      const std::string path = (fs::path(so.slurm) / fmt::format("shard_{}.json", i)).string();
      WriteFileAtomic(path, common::DumpJson(shard_doc(i, so.shards, range, run_range(range))) + "\n");
      const nlohmann::json shard = ReadJsonFile(path);
      for (const auto& r : shard.at("runs")) runs.push_back(r);
    }
  } else {
    Note(g, fmt::format("validate: {} Monte-Carlo samples over {} cases on {} worker(s)", f.samples, job.cases.size(),
                        common::WorkerCount(job.jobs, f.samples)));
    // Through the text form, exactly as a shard's runs reach merge.
    runs = nlohmann::json::parse(common::DumpJson(run_range({0, f.samples})));
  }
  const nlohmann::json doc = MonteCarloDocument(header, runs, f.keep_worst);
  const double pass_share = doc["summary"]["pass_share"].get<double>();
  EmitDocument(g, doc, job.output, [&]() {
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

// The shape merge relies on, checked before any value is used: a shard file is input like any
// other, and a run whose `case` is past the header's cases indexed past the end of a vector.
class ShardShape {
 public:
  explicit ShardShape(std::string path) : path_(std::move(path)) {}

  enum class Kind { kString, kNumber, kUnsigned, kBool, kObject, kArray, kAny };

  const nlohmann::json& Need(const nlohmann::json& parent, const std::string& where, const char* key, Kind kind) const {
    if (!parent.is_object()) Fail(where, "expected an object");
    const auto it = parent.find(key);
    const std::string at = where.empty() ? key : where + "." + key;
    if (it == parent.end()) Fail(at, "missing");
    const nlohmann::json& v = *it;
    const bool ok = kind == Kind::kString     ? v.is_string()
                    : kind == Kind::kNumber   ? v.is_number()
                    : kind == Kind::kUnsigned ? v.is_number_unsigned()
                    : kind == Kind::kBool     ? v.is_boolean()
                    : kind == Kind::kObject   ? v.is_object()
                    : kind == Kind::kArray    ? v.is_array()
                                              : true;
    if (!ok) {
      static const char* const names[] = {"a string", "a number", "a non-negative integer", "true or false",
                                          "an object", "a list", "a value"};
      Fail(at, "found " + common::Describe(v) + ", expected " + names[static_cast<int>(kind)]);
    }
    return v;
  }

  [[noreturn]] void Fail(const std::string& where, const std::string& what) const {
    throw std::invalid_argument(path_ + ": " + where + ": " + what);
  }

 private:
  std::string path_;
};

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

void RegisterMerge(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("merge", "Merge the shard documents of a split job (validate --samples, fleet)");
  struct Opts {
    std::vector<std::string> shards;
    std::string output;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("SHARDS", o->shards, "Shard documents (JSON), in any order")->required();
  sub->add_option("-o,--output", o->output, "The merged document");
  reg.Add(sub, [o, &reg]() -> int {
    struct Shard {
      std::string path;
      nlohmann::json doc;
    };
    std::vector<Shard> shards;
    for (const auto& p : o->shards) {
      RequireFile(p, "SHARDS");
      shards.push_back({p, ReadJsonFile(p)});
    }
    const auto& first = shards.front();
    const std::string format = first.doc.is_object() ? first.doc.value("format", "") : "";
    if (format != kShardFormat && format != "omnitune-fleet-shard/1") {
      throw std::invalid_argument(first.path + ": format: '" + common::Excerpt(format) +
                                  "', expected omnitune-montecarlo-shard/1 or omnitune-fleet-shard/1");
    }
    const char* list = format == kShardFormat ? "runs" : "robots";
    std::size_t count = 0;
    // By index: a map, not a vector of `count` slots, since the count is the file's word (a count of
    // 2^64 - 1 asked for a vector that size).
    std::map<std::size_t, const Shard*> by_index;
    for (const auto& s : shards) {
      const auto& d = s.doc;
      if (!d.is_object() || d.value("format", "") != format) {
        throw std::invalid_argument(s.path + ": format: expected " + format + " like " + first.path);
      }
      for (const char* key : {"header", "shard", list}) {
        if (!d.contains(key)) throw std::invalid_argument(s.path + ": key '" + key + "' missing");
      }
      if (d["header"] != first.doc["header"] || d.value("keep_worst", nlohmann::json()) != first.doc.value("keep_worst", nlohmann::json())) {
        throw std::invalid_argument(s.path + ": header: differs from " + first.path + "'s (shards of another job?)");
      }
      const auto& sh = d["shard"];
      if (!sh.contains("index") || !sh["index"].is_number_unsigned() || !sh.contains("count") ||
          !sh["count"].is_number_unsigned()) {
        throw std::invalid_argument(s.path + ": shard: expected index and count (non-negative integers)");
      }
      const auto n = sh["count"].get<std::size_t>(), i = sh["index"].get<std::size_t>();
      if (count == 0) count = n;
      if (n != count || i >= n) {
        throw std::invalid_argument(fmt::format("{}: shard: {}/{}, expected i/{} with i < {}", s.path, i, n, count, count));
      }
      if (const auto at = by_index.find(i); at != by_index.end()) {
        throw std::invalid_argument(fmt::format("{}: shard {}/{} also in {}", s.path, i, n, at->second->path));
      }
      by_index[i] = &s;
    }
    // The first index without a shard: a gap among the given ones, or the one after them.
    std::size_t expected = 0;
    for (const auto& [i, s] : by_index) {
      if (i != expected) break;
      ++expected;
    }
    if (expected < count) throw std::invalid_argument(fmt::format("SHARDS: shard {}/{} missing", expected, count));
    const bool montecarlo = format == kShardFormat;
    if (montecarlo) {
      CheckMonteCarloHeader(ShardShape(first.path), first.doc["header"]);
      if (first.doc.contains("keep_worst")) {
        (void)ShardShape(first.path).Need(first.doc, "", "keep_worst", ShardShape::Kind::kUnsigned);
      }
    } else {
      CheckFleetHeader(ShardShape(first.path), first.doc["header"]);
    }
    const std::size_t n_cases = montecarlo ? first.doc["header"]["cases"].size() : 0;
    nlohmann::json items = nlohmann::json::array();
    std::vector<std::string> origin;  // per item: "<shard file>: <list>[k]", for messages
    for (const auto& [index, s] : by_index) {
      const ShardShape x(s->path);
      if (!s->doc[list].is_array()) x.Fail(list, "found " + common::Describe(s->doc[list]) + ", expected a list");
      std::size_t k = 0;
      for (const auto& r : s->doc[list]) {
        if (montecarlo) {
          CheckMonteCarloRun(x, r, k++, n_cases, first.doc["header"]["acceptance"]);
        } else {
          CheckFleetRobot(x, r, k++);
        }
        items.push_back(r);
        origin.push_back(fmt::format("{}: {}[{}]", s->path, list, k - 1));
      }
    }
    nlohmann::json doc;
    if (format == kShardFormat) {
      const auto& h = first.doc["header"];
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
      doc = MonteCarloDocument(h, items, first.doc.value("keep_worst", std::size_t{5}));
    } else {
      const auto& h = first.doc["header"];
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
      doc = FleetDocument(h, items);
    }
    EmitDocument(reg.global, doc, o->output, [&]() {
      std::cout << fmt::format("merged {} shards ({} {}) into {}\n", count, items.size(), list,
                               o->output.empty() ? "(no -o given)" : o->output);
    });
    return kExitOk;
  });
}

}  // namespace omnitune::app
