#pragma once
// Constants shared by the sources of omnitune::tuning (one definition, so that the sources can
// be compiled together in unity batches).

namespace omnitune::tuning::internal {

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace omnitune::tuning::internal
