#include "omnitune/tuning/inputs.h"

#include "omnitune/common/input_check.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace omnitune::tuning {

namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& path, const std::string& key, const std::string& what) {
  throw std::invalid_argument(fmt::format("{}: {}: {}", path, key, what));
}

void CheckFormat(const std::string& path, const json& doc, const std::string& format) {
  if (!doc.is_object()) Fail(path, "(document)", "found " + std::string(doc.type_name()) + ", expected an object");
  if (!doc.contains("format")) Fail(path, "format", "missing, expected \"" + format + "\"");
  if (!doc["format"].is_string() || doc["format"].get<std::string>() != format) {
    Fail(path, "format", "found " + common::Describe(doc["format"]) + ", expected \"" + format + "\"");
  }
}

const json& Child(const std::string& path, const json& node, const std::string& key, const std::string& name) {
  if (!node.is_object()) Fail(path, key, "found " + std::string(node.type_name()) + ", expected an object");
  if (!node.contains(name)) Fail(path, key + (key.empty() ? "" : ".") + name, "missing");
  return node.at(name);
}

double Number(const std::string& path, const json& node, const std::string& key) {
  if (!node.is_number()) Fail(path, key, "found " + common::Describe(node) + ", expected a number");
  const double v = node.get<double>();
  if (!std::isfinite(v)) Fail(path, key, "found a non-finite number");
  return v;
}

FirstOrderModel ReadModel(const std::string& path, const json& node, const std::string& key) {
  if (!node.is_object()) Fail(path, key, "found " + std::string(node.type_name()) + ", expected {K, tau, L}");
  FirstOrderModel m;
  m.K = Number(path, Child(path, node, key, "K"), key + ".K");
  m.tau = Number(path, Child(path, node, key, "tau"), key + ".tau");
  m.L = node.contains("L") ? Number(path, node["L"], key + ".L") : 0.0;
  if (!(m.K >= 1e-6 && m.K <= 1e6)) Fail(path, key + ".K", fmt::format("found {}, expected a gain in [1e-6, 1e6]", m.K));
  if (!(m.tau >= 1e-6 && m.tau <= 100.0)) {
    Fail(path, key + ".tau", fmt::format("found {}, expected a time constant in [1e-6, 100] s", m.tau));
  }
  if (!(m.L >= 0.0 && m.L <= 10.0)) Fail(path, key + ".L", fmt::format("found {}, expected a dead time in [0, 10] s", m.L));
  return m;
}

// statistics.<...>: {K: {min, max, ...}, tau: {...}, L: {...}}; L optional.
std::optional<ParameterSpread> ReadSpread(const std::string& path, const json& node, const std::string& key) {
  if (!node.is_object()) Fail(path, key, "found " + std::string(node.type_name()) + ", expected an object");
  if (!node.contains("K") || !node.contains("tau")) return std::nullopt;
  const auto range = [&](const char* p, double& lo, double& hi) {
    const std::string k = key + "." + p;
    const json& s = node.at(p);
    if (!s.is_object()) Fail(path, k, "found " + common::Describe(s) + ", expected {n, mean, std, median, min, max}");
    if (s.contains("n")) {
      // A count of segments: a whole number (n: -5 or 2.5 passed before).
      const double n = Number(path, s["n"], k + ".n");
      if (!(n >= 0.0 && n <= 1e9 && n == std::floor(n))) {
        Fail(path, k + ".n", fmt::format("found {}, expected a whole number of segments >= 0", n));
      }
      if (n == 0.0) return false;
    }
    if (s.contains("std")) {
      const double sd = Number(path, s["std"], k + ".std");
      if (!(sd >= 0.0)) Fail(path, k + ".std", fmt::format("found {}, expected a standard deviation >= 0", sd));
    }
    for (const char* stat : {"mean", "median"}) {
      if (s.contains(stat)) (void)Number(path, s[stat], k + "." + stat);
    }
    lo = Number(path, Child(path, s, k, "min"), k + ".min");
    hi = Number(path, Child(path, s, k, "max"), k + ".max");
    if (lo > hi) Fail(path, k, fmt::format("min {} > max {}", lo, hi));
    // The same physical bounds as the model's own values (ReadModel).
    const bool is_K = std::string(p) == "K";
    const bool is_tau = std::string(p) == "tau";
    const double floor_value = is_K || is_tau ? 1e-6 : 0.0;
    const double ceiling = is_K ? 1e6 : is_tau ? 100.0 : 10.0;
    const char* unit = is_K ? "" : " s";
    for (const auto& [value, bound] : {std::pair<double, const char*>{lo, "min"}, {hi, "max"}}) {
      if (!(value >= floor_value && value <= ceiling)) {
        Fail(path, k + "." + bound, fmt::format("found {}, expected a value in [{}, {}]{}", value, floor_value,
                                                ceiling, unit));
      }
    }
    return true;
  };
  ParameterSpread sp;
  if (!range("K", sp.K_min, sp.K_max) || !range("tau", sp.tau_min, sp.tau_max)) return std::nullopt;
  if (node.contains("L") && !range("L", sp.L_min, sp.L_max)) sp.L_min = sp.L_max = 0.0;
  if (sp.K_min <= 0.0 || sp.tau_min <= 0.0 || sp.L_min < 0.0) {
    Fail(path, key, "spread has a non-positive K or tau or a negative L");
  }
  return sp;
}

