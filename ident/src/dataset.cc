#include "omnitune/ident/dataset.h"

#include "omnitune/common/input_check.h"
#include "omnitune/common/yaml_reader.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <functional>
#include <charconv>
#include <map>
#include <memory>
#include <muParser.h>
#include <memory>
#include <re2/re2.h>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <unordered_map>

#include "bag_manifest.h"
#include "omnitune/ident/log_reader.h"

namespace omnitune::ident {

std::string LeadingIdentifier(const std::string& name) {
  std::size_t k = 0;
  while (k < name.size() && (std::isalnum(static_cast<unsigned char>(name[k])) || name[k] == '_')) ++k;
  return name.substr(0, k);
}

namespace fs = std::filesystem;

const char* ToString(ExperimentKind kind) noexcept {
  switch (kind) {
    case ExperimentKind::kWheelStep: return "wheel_step";
    case ExperimentKind::kBodyStep: return "body_step";
    case ExperimentKind::kDeadzone: return "deadzone";
    case ExperimentKind::kTrajectoryRun: return "trajectory_run";
  }
  return "?";
}


namespace {

// ---------------------------------------------------------------------------------------------
// Manifest parsing helpers: every message names the manifest, line, column and key.

using common::yaml::CheckKeys;
using common::yaml::Describe;
using common::yaml::Fail;
using common::yaml::GetBool;
using common::yaml::GetDouble;
using common::yaml::GetNames;
using common::yaml::GetPerWheel;
using common::yaml::GetString;
using common::yaml::Where;

// Applies a named preset to `read` (explicit keys given next to it override it).
void ApplyPreset(const std::string& path, const YAML::Node& node, const std::string& key,
                 const std::string& name, ReadSpec& read) {
  if (name == "5dpo-trajectory-log") {
    read.csv.header = true;
    read.csv.columns.clear();
    read.csv.delimiter = ',';
    read.csv.skip_lines = 11;
    read.csv.glued_header = true;
    read.time = "time";
    read.active = "traj";
  } else {
    std::string list;
    for (const auto& p : ReadPresets()) list += (list.empty() ? "" : ", ") + p;
    Fail(path, node, key, "unknown preset '" + name + "', expected one of: " + list);
  }
  read.preset = name;
}

// An assignment ('=', '+=', ...) inside an expression: muparser would evaluate it and overwrite
// the column variable it names, so every later row would read the assigned value.
bool HasAssignment(const std::string& expression) {
  for (std::size_t i = 0; i < expression.size(); ++i) {
    if (expression[i] != '=') continue;
    const char before = i > 0 ? expression[i - 1] : ' ';
    const char after = i + 1 < expression.size() ? expression[i + 1] : ' ';
    if (after == '=') {  // '==': skip both
      ++i;
      continue;
    }
    if (before == '<' || before == '>' || before == '!') continue;
    return true;
  }
  return false;
}

void CheckNoAssignment(const std::string& path, const YAML::Node& node, const std::string& key,
                       const std::string& expression) {
  if (HasAssignment(expression)) {
    Fail(path, node, key,
         "'" + common::Excerpt(expression) + "' assigns a value, expected an expression of columns ('==' compares)");
  }
}

void ParseRead(const std::string& path, const YAML::Node& node, const std::string& prefix,
               ReadSpec& read) {
  CheckKeys(path, node, prefix,
            {"header", "columns", "delimiter", "time", "preset", "skip_lines", "glued_header", "active", "topic",
             "fields", "join", "sample_period"});
  ParseBagOptions(path, node, prefix, read.bag);
  if (node["preset"]) {
    ApplyPreset(path, node["preset"], prefix + ".preset",
                GetString(path, node["preset"], prefix + ".preset"), read);
  }
  if (node["skip_lines"]) {
    const double n = GetDouble(path, node["skip_lines"], prefix + ".skip_lines");
    if (!(n >= 0.0) || n != std::floor(n) || n > 1e6) {
      Fail(path, node["skip_lines"], prefix + ".skip_lines",
           "found " + Describe(node["skip_lines"]) + ", expected a whole number of lines >= 0");
    }
    read.csv.skip_lines = static_cast<std::size_t>(n);
  }
  if (node["glued_header"]) read.csv.glued_header = GetBool(path, node["glued_header"], prefix + ".glued_header");
  if (node["active"]) read.active = GetString(path, node["active"], prefix + ".active");
  if (node["header"]) read.csv.header = GetBool(path, node["header"], prefix + ".header");
  if (node["columns"]) read.csv.columns = GetNames(path, node["columns"], prefix + ".columns");
  if (node["delimiter"]) {
    const std::string d = GetString(path, node["delimiter"], prefix + ".delimiter");
    if (d == "\\t" || d == "tab") {
      read.csv.delimiter = '\t';
    } else if (d.size() == 1 && IsNumberCharacter(d[0])) {
      Fail(path, node["delimiter"], prefix + ".delimiter",
           "found '" + d + "', a character that numbers are written with; expected a separator such as ',', ';' or \\t");
    } else if (d.size() == 1) {
      read.csv.delimiter = d[0];
    } else {
      Fail(path, node["delimiter"], prefix + ".delimiter",
           "found '" + d + "', expected a single character (or \\t)");
    }
  }
  if (node["time"]) {
    read.time = GetString(path, node["time"], prefix + ".time");
    CheckNoAssignment(path, node["time"], prefix + ".time", read.time);
  }
  if (node["sample_period"]) {
    read.sample_period = GetString(path, node["sample_period"], prefix + ".sample_period");
    CheckNoAssignment(path, node["sample_period"], prefix + ".sample_period", read.sample_period);
  }
  for (BagJoin& join : read.bag.join) join.on = read.time;  // the rows' time column
}

// A `from_filename` pattern: RE2 syntax (Perl-like, without look-around or back-references),
// compiled with a bounded memory budget and matched in time linear in the file name's length,
// leftmost-longest. A pattern is at most as long as a file name.
constexpr std::size_t kMaxPatternBytes = 255;

// The compiled pattern; throws std::invalid_argument with RE2's reason when it does not compile.
std::unique_ptr<re2::RE2> FileNamePattern(const std::string& pattern) {
  re2::RE2::Options options;
  options.set_longest_match(true);
  options.set_log_errors(false);
  options.set_max_mem(std::int64_t{8} << 20);
  auto re = std::make_unique<re2::RE2>(pattern, options);
  if (!re->ok()) throw std::invalid_argument(re->error());
  return re;
}

// What leftmost-longest matching cannot honour or would make slow, refused with the reason (empty:
// none). It follows every alternative at once and keeps the longest match, so a lazy quantifier
// (`*?`) would silently act greedy; and its work grows with the automaton, which counted
// repetitions multiply (`(a{0,150}){0,300}`: 45,000 states, 10^9 steps per file name).
std::string UnsupportedInPattern(const std::string& p) {
  std::size_t product = 1;
  bool in_class = false;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const char c = p[i];
    if (c == '\\') {
      ++i;
      continue;
    }
    if (in_class) {
      if (c == ']') in_class = false;
      continue;
    }
    if (c == '[') {
      in_class = true;
      continue;
    }
    const bool quantifier = c == '*' || c == '+' || c == '?' || c == '}';
    if (quantifier && i + 1 < p.size() && p[i + 1] == '?' && !(c == '?' && i > 0 && p[i - 1] == '(')) {
      return "a lazy quantifier ('" + p.substr(i, 2) + "'), which leftmost-longest matching cannot honour "
             "(it takes the longest match); expected a greedy pattern such as '([0-9.]+)'";
    }
    if (c == '{') {
      std::size_t j = i + 1;
      const auto number = [&]() {
        std::size_t v = 0;
        while (j < p.size() && std::isdigit(static_cast<unsigned char>(p[j]))) {
          v = std::min<std::size_t>(v * 10 + static_cast<std::size_t>(p[j++] - '0'), 100000);
        }
        return v;
      };
      const std::size_t low = number();
      std::size_t high = low;
      if (j < p.size() && p[j] == ',') {
        ++j;
        high = j < p.size() && p[j] == '}' ? low + 1 : number();  // {n,}: n copies and a star
      }
      product = std::min<std::size_t>(product * std::max<std::size_t>(high, 1), 1000000);
      if (product > kMaxPatternBytes) {
        return "counted repetitions ({n,m}) whose counts multiply to more than " + std::to_string(kMaxPatternBytes) +
               " (the longest file name), expected smaller counts";
      }
    }
  }
  return "";
}

void ParseChannels(const std::string& path, const YAML::Node& node, const std::string& prefix,
                   std::vector<ChannelDef>& channels) {
  if (!node.IsMap()) Fail(path, node, prefix, "found " + Describe(node) + ", expected a mapping name: expression");
  // Counted before the names are compared (one by one against those before them), and again
  // with the manifest's channels that an experiment's own do not replace.
  auto too_many = [&](std::size_t n, const std::string& with) {
    Fail(path, node, prefix,
         std::to_string(n) + " channels" + with + ", expected at most " + std::to_string(kMaxChannels) +
             " derived channels per experiment");
  };
  if (node.size() > kMaxChannels) too_many(node.size(), "");
  const std::size_t inherited = channels.size();
  for (const auto& kv : node) {
    const std::string name = kv.first.as<std::string>();
    const std::string key = prefix + "." + name;
    if (!IsIdentifier(name)) {
      Fail(path, kv.first, key, "'" + name + "' is not a valid channel name, expected [A-Za-z_][A-Za-z0-9_]*");
    }
    ChannelDef def{name, "", Where(path, kv.second), false, ""};
    if (kv.second.IsScalar()) {
      def.expression = kv.second.Scalar();
      CheckNoAssignment(path, kv.second, key, def.expression);
    } else if (kv.second.IsMap()) {
      CheckKeys(path, kv.second, key, {"from_filename"});
      if (!kv.second["from_filename"]) {
        Fail(path, kv.second, key + ".from_filename", "missing, expected {from_filename: 'regex with a (group)'}");
      }
      def.from_filename = GetString(path, kv.second["from_filename"], key + ".from_filename");
      if (def.from_filename.size() > kMaxPatternBytes) {
        Fail(path, kv.second["from_filename"], key + ".from_filename",
             "pattern '" + common::Excerpt(def.from_filename) + "' of " + std::to_string(def.from_filename.size()) +
                 " bytes, expected at most " + std::to_string(kMaxPatternBytes) + " (the longest file name)");
      }
      if (const std::string why = UnsupportedInPattern(def.from_filename); !why.empty()) {
        Fail(path, kv.second["from_filename"], key + ".from_filename",
             "pattern '" + common::Excerpt(def.from_filename) + "' has " + why);
      }
      std::unique_ptr<re2::RE2> re;
      try {
        re = FileNamePattern(def.from_filename);
      } catch (const std::invalid_argument& e) {
        Fail(path, kv.second["from_filename"], key + ".from_filename",
             "pattern '" + common::Excerpt(def.from_filename) + "' is not a valid regular expression (" + e.what() + ")");
      }
      if (re->NumberOfCapturingGroups() < 1) {
        Fail(path, kv.second["from_filename"], key + ".from_filename",
             "pattern '" + common::Excerpt(def.from_filename) + "' has no group, expected one (...) around the number");
      }
    } else {
      Fail(path, kv.second, key,
           "found " + Describe(kv.second) + ", expected an expression or {from_filename: 'regex'}");
    }
    auto it = std::find_if(channels.begin(), channels.end(),
                           [&](const ChannelDef& c) { return c.name == name; });
    if (it != channels.end()) {
      *it = def;
    } else {
      channels.push_back(def);
    }
  }
  if (channels.size() > kMaxChannels) too_many(channels.size(), " with the manifest's " + std::to_string(inherited));
}

}  // namespace

