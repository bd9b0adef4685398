#include "omnitune/tuning/controller_config.h"

#include "omnitune/common/input_check.h"
#include "omnitune/common/yaml_reader.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <stdexcept>

#include "omnitune/tuning/feedforward.h"

namespace omnitune::tuning {

namespace {


// Shortest round-trip text of a double, always with a '.' or an exponent so that a reader
// typing by syntax (ROS 2 parameters) sees a double.
std::string Num(double x) {
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  if (std::isnan(x)) return ".nan";
  std::string s = fmt::format("{}", x);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

bool AllEqual(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [&](double x) { return x == v.front(); });
}

std::string List(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Num(v[i]);
  return s + "]";
}

std::string ScalarOrList(const std::vector<double>& v) { return !v.empty() && AllEqual(v) ? Num(v.front()) : List(v); }

std::string MarginYaml(const MarginFigures& m) {
  return fmt::format("{{stable: {}, gain_margin: {}, phase_margin_deg: {}, delay_margin: {}, Ms: {}, bandwidth: {}, "
                     "worst_Ms: {}, stable_over_spread: {}}}",
                     m.stable ? "true" : "false", Num(m.gain_margin), Num(m.phase_margin_deg), Num(m.delay_margin),
                     Num(m.Ms), Num(m.bandwidth), Num(m.worst_Ms), m.stable_over_spread ? "true" : "false");
}

// A runtime setting's value as the document writes it.
std::string SettingYaml(const control::SettingSpec& spec, const control::RuntimeSettings& settings) {
  switch (spec.type) {
    case control::SettingSpec::Type::kDouble:
      return Num(control::SettingValue(spec, settings));
    case control::SettingSpec::Type::kInt:
      return std::to_string(static_cast<int>(control::SettingValue(spec, settings)));
    case control::SettingSpec::Type::kBool:
    case control::SettingSpec::Type::kEnum:
      return control::SettingSpelling(spec, settings);
  }
  return "";
}

nlohmann::ordered_json SettingJson(const control::SettingSpec& spec, const control::RuntimeSettings& settings) {
  switch (spec.type) {
    case control::SettingSpec::Type::kDouble:
      return control::SettingValue(spec, settings);
    case control::SettingSpec::Type::kInt:
      return static_cast<int>(control::SettingValue(spec, settings));
    case control::SettingSpec::Type::kBool:
      return control::SettingValue(spec, settings) != 0.0;
    case control::SettingSpec::Type::kEnum:
      return control::SettingSpelling(spec, settings);
  }
  return nullptr;
}

nlohmann::json JsonNum(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

nlohmann::json MarginJson(const MarginFigures& m) {
  return {{"stable", m.stable},          {"gain_margin", JsonNum(m.gain_margin)},
          {"phase_margin_deg", JsonNum(m.phase_margin_deg)}, {"delay_margin", JsonNum(m.delay_margin)},
          {"Ms", JsonNum(m.Ms)},         {"bandwidth", JsonNum(m.bandwidth)},
          {"worst_Ms", JsonNum(m.worst_Ms)}, {"stable_over_spread", m.stable_over_spread}};
}

// ---- strict reader ----

struct Reader {
  std::string path;

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& key, const std::string& what) const {
    common::yaml::Fail(path, node, key, what);
  }

  static std::string Describe(const YAML::Node& n) { return common::yaml::Describe(n); }

  void Map(const YAML::Node& node, const std::string& key, const std::vector<const char*>& required,
           const std::vector<const char*>& optional = {}) const {
    if (!node.IsMap()) Fail(node, key, "found " + Describe(node) + ", expected a mapping");
    std::set<std::string> known;
    std::string list;
    for (const char* k : required) {
      known.insert(k);
      list += (list.empty() ? "" : ", ") + std::string(k);
    }
    for (const char* k : optional) {
      known.insert(k);
      list += (list.empty() ? "" : ", ") + std::string(k);
    }
    for (const auto& kv : node) {
      const std::string k = kv.first.as<std::string>();
      if (!known.count(k)) Fail(kv.first, Join(key, k), "unknown key, expected one of " + list);
    }
    for (const char* k : required) {
      if (!node[k]) Fail(node, Join(key, k), "missing");
    }
  }

  static std::string Join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

  double Double(const YAML::Node& parent, const std::string& key, const char* name, bool allow_inf = false) const {
    const YAML::Node n = parent[name];
    const std::string k = Join(key, name);
    if (allow_inf && n.IsNull()) return std::numeric_limits<double>::infinity();
    if (!n.IsScalar()) Fail(n, k, "found " + Describe(n) + ", expected a number");
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      Fail(n, k, "found " + Describe(n) + ", expected a number");
    }
    if (std::isnan(v) || (!allow_inf && std::isinf(v))) Fail(n, k, "found " + Describe(n) + ", expected a finite number");
    return v;
  }

