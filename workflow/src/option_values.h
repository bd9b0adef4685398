#pragma once
// Named option values as the steps take them: the command line checks the names against the
// same lists, and a library caller with a wrong name gets std::invalid_argument naming the option.

#include <optional>
#include <stdexcept>
#include <string>

#include "omnitune/common/input_check.h"
#include "omnitune/plant/plant.h"

namespace omnitune::workflow {

/// *value, or std::invalid_argument "<option>: found '<text>', expected <choices>".
template <typename T>
T OptionValue(const std::optional<T>& value, const char* option, const std::string& text, const std::string& choices) {
  if (!value) {
    throw std::invalid_argument(std::string(option) + ": found '" + common::Excerpt(text) + "', expected " + choices);
  }
  return *value;
}

/// The plant kind named by --plant.
inline plant::PlantKind PlantKindOption(const std::string& name) {
  std::string choices;
  for (const std::string& n : plant::PlantKindNames()) choices += (choices.empty() ? "" : ", ") + n;
  return OptionValue(plant::ParsePlantKind(name), "--plant", name, choices);
}

}  // namespace omnitune::workflow