void ReadMecanumBlock(const std::string& path, const YAML::Node& node, control::WheelLayout* robot) {
  for (const char* key : {"wheel_angles", "wheel_distance"}) {
    if (node[key]) {
      common::yaml::Fail(path, node[key], std::string("robot.") + key,
                         "a mecanum robot's wheels sit at (+-half_length, +-half_width), expected those keys instead");
    }
  }
  common::yaml::MecanumKeys keys;
  keys.diameter = "wheel_diameter";
  keys.signs = "wheel_signs";
  auto m = common::yaml::GetMecanum(path, node, "robot", keys, control::MecanumHalfSizeProblem,
                                    control::MecanumRollerProblem, control::MecanumRollers);
  robot->SetMecanum(m.half_length, m.half_width, std::move(m.roller_angles_deg), std::move(m.diameter),
                    std::move(m.signs));
}

namespace {

control::WheelLayout ParseRobot(const std::string& path, const YAML::Node& node) {
  CheckKeys(path, node, "robot",
            {"kinematics", "wheel_distance", "wheel_diameter", "wheel_signs", "wheel_angles", "half_length",
             "half_width", "roller_angles"});
  control::WheelLayout robot;
  if (node["kinematics"]) robot.kinematics = GetString(path, node["kinematics"], "robot.kinematics");
  if (robot.kinematics == control::kMecanum) {
    ReadMecanumBlock(path, node, &robot);
    return robot;
  }
  for (const char* key : {"half_length", "half_width", "roller_angles"}) {
    if (node[key]) Fail(path, node[key], std::string("robot.") + key, "is a mecanum key, expected kinematics: mecanum");
  }
  std::size_t n = 3;
  if (robot.kinematics == "omni3") {
    robot.wheel_angles_deg = {-60.0, 60.0, 180.0};
    if (node["wheel_angles"]) {
      robot.wheel_angles_deg = GetPerWheel(path, node["wheel_angles"], "robot.wheel_angles", 3);
    }
  } else if (robot.kinematics == "omni") {
    if (!node["wheel_angles"] || !node["wheel_angles"].IsSequence()) {
      Fail(path, node, "robot.wheel_angles", "missing: kinematics 'omni' needs the list of wheel mounting angles [deg]");
    }
    n = node["wheel_angles"].size();
    robot.wheel_angles_deg = GetPerWheel(path, node["wheel_angles"], "robot.wheel_angles", n);
  } else {
    Fail(path, node["kinematics"], "robot.kinematics",
         "unknown kinematics '" + robot.kinematics + "', expected omni3, omni or mecanum");
  }
  for (const char* key : {"wheel_distance", "wheel_diameter"}) {
    if (!node[key]) Fail(path, node, std::string("robot.") + key, "missing, expected a length [m]");
  }
  robot.wheel_distance = GetPerWheel(path, node["wheel_distance"], "robot.wheel_distance", n);
  robot.wheel_diameter = GetPerWheel(path, node["wheel_diameter"], "robot.wheel_diameter", n);
  robot.wheel_signs = node["wheel_signs"]
                          ? GetPerWheel(path, node["wheel_signs"], "robot.wheel_signs", n)
                          : std::vector<double>(n, 1.0);
  try {
    robot.KinematicsParams().Validate();
  } catch (const std::invalid_argument& e) {
    Fail(path, node, "robot", e.what());
  }
  return robot;
}

// A list of exactly `n` channel names.
std::vector<std::string> GetChannelList(const std::string& path, const YAML::Node& node,
                                        const std::string& key, std::size_t n, const char* what) {
  if (!node.IsSequence() || node.size() != n) {
    Fail(path, node, key, "found " + Describe(node) + ", expected a list of " + std::to_string(n) +
                              " channel names " + what);
  }
  return GetNames(path, node, key);
}

void ParseTrajectoryRun(const std::string& path, const YAML::Node& e, const std::string& prefix,
                        const fs::path& base, bool check_files, ExperimentSpec& x) {
  for (const char* key : {"trajectory", "speed", "window", "pose", "reference"}) {
    if (!e[key]) {
      const std::string what =
          std::string(key) == "trajectory" ? "square, square-th, eight or a reference file"
          : std::string(key) == "speed"    ? "the nominal speed [m/s]"
          : std::string(key) == "window"   ? "M, the future-window size the run used"
                                           : "a list of channels [x, y, theta]";
      Fail(path, e, prefix + "." + key, "missing, expected " + what);
    }
  }
  TrajectoryRunSpec& r = x.run;
  r.trajectory = GetString(path, e["trajectory"], prefix + ".trajectory");
  if (r.trajectory != "square" && r.trajectory != "square-th" && r.trajectory != "eight") {
    const fs::path file(r.trajectory);
    r.reference_path = file.is_absolute() ? file.string() : (base / file).lexically_normal().string();
    std::error_code ec;
    if (check_files && !fs::is_regular_file(r.reference_path, ec)) {
      Fail(path, e["trajectory"], prefix + ".trajectory",
           "'" + r.trajectory + "' is neither square, square-th, eight nor a reference file (" +
               r.reference_path + " not found)");
    }
  }
  r.speed = GetDouble(path, e["speed"], prefix + ".speed");
  if (!(r.speed > 0.0) || r.speed > 100.0) {
    Fail(path, e["speed"], prefix + ".speed", "found " + Describe(e["speed"]) + ", expected a speed in (0, 100] m/s");
  }
  const double m = GetDouble(path, e["window"], prefix + ".window");
  if (m != std::floor(m) || m < 1.0 || m > 1000.0) {
    Fail(path, e["window"], prefix + ".window",
         "found " + Describe(e["window"]) + ", expected M, a whole number of trajectory points");
  }
  r.window = static_cast<int>(m);
  r.pose = GetChannelList(path, e["pose"], prefix + ".pose", 3, "[x, y, theta]");
  r.reference = GetChannelList(path, e["reference"], prefix + ".reference", 3, "[x, y, theta]");
  if (e["command"]) r.command = GetChannelList(path, e["command"], prefix + ".command", 3, "[v, vn, w]");
  if (e["velocity"]) r.velocity = GetChannelList(path, e["velocity"], prefix + ".velocity", 3, "[v, vn, w]");
  if (e["span"]) {
    const YAML::Node w = e["span"];
    if (!w.IsSequence() || w.size() != 2) {
      Fail(path, w, prefix + ".span", "found " + Describe(w) + ", expected [t_start, t_end]");
    }
    const double t0 = GetDouble(path, w[0], prefix + ".span[0]");
    const double t1 = GetDouble(path, w[1], prefix + ".span[1]");
    if (!(t1 > t0)) Fail(path, w, prefix + ".span", "end must be after start");
    x.window = std::make_pair(t0, t1);
  }
}

}  // namespace

