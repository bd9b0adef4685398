#pragma once
// Strict reading of the plant's YAML files (robot descriptions and plans): every message names
// the file, line, column and key, what was found and what was expected.

#include <yaml-cpp/yaml.h>

#include "omnitune/common/input_check.h"

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace omnitune::plant::yaml {

inline std::string Where(const std::string& path, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return path;
  return path + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

[[noreturn]] inline void Fail(const std::string& path, const YAML::Node& node,
                              const std::string& key, const std::string& what) {
  throw std::invalid_argument(Where(path, node) + ": " + key + ": " + what);
}

inline std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return "'" + common::Excerpt(node.Scalar()) + "'";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "an undefined value";
  }
}

/// Loads a YAML file; syntax errors, repeated keys and text that is not UTF-8 carry the position.
inline YAML::Node LoadFile(const std::string& path, const std::string& what) {
  return common::LoadYamlFile(path, what);
}

inline std::string Join(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

/// A mapping whose keys are all in `allowed`.
inline void CheckKeys(const std::string& path, const YAML::Node& map, const std::string& prefix,
                      const std::set<std::string>& allowed) {
  if (!map.IsMap()) {
    Fail(path, map, prefix.empty() ? "document" : prefix,
         "found " + Describe(map) + ", expected a mapping");
  }
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (allowed.count(key) == 0) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(path, kv.first, Join(prefix, key), "unknown key, expected one of: " + list);
    }
  }
}

/// The child `key` of `map`, which must exist.
inline YAML::Node Require(const std::string& path, const YAML::Node& map, const std::string& prefix,
                          const std::string& key, const std::string& expected) {
  const YAML::Node n = map[key];
  if (!n) Fail(path, map, Join(prefix, key), "missing, expected " + expected);
  return n;
}

inline std::string GetString(const std::string& path, const YAML::Node& node,
                             const std::string& key) {
  if (!node.IsScalar()) Fail(path, node, key, "found " + Describe(node) + ", expected a string");
  return node.Scalar();
}

inline double GetDouble(const std::string& path, const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) Fail(path, node, key, "found " + Describe(node) + ", expected a number");
  double value = 0.0;
  try {
    value = node.as<double>();
  } catch (const YAML::Exception&) {
    Fail(path, node, key, "found " + Describe(node) + ", expected a number");
  }
  if (!std::isfinite(value))
    Fail(path, node, key, "found " + Describe(node) + ", expected a finite number");
  return value;
}

inline int GetInt(const std::string& path, const YAML::Node& node, const std::string& key) {
  const double v = GetDouble(path, node, key);
  if (v != std::floor(v) || std::fabs(v) > 2e9) {
    Fail(path, node, key, "found " + Describe(node) + ", expected an integer");
  }
  return static_cast<int>(v);
}

inline bool GetBool(const std::string& path, const YAML::Node& node, const std::string& key) {
  try {
    return node.as<bool>();
  } catch (const YAML::Exception&) {
    Fail(path, node, key, "found " + Describe(node) + ", expected true or false");
  }
}

/// A list of numbers.
inline std::vector<double> GetList(const std::string& path, const YAML::Node& node,
                                   const std::string& key) {
  if (!node.IsSequence())
    Fail(path, node, key, "found " + Describe(node) + ", expected a list of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    out.push_back(GetDouble(path, node[i], key + "[" + std::to_string(i) + "]"));
  }
  return out;
}

/// A number or a list of n numbers, expanded to n entries.
inline std::vector<double> GetPerWheel(const std::string& path, const YAML::Node& node,
                                       const std::string& key, std::size_t n) {
  if (node.IsSequence()) {
    if (node.size() != n) {
      Fail(path, node, key,
           "has " + std::to_string(node.size()) + " entries, expected one per wheel (" +
               std::to_string(n) + ")");
    }
    return GetList(path, node, key);
  }
  return std::vector<double>(n, GetDouble(path, node, key));
}

}  // namespace omnitune::plant::yaml