// n, mean and std of a statistics object as given (anything else: empty); nullopt for a value
// that is not an object.
std::optional<GroupStatistic> StatisticOf(const json& node) {
  if (!node.is_object()) return std::nullopt;
  GroupStatistic s;
  s.n = node.contains("n") && node["n"].is_number() ? node["n"].get<double>() : 0.0;
  if (node.contains("mean") && node["mean"].is_number()) s.mean = node["mean"].get<double>();
  if (node.contains("std") && node["std"].is_number()) s.std = node["std"].get<double>();
  return s;
}

GroupStatistics StatisticsOf(const json& node) {
  GroupStatistics g;
  if (!node.is_object()) return g;
  if (node.contains("K")) g.K = StatisticOf(node["K"]);
  if (node.contains("tau")) g.tau = StatisticOf(node["tau"]);
  if (node.contains("L")) g.L = StatisticOf(node["L"]);
  return g;
}

std::vector<double> PerWheel(const std::string& path, const json& node, const std::string& key, std::size_t n) {
  if (node.is_number()) return std::vector<double>(n, Number(path, node, key));
  if (!node.is_array() || node.size() != n) {
    Fail(path, key, fmt::format("found {}, expected a number or a list of {} numbers", common::Describe(node), n));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(Number(path, node[i], fmt::format("{}[{}]", key, i)));
  return out;
}

}  // namespace

namespace {

control::WheelLayout ReadRobotJson(const std::string& path, const nlohmann::json& node, const std::string& key) {
  if (!node.is_object()) Fail(path, key, "found " + std::string(node.type_name()) + ", expected an object");
  for (const auto& [k, v] : node.items()) {
    (void)v;
    if (k != "kinematics" && k != "wheel_distance" && k != "wheel_diameter" && k != "wheel_signs" &&
        k != "wheel_angles" && k != "half_length" && k != "half_width" && k != "roller_angles") {
      Fail(path, key + "." + k,
           "unknown key, expected kinematics, wheel_distance, wheel_diameter, wheel_signs, wheel_angles or (mecanum) "
           "half_length, half_width, roller_angles");
    }
  }
  control::WheelLayout r;
  if (node.contains("kinematics")) {
    if (!node["kinematics"].is_string()) Fail(path, key + ".kinematics", "found " + common::Describe(node["kinematics"]) + ", expected omni3 or omni");
    r.kinematics = node["kinematics"].get<std::string>();
  }
  std::size_t n = 3;
  if (r.kinematics == control::kMecanum) {
    const auto half = [&](const char* name) {
      const double x = Number(path, Child(path, node, key, name), key + "." + name);
      if (const std::string p = control::MecanumHalfSizeProblem(x); !p.empty()) Fail(path, key + "." + name, p);
      return x;
    };
    const double half_length = half("half_length"), half_width = half("half_width");
    const std::vector<double> rollers =
        node.contains("roller_angles") ? PerWheel(path, node["roller_angles"], key + ".roller_angles", 4)
                                       : control::MecanumRollers(45.0);
    for (std::size_t i = 0; i < 4; ++i) {
      if (const std::string p = control::MecanumRollerProblem(rollers[i]); !p.empty()) {
        Fail(path, fmt::format("{}.roller_angles[{}]", key, i), p);
      }
    }
    r.SetMecanum(half_length, half_width, rollers,
                 PerWheel(path, Child(path, node, key, "wheel_diameter"), key + ".wheel_diameter", 4),
                 node.contains("wheel_signs") ? PerWheel(path, node["wheel_signs"], key + ".wheel_signs", 4)
                                              : std::vector<double>(4, 1.0));
  } else if (r.kinematics == "omni3") {
    r.wheel_angles_deg = {-60.0, 60.0, 180.0};
    if (node.contains("wheel_angles")) r.wheel_angles_deg = PerWheel(path, node["wheel_angles"], key + ".wheel_angles", 3);
  } else if (r.kinematics == "omni") {
    if (!node.contains("wheel_angles") || !node["wheel_angles"].is_array()) {
      Fail(path, key + ".wheel_angles", "missing: kinematics 'omni' needs the list of wheel angles [deg]");
    }
    n = node["wheel_angles"].size();
    r.wheel_angles_deg = PerWheel(path, node["wheel_angles"], key + ".wheel_angles", n);
  } else {
    Fail(path, key + ".kinematics", "found '" + r.kinematics + "', expected omni3, omni or mecanum");
  }
  if (!r.IsMecanum()) {
    r.wheel_distance = PerWheel(path, Child(path, node, key, "wheel_distance"), key + ".wheel_distance", n);
    r.wheel_diameter = PerWheel(path, Child(path, node, key, "wheel_diameter"), key + ".wheel_diameter", n);
    r.wheel_signs = node.contains("wheel_signs") ? PerWheel(path, node["wheel_signs"], key + ".wheel_signs", n)
                                                 : std::vector<double>(n, 1.0);
  }
  try {
    r.KinematicsParams().Validate();
  } catch (const std::invalid_argument& e) {
    Fail(path, key, e.what());
  }
  return r;
}

}  // namespace