std::vector<std::string> ReadPresets() { return {"5dpo-trajectory-log"}; }

Dataset LoadManifest(const std::string& path) {
  {
    std::error_code ec;
    const auto status = fs::status(path, ec);
    if (ec || !fs::exists(status)) throw std::invalid_argument(path + ": manifest not found");
    if (fs::is_directory(status)) {
      throw std::invalid_argument(path + ": is a folder, expected a dataset manifest (YAML file)");
    }
  }
  return ParseManifest(common::ReadTextFile(path, "manifest", common::kMaxManifestBytes), path);
}

Dataset ParseManifest(std::string_view text, const std::string& path, const ManifestOptions& options) {
  const YAML::Node root = common::LoadYamlText(text, path, "manifest");
  if (root.IsNull()) {
    throw std::invalid_argument(path + ": the file holds no YAML document (empty, or comments only), expected a "
                                "dataset manifest (format: omnitune-dataset/1 and its experiments; docs/dataset.md)");
  }
  CheckKeys(path, root, "",
            {"format", "name", "robot", "simulated_robot", "read", "channels", "body_velocity", "experiments"}, "");

  if (!root["format"]) Fail(path, root, "format", "missing, expected 'omnitune-dataset/1'");
  const std::string format = GetString(path, root["format"], "format");
  if (format != "omnitune-dataset/1") {
    Fail(path, root["format"], "format", "found '" + format + "', expected 'omnitune-dataset/1'");
  }

  Dataset ds;
  ds.path = path;
  if (root["name"]) ds.name = GetString(path, root["name"], "name");
  if (root["robot"]) ds.robot = ParseRobot(path, root["robot"]);
  if (root["simulated_robot"]) {
    const std::string file = GetString(path, root["simulated_robot"], "simulated_robot");
    try {
      common::CheckPath(file, "");
    } catch (const std::invalid_argument& ex) {
      Fail(path, root["simulated_robot"], "simulated_robot", ex.what());
    }
    const fs::path p(file);
    ds.simulated_robot =
        p.is_absolute() ? p.string() : (fs::path(path).parent_path() / p).lexically_normal().string();
  }

  ReadSpec read;
  if (root["read"]) ParseRead(path, root["read"], "read", read);
  std::vector<ChannelDef> channels;
  if (root["channels"]) ParseChannels(path, root["channels"], "channels", channels);
  for (auto& c : channels) c.optional = true;
  std::vector<std::string> body;
  if (root["body_velocity"]) body = GetNames(path, root["body_velocity"], "body_velocity");

  const YAML::Node exps = root["experiments"];
  if (!exps) Fail(path, root, "experiments", "missing, expected a list of experiments");
  if (!exps.IsSequence() || exps.size() == 0) {
    Fail(path, exps, "experiments", "found " + Describe(exps) + ", expected a non-empty list");
  }
  if (exps.size() > kMaxExperiments) {
    Fail(path, exps, "experiments",
         std::to_string(exps.size()) + " experiments, expected at most " + std::to_string(kMaxExperiments) +
             " (split the dataset into several manifests)");
  }
  // Every experiment evaluates and holds the manifest's channels: checked before they are copied.
  std::size_t channel_uses = 0;
  auto count_uses = [&](const YAML::Node& at, const std::string& key, std::size_t i, std::size_t n) {
    channel_uses += n;
    if (channel_uses > kMaxChannelUses) {
      Fail(path, at, key,
           "experiments[0.." + std::to_string(i) + "] use " + std::to_string(channel_uses) +
               " derived channels in all (each evaluates the " + std::to_string(channels.size()) +
               " manifest-wide channels), expected at most " + std::to_string(kMaxChannelUses) +
               ": fewer manifest-wide channels, or give them to the experiments that use them");
    }
  };
  const fs::path base = fs::path(path).parent_path();
  for (std::size_t i = 0; i < exps.size(); ++i) {
    const YAML::Node e = exps[i];
    const std::string prefix = "experiments[" + std::to_string(i) + "]";
    if (!e.IsMap()) Fail(path, e, prefix, "found " + Describe(e) + ", expected a mapping");
    if (!e["kind"]) Fail(path, e, prefix + ".kind", "missing, expected wheel_step, body_step, deadzone or trajectory_run");
    ExperimentSpec x;
    x.index = i;
    x.where = Where(path, e);
    const std::string kind = GetString(path, e["kind"], prefix + ".kind");
    if (kind == "wheel_step") {
      x.kind = ExperimentKind::kWheelStep;
    } else if (kind == "body_step") {
      x.kind = ExperimentKind::kBodyStep;
    } else if (kind == "deadzone") {
      x.kind = ExperimentKind::kDeadzone;
    } else if (kind == "trajectory_run") {
      x.kind = ExperimentKind::kTrajectoryRun;
    } else {
      Fail(path, e["kind"], prefix + ".kind",
           "unknown kind '" + kind + "', expected wheel_step, body_step, deadzone or trajectory_run");
    }
    const bool run = x.kind == ExperimentKind::kTrajectoryRun;
    if (run) {
      CheckKeys(path, e, prefix,
                {"kind", "file", "trajectory", "speed", "window", "pose", "reference", "command",
                 "velocity", "span", "read", "channels", "body_velocity"});
      if (!e["file"]) Fail(path, e, prefix + ".file", "missing");
    } else {
      CheckKeys(path, e, prefix,
                {"kind", "motion", "file", "input", "output", "window", "read", "channels",
                 "body_velocity"});
      for (const char* key : {"file", "input", "output"}) {
        if (!e[key]) Fail(path, e, prefix + "." + key, "missing");
      }
      if (e["motion"]) {
        const std::string m = GetString(path, e["motion"], prefix + ".motion");
        const auto motion = control::ParseAxis(m);
        if (!motion) Fail(path, e["motion"], prefix + ".motion", "unknown motion '" + m + "', expected v, vn or w");
        x.motion = *motion;
      } else if (x.kind == ExperimentKind::kWheelStep || x.kind == ExperimentKind::kDeadzone) {
        x.has_motion = false;  // motor-only runs: grouped by motor (steps) or as "motors" (dead zone)
      } else {
        Fail(path, e, prefix + ".motion", "missing, expected v, vn or w");
      }
    }
    x.file = GetString(path, e["file"], prefix + ".file");
    try {
      common::CheckPath(x.file, "");
    } catch (const std::invalid_argument& ex) {
      Fail(path, e["file"], prefix + ".file", ex.what());
    }
    const fs::path file(x.file);
    x.path = file.is_absolute() ? file.string() : (base / file).lexically_normal().string();
    if (options.check_files) {
      std::error_code ec;
      const auto status = fs::status(x.path, ec);
      if (ec || !fs::exists(status)) {
        const std::string hint = x.file.front() == '~'
                                     ? " (a leading '~' is not expanded to a home folder: relative paths start "
                                       "at the manifest's folder)"
                                     : "";
        Fail(path, e["file"], prefix + ".file", "log file '" + x.path + "' not found" + hint);
      }
      if (fs::is_directory(status)) {
        Fail(path, e["file"], prefix + ".file", "'" + x.path + "' is a folder, expected a log file");
      }
      // A FIFO would block the reader and a device such as /dev/zero never ends.
      if (!fs::is_regular_file(status)) {
        Fail(path, e["file"], prefix + ".file",
             "'" + x.path + "' is not a regular file (a FIFO, socket or device), expected a log file");
      }
    }
    if (run) {
      ParseTrajectoryRun(path, e, prefix, base, options.check_files, x);
    } else {
      x.input = GetNames(path, e["input"], prefix + ".input");
      x.output = GetNames(path, e["output"], prefix + ".output");
      if (x.input.size() != x.output.size() && x.input.size() != 1) {
        Fail(path, e["output"], prefix + ".output",
             std::to_string(x.output.size()) + " outputs for " + std::to_string(x.input.size()) +
                 " inputs, expected them paired by position (or a single input)");
      }
      // One channel measured twice would fit one motor's response to two inputs (wheel.K ~ 0).
      for (const char* key : {"input", "output"}) {
        const std::vector<std::string>& names = std::string(key) == "input" ? x.input : x.output;
        std::map<std::string, std::size_t> first;  // name -> its first position
        for (std::size_t a = 0; a < names.size(); ++a) {
          const auto [at, fresh] = first.emplace(names[a], a);
          if (!fresh) {
            Fail(path, e[key], prefix + "." + key,
                 "'" + names[a] + "' given twice (positions " + std::to_string(at->second) + " and " +
                     std::to_string(a) + "), expected one channel per motor");
          }
        }
      }
    }
    if (!run && e["window"]) {
      const YAML::Node w = e["window"];
      if (!w.IsSequence() || w.size() != 2) {
        Fail(path, w, prefix + ".window", "found " + Describe(w) + ", expected [t_start, t_end]");
      }
      const double t0 = GetDouble(path, w[0], prefix + ".window[0]");
      const double t1 = GetDouble(path, w[1], prefix + ".window[1]");
      if (!(t1 > t0)) Fail(path, w, prefix + ".window", "end must be after start");
      x.window = std::make_pair(t0, t1);
    }
    x.read = read;
    if (e["read"]) ParseRead(path, e["read"], prefix + ".read", x.read);
    count_uses(e, prefix, i, channels.size());
    x.channels = channels;
    if (e["channels"]) {
      const std::size_t before = x.channels.size();
      ParseChannels(path, e["channels"], prefix + ".channels", x.channels);
      count_uses(e["channels"], prefix + ".channels", i, x.channels.size() - before);
    }
    x.body_velocity = body;
    if (e["body_velocity"]) x.body_velocity = GetNames(path, e["body_velocity"], prefix + ".body_velocity");
    if (!x.body_velocity.empty()) {
      if (!ds.robot) {
        Fail(path, root["body_velocity"] ? root["body_velocity"] : e["body_velocity"],
             "body_velocity", "needs the robot section (wheel geometry) to compute v, vn, w");
      }
      if (x.body_velocity.size() != ds.robot->wheel_angles_deg.size()) {
        Fail(path, e, prefix + ".body_velocity",
             std::to_string(x.body_velocity.size()) + " wheel-speed channels for a robot with " +
                 std::to_string(ds.robot->wheel_angles_deg.size()) + " wheels");
      }
    }
    ds.experiments.push_back(std::move(x));
  }
  return ds;
}

