#pragma once
// Constants shared by the test files (one definition, so that files batched into one unity
// translation unit do not define them twice).

namespace omnitune::testing {

inline constexpr double kPi = 3.14159265358979323846;
/// Half a unit in the fourth decimal: the tolerance of a figure printed with four decimals.
inline constexpr double kPrinted4 = 0.5e-4;

}  // namespace omnitune::testing