ModelsInput ReadModels(const std::string& path) { return ParseModels(common::ReadTextFile(path, "models file"), path); }

ModelsInput ParseModels(std::string_view document, const std::string& path) {
  const json doc = common::ParseJsonText(document, path);
  CheckFormat(path, doc, "omnitune-models/1");
  ModelsInput in;
  in.path = path;
  const json& model = Child(path, doc, "", "model");
  in.wheel = ReadModel(path, Child(path, model, "model", "wheel"), "model.wheel");
  if (model["wheel"].contains("sample_period")) {
    in.wheel_sample_period = Number(path, model["wheel"]["sample_period"], "model.wheel.sample_period");
    if (!(in.wheel_sample_period > 0.0 && in.wheel_sample_period <= 10.0)) {
      Fail(path, "model.wheel.sample_period", fmt::format("found {}, expected a period in (0, 10] s", in.wheel_sample_period));
    }
  }
  if (doc.contains("motors")) {
    const json& motors = doc["motors"];
    if (!motors.is_object()) Fail(path, "motors", "found " + common::Describe(motors) + ", expected an object by motor");
    for (const auto& [name, m] : motors.items()) {
      const std::string key = "motors." + name;
      in.motors.push_back({name, ReadModel(path, Child(path, m, key, "model"), key + ".model")});
    }
  }
  if (doc.contains("supply_voltage")) {
    const json& sv = doc["supply_voltage"];
    if (!sv.is_object()) Fail(path, "supply_voltage", "found " + common::Describe(sv) + ", expected {channel, value}");
    in.supply_voltage = Number(path, Child(path, sv, "supply_voltage", "value"), "supply_voltage.value");
    if (!(in.supply_voltage > 0.0 && in.supply_voltage <= 1000.0)) {
      Fail(path, "supply_voltage.value", fmt::format("found {}, expected a voltage in (0, 1000] V", in.supply_voltage));
    }
    const json& ch = Child(path, sv, "supply_voltage", "channel");
    if (!ch.is_string()) Fail(path, "supply_voltage.channel", "found " + common::Describe(ch) + ", expected a name");
    in.supply_channel = ch.get<std::string>();
  }
  in.has_body = model.contains("body");
  if (in.has_body) {
    const json& body = model["body"];
    for (std::size_t a = 0; a < 3; ++a) {
      in.body[a] = ReadModel(path, Child(path, body, "model.body", control::kAxisNames[a]), std::string("model.body.") + control::kAxisNames[a]);
    }
  }
  if (doc.contains("statistics")) {
    const json& st = doc["statistics"];
    if (!st.is_object()) Fail(path, "statistics", "found " + common::Describe(st) + ", expected an object");
    if (st.contains("wheel") && st["wheel"].is_object()) {
      const json& wheel = st["wheel"];
      if (wheel.contains("all")) {
        in.wheel_spread = ReadSpread(path, wheel["all"], "statistics.wheel.all");
      } else {
        // No pooled statistics: the envelope of the per-motion spreads.
        for (const char* motion : control::kAxisNames) {
          if (!wheel.contains(motion)) continue;
          const auto sp = ReadSpread(path, wheel[motion], std::string("statistics.wheel.") + motion);
          if (!sp) continue;
          if (!in.wheel_spread) {
            in.wheel_spread = sp;
            continue;
          }
          auto& w = *in.wheel_spread;
          w.K_min = std::min(w.K_min, sp->K_min);
          w.K_max = std::max(w.K_max, sp->K_max);
          w.tau_min = std::min(w.tau_min, sp->tau_min);
          w.tau_max = std::max(w.tau_max, sp->tau_max);
          w.L_min = std::min(w.L_min, sp->L_min);
          w.L_max = std::max(w.L_max, sp->L_max);
        }
      }
    }
    if (st.contains("body") && st["body"].is_object()) {
      for (std::size_t a = 0; a < 3; ++a) {
        if (st["body"].contains(control::kAxisNames[a])) {
          in.body_spread[a] = ReadSpread(path, st["body"][control::kAxisNames[a]], std::string("statistics.body.") + control::kAxisNames[a]);
        }
      }
    }
  }
  if (doc.contains("statistics") && doc["statistics"].is_object() && doc["statistics"].contains("wheel") &&
      doc["statistics"]["wheel"].is_object()) {
    const json& wheel = doc["statistics"]["wheel"];
    for (std::size_t a = 0; a < 3; ++a) {
      if (wheel.contains(control::kAxisNames[a])) in.wheel_statistics[a] = StatisticsOf(wheel[control::kAxisNames[a]]);
    }
    if (wheel.contains("all")) in.wheel_statistics_all = StatisticsOf(wheel["all"]);
  }
  if (doc.contains("segments") && doc["segments"].is_array()) {
    in.has_segments = true;
    for (const json& s : doc["segments"]) {
      if (!s.is_object() || !s.contains("kind") || s["kind"] != "wheel_step" || !s.contains("valid") || s["valid"] != true) {
        continue;
      }
      WheelSegmentFit f;
      const auto value = [&](const char* key, std::optional<double>& v, std::optional<double>& half) {
        if (s.contains(key) && s[key].is_number()) v = s[key].get<double>();
        const std::string ci = std::string(key) + "_ci95";
        if (s.contains(ci) && s[ci].is_array() && s[ci].size() == 2 && s[ci][0].is_number() && s[ci][1].is_number()) {
          half = 0.5 * (s[ci][1].get<double>() - s[ci][0].get<double>());
        }
      };
      value("K", f.K, f.K_half_width);
      value("tau", f.tau, f.tau_half_width);
      value("L", f.L, f.L_half_width);
      in.wheel_segments.push_back(f);
    }
  }
  if (doc.contains("robot") && !doc["robot"].is_null()) in.robot = ReadRobotJson(path, doc["robot"], "robot");
  if (doc.contains("uncertainty")) {
    const json& u = doc["uncertainty"];
    if (!u.is_object()) Fail(path, "uncertainty", "found " + common::Describe(u) + ", expected an object");
    const double sigmas = u.contains("sigmas") ? Number(path, u["sigmas"], "uncertainty.sigmas") : 2.0;
    if (!(sigmas > 0.0)) Fail(path, "uncertainty.sigmas", fmt::format("found {}, expected > 0", sigmas));
    const auto boxes = [&](const char* kind) {
      std::vector<std::pair<std::string, RegionBox>> out;  // (motion, box)
      if (!u.contains(kind)) return out;
      const std::string key = std::string("uncertainty.") + kind;
      const json& list = u[kind];
      if (!list.is_array()) Fail(path, key, "found " + common::Describe(list) + ", expected a list of groups");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string k = fmt::format("{}[{}]", key, i);
        const json& g = list[i];
        if (!g.is_object()) Fail(path, k, "found " + common::Describe(g) + ", expected {motion, motor, n, K, tau, L}");
        const auto text = [&](const char* name) {
          if (!g.contains(name) || g[name].is_null()) return std::string();
          if (!g[name].is_string()) Fail(path, k + "." + name, "found " + common::Describe(g[name]) + ", expected a name or null");
          return g[name].get<std::string>();
        };
        const std::string motion = text("motion");
        const std::string motor = text("motor");
        RegionBox b;
        b.motor = motor;
        b.name = motor.empty() ? std::string(kind) + " " + (motion.empty() ? "all" : motion)
                               : motor + (motion.empty() ? "" : " in " + motion);
        const auto range = [&](const char* p, double& lo, double& hi) {
          const std::string kp = k + "." + p;
          const json& r = Child(path, g, k, p);
          lo = Number(path, Child(path, r, kp, "lo"), kp + ".lo");
          hi = Number(path, Child(path, r, kp, "hi"), kp + ".hi");
          if (!(lo <= hi)) Fail(path, kp, fmt::format("lo {} > hi {}", lo, hi));
        };
        if (g.contains("covariance")) {
          const json& c = g["covariance"];
          if (!c.is_array() || c.size() != 9) {
            Fail(path, k + ".covariance", "found " + common::Describe(c) + ", expected 9 numbers (3 x 3, row-major)");
          }
          std::array<double, 9> cov{};
          for (std::size_t j = 0; j < 9; ++j) cov[j] = Number(path, c[j], fmt::format("{}.covariance[{}]", k, j));
          b.covariance = cov;
          const char* names[] = {"K", "tau", "L"};
          for (std::size_t j = 0; j < 3; ++j) {
            const std::string kp = k + "." + names[j];
            b.mean[j] = Number(path, Child(path, Child(path, g, k, names[j]), kp, "mean"), kp + ".mean");
          }
          b.sigmas = sigmas;
        }
        range("K", b.range.K_min, b.range.K_max);
        range("tau", b.range.tau_min, b.range.tau_max);
        range("L", b.range.L_min, b.range.L_max);
        if (!(b.range.K_min > 0.0) || !(b.range.tau_min > 0.0) || b.range.L_min < 0.0) {
          Fail(path, k, "region has a non-positive K or tau or a negative L");
        }
        out.emplace_back(motion, b);
      }
      return out;
    };
    for (auto& [motion, b] : boxes("wheel")) in.wheel_region.push_back(std::move(b));
    for (auto& [motion, b] : boxes("body")) {
      for (std::size_t a = 0; a < 3; ++a) {
        if (motion == control::kAxisNames[a]) in.body_region[a].push_back(b);
      }
    }
  }
  if (in.wheel_region.empty() && in.wheel_spread) in.wheel_region.push_back({"fitted spread", "", *in.wheel_spread, std::nullopt, {}, 2.0});
  for (std::size_t a = 0; a < 3; ++a) {
    if (in.body_region[a].empty() && in.body_spread[a]) in.body_region[a].push_back({"fitted spread", "", *in.body_spread[a], std::nullopt, {}, 2.0});
  }
  return in;
}