namespace {

// Resolves names to column indices: exact header names, col1.., `name#k` (the k-th column
// named `name`, 1-based) and the leading identifier of a header like "t (s)" when it is
// unambiguous. A bare name that several columns share is an error that lists them.
class ColumnIndex {
 public:
  // `where` (the manifest's experiment, "dataset.yaml:12:5: experiments[2]") leads the messages.
  explicit ColumnIndex(const CsvTable& table, const std::string& where = "")
      : path_(where.empty() ? table.path : where + ": " + table.path), channel_(table.names.size()) {
    std::map<std::string, int> lead_count;
    std::map<std::string, std::vector<std::size_t>> by_name;
    std::vector<std::string> leads(table.names.size());
    for (std::size_t c = 0; c < table.names.size(); ++c) {
      const std::string& n = table.names[c];
      by_name[n].push_back(c);
      std::size_t k = 0;
      while (k < n.size() && (std::isalnum(static_cast<unsigned char>(n[k])) || n[k] == '_')) ++k;
      leads[c] = n.substr(0, k);
      if (IsIdentifier(leads[c]) && leads[c] != n) ++lead_count[leads[c]];
    }
    for (const auto& [n, cols] : by_name) {
      for (std::size_t k = 0; k < cols.size(); ++k) {
        const std::string numbered = n + "#" + std::to_string(k + 1);
        if (cols.size() > 1 && by_name.count(numbered)) {
          // `pwm#2` would name both the header's own column and the second `pwm`.
          throw std::invalid_argument(path_ + ": column " + std::to_string(by_name.at(numbered).front() + 1) +
                                      " is named '" + common::Excerpt(numbered, 40) + "', which also names column " +
                                      std::to_string(cols[k] + 1) + " (number " + std::to_string(k + 1) +
                                      " of the columns named '" + common::Excerpt(n, 32) +
                                      "'), expected header names that do not clash (rename one)");
        }
        aliases_.emplace(numbered, cols[k]);
        channel_[cols[k]] = cols.size() > 1 ? numbered : n;
      }
      if (cols.size() > 1) {
        ambiguous_.emplace(n, cols);
      } else {
        names_.emplace(n, cols[0]);
      }
    }
    for (std::size_t c = 0; c < table.names.size(); ++c) {
      aliases_.emplace("col" + std::to_string(c + 1), c);
      if (IsIdentifier(leads[c]) && leads[c] != table.names[c] && lead_count[leads[c]] == 1 &&
          by_name.count(leads[c]) == 0) {
        aliases_.emplace(leads[c], c);
      }
    }
  }
  // The column a name refers to; throws std::invalid_argument for a bare repeated name.
  std::optional<std::size_t> Find(const std::string& name) const {
    if (auto it = names_.find(name); it != names_.end()) return it->second;
    if (auto it = aliases_.find(name); it != aliases_.end()) return it->second;
    if (auto it = ambiguous_.find(name); it != ambiguous_.end()) {
      const auto& cols = it->second;
      std::string list;
      constexpr std::size_t kListed = 8;
      for (std::size_t k = 0; k < cols.size() && k < kListed; ++k) {
        list += (k ? ", " : "") + std::to_string(cols[k] + 1);
      }
      if (cols.size() > kListed) list += " and " + std::to_string(cols.size() - kListed) + " more";
      const std::string bare = common::Excerpt(name, 32);
      throw std::invalid_argument(path_ + ": column name '" + bare + "' is ambiguous: columns " + list +
                                  " all have it; pick one as " + bare + "#1 .. " + bare + "#" +
                                  std::to_string(cols.size()) + " (the k-th column of that name)");
    }
    return std::nullopt;
  }
  // The channel name of column c in the loaded series: its header name, or `name#k` when
  // several columns share it.
  const std::string& ChannelName(std::size_t c) const { return channel_[c]; }

