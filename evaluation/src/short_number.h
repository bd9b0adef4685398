#pragma once
// A number for an error message: at most 6 significant digits.
#include <fmt/format.h>

#include <string>

namespace omnitune::evaluation {

inline std::string ShortNumber(double v) { return fmt::format("{:.6g}", v); }

}  // namespace omnitune::evaluation