  double Positive(const YAML::Node& parent, const std::string& key, const char* name) const {
    const double v = Double(parent, key, name);
    if (v <= 0.0) Fail(parent[name], Join(key, name), fmt::format("found {}, expected a value > 0", v));
    return v;
  }

  bool Bool(const YAML::Node& parent, const std::string& key, const char* name) const {
    const YAML::Node n = parent[name];
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      Fail(n, Join(key, name), "found " + Describe(n) + ", expected true or false");
    }
  }

  std::string String(const YAML::Node& parent, const std::string& key, const char* name) const {
    const YAML::Node n = parent[name];
    if (!n.IsScalar()) Fail(n, Join(key, name), "found " + Describe(n) + ", expected a string");
    return n.Scalar();
  }

  std::vector<double> PerWheel(const YAML::Node& parent, const std::string& key, const char* name,
                               std::size_t n) const {
    const YAML::Node node = parent[name];
    const std::string k = Join(key, name);
    if (node.IsScalar()) return std::vector<double>(n, Double(parent, key, name));
    if (!node.IsSequence() || node.size() != n) {
      Fail(node, k, fmt::format("found {}, expected a number or a list of {} numbers", Describe(node), n));
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < n; ++i) {
      const YAML::Node e = node[i];
      try {
        out.push_back(e.as<double>());
      } catch (const YAML::Exception&) {
        Fail(e, fmt::format("{}[{}]", k, i), "found " + Describe(e) + ", expected a number");
      }
    }
    return out;
  }

  MarginFigures Margin(const YAML::Node& node, const std::string& key) const {
    Map(node, key, {"stable", "gain_margin", "phase_margin_deg", "delay_margin", "Ms", "bandwidth"},
        {"worst_Ms", "stable_over_spread"});
    MarginFigures m;
    m.stable = Bool(node, key, "stable");
    m.gain_margin = Double(node, key, "gain_margin", true);
    m.phase_margin_deg = Double(node, key, "phase_margin_deg", true);
    m.delay_margin = Double(node, key, "delay_margin", true);
    m.Ms = Double(node, key, "Ms", true);
    m.bandwidth = Double(node, key, "bandwidth", true);
    if (node["worst_Ms"]) m.worst_Ms = Double(node, key, "worst_Ms", true);
    if (node["stable_over_spread"]) m.stable_over_spread = Bool(node, key, "stable_over_spread");
    return m;
  }
};

}  // namespace

std::string WriteControllerYaml(const ControllerConfig& c) {
  std::string s = fmt::format("format: {}\n", kControllerFormat);
  const auto& r = c.robot;
  if (r.kinematics == control::kMotorsOnly) {
    s += fmt::format("robot: {{kinematics: {}, motors: {}}}\n", r.kinematics, r.size());
  } else if (r.IsMecanum()) {
    s += fmt::format("robot: {{kinematics: {}, half_length: {}, half_width: {}, roller_angles: {}, wheel_diameter: {}, "
                     "wheel_signs: {}}}\n",
                     r.kinematics, Num(r.half_length), Num(r.half_width), List(r.roller_angles_deg),
                     ScalarOrList(r.wheel_diameter), List(r.wheel_signs));
  } else {
    s += fmt::format("robot: {{kinematics: {}", r.kinematics);
    if (r.kinematics != "omni3") s += ", wheel_angles: " + List(r.wheel_angles_deg);
    s += fmt::format(", wheel_distance: {}, wheel_diameter: {}, wheel_signs: {}}}\n", ScalarOrList(r.wheel_distance),
                     ScalarOrList(r.wheel_diameter), List(r.wheel_signs));
  }
  const auto& pi = c.wheel_pi;
  s += fmt::format("wheel_pi: {{K: {}, tau: {}, L: {}, tau_cl: {}, Kc: {}, Ti: {}, period: {}, v_max: {}}}\n",
                   Num(pi.K), Num(pi.tau), Num(pi.L), Num(pi.tau_cl), Num(pi.Kc), Num(pi.Ti), Num(pi.period),
                   Num(pi.v_max));
  s += fmt::format("dead_zone: {{V0: {}, Vd: {}}}\n", Num(c.dead_zone.V0), Num(c.dead_zone.Vd));
  if (!c.motor_pi.empty()) {
    s += "motor_pi:\n";
    for (const MotorPi& m : c.motor_pi) {
      s += fmt::format("  - {{name: {}, K: {}, tau: {}, L: {}, tau_cl: {}, Kc: {}, Ti: {}}}\n", m.name, Num(m.K),
                       Num(m.tau), Num(m.L), Num(m.tau_cl), Num(m.Kc), Num(m.Ti));
    }
  }
  if (c.has_pose) {
    s += fmt::format("pose:\n  period: {}\n  settling_time: {}\n", Num(c.pose.period), Num(c.pose.settling_time));
    for (std::size_t a = 0; a < 3; ++a) {
      const auto& x = c.pose.axes[a];
      s += fmt::format("  {}: {{K: {}, tau: {}, Kc: {}, Td: {}{}{}}}\n", control::kAxisNames[a], Num(x.K), Num(x.tau), Num(x.Kc),
                       Num(x.Td), x.L > 0.0 ? ", L: " + Num(x.L) : std::string(),
                       x.settling_time > 0.0 ? ", settling_time: " + Num(x.settling_time) : std::string());
    }
    const auto& ff = c.feedforward;
    s += fmt::format("feedforward: {{mode: {}, time_window: {}, point_spacing: {}, window_sizes: [", control::ToString(ff.mode),
                     Num(ff.time_window), Num(ff.point_spacing));
    for (std::size_t i = 0; i < ff.window_sizes.size(); ++i) {
      s += fmt::format("{}{{speed: {}, M: {}}}", i ? ", " : "", Num(ff.window_sizes[i].speed), ff.window_sizes[i].M);
    }
    s += "]}\n";
  } else {
    s += "# wheel-only controller (no body models): no pose loop, no feed-forward\n";
  }
  s += "runtime: {";
  bool first = true;
  for (const control::SettingSpec& spec : control::RuntimeSettingSpecs()) {
    s += std::string(first ? "" : ", ") + spec.name + ": " + SettingYaml(spec, c.settings);
    first = false;
  }
  s += "}\n";
  if (c.margins) {
    const auto& m = *c.margins;
    s += fmt::format("margins:\n  max_ms: {}\n  wheel_pi: {}\n", Num(m.max_ms), MarginYaml(m.wheel_pi));
    if (c.has_pose) {
      for (std::size_t a = 0; a < 3; ++a) s += fmt::format("  {}: {}\n", control::kAxisNames[a], MarginYaml(m.pose[a]));
    }
  }
  return s;
}

