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

}  // namespace omnitune::common::yaml