 private:
  std::string path_;
  std::vector<std::string> channel_;
  std::unordered_map<std::string, std::size_t> names_;
  std::unordered_map<std::string, std::size_t> aliases_;
  std::map<std::string, std::vector<std::size_t>> ambiguous_;
};

// Characters of a variable name in the manifest's expressions: identifiers and `name#k`.
constexpr const char* kNameChars = "0123456789_#abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ";

// muparser reads "a, b" as a list of expressions and evaluates to the last one, so a decimal
// comma ("pwm1 * 0,0235") silently gave the constant 235. A comma outside every parenthesis
// (function arguments, min(a, b), sit inside them) is refused as a parse error.
void SetOneExpression(mu::Parser& parser, const std::string& expression) {
  int depth = 0;
  for (std::size_t i = 0; i < expression.size(); ++i) {
    const char c = expression[i];
    if (c == '(') ++depth;
    if (c == ')') --depth;
    if (c == ',' && depth <= 0) {
      throw mu::Parser::exception_type("a list of expressions (',' at character " + std::to_string(i + 1) +
                                       " outside parentheses), expected one expression (for a decimal comma, "
                                       "write a point)");
    }
  }
  parser.SetExpr(expression);
}

// After an evaluation: more than one result is the same list of expressions, put in parentheses.
void CheckOneResult(const mu::Parser& parser) {
  if (parser.GetNumResults() != 1) {
    throw mu::Parser::exception_type("a list of " + std::to_string(parser.GetNumResults()) +
                                     " expressions, expected one expression (for a decimal comma, write a point)");
  }
}

// Evaluates `expression` (time or sample period) over the columns of the table, row by row.
// `key` names the manifest key for messages.
std::vector<double> EvalOverColumns(const std::string& expression, const CsvTable& table, const ColumnIndex& columns,
                                    const std::string& where, const std::string& key) {
  mu::Parser parser;
  std::vector<std::string> vars;
  try {
    parser.DefineNameChars(kNameChars);
    SetOneExpression(parser, expression);
    for (const auto& [var, ptr] : parser.GetUsedVar()) {
      (void)ptr;
      vars.push_back(var);
    }
  } catch (const mu::Parser::exception_type& e) {
    throw std::invalid_argument(where + ": " + key + ": '" + common::Excerpt(expression) +
                                "' is neither a column nor an expression that parses: " + common::Excerpt(e.GetMsg(), 200));
  }
  std::vector<double> slots(vars.size(), 0.0);
  std::vector<const std::vector<double>*> src;
  for (std::size_t k = 0; k < vars.size(); ++k) {
    const auto c = columns.Find(vars[k]);
    if (!c) {
      throw std::invalid_argument(where + ": " + key + ": '" + common::Excerpt(vars[k]) + "' in '" +
                                  common::Excerpt(expression) + "' is not a column of " + table.path);
    }
    src.push_back(&table.columns[*c]);
    parser.DefineVar(vars[k], &slots[k]);
  }
  std::vector<double> out(table.rows());
  try {
    for (std::size_t r = 0; r < out.size(); ++r) {
      for (std::size_t k = 0; k < src.size(); ++k) slots[k] = (*src[k])[r];
      out[r] = parser.Eval();
      if (r == 0) CheckOneResult(parser);
      if (!std::isfinite(out[r])) {
        throw std::invalid_argument(where + ": " + key + ": '" + common::Excerpt(expression) + "' is not finite at " +
                                    table.path + ":" + std::to_string(table.line(r)) + ", expected finite values");
      }
    }
  } catch (const mu::Parser::exception_type& e) {
    throw std::invalid_argument(where + ": " + key + ": cannot evaluate '" + common::Excerpt(expression) +
                                "': " + common::Excerpt(e.GetMsg(), 200));
  }
  return out;
}

std::string ListColumns(const CsvTable& table) {
  std::string s;
  constexpr std::size_t kListed = 20;  // a bounded message, whatever the width of the file
  for (std::size_t c = 0; c < table.names.size() && c < kListed; ++c) {
    s += (c ? ", " : "") + std::string("col") + std::to_string(c + 1) + "='" +
         common::Excerpt(table.names[c], 32) + "'";
  }
  if (table.names.size() > kListed) s += " and " + std::to_string(table.names.size() - kListed) + " more";
  return s;
}

}  // namespace

