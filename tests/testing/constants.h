#pragma once
// Constants shared by the test files (one definition, so that files batched into one unity
// translation unit do not define them twice).

#include "omnitune/control/axis.h"

namespace omnitune::testing {

using control::kPi;
/// Half a unit in the fourth decimal: the tolerance of a figure printed with four decimals.
inline constexpr double kPrinted4 = 0.5e-4;

}  // namespace omnitune::testing
