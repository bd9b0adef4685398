#pragma once
// Private helpers for the parameter checks of omnitune::control (construction time only).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "omnitune/control/axis.h"

namespace omnitune::control::internal {

using control::kPi;

// Shortest round-trip formatting of a double for error messages ("0.5212", "inf", "nan").
inline std::string FormatValue(double value) {
  char buffer[32];
  if (std::isfinite(value) && value == std::floor(value) && std::abs(value) < 1e15) {
    std::snprintf(buffer, sizeof(buffer), "%.0f", value);  // integers in full: "100", not "1e+02"
    return buffer;
  }
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  // Trim to the shortest representation that still round-trips.
  for (int precision = 1; precision <= 17; ++precision) {
    char shorter[32];
    std::snprintf(shorter, sizeof(shorter), "%.*g", precision, value);
    if (std::strtod(shorter, nullptr) == value || std::isnan(value)) return shorter;
  }
  return buffer;
}

// Throws "<where>: <field> = <value>, expected <constraint>".
[[noreturn]] inline void ThrowInvalid(const std::string& where, const std::string& field,
                                      double value, const std::string& constraint) {
  throw std::invalid_argument(where + ": " + field + " = " + FormatValue(value) + ", expected " +
                              constraint);
}

inline void RequirePositive(const std::string& where, const std::string& field, double value) {
  if (!(value > 0.0) || !std::isfinite(value))
    ThrowInvalid(where, field, value, "a finite value > 0");
}

inline void RequireNonNegative(const std::string& where, const std::string& field, double value) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    ThrowInvalid(where, field, value, "a finite value >= 0");
  }
}

}  // namespace omnitune::control::internal
