#pragma once
/// Located, typed reading of YAML values: the one set of getters every document reader uses
/// (dataset manifests, robot descriptions, plans, controller documents, bag manifests).
///
/// Every failure throws std::invalid_argument "<file>:<line>:<column>: <key>: <what>", where the
/// key is the dotted path of the value in its document (`experiments[2].input`) and `what` says
/// what was found and what was expected.

#include <yaml-cpp/yaml.h>

#include <set>
#include <string>
#include <vector>

namespace omnitune::common::yaml {

/// "file:line:column" of the node (1-based), or the file alone when the node has no position.
[[nodiscard]] std::string Where(const std::string& path, const YAML::Node& node);

/// Throws std::invalid_argument "Where(node): key: what".
[[noreturn]] void Fail(const std::string& path, const YAML::Node& node, const std::string& key,
                       const std::string& what);

/// What a node holds, for messages: "nothing", "'text'" (an excerpt), "a list", "a mapping".
[[nodiscard]] std::string Describe(const YAML::Node& node);

/// "prefix.key", or "key" when the prefix is empty.
[[nodiscard]] std::string Join(const std::string& prefix, const std::string& key);

/// `map` must be a mapping whose keys are all in `allowed`. A node that is not a mapping is
/// reported under `prefix`, or under `unnamed` when the prefix is empty (the document's root).
void CheckKeys(const std::string& path, const YAML::Node& map, const std::string& prefix,
               const std::set<std::string>& allowed, const std::string& unnamed = "document");

/// The child `key` of `map`, which must exist ("missing, expected <expected>" otherwise).
[[nodiscard]] YAML::Node Require(const std::string& path, const YAML::Node& map, const std::string& prefix,
                                 const std::string& key, const std::string& expected);

/// A scalar's text.
[[nodiscard]] std::string GetString(const std::string& path, const YAML::Node& node, const std::string& key);
/// A finite number.
[[nodiscard]] double GetDouble(const std::string& path, const YAML::Node& node, const std::string& key);
/// A whole number within +/-2e9.
[[nodiscard]] int GetInt(const std::string& path, const YAML::Node& node, const std::string& key);
/// true or false (YAML's spellings).
[[nodiscard]] bool GetBool(const std::string& path, const YAML::Node& node, const std::string& key);
/// A list of finite numbers.
[[nodiscard]] std::vector<double> GetList(const std::string& path, const YAML::Node& node, const std::string& key);
/// A name or a non-empty list of names.
[[nodiscard]] std::vector<std::string> GetNames(const std::string& path, const YAML::Node& node,
                                                const std::string& key);
/// A number, or a list of exactly n numbers (one per wheel); expanded to n entries.
[[nodiscard]] std::vector<double> GetPerWheel(const std::string& path, const YAML::Node& node,
                                              const std::string& key, std::size_t n);

/// The keys of a mecanum robot's geometry in one document (they differ between the robot
/// description and the `robot:` blocks).
struct MecanumKeys {
  std::string half_length = "half_length";
  std::string half_width = "half_width";
  std::string rollers = "roller_angles";
  std::string diameter;
  std::string signs;
};

/// A mecanum robot's geometry as read: four wheels (front-left, front-right, rear-left,
/// rear-right).
struct MecanumValues {
  double half_length = 0.0, half_width = 0.0;  // [m]
  std::vector<double> roller_angles_deg, diameter, signs;
};

/// Reads the mecanum keys of the mapping `map` (under `prefix`): half_length and half_width
/// (required), the roller angles (optional: one magnitude, expanded by `rollers_of`, or four
/// signed values; 45 when absent), the diameter (required, one or four) and the signs (optional,
/// +1 or -1, one or four). `half_problem` and `roller_problem` say what is wrong with a value
/// (empty when nothing); a problem fails at the value's node.
using ValueProblem = std::string (*)(double);
using RollerPattern = std::vector<double> (*)(double);
[[nodiscard]] MecanumValues GetMecanum(const std::string& path, const YAML::Node& map, const std::string& prefix,
                                       const MecanumKeys& keys, ValueProblem half_problem,
                                       ValueProblem roller_problem, RollerPattern rollers_of);

}  // namespace omnitune::common::yaml
