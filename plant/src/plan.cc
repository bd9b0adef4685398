#include "omnitune/plant/plan.h"

#include <fmt/format.h>

#include "omnitune/common/input_check.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <stdexcept>

#include "omnitune/common/input_check.h"
#include "omnitune/common/yaml_reader.h"

namespace omnitune::plant {

namespace yaml = common::yaml;

const char* ToString(PlanKind kind) noexcept {
  switch (kind) {
    case PlanKind::kWheelStep:
      return "wheel_step";
    case PlanKind::kBodyStep:
      return "body_step";
    case PlanKind::kDeadzone:
      return "deadzone";
  }
  return "?";
}

std::string PlannedExperiment::FileOf(int n) const {
  // Every "{n}" (a folder per trial and a file per trial: "t{n}/log_{n}.csv").
  std::string f = file;
  const std::string number = std::to_string(n);
  for (std::size_t pos = f.find("{n}"); pos != std::string::npos; pos = f.find("{n}", pos + number.size())) {
    f.replace(pos, 3, number);
  }
  return f;
}

double PlannedExperiment::Duration() const {
  switch (kind) {
    case PlanKind::kWheelStep:
    case PlanKind::kBodyStep:
      return 2.0 * lead +
             hold * static_cast<double>(levels.size() * static_cast<std::size_t>(cycles));
    case PlanKind::kDeadzone: {
      const int n = static_cast<int>(std::floor((stop - start) / step + 1e-9)) + 1;
      return lead + n * (hold + rest);
    }
  }
  return 0.0;
}

control::WheelPiParams PaperWheelPi() {
  control::WheelPiParams p;
  p.Kc = 0.547957;
  p.Ti = 0.208736;
  p.period = 0.01;
  p.v_max = 24.0;
  p.dead_zone = {1.3030, 0.5212};
  p.anti_windup = control::AntiWindup::kConditional;
  p.reset_on_zero_reference = true;
  return p;
}

namespace {

// A log name that stays inside the output folder, keeps clear of the manifest and is a name
// the file system accepts; `fail(key, what)` throws.
template <typename Fail>
void CheckOutputName(const std::string& file, const Fail& fail) {
  try {
    common::CheckPath(file, "");
  } catch (const std::invalid_argument& ex) {
    fail("file", ex.what());
  }
  for (const auto& part : std::filesystem::path(file)) {
    if (part == "..") {
      fail("file", "'" + common::Excerpt(file) + "' climbs out with '..', expected a path inside the output folder");
    }
  }
  const std::string normal = std::filesystem::path(file).lexically_normal().string();
  if (normal == "." || normal.empty()) {
    fail("file", "'" + common::Excerpt(file) + "' names the output folder itself, expected a file name");
  }
  if (file.front() == '~') {
    // No shell reads the plan: "~/w.csv" would become a folder named "~" inside the output.
    fail("file", "'" + common::Excerpt(file) + "' starts with '~', which is not expanded to a home folder; "
                 "expected a path relative to the output folder");
  }
  if (normal == "dataset.yaml") {
    fail("file", "'" + common::Excerpt(file) + "' is the manifest simulate writes, expected another name");
  }
  if (normal != file || file.back() == '/') {
    fail("file", "'" + common::Excerpt(file) + "' is not a plain relative path (expected '" +
                     common::Excerpt(normal) + "', no '.', '..', '//' or trailing '/')");
  }
}

}  // namespace

void Plan::Validate() const {
  if (experiments.empty()) throw std::invalid_argument("experiments: empty, expected at least one");
  std::set<std::string> files;
  std::map<std::string, std::size_t> owner;  // file -> experiment index
  double total = 0.0;  // simulated time of the whole plan [s]
  for (std::size_t i = 0; i < experiments.size(); ++i) {
    const PlannedExperiment& e = experiments[i];
    const std::string p =
        (e.where.empty() ? "" : e.where + ": ") + "experiments[" + std::to_string(i) + "].";
    auto fail = [&](const std::string& key, const std::string& what) {
      throw std::invalid_argument(p + key + ": " + what);
    };
    if (e.file.empty()) fail("file", "empty, expected a relative path");
    if (std::filesystem::path(e.file).is_absolute())
      fail("file", "'" + e.file + "' is absolute, expected a path relative to the output folder");
    if (e.repeat < 1 || e.repeat > 1000) fail("repeat", std::to_string(e.repeat) + ", expected in [1, 1000]");
    if (e.repeat > 1 && e.file.find("{n}") == std::string::npos)
      fail("file", "'" + e.file + "' needs '{n}' (the trial number) with repeat > 1");
    for (int n = 1; n <= e.repeat; ++n) {
      const std::string f = e.FileOf(n);
      CheckOutputName(f, fail);
      if (!files.insert(f).second) fail("file", "'" + f + "' is written by another experiment");
      owner[f] = i;
    }
    if (!(e.hold > 0)) fail("hold", std::to_string(e.hold) + ", expected > 0 s");
    if (!(e.lead >= 0)) fail("lead", std::to_string(e.lead) + ", expected >= 0 s");
    if (e.kind == PlanKind::kDeadzone) {
      if (!(e.start > 0)) fail("start", std::to_string(e.start) + ", expected > 0 V");
      if (!(e.step > 0)) fail("step", std::to_string(e.step) + ", expected > 0 V");
      if (!(e.stop >= e.start)) fail("stop", std::to_string(e.stop) + ", expected >= start");
      if (!(e.rest >= 0)) fail("rest", std::to_string(e.rest) + ", expected >= 0 s");
      if ((e.stop - e.start) / e.step > 1000)
        fail("step", "more than 1000 levels, expected a coarser staircase");
    } else {
      if (e.levels.empty()) fail("levels", "empty, expected at least one level");
      if (e.cycles < 1) fail("cycles", std::to_string(e.cycles) + ", expected >= 1");
      // Wheel steps are voltages (a robot's supply is at most 1000 V, RobotDescription); body
      // steps are speeds in m/s or rad/s.
      const bool volts = e.kind == PlanKind::kWheelStep;
      const double bound = volts ? 1000.0 : 100.0;
      for (std::size_t j = 0; j < e.levels.size(); ++j) {
        if (!(std::fabs(e.levels[j]) <= bound)) {
          fail("levels[" + std::to_string(j) + "]",
               fmt::format("found {}, expected a level in [-{}, {}] {}", e.levels[j], bound, bound,
                           volts ? "V" : "m/s or rad/s"));
        }
      }
    }
    if (e.Duration() > 3600.0)
      fail("hold", "the experiment lasts more than an hour, expected a shorter plan");
    // Each trial is a bounded experiment, but 1000 trials or 2000 experiments of 59 minutes each
    // ran for days: the plan as a whole is bounded too.
    total += e.Duration() * static_cast<double>(e.repeat);
    if (total > 3600.0) {
      fail(e.repeat > 1 ? "repeat" : "hold",
           fmt::format("the plan reaches {:.0f} s of simulated time here, expected at most 3600 s in all", total));
    }
    if (e.kind == PlanKind::kBodyStep) {
      try {
        e.pi.Validate();
      } catch (const std::invalid_argument& ex) {
        fail("controller", ex.what());
      }
    }
  }
  // A log cannot also be the folder of another one (a.csv and a.csv/b.csv).
  for (const auto& [file, i] : owner) {
    for (auto dir = std::filesystem::path(file).parent_path(); !dir.empty(); dir = dir.parent_path()) {
      const auto clash = owner.find(dir.string());
      if (clash != owner.end()) {
        const PlannedExperiment& e = experiments[i];
        throw std::invalid_argument((e.where.empty() ? "" : e.where + ": ") + "experiments[" +
                                    std::to_string(i) + "].file: '" + common::Excerpt(file) +
                                    "' would be written inside '" + common::Excerpt(clash->first) +
                                    "', which experiments[" + std::to_string(clash->second) +
                                    "] writes as a file");
      }
    }
  }
}

namespace {

using yaml::Fail;

}  // namespace

Plan LoadPlan(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw std::invalid_argument(path + ": plan not found");
  return ParsePlan(common::ReadTextFile(path, "plan", common::kMaxConfigBytes), path);
}

Plan ParsePlan(std::string_view text, const std::string& path) {
  const YAML::Node root = common::LoadYamlText(text, path, "plan");
  yaml::CheckKeys(path, root, "", {"format", "name", "seed", "experiments"});
  const YAML::Node format = yaml::Require(path, root, "", "format", "'omnitune-plan/1'");
  if (yaml::GetString(path, format, "format") != "omnitune-plan/1") {
    Fail(path, format, "format",
         "found " + yaml::Describe(format) + ", expected 'omnitune-plan/1'");
  }
  Plan plan;
  plan.path = path;
  if (root["name"]) plan.name = yaml::GetString(path, root["name"], "name");
  if (root["seed"]) {
    const int s = yaml::GetInt(path, root["seed"], "seed");
    if (s < 0)
      Fail(path, root["seed"], "seed",
           "found " + yaml::Describe(root["seed"]) + ", expected an integer >= 0");
    plan.seed = static_cast<std::uint64_t>(s);
  }
  const YAML::Node exps = yaml::Require(path, root, "", "experiments", "a list of experiments");
  if (!exps.IsSequence() || exps.size() == 0) {
    Fail(path, exps, "experiments",
         "found " + yaml::Describe(exps) + ", expected a non-empty list");
  }
  for (std::size_t i = 0; i < exps.size(); ++i) {
    const YAML::Node e = exps[i];
    const std::string pre = "experiments[" + std::to_string(i) + "]";
    yaml::CheckKeys(path, e, pre,
                    {"kind", "motion", "file", "repeat", "levels", "hold", "cycles", "lead",
                     "start", "step", "stop", "rest", "controller"});
    PlannedExperiment x;
    x.where = yaml::Where(path, e);
    const YAML::Node kind =
        yaml::Require(path, e, pre, "kind", "wheel_step, body_step or deadzone");
    const std::string k = yaml::GetString(path, kind, pre + ".kind");
    if (k == "wheel_step") {
      x.kind = PlanKind::kWheelStep;
    } else if (k == "body_step") {
      x.kind = PlanKind::kBodyStep;
    } else if (k == "deadzone") {
      x.kind = PlanKind::kDeadzone;
    } else {
      Fail(path, kind, pre + ".kind",
           "unknown kind '" + k + "', expected wheel_step, body_step or deadzone");
    }
    const YAML::Node motion = yaml::Require(path, e, pre, "motion", "v, vn or w");
    const std::string m = yaml::GetString(path, motion, pre + ".motion");
    const std::optional<control::Axis> axis = control::ParseAxis(m);
    if (!axis) Fail(path, motion, pre + ".motion", "unknown motion '" + m + "', expected v, vn or w");
    x.motion = *axis;
    x.file = yaml::GetString(
        path, yaml::Require(path, e, pre, "file", "a CSV path relative to the output folder"),
        pre + ".file");
    auto num = [&](const char* key, double& out, bool positive, bool non_negative) {
      if (!e[key]) return;
      out = yaml::GetDouble(path, e[key], pre + "." + key);
      if (positive && !(out > 0))
        Fail(path, e[key], pre + "." + key,
             "found " + yaml::Describe(e[key]) + ", expected a value > 0");
      if (non_negative && !(out >= 0))
        Fail(path, e[key], pre + "." + key,
             "found " + yaml::Describe(e[key]) + ", expected a value >= 0");
    };
    auto integer = [&](const char* key, int& out) {
      if (!e[key]) return;
      out = yaml::GetInt(path, e[key], pre + "." + key);
      if (out < 1)
        Fail(path, e[key], pre + "." + key,
             "found " + yaml::Describe(e[key]) + ", expected an integer >= 1");
    };
    integer("repeat", x.repeat);
    integer("cycles", x.cycles);
    num("hold", x.hold, true, false);
    num("lead", x.lead, false, true);
    if (x.kind == PlanKind::kDeadzone) {
      for (const char* key : {"start", "step", "stop"}) {
        if (!e[key])
          Fail(path, e, pre + "." + key, "missing, expected a voltage [V] (deadzone staircase)");
      }
      if (e["levels"])
        Fail(path, e["levels"], pre + ".levels",
             "not used by a deadzone staircase, expected start, step, stop");
      num("start", x.start, true, false);
      num("step", x.step, true, false);
      num("stop", x.stop, true, false);
      num("rest", x.rest, false, true);
      if (x.stop < x.start)
        Fail(path, e["stop"], pre + ".stop",
             "found " + yaml::Describe(e["stop"]) + ", expected >= start");
    } else {
      const YAML::Node levels = yaml::Require(
          path, e, pre, "levels",
          x.kind == PlanKind::kWheelStep ? "a list of voltages [V]" : "a list of references");
      x.levels = yaml::GetList(path, levels, pre + ".levels");
      if (x.levels.empty())
        Fail(path, levels, pre + ".levels", "empty, expected at least one level");
      for (const char* key : {"start", "step", "stop", "rest"}) {
        if (e[key]) Fail(path, e[key], pre + "." + key, std::string("only for kind deadzone"));
      }
    }
    x.pi = PaperWheelPi();
    if (e["controller"]) {
      const YAML::Node c = e["controller"];
      const std::string cp = pre + ".controller";
      if (x.kind != PlanKind::kBodyStep) Fail(path, c, cp, "only for kind body_step");
      yaml::CheckKeys(path, c, cp,
                      {"Kc", "Ti", "v_max", "V0", "Vd", "anti_windup", "reset_on_zero_reference"});
      if (c["Kc"]) x.pi.Kc = yaml::GetDouble(path, c["Kc"], cp + ".Kc");
      if (c["Ti"]) x.pi.Ti = yaml::GetDouble(path, c["Ti"], cp + ".Ti");
      if (c["v_max"]) x.pi.v_max = yaml::GetDouble(path, c["v_max"], cp + ".v_max");
      if (c["V0"]) x.pi.dead_zone.V0 = yaml::GetDouble(path, c["V0"], cp + ".V0");
      if (c["Vd"]) x.pi.dead_zone.Vd = yaml::GetDouble(path, c["Vd"], cp + ".Vd");
      if (c["anti_windup"]) {
        const std::string a = yaml::GetString(path, c["anti_windup"], cp + ".anti_windup");
        if (a == "conditional") {
          x.pi.anti_windup = control::AntiWindup::kConditional;
        } else if (a == "back_calculation") {
          x.pi.anti_windup = control::AntiWindup::kBackCalculation;
        } else {
          Fail(path, c["anti_windup"], cp + ".anti_windup",
               "unknown '" + a + "', expected conditional or back_calculation");
        }
      }
      if (c["reset_on_zero_reference"]) {
        x.pi.reset_on_zero_reference =
            yaml::GetBool(path, c["reset_on_zero_reference"], cp + ".reset_on_zero_reference");
      }
      try {
        x.pi.Validate();
      } catch (const std::invalid_argument& ex) {
        Fail(path, c, cp, ex.what());
      }
    }
    plan.experiments.push_back(std::move(x));
  }
  try {
    plan.Validate();
  } catch (const std::invalid_argument& ex) {
    throw std::invalid_argument(
        std::string(ex.what()).rfind(path, 0) == 0 ? ex.what() : path + ": " + ex.what());
  }
  return plan;
}

}  // namespace omnitune::plant