namespace {

// The variables an expression names (none if it does not parse: the full reading reports that).
std::vector<std::string> ExpressionVars(const std::string& expression) {
  std::vector<std::string> vars;
  try {
    mu::Parser parser;
    parser.DefineNameChars(kNameChars);
    parser.SetExpr(expression);
    for (const auto& [var, ptr] : parser.GetUsedVar()) {
      (void)ptr;
      vars.push_back(var);
    }
  } catch (const mu::Parser::exception_type&) {
  }
  return vars;
}

// The channels an experiment itself uses (LoadOptions::only_used).
std::set<std::string> UsedChannels(const ExperimentSpec& x) {
  std::set<std::string> used;
  const auto add = [&](const std::vector<std::string>& names) { used.insert(names.begin(), names.end()); };
  if (x.kind == ExperimentKind::kTrajectoryRun) {
    add(x.run.pose);
    add(x.run.reference);
    add(x.run.command);
    add(x.run.velocity);
    if (!x.read.active.empty()) used.insert(x.read.active);
  } else {
    add(x.input);
    add(x.output);
    if (x.kind == ExperimentKind::kWheelStep) used.insert(std::begin(kSupplyChannelNames), std::end(kSupplyChannelNames));
  }
  return used;
}

// The columns (given the log's names) that the used channels, every channel of the manifest
// (all are computed and checked), the body velocity, the time base and the sample periods are
// computed from, following channel expressions; generous
// where a name is ambiguous or an expression does not parse (the full reading reports those).
std::vector<bool> UsedColumns(const ExperimentSpec& x, const std::vector<std::string>& names) {
  CsvTable header;
  header.path = x.path;
  header.names = names;
  const ColumnIndex columns(header);
  std::vector<bool> keep(names.size(), false);
  std::multimap<std::string, const ChannelDef*> defs;
  for (const ChannelDef& def : x.channels) defs.emplace(def.name, &def);
  const std::set<std::string> body(std::begin(control::kAxisNames), std::end(control::kAxisNames));
  std::set<std::string> seen;
  std::vector<std::string> todo;
  const auto want = [&](const std::string& n) {
    if (seen.insert(n).second) todo.push_back(n);
  };
  for (const std::string& n : UsedChannels(x)) want(n);
  // Every channel is computed (and checked) whether used or not, and the body velocity too.
  for (const ChannelDef& def : x.channels) want(def.name);
  if (!x.body_velocity.empty()) want("v");
  for (const std::string& n : ExpressionVars(x.read.time)) want(n);
  want(x.read.time);
  if (!x.read.sample_period.empty()) {
    for (const std::string& n : ExpressionVars(x.read.sample_period)) want(n);
  }
  while (!todo.empty()) {
    const std::string n = todo.back();
    todo.pop_back();
    const auto [first, last] = defs.equal_range(n);
    for (auto it = first; it != last; ++it) {
      if (it->second->from_filename.empty()) {
        for (const std::string& dep : ExpressionVars(it->second->expression)) want(dep);
      }
    }
    if (!x.body_velocity.empty() && body.count(n) != 0) {
      for (const std::string& wheel : x.body_velocity) want(wheel);
    }
    try {
      if (const auto c = columns.Find(n)) keep[*c] = true;  // also when a channel shadows it
    } catch (const std::invalid_argument&) {
      for (std::size_t c = 0; c < names.size(); ++c) keep[c] = keep[c] || names[c] == n;  // ambiguous
    }
  }
  return keep;
}

TimeSeries BuildSeries(const Dataset& dataset, const ExperimentSpec& x, CsvTable& table, const LoadOptions& options);

CsvOptions CsvFor(const ExperimentSpec& x, const LoadOptions& options) {
  CsvOptions csv = x.read.csv;
  if (options.only_used) {
    csv.keep = [&x](const std::vector<std::string>& names) { return UsedColumns(x, names); };
  }
  return csv;
}

}  // namespace

TimeSeries LoadExperiment(const Dataset& dataset, const ExperimentSpec& x, const LoadOptions& options) {
  CsvTable table = LogReaderFor(x.path).read(x.path, x.read, CsvFor(x, options));
  common::NoteInputFile(x.path);
  return BuildSeries(dataset, x, table, options);
}

TimeSeries LoadExperimentText(const Dataset& dataset, const ExperimentSpec& x, std::string_view csv_text,
                              const LoadOptions& options) {
  CsvTable table = ReadCsvText(csv_text, x.path, CsvFor(x, options));
  return BuildSeries(dataset, x, table, options);
}

namespace {

TimeSeries BuildSeries(const Dataset& dataset, const ExperimentSpec& x, CsvTable& table, const LoadOptions& options) {
  const std::string prefix = "experiments[" + std::to_string(x.index) + "]";
  const ColumnIndex columns(table, x.where + ": " + prefix);
  // Rows whose logged sample period is 0 or missing (a driver's first row, before it has a
  // previous sample) have no period, and a speed computed from it is not finite: they are left
  // out, and the time they stood for is kept from the time stamps.
  std::vector<double> period;
  std::vector<double> dropped_before;  // per kept row: stamp time of the rows left out just before it
  std::string dropped_note;
  if (!x.read.sample_period.empty() && table.rows() > 0) {
    period = EvalOverColumns(x.read.sample_period, table, columns, x.where, prefix + ".read.sample_period");
    std::vector<bool> keep(table.rows(), true);
    std::size_t left_out = 0;
    std::string lines;
    for (std::size_t r = 0; r < table.rows(); ++r) {
      if (!(period[r] == 0.0 || std::isnan(period[r]))) continue;
      keep[r] = false;
      if (left_out < 5) lines += (left_out == 0 ? "" : ", ") + std::to_string(table.line(r));
      ++left_out;
    }
    if (left_out > 0) {
      if (left_out == table.rows()) {
        throw std::invalid_argument(x.path + ": " + prefix + ".read.sample_period: '" +
                                    common::Excerpt(x.read.sample_period) +
                                    "' is 0 or missing on every row, expected the logged periods [s]");
      }
      std::vector<double> stamps;
      if (const auto tc = columns.Find(x.read.time)) {
        stamps = table.columns[*tc];
      } else if (!IsIdentifier(x.read.time)) {
        stamps = EvalOverColumns(x.read.time, table, columns, x.where, prefix + ".read.time");
      }
      std::vector<double> kept_period;
      double gap = 0.0;
      for (std::size_t r = 0; r < table.rows(); ++r) {
        if (!keep[r]) {
          // A left-out row after the first kept one stood for the time from its predecessor.
          if (!kept_period.empty() && r > 0 && !stamps.empty()) gap += stamps[r] - stamps[r - 1];
          continue;
        }
        kept_period.push_back(period[r]);
        dropped_before.push_back(gap);
        gap = 0.0;
      }
      table.KeepRows(keep);
      period = std::move(kept_period);
      dropped_note = x.path + ": " + std::to_string(left_out) + " row" + (left_out == 1 ? "" : "s") +
                     " with a logged sample period of 0 or none left out (line" + (left_out == 1 ? " " : "s ") +
                     lines + (left_out > 5 ? ", ..." : "") + ")";
    }
  }
  const std::size_t rows = table.rows();
  const std::set<std::string> used = options.only_used ? UsedChannels(x) : std::set<std::string>{};
  // Whether column c becomes a channel of the series of its own name.
  // (A column headed `vbatt (V)` is also kept for a used `vbatt`, its leading identifier.)
  const auto keep_column = [&](std::size_t c) {
    if (!options.only_used) return true;
    if (table.columns[c].size() != rows) return false;
    const std::string& name = columns.ChannelName(c);
    return used.count(name) != 0 || used.count(LeadingIdentifier(name)) != 0;
  };

  // Time: a column or an expression of columns (then shifted to start at zero, as a bag's stamps
  // are), optionally
  // rebuilt from the logged sample periods; strictly increasing. A time column is not copied
  // until the end (then moved if it is not also kept as a channel).
  std::vector<double> time_values;
  const std::vector<double>* time_source = &time_values;
  const auto time_col = columns.Find(x.read.time);
  if (time_col && LogReaderFor(x.path).absolute_stamps && rows > 0) {
    // Stamps (seconds since 1970, as a bag's): shifted to start at zero, as a time expression
    // is, so that step times read as in the CSV of the same run (32.39 s, not 1682445858.06 s).
    time_values = table.columns[*time_col];
    const double t0 = time_values.front();
    for (double& v : time_values) v -= t0;
  } else if (time_col) {
    time_source = &table.columns[*time_col];
  } else if (!IsIdentifier(x.read.time) && rows > 0) {
    time_values = EvalOverColumns(x.read.time, table, columns, x.where, prefix + ".read.time");
    const double t0 = time_values.front();
    for (double& v : time_values) v -= t0;
  } else {
    throw std::invalid_argument(x.where + ": " + prefix + ".read.time: time column '" + common::Excerpt(x.read.time) +
                                "' not found in " + x.path + "; columns are: " + ListColumns(table));
  }
  const std::size_t time_column = time_col ? *time_col + 1 : 0;  // for messages (0: an expression)
  if (!x.read.sample_period.empty() && rows > 0) {
    if (time_source != &time_values) {
      time_values = *time_source;
      time_source = &time_values;
    }
    for (std::size_t r = 1; r < rows; ++r) {
      if (!(period[r] > 0.0 && period[r] < 1e3)) {
        std::ostringstream os;
        os << x.path << ":" << table.line(r) << ": " << prefix << ".read.sample_period: '"
           << common::Excerpt(x.read.sample_period) << "' is " << period[r] << " s, expected a period in (0, 1000) s";
        throw std::invalid_argument(os.str());
      }
      time_values[r] = time_values[r - 1] + (dropped_before.empty() ? 0.0 : dropped_before[r]) + period[r];
    }
  }
  const std::vector<double>& t = *time_source;
  for (std::size_t r = 1; r < rows; ++r) {
    if (!(t[r] > t[r - 1])) {
      std::ostringstream os;
      os.precision(12);
      os << x.path << ":" << table.line(r);
      if (time_column > 0) os << ":" << time_column;
      os << ": time is not strictly increasing: t = " << t[r] << " s follows t = " << t[r - 1] << " s (line "
         << table.line(r - 1) << ")";
      throw std::invalid_argument(os.str());
    }
  }
  // A time base in the wrong unit (nanoseconds read as seconds, or a scale of 1e-200) gave models
  // with tau of 1e-21 s and a sample period written as 0: the typical step must be a sample
  // period this tool can work with.
  if (rows > 2) {
    std::vector<double> steps(rows - 1);
    for (std::size_t r = 1; r < rows; ++r) steps[r - 1] = t[r] - t[r - 1];
    const auto middle = steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2);
    std::nth_element(steps.begin(), middle, steps.end());
    if (!(*middle >= 1e-6 && *middle <= 1e3)) {
      std::ostringstream os;
      os << x.where << ": " << prefix << ".read.time: the median time step of " << x.path << " is " << *middle
         << " s, expected between 1e-06 s and 1000 s (sample rates up to 1 MHz); is the time in seconds? (an "
            "expression such as 't_ms * 1e-3' converts it)";
      throw std::invalid_argument(os.str());
    }
  }

