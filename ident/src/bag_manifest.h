#pragma once
// Manifest keys of a bag log (`read.topic`, `read.fields`), parsed beside dataset.cc's ParseRead.
#include <yaml-cpp/yaml.h>

#include <string>

#include "omnitune/ident/bag_reader.h"

namespace omnitune::ident {

/// Reads `topic` (a string) and `fields` (a mapping column name -> field path) of a `read` block
/// into `bag`, if present. Throws std::invalid_argument "manifest:line:col: key: ...".
void ParseBagOptions(const std::string& path, const YAML::Node& read, const std::string& prefix, BagOptions& bag);

}  // namespace omnitune::ident