std::string WriteControllerJson(const ControllerConfig& c) {
  nlohmann::ordered_json doc;
  doc["format"] = kControllerFormat;
  const auto& r = c.robot;
  nlohmann::ordered_json robot;
  robot["kinematics"] = r.kinematics;
  const auto scalar_or_list = [](const std::vector<double>& v) {
    return !v.empty() && AllEqual(v) ? nlohmann::ordered_json(v.front()) : nlohmann::ordered_json(v);
  };
  if (r.kinematics == control::kMotorsOnly) {
    robot["motors"] = r.size();
  } else if (r.IsMecanum()) {
    robot["half_length"] = r.half_length;
    robot["half_width"] = r.half_width;
    robot["roller_angles"] = r.roller_angles_deg;
    robot["wheel_diameter"] = scalar_or_list(r.wheel_diameter);
    robot["wheel_signs"] = r.wheel_signs;
  } else {
    if (r.kinematics != "omni3") robot["wheel_angles"] = r.wheel_angles_deg;
    robot["wheel_distance"] = scalar_or_list(r.wheel_distance);
    robot["wheel_diameter"] = scalar_or_list(r.wheel_diameter);
    robot["wheel_signs"] = r.wheel_signs;
  }
  doc["robot"] = robot;
  const auto& pi = c.wheel_pi;
  doc["wheel_pi"] = {{"K", pi.K},   {"tau", pi.tau},       {"L", pi.L},          {"tau_cl", pi.tau_cl},
                     {"Kc", pi.Kc}, {"Ti", pi.Ti},         {"period", pi.period}, {"v_max", pi.v_max}};
  doc["dead_zone"] = {{"V0", c.dead_zone.V0}, {"Vd", c.dead_zone.Vd}};
  if (!c.motor_pi.empty()) {
    doc["motor_pi"] = nlohmann::ordered_json::array();
    for (const MotorPi& m : c.motor_pi) {
      doc["motor_pi"].push_back({{"name", m.name}, {"K", m.K}, {"tau", m.tau}, {"L", m.L}, {"tau_cl", m.tau_cl},
                                 {"Kc", m.Kc}, {"Ti", m.Ti}});
    }
  }
  nlohmann::ordered_json pose;
  pose["period"] = c.pose.period;
  pose["settling_time"] = c.pose.settling_time;
  for (std::size_t a = 0; a < 3; ++a) {
    const auto& x = c.pose.axes[a];
    pose[control::kAxisNames[a]] = {{"K", x.K}, {"tau", x.tau}, {"Kc", x.Kc}, {"Td", x.Td}};
    if (x.L > 0.0) pose[control::kAxisNames[a]]["L"] = x.L;
    if (x.settling_time > 0.0) pose[control::kAxisNames[a]]["settling_time"] = x.settling_time;
  }
  if (c.has_pose) doc["pose"] = pose;
  nlohmann::ordered_json ff;
  ff["mode"] = control::ToString(c.feedforward.mode);
  ff["time_window"] = c.feedforward.time_window;
  ff["point_spacing"] = c.feedforward.point_spacing;
  ff["window_sizes"] = nlohmann::ordered_json::array();
  for (const auto& w : c.feedforward.window_sizes) ff["window_sizes"].push_back({{"speed", w.speed}, {"M", w.M}});
  if (c.has_pose) doc["feedforward"] = ff;
  nlohmann::ordered_json runtime = nlohmann::ordered_json::object();
  for (const control::SettingSpec& spec : control::RuntimeSettingSpecs()) runtime[spec.name] = SettingJson(spec, c.settings);
  doc["runtime"] = runtime;
  if (c.margins) {
    nlohmann::ordered_json m;
    m["max_ms"] = c.margins->max_ms;
    m["wheel_pi"] = MarginJson(c.margins->wheel_pi);
    if (c.has_pose) {
      for (std::size_t a = 0; a < 3; ++a) m[control::kAxisNames[a]] = MarginJson(c.margins->pose[a]);
    }
    doc["margins"] = m;
  }
  return doc.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

void ValidateControllerConfig(const ControllerConfig& c) {
  const auto positive = [](double v, const std::string& key) {
    if (!std::isfinite(v) || v <= 0.0) throw std::invalid_argument(fmt::format("{}: found {}, expected a value > 0", key, v));
  };
  const auto finite = [](double v, const std::string& key) {
    if (!std::isfinite(v)) throw std::invalid_argument(fmt::format("{}: found {}, expected a finite number", key, v));
  };
  if (c.robot.kinematics != control::kMotorsOnly) {
    try {
      c.robot.KinematicsParams().Validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("robot: ") + e.what());
    }
  } else if (c.has_pose) {
    throw std::invalid_argument("robot.kinematics: 'motors' has no geometry for the pose loop, expected omni3 or omni");
  }
  if (!c.motor_pi.empty() && c.motor_pi.size() != c.robot.size()) {
    throw std::invalid_argument(fmt::format("motor_pi: found {} motors, expected {} (one per motor of robot)",
                                            c.motor_pi.size(), c.robot.size()));
  }
  for (std::size_t i = 0; i < c.motor_pi.size(); ++i) {
    const MotorPi& m = c.motor_pi[i];
    const std::string k = fmt::format("motor_pi[{}].", i);
    positive(m.K, k + "K");
    positive(m.tau, k + "tau");
    positive(m.Kc, k + "Kc");
    positive(m.Ti, k + "Ti");
    positive(m.tau_cl, k + "tau_cl");
    if (!(m.L >= 0.0) || !std::isfinite(m.L)) throw std::invalid_argument(fmt::format("{}L: found {}, expected >= 0 s", k, m.L));
  }
  positive(c.wheel_pi.Kc, "wheel_pi.Kc");
  positive(c.wheel_pi.Ti, "wheel_pi.Ti");
  positive(c.wheel_pi.period, "wheel_pi.period");
  positive(c.wheel_pi.v_max, "wheel_pi.v_max");
  finite(c.wheel_pi.K, "wheel_pi.K");
  finite(c.wheel_pi.tau, "wheel_pi.tau");
  finite(c.wheel_pi.L, "wheel_pi.L");
  finite(c.wheel_pi.tau_cl, "wheel_pi.tau_cl");
  if (!(c.dead_zone.V0 >= 0.0) || !std::isfinite(c.dead_zone.V0)) {
    throw std::invalid_argument(fmt::format("dead_zone.V0: found {}, expected a voltage >= 0", c.dead_zone.V0));
  }
  if (!(c.dead_zone.Vd >= 0.0 && c.dead_zone.Vd <= c.dead_zone.V0)) {
    throw std::invalid_argument(fmt::format("dead_zone.Vd: found {}, expected 0 <= Vd <= V0 = {}", c.dead_zone.Vd, c.dead_zone.V0));
  }
  if (!(c.dead_zone.V0 < c.wheel_pi.v_max)) {
    throw std::invalid_argument(fmt::format("dead_zone.V0: found {} V, expected below wheel_pi.v_max = {} V",
                                            c.dead_zone.V0, c.wheel_pi.v_max));
  }
  if (c.has_pose) {
    positive(c.pose.period, "pose.period");
    positive(c.pose.settling_time, "pose.settling_time");
  }
  // Physically sensible ranges: beyond them a simulation runs for hours or a gain is a typo.
  const auto within = [](double v, double lo, bool lo_open, double hi, const std::string& key, const char* unit) {
    if (!(lo_open ? v > lo : v >= lo) || !(v <= hi)) {
      throw std::invalid_argument(fmt::format("{}: found {}, expected a value in {}{}, {}] {}", key, v,
                                              lo_open ? "(" : "[", lo, hi, unit));
    }
  };
  within(c.wheel_pi.period, 1e-4, false, 10.0, "wheel_pi.period", "s");
  if (c.has_pose) within(c.pose.period, 1e-4, false, 10.0, "pose.period", "s");
  within(c.wheel_pi.K, 1e-6, false, 1e6, "wheel_pi.K", "(rad/s)/V");
  within(c.wheel_pi.Kc, 0.0, true, 1e6, "wheel_pi.Kc", "V/(rad/s)");
  within(c.wheel_pi.tau, 0.0, true, 100.0, "wheel_pi.tau", "s");
  within(c.wheel_pi.L, 0.0, false, 10.0, "wheel_pi.L", "s");
  within(c.wheel_pi.tau_cl, 0.0, true, 100.0, "wheel_pi.tau_cl", "s");
  within(c.wheel_pi.Ti, 0.0, true, 1000.0, "wheel_pi.Ti", "s");
  within(c.wheel_pi.v_max, 0.0, true, 1000.0, "wheel_pi.v_max", "V");
  for (const control::SettingSpec& spec : control::RuntimeSettingSpecs()) {
    const double v = control::SettingValue(spec, c.settings);
    if (const auto what = control::CheckSettingValue(spec, v, c.settings)) {
      throw std::invalid_argument(fmt::format("runtime.{}: found {}, {}", spec.name, v, *what));
    }
  }
  if (c.margins) within(c.margins->max_ms, 1.0, true, 100.0, "margins.max_ms", "(peak sensitivity, >= 1 always)");
  if (!c.has_pose) return;  // the rest is the pose loop's
  within(c.pose.settling_time, 0.0, true, 100.0, "pose.settling_time", "s");
  within(c.feedforward.time_window, 0.0, true, 10.0, "feedforward.time_window", "s");
  within(c.feedforward.point_spacing, 1e-4, false, 10.0, "feedforward.point_spacing", "m");
  if (c.feedforward.window_sizes.size() > kMaxWindowSizes) {
    throw std::invalid_argument(fmt::format("feedforward.window_sizes: {} entries, expected at most {}",
                                            c.feedforward.window_sizes.size(), kMaxWindowSizes));
  }
  for (std::size_t i = 0; i < c.feedforward.window_sizes.size(); ++i) {
    within(c.feedforward.window_sizes[i].speed, 1e-3, false, 100.0,
           fmt::format("feedforward.window_sizes[{}].speed", i), "m/s");
  }
  for (std::size_t i = 0; i < c.feedforward.window_sizes.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (c.feedforward.window_sizes[j].speed == c.feedforward.window_sizes[i].speed) {
        throw std::invalid_argument(fmt::format(
            "feedforward.window_sizes[{}].speed: found {} m/s again (entry {}), expected each speed once (the "
            "runtime would not know which M to use)", i, c.feedforward.window_sizes[i].speed, j));
      }
    }
  }
  for (std::size_t a = 0; a < 3; ++a) {
    within(c.pose.axes[a].K, 1e-6, false, 1e6, std::string("pose.") + control::kAxisNames[a] + ".K", "");
    within(c.pose.axes[a].Kc, 0.0, true, 1e6, std::string("pose.") + control::kAxisNames[a] + ".Kc", "1/s");
    within(c.pose.axes[a].tau, 0.0, true, 100.0, std::string("pose.") + control::kAxisNames[a] + ".tau", "s");
    within(c.pose.axes[a].Td, 0.0, false, 100.0, std::string("pose.") + control::kAxisNames[a] + ".Td", "s");
  }
  for (std::size_t a = 0; a < 3; ++a) {
    const std::string k = std::string("pose.") + control::kAxisNames[a];
    positive(c.pose.axes[a].K, k + ".K");
    positive(c.pose.axes[a].tau, k + ".tau");
    positive(c.pose.axes[a].Kc, k + ".Kc");
    if (!(c.pose.axes[a].Td >= 0.0) || !std::isfinite(c.pose.axes[a].Td)) {
      throw std::invalid_argument(fmt::format("{}.Td: found {}, expected a derivative time >= 0 s", k, c.pose.axes[a].Td));
    }
  }
  positive(c.feedforward.time_window, "feedforward.time_window");
  positive(c.feedforward.point_spacing, "feedforward.point_spacing");
  for (std::size_t i = 0; i < c.feedforward.window_sizes.size(); ++i) {
    const auto& w = c.feedforward.window_sizes[i];
    positive(w.speed, fmt::format("feedforward.window_sizes[{}].speed", i));
    if (w.M < c.settings.window_min || w.M > c.settings.window_max) {
      throw std::invalid_argument(fmt::format("feedforward.window_sizes[{}].M: found {}, expected an integer in [{}, {}]", i,
                                              w.M, c.settings.window_min, c.settings.window_max));
    }
  }
  // What is left (the runtime block) in the runtime's own key names.
  if (const auto p = RuntimeConfigFrom(c).Check()) throw std::invalid_argument(p->key + ": " + p->what);
}

