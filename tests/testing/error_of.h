#pragma once
// The message of the std::invalid_argument a call throws, for error-message tests.

#include <functional>
#include <stdexcept>
#include <string>

namespace omnitune::testing {

/// What `f` throws as std::invalid_argument, or "(no error)".
inline std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace omnitune::testing