DeadzoneInput ReadDeadzone(const std::string& path, bool require_compensation) {
  return ParseDeadzone(common::ReadTextFile(path, "dead-zone file"), path, require_compensation);
}

DeadzoneInput ParseDeadzone(std::string_view text, const std::string& path, bool require_compensation) {
  const json doc = common::ParseJsonText(text, path);
  CheckFormat(path, doc, "omnitune-deadzone/1");
  DeadzoneInput in;
  in.path = path;
  if (doc.contains("statistics") && doc["statistics"].is_object()) {
    for (std::size_t a = 0; a < 3; ++a) {
      const char* motion = control::kAxisNames[a];
      if (doc["statistics"].contains(motion)) in.statistics[a] = StatisticOf(doc["statistics"][motion]);
    }
  }
  if (!require_compensation && !doc.contains("compensation")) {
    in.has_compensation = false;
    return in;
  }
  const json& c = Child(path, doc, "", "compensation");
  in.V0 = Number(path, Child(path, c, "compensation", "V0"), "compensation.V0");
  in.Vd = Number(path, Child(path, c, "compensation", "Vd"), "compensation.Vd");
  if (in.V0 < 0.0) Fail(path, "compensation.V0", fmt::format("found {}, expected a voltage >= 0 V", in.V0));
  if (in.Vd < 0.0 || in.Vd > in.V0) {
    Fail(path, "compensation.Vd", fmt::format("found {}, expected 0 <= Vd <= V0 = {}", in.Vd, in.V0));
  }
  return in;
}

}  // namespace omnitune::tuning