control::RuntimeConfig RuntimeConfigFrom(const ControllerConfig& c) { return c; }

ControllerConfig ReadControllerConfig(const std::string& path, bool allow_wheel_only) {
  if (!std::filesystem::is_regular_file(path)) throw std::invalid_argument(path + ": controller configuration not found");
  return ParseControllerConfig(common::ReadTextFile(path, "controller configuration", common::kMaxConfigBytes), path, allow_wheel_only);
}

ControllerConfig ParseControllerConfig(std::string_view text, const std::string& path, bool allow_wheel_only) {
  const YAML::Node root = common::LoadYamlText(text, path, "controller configuration");
  const Reader rd{path};
  rd.Map(root, "", {"format", "robot", "wheel_pi", "dead_zone"}, {"motor_pi", "pose", "feedforward", "runtime", "margins"});
  const bool has_pose = static_cast<bool>(root["pose"]);
  if (!has_pose && !allow_wheel_only) {
    rd.Fail(root, "pose",
            "missing: this controller has only the wheel loop (tune without body models); this command needs the "
            "pose loop: identify body_step experiments and tune again");
  }
  if (has_pose && !root["feedforward"]) rd.Fail(root, "feedforward", "missing");
  if (!has_pose && root["feedforward"]) rd.Fail(root["feedforward"], "feedforward", "found without a pose loop, expected neither or both");
  if (rd.String(root, "", "format") != kControllerFormat) {
    rd.Fail(root["format"], "format", fmt::format("found '{}', expected {}", root["format"].Scalar(), kControllerFormat));
  }
  ControllerConfig c;
  const YAML::Node robot_node = root["robot"];
  const bool motors_only = robot_node.IsMap() && robot_node["kinematics"] && robot_node["kinematics"].IsScalar() &&
                           robot_node["kinematics"].Scalar() == control::kMotorsOnly;
  if (motors_only) {
    // The wheel loops alone: a motor count, no geometry.
    const YAML::Node& n = robot_node;
    rd.Map(n, "robot", {"kinematics", "motors"});
    if (has_pose) rd.Fail(n["kinematics"], "robot.kinematics", "'motors' has no geometry for the pose loop, expected omni3 or omni");
    const double motors = rd.Double(n, "robot", "motors");
    if (!(motors >= 1.0 && motors <= control::kMaxWheels) || motors != std::floor(motors)) {
      rd.Fail(n["motors"], "robot.motors", fmt::format("found {}, expected a whole number from 1 to {}", motors, control::kMaxWheels));
    }
    c.robot.kinematics = control::kMotorsOnly;
    c.robot.wheel_signs.assign(static_cast<std::size_t>(motors), 1.0);
  } else {
    const YAML::Node n = root["robot"];
    const bool mecanum = n && n.IsMap() && n["kinematics"] && n["kinematics"].IsScalar() &&
                         n["kinematics"].Scalar() == control::kMecanum;
    if (mecanum) {
      rd.Map(n, "robot", {"kinematics", "half_length", "half_width", "wheel_diameter", "wheel_signs"}, {"roller_angles"});
    } else {
      rd.Map(n, "robot", {"kinematics", "wheel_distance", "wheel_diameter", "wheel_signs"}, {"wheel_angles"});
    }
    auto& r = c.robot;
    r.kinematics = rd.String(n, "robot", "kinematics");
    std::size_t count = 3;
    if (mecanum) {
      ident::ReadMecanumBlock(rd.path, n, &r);
    } else if (r.kinematics == "omni3") {
      r.wheel_angles_deg = n["wheel_angles"] ? rd.PerWheel(n, "robot", "wheel_angles", 3) : std::vector<double>{-60.0, 60.0, 180.0};
    } else if (r.kinematics == "omni") {
      if (!n["wheel_angles"] || !n["wheel_angles"].IsSequence()) {
        rd.Fail(n, "robot.wheel_angles", "missing: kinematics 'omni' needs the list of wheel angles [deg]");
      }
      count = n["wheel_angles"].size();
      r.wheel_angles_deg = rd.PerWheel(n, "robot", "wheel_angles", count);
    } else {
      rd.Fail(n["kinematics"], "robot.kinematics", "found '" + r.kinematics + "', expected omni3, omni, mecanum or motors");
    }
    if (!mecanum) {
      r.wheel_distance = rd.PerWheel(n, "robot", "wheel_distance", count);
      r.wheel_diameter = rd.PerWheel(n, "robot", "wheel_diameter", count);
      r.wheel_signs = rd.PerWheel(n, "robot", "wheel_signs", count);
    }
    try {
      r.KinematicsParams().Validate();
    } catch (const std::invalid_argument& e) {
      rd.Fail(n, "robot", e.what());
    }
  }
  {
    const YAML::Node n = root["wheel_pi"];
    rd.Map(n, "wheel_pi", {"K", "tau", "L", "tau_cl", "Kc", "Ti", "period", "v_max"});
    auto& p = c.wheel_pi;
    p.K = rd.Double(n, "wheel_pi", "K");
    p.tau = rd.Double(n, "wheel_pi", "tau");
    p.L = rd.Double(n, "wheel_pi", "L");
    p.tau_cl = rd.Double(n, "wheel_pi", "tau_cl");
    p.Kc = rd.Positive(n, "wheel_pi", "Kc");
    p.Ti = rd.Positive(n, "wheel_pi", "Ti");
    p.period = rd.Positive(n, "wheel_pi", "period");
    p.v_max = rd.Positive(n, "wheel_pi", "v_max");
  }
  {
    const YAML::Node n = root["dead_zone"];
    rd.Map(n, "dead_zone", {"V0", "Vd"});
    c.dead_zone.V0 = rd.Double(n, "dead_zone", "V0");
    c.dead_zone.Vd = rd.Double(n, "dead_zone", "Vd");
    if (c.dead_zone.V0 < 0.0) rd.Fail(n["V0"], "dead_zone.V0", fmt::format("found {}, expected >= 0 V", c.dead_zone.V0));
    if (c.dead_zone.Vd < 0.0 || c.dead_zone.Vd > c.dead_zone.V0) {
      rd.Fail(n["Vd"], "dead_zone.Vd", fmt::format("found {}, expected 0 <= Vd <= V0 = {}", c.dead_zone.Vd, c.dead_zone.V0));
    }
  }
  if (root["motor_pi"]) {
    const YAML::Node list = root["motor_pi"];
    if (!list.IsSequence()) rd.Fail(list, "motor_pi", "found " + common::yaml::Describe(list) + ", expected a list, one entry per motor");
    if (list.size() != c.robot.size()) {
      rd.Fail(list, "motor_pi", fmt::format("found {} motors, expected {} (one per motor of robot)", list.size(), c.robot.size()));
    }
    for (std::size_t i = 0; i < list.size(); ++i) {
      const YAML::Node n = list[i];
      const std::string k = fmt::format("motor_pi[{}]", i);
      rd.Map(n, k, {"name", "K", "tau", "L", "tau_cl", "Kc", "Ti"});
      MotorPi m;
      m.name = rd.String(n, k, "name");
      m.K = rd.Positive(n, k, "K");
      m.tau = rd.Positive(n, k, "tau");
      m.L = rd.Double(n, k, "L");
      if (!(m.L >= 0.0)) rd.Fail(n["L"], k + ".L", fmt::format("found {}, expected >= 0 s", m.L));
      m.tau_cl = rd.Positive(n, k, "tau_cl");
      m.Kc = rd.Positive(n, k, "Kc");
      m.Ti = rd.Positive(n, k, "Ti");
      c.motor_pi.push_back(m);
    }
  }
  c.has_pose = has_pose;
  if (has_pose) {
    const YAML::Node n = root["pose"];
    rd.Map(n, "pose", {"period", "settling_time", control::kAxisNames[0], control::kAxisNames[1], control::kAxisNames[2]});
    c.pose.period = rd.Positive(n, "pose", "period");
    c.pose.settling_time = rd.Positive(n, "pose", "settling_time");
    for (std::size_t a = 0; a < 3; ++a) {
      const std::string k = std::string("pose.") + control::kAxisNames[a];
      const YAML::Node x = n[control::kAxisNames[a]];
      rd.Map(x, k, {"K", "tau", "Kc", "Td"}, {"L", "settling_time"});
      if (x["settling_time"]) c.pose.axes[a].settling_time = rd.Positive(x, k, "settling_time");
      c.pose.axes[a].K = rd.Positive(x, k, "K");
      c.pose.axes[a].tau = rd.Positive(x, k, "tau");
      c.pose.axes[a].Kc = rd.Positive(x, k, "Kc");
      c.pose.axes[a].Td = rd.Double(x, k, "Td");
      if (c.pose.axes[a].Td < 0.0) rd.Fail(x["Td"], k + ".Td", fmt::format("found {}, expected >= 0 s", c.pose.axes[a].Td));
      if (x["L"]) {
        c.pose.axes[a].L = rd.Double(x, k, "L");
        if (!(c.pose.axes[a].L >= 0.0 && c.pose.axes[a].L <= 1.0)) {
          rd.Fail(x["L"], k + ".L", fmt::format("found {}, expected a dead time in [0, 1] s", c.pose.axes[a].L));
        }
      }
    }
  }
  if (has_pose) {
    const YAML::Node n = root["feedforward"];
    rd.Map(n, "feedforward", {"mode", "time_window"}, {"point_spacing", "window_sizes"});
    const std::string mode = rd.String(n, "feedforward", "mode");
    if (!control::ParseFeedForwardMode(mode.c_str(), &c.feedforward.mode)) {
      rd.Fail(n["mode"], "feedforward.mode", "found '" + mode + "', expected full, velocity, none or paper");
    }
    c.feedforward.time_window = rd.Positive(n, "feedforward", "time_window");
    if (n["point_spacing"]) c.feedforward.point_spacing = rd.Positive(n, "feedforward", "point_spacing");
    if (n["window_sizes"]) {
      const YAML::Node list = n["window_sizes"];
      if (!list.IsSequence()) rd.Fail(list, "feedforward.window_sizes", "found " + Reader::Describe(list) + ", expected a list of {speed, M}");
      if (list.size() > kMaxWindowSizes) {
        rd.Fail(list, "feedforward.window_sizes",
                fmt::format("{} entries, expected at most {} speeds", list.size(), kMaxWindowSizes));
      }
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string k = fmt::format("feedforward.window_sizes[{}]", i);
        const YAML::Node e = list[i];
        rd.Map(e, k, {"speed", "M"});
        WindowSize w;
        w.speed = rd.Positive(e, k, "speed");
        const double m = rd.Double(e, k, "M");
        if (m != std::floor(m) || m < control::kMinWindow || m > control::kMaxWindow) {
          rd.Fail(e["M"], k + ".M",
                  fmt::format("found {}, expected an integer in [{}, {}]", m, control::kMinWindow, control::kMaxWindow));
        }
        w.M = static_cast<int>(m);
        c.feedforward.window_sizes.push_back(w);
      }
    }
  }
  if (root["runtime"]) {
    const YAML::Node n = root["runtime"];
    const auto& specs = control::RuntimeSettingSpecs();
    std::vector<const char*> names;
    for (const auto& spec : specs) names.push_back(spec.name);
    rd.Map(n, "runtime", {}, names);
    auto& rt = c.settings;
    for (const control::SettingSpec& spec : specs) {
      if (!n[spec.name]) continue;
      const std::string key = std::string("runtime.") + spec.name;
      switch (spec.type) {
        case control::SettingSpec::Type::kEnum: {
          const std::string v = rd.String(n, "runtime", spec.name);
          if (!control::ParseSettingSpelling(spec, v, rt)) {
            rd.Fail(n[spec.name], key, "found '" + v + "', expected " + control::SpellingChoices(spec));
          }
          break;
        }
        case control::SettingSpec::Type::kBool:
          control::SetSetting(spec, rt, rd.Bool(n, "runtime", spec.name) ? 1.0 : 0.0);
          break;
        case control::SettingSpec::Type::kDouble:
        case control::SettingSpec::Type::kInt: {
          const double v = rd.Double(n, "runtime", spec.name);
          if (const auto what = control::CheckSettingValue(spec, v, rt)) rd.Fail(n[spec.name], key, fmt::format("found {}, {}", v, *what));
          control::SetSetting(spec, rt, v);
          break;
        }
      }
    }
  }
  if (root["margins"]) {
    const YAML::Node n = root["margins"];
    if (has_pose) {
      rd.Map(n, "margins", {"max_ms", "wheel_pi", control::kAxisNames[0], control::kAxisNames[1], control::kAxisNames[2]});
    } else {
      rd.Map(n, "margins", {"max_ms", "wheel_pi"});
    }
    MarginsConfig m;
    m.max_ms = rd.Positive(n, "margins", "max_ms");
    m.wheel_pi = rd.Margin(n["wheel_pi"], "margins.wheel_pi");
    if (has_pose) {
      for (std::size_t a = 0; a < 3; ++a) m.pose[a] = rd.Margin(n[control::kAxisNames[a]], std::string("margins.") + control::kAxisNames[a]);
    }
    c.margins = m;
  }
  try {
    ValidateControllerConfig(c);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(common::LocatedByLeadingKey(root, path, e.what()));
  }
  return c;
}

}  // namespace omnitune::tuning