  TimeSeries series(x.path);
  if (!dropped_note.empty()) series.AddNote(dropped_note);

  // Channels taken from the file name become constants.
  std::vector<ChannelDef> defs = x.channels;
  for (ChannelDef& def : defs) {
    if (def.from_filename.empty()) continue;
    const std::string file_name = std::filesystem::path(x.path).filename().string();
    const std::unique_ptr<re2::RE2> re = FileNamePattern(def.from_filename);  // checked when the manifest was read
    const std::string key = "channels." + def.name + ".from_filename";
    re2::StringPiece group;
    if (!re2::RE2::PartialMatch(file_name, *re, &group)) {
      throw std::invalid_argument(def.where + ": " + key + ": pattern '" + common::Excerpt(def.from_filename) +
                                  "' does not match the file name '" + common::Excerpt(file_name) + "' of " + prefix);
    }
    std::string text(group.data(), group.size());
    // `batt-([0-9.]+)` on `batt-12.3.csv` also takes the dot of the extension: dropped.
    while (!text.empty() && text.back() == '.') text.pop_back();
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(value)) {
      throw std::invalid_argument(def.where + ": " + key + ": the group captures '" + common::Excerpt(text) +
                                  "' in the file name '" + common::Excerpt(file_name) + "', expected a number");
    }
    std::ostringstream os;
    os.precision(17);
    os << value;
    def.expression = os.str();
  }

  // Derived values by name: channels and the body velocity; they shadow columns.
  std::unordered_map<std::string, std::vector<double>> derived;
  std::unordered_map<std::string, std::size_t> def_index;
  for (std::size_t i = 0; i < defs.size(); ++i) def_index.emplace(defs[i].name, i);
  const bool want_body = !x.body_velocity.empty();
  const std::vector<std::string> body_names(std::begin(control::kAxisNames), std::end(control::kAxisNames));
  auto is_body = [&](const std::string& n) {
    return want_body && std::find(body_names.begin(), body_names.end(), n) != body_names.end();
  };

  // Dependencies of each channel (and of the body-velocity node, named "@body").
  std::vector<std::unique_ptr<mu::Parser>> parsers(defs.size());
  std::vector<std::vector<std::string>> deps(defs.size());
  for (std::size_t i = 0; i < defs.size(); ++i) {
    const ChannelDef& def = defs[i];
    auto parser = std::make_unique<mu::Parser>();
    try {
      parser->DefineNameChars(kNameChars);
      SetOneExpression(*parser, def.expression);
      for (const auto& [var, ptr] : parser->GetUsedVar()) {
        (void)ptr;
        deps[i].push_back(var);
      }
    } catch (const mu::Parser::exception_type& e) {
      throw std::invalid_argument(def.where + ": channels." + def.name + ": expression '" +
                                  common::Excerpt(def.expression) + "' does not parse: " +
                                  common::Excerpt(e.GetMsg(), 200));
    }
    parsers[i] = std::move(parser);
  }
  // Manifest-wide channels this log cannot provide are dropped (to a fixpoint).
  std::vector<bool> dropped(defs.size(), false);
  std::vector<std::string> dropped_reason(defs.size());
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t i = 0; i < defs.size(); ++i) {
      if (dropped[i] || !defs[i].optional) continue;
      for (const std::string& var : deps[i]) {
        const auto d = def_index.find(var);
        const bool missing = (d == def_index.end() && !is_body(var) && !columns.Find(var)) ||
                             (d != def_index.end() && dropped[d->second]);
        if (missing) {
          dropped[i] = changed = true;
          dropped_reason[i] = var;
          break;
        }
      }
    }
  }
  for (std::size_t i = 0; i < defs.size(); ++i) {
    if (dropped[i]) def_index.erase(defs[i].name);
  }
  for (std::size_t i = 0; i < defs.size(); ++i) {
    if (dropped[i]) continue;
    for (const std::string& var : deps[i]) {
      const auto d = def_index.find(var);
      if (d == def_index.end() && !is_body(var) && !columns.Find(var)) {
        const ChannelDef& def = defs[i];
        std::string why = "'" + var + "' is neither a column of " + x.path + " nor a channel";
        for (std::size_t j = 0; j < defs.size(); ++j) {
          if (dropped[j] && defs[j].name == var) {
            why = "channel '" + var + "' cannot be computed for " + x.path + ": it refers to '" +
                  dropped_reason[j] + "', which this log lacks";
          }
        }
        throw std::invalid_argument(def.where + ": channels." + def.name + ": " + why +
                                    "; columns are: " + ListColumns(table));
      }
    }
  }
  for (const std::string& wheel : x.body_velocity) {
    if (def_index.count(wheel) == 0 && !columns.Find(wheel)) {
      throw std::invalid_argument(x.where + ": body_velocity: wheel-speed channel '" + wheel +
                                  "' is neither a column of " + x.path + " nor a channel");
    }
  }

  // Depth-first evaluation in dependency order, with cycle detection.
  enum class Mark { kNone, kActive, kDone };
  std::vector<Mark> marks(defs.size(), Mark::kNone);
  Mark body_mark = Mark::kNone;
  std::vector<std::string> stack;
  auto source = [&](const std::string& name) -> const std::vector<double>& {
    if (auto it = derived.find(name); it != derived.end()) return it->second;
    return table.columns[*columns.Find(name)];
  };
  std::function<void(const std::string&)> visit;
  auto cycle_error = [&](const std::string& name, const std::string& where) {
    std::string chain;
    auto it = std::find(stack.begin(), stack.end(), name);
    for (; it != stack.end(); ++it) chain += *it + " -> ";
    throw std::invalid_argument(where + ": channels." + stack.back() +
                                ": expression refers to itself through " + chain + name);
  };
  auto eval_body = [&]() {
    if (body_mark == Mark::kDone) return;
    if (body_mark == Mark::kActive) cycle_error("v", x.where);
    body_mark = Mark::kActive;
    stack.push_back("body_velocity");
    for (const auto& wheel : x.body_velocity) visit(wheel);
    stack.pop_back();
    const control::OmniKinematics kin(dataset.robot->KinematicsParams());
    std::vector<double> v(rows), vn(rows), w(rows);
    control::WheelVector speeds(static_cast<int>(x.body_velocity.size()));
    std::vector<const std::vector<double>*> src;
    for (const auto& wheel : x.body_velocity) src.push_back(&source(wheel));
    for (std::size_t r = 0; r < rows; ++r) {
      for (std::size_t k = 0; k < src.size(); ++k) speeds[static_cast<int>(k)] = (*src[k])[r];
      const control::BodyVelocity b = kin.BodyFromWheels(speeds);
      v[r] = b.v;
      vn[r] = b.vn;
      w[r] = b.w;
    }
    derived[control::AxisName(control::Axis::kV)] = std::move(v);
    derived[control::AxisName(control::Axis::kVn)] = std::move(vn);
    derived[control::AxisName(control::Axis::kW)] = std::move(w);
    body_mark = Mark::kDone;
  };
  visit = [&](const std::string& name) {
    if (is_body(name) && def_index.count(name) == 0) {
      eval_body();
      return;
    }
    const auto it = def_index.find(name);
    if (it == def_index.end()) return;  // a column
    const std::size_t i = it->second;
    const ChannelDef& def = defs[i];
    if (marks[i] == Mark::kDone) return;
    if (marks[i] == Mark::kActive) cycle_error(name, def.where);
    marks[i] = Mark::kActive;
    stack.push_back(name);
    for (const auto& dep : deps[i]) {
      if (dep == name) cycle_error(name, def.where);
      visit(dep);
    }
    stack.pop_back();
    // Bind every variable to a slot refreshed per row.
    std::vector<double> slots(deps[i].size(), 0.0);
    std::vector<const std::vector<double>*> src;
    mu::Parser& p = *parsers[i];
    for (std::size_t k = 0; k < deps[i].size(); ++k) {
      src.push_back(&source(deps[i][k]));
      p.DefineVar(deps[i][k], &slots[k]);
    }
    std::vector<double> out(rows);
    try {
      for (std::size_t r = 0; r < rows; ++r) {
        for (std::size_t k = 0; k < src.size(); ++k) slots[k] = (*src[k])[r];
        out[r] = p.Eval();
        if (r == 0) CheckOneResult(p);
        if (!std::isfinite(out[r])) {
          std::ostringstream os;
          os << def.where << ": channels." << def.name << ": '" << common::Excerpt(def.expression)
             << "' is not finite at t = " << t[r] << " s (" << x.path << ":" << table.line(r)
             << "), expected finite values";
          throw std::invalid_argument(os.str());
        }
      }
    } catch (const mu::Parser::exception_type& e) {
      throw std::invalid_argument(def.where + ": channels." + def.name + ": cannot evaluate '" +
                                  common::Excerpt(def.expression) + "': " + common::Excerpt(e.GetMsg(), 200));
    }
    derived[name] = std::move(out);
    marks[i] = Mark::kDone;
  };
  for (const auto& def : defs) {
    if (def_index.count(def.name) != 0) visit(def.name);
  }
  if (want_body) eval_body();
  // The columns move into the series (no copy of a large log), then the derived channels.
  if (time_source == &time_values) {
    series.set_time(std::move(time_values));  // `t` is empty from here on
  } else if (keep_column(*time_col)) {
    series.set_time(*time_source);
  } else {
    series.set_time(std::move(table.columns[*time_col]));
  }
  for (std::size_t c = 0; c < table.names.size(); ++c) {
    if (keep_column(c)) series.SetChannel(columns.ChannelName(c), std::move(table.columns[c]));
  }
  for (const auto& def : defs) {
    if (def_index.count(def.name) == 0) continue;
    if (options.only_used && used.count(def.name) == 0) continue;
    if (auto d = derived.find(def.name); d != derived.end()) {
      series.SetChannel(def.name, std::move(d->second));
      derived.erase(d);  // a name listed twice is set once
    }
  }
  if (want_body) {
    for (const auto& n : body_names) {
      if (def_index.count(n) == 0 && (!options.only_used || used.count(n) != 0)) {
        series.SetChannel(n, std::move(derived.at(n)));
      }
    }
  }

  // Inputs and outputs must resolve; aliases (col3, t) become channels of their own.
  auto require = [&](const std::vector<std::string>& names, const char* key) {
    for (const auto& n : names) {
      if (series.HasChannel(n)) continue;
      const auto c = columns.Find(n);
      if (!c) {
        for (std::size_t j = 0; j < defs.size(); ++j) {
          if (dropped[j] && defs[j].name == n) {
            throw std::invalid_argument(defs[j].where + ": channels." + n + ": needed by " + prefix +
                                        "." + key + " but it refers to '" + dropped_reason[j] +
                                        "', which " + x.path + " lacks; columns are: " + ListColumns(table));
          }
        }
        throw std::invalid_argument(x.where + ": " + prefix + "." + key + ": channel '" + n +
                                    "' is neither a column of " + x.path +
                                    " nor a channel; columns are: " + ListColumns(table));
      }
      // An alias (col3, t) of a column: a copy of the column's channel, or of the column itself
      // when only the used channels were kept.
      const std::string& name = columns.ChannelName(*c);
      if (series.HasChannel(name)) {
        series.SetChannel(n, std::vector<double>(series.Channel(name)));
      } else if (*c == time_col.value_or(table.names.size()) && table.columns[*c].empty()) {
        series.SetChannel(n, std::vector<double>(series.time()));
      } else {
        series.SetChannel(n, std::vector<double>(table.columns[*c]));
      }
    }
  };
  if (x.kind == ExperimentKind::kTrajectoryRun) {
    require(x.run.pose, "pose");
    require(x.run.reference, "reference");
    require(x.run.command, "command");
    require(x.run.velocity, "velocity");
    if (!x.read.active.empty()) require({x.read.active}, "read.active");
  } else {
    require(x.input, "input");
    require(x.output, "output");
  }

  // A log with no data rows has no time span to hold a window: it gets the count message below
  // (time().front() of an empty series was read here, found by fuzz_manifest).
  const bool windowed = x.window && series.size() > 0;
  if (windowed) {
    const auto [t0, t1] = *x.window;
    const double half = 0.5 * series.MedianPeriod();
    if (t0 < series.time().front() - half || t1 > series.time().back() + half) {
      std::ostringstream os;
      // A trajectory run's time span is its `span` key; a step experiment's, `window`.
      os << x.where << ": " << prefix << (x.kind == ExperimentKind::kTrajectoryRun ? ".span" : ".window") << ": ["
         << t0 << ", " << t1
         << "] s is outside the log's time span [" << series.time().front() << ", " << series.time().back()
         << "] s of "
         << x.path;
      throw std::invalid_argument(os.str());
    }
    series = series.Slice(t0, t1);
  }
  if (series.size() < kMinSamples) {
    throw std::invalid_argument(x.where + ": " + prefix + ": only " + std::to_string(series.size()) +
                                " samples in " + x.path + (windowed ? " within the window" : "") +
                                ", expected at least " + std::to_string(kMinSamples));
  }
  return series;
}

}  // namespace

}  // namespace omnitune::ident
