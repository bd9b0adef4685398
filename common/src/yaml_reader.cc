#include "omnitune/common/yaml_reader.h"

#include <cmath>
#include <stdexcept>

#include "omnitune/common/input_check.h"

namespace omnitune::common::yaml {

std::string Where(const std::string& path, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return path;
  return path + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

void Fail(const std::string& path, const YAML::Node& node, const std::string& key, const std::string& what) {
  throw std::invalid_argument(Where(path, node) + ": " + (key.empty() ? "" : key + ": ") + what);
}

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return "'" + Excerpt(node.Scalar()) + "'";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "an undefined value";
  }
}

std::string Join(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

void CheckKeys(const std::string& path, const YAML::Node& map, const std::string& prefix,
               const std::set<std::string>& allowed, const std::string& unnamed) {
  if (!map.IsMap()) Fail(path, map, prefix.empty() ? unnamed : prefix, "found " + Describe(map) + ", expected a mapping");
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (allowed.count(key) == 0) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(path, kv.first, Join(prefix, key), "unknown key, expected one of: " + list);
    }
  }
}

YAML::Node Require(const std::string& path, const YAML::Node& map, const std::string& prefix,
                   const std::string& key, const std::string& expected) {
  const YAML::Node n = map[key];
  if (!n) Fail(path, map, Join(prefix, key), "missing, expected " + expected);
  return n;
}

std::string GetString(const std::string& path, const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) Fail(path, node, key, "found " + Describe(node) + ", expected a string");
  return node.Scalar();
}

double GetDouble(const std::string& path, const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) Fail(path, node, key, "found " + Describe(node) + ", expected a number");
  double value = 0.0;
  try {
    value = node.as<double>();
  } catch (const YAML::Exception&) {
    Fail(path, node, key, "found " + Describe(node) + ", expected a number");
  }
  if (!std::isfinite(value)) Fail(path, node, key, "found " + Describe(node) + ", expected a finite number");
  return value;
}

int GetInt(const std::string& path, const YAML::Node& node, const std::string& key) {
  const double v = GetDouble(path, node, key);
  if (v != std::floor(v) || std::fabs(v) > 2e9) Fail(path, node, key, "found " + Describe(node) + ", expected an integer");
  return static_cast<int>(v);
}

bool GetBool(const std::string& path, const YAML::Node& node, const std::string& key) {
  try {
    return node.as<bool>();
  } catch (const YAML::Exception&) {
    Fail(path, node, key, "found " + Describe(node) + ", expected true or false");
  }
}

std::vector<double> GetList(const std::string& path, const YAML::Node& node, const std::string& key) {
  if (!node.IsSequence()) Fail(path, node, key, "found " + Describe(node) + ", expected a list of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    out.push_back(GetDouble(path, node[i], key + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::vector<std::string> GetNames(const std::string& path, const YAML::Node& node, const std::string& key) {
  std::vector<std::string> out;
  if (node.IsScalar()) {
    out.push_back(node.Scalar());
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      out.push_back(GetString(path, node[i], key + "[" + std::to_string(i) + "]"));
    }
  } else {
    Fail(path, node, key, "found " + Describe(node) + ", expected a name or a list of names");
  }
  if (out.empty()) Fail(path, node, key, "the list is empty, expected at least one name");
  return out;
}

std::vector<double> GetPerWheel(const std::string& path, const YAML::Node& node, const std::string& key,
                                std::size_t n) {
  if (!node.IsSequence()) return std::vector<double>(n, GetDouble(path, node, key));
  if (node.size() != n) {
    Fail(path, node, key,
         "has " + std::to_string(node.size()) + " entries, expected one per wheel (" + std::to_string(n) + ")");
  }
  return GetList(path, node, key);
}

MecanumValues GetMecanum(const std::string& path, const YAML::Node& map, const std::string& prefix,
                         const MecanumKeys& keys, ValueProblem half_problem, ValueProblem roller_problem,
                         RollerPattern rollers_of) {
  constexpr std::size_t n = 4;
  MecanumValues m;
  const auto half = [&](const std::string& key) {
    const YAML::Node node = Require(path, map, prefix, key, "a length [m]");
    const double x = GetDouble(path, node, Join(prefix, key));
    if (const std::string p = half_problem(x); !p.empty()) Fail(path, node, Join(prefix, key), p);
    return x;
  };
  m.half_length = half(keys.half_length);
  m.half_width = half(keys.half_width);
  const YAML::Node rollers = map[keys.rollers];
  const std::string rollers_key = Join(prefix, keys.rollers);
  const bool listed = rollers && rollers.IsSequence();
  m.roller_angles_deg = listed ? GetPerWheel(path, rollers, rollers_key, n)
                               : rollers_of(rollers ? GetDouble(path, rollers, rollers_key) : 45.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (const std::string p = roller_problem(m.roller_angles_deg[i]); !p.empty()) {
      Fail(path, listed ? rollers[i] : rollers, listed ? rollers_key + "[" + std::to_string(i) + "]" : rollers_key, p);
    }
  }
  const std::string diameter_key = Join(prefix, keys.diameter), signs_key = Join(prefix, keys.signs);
  const YAML::Node diameter = Require(path, map, prefix, keys.diameter, "a wheel diameter [m] or one per wheel");
  m.diameter = GetPerWheel(path, diameter, diameter_key, n);
  m.signs = map[keys.signs] ? GetPerWheel(path, map[keys.signs], signs_key, n) : std::vector<double>(n, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto at = [&](const YAML::Node& node) { return node.IsSequence() ? node[i] : node; };
    const std::string idx = "[" + std::to_string(i) + "]";
    if (!(m.diameter[i] >= 0.005 && m.diameter[i] <= 2.0)) {
      Fail(path, at(diameter), diameter_key + (diameter.IsSequence() ? idx : ""),
           "found " + Describe(at(diameter)) + ", expected a wheel diameter in [0.005, 2] m");
    }
    if (m.signs[i] != 1.0 && m.signs[i] != -1.0) {
      const YAML::Node s = map[keys.signs];
      Fail(path, at(s), signs_key + (s.IsSequence() ? idx : ""), "found " + Describe(at(s)) + ", expected +1 or -1");
    }
  }
  return m;
}

}  // namespace omnitune::common::yaml
