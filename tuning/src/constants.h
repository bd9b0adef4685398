#pragma once
// Constants shared by the sources of omnitune::tuning: the project's one pi, by name.

#include "omnitune/control/axis.h"

namespace omnitune::tuning::internal {

using control::kPi;

}  // namespace omnitune::tuning::internal
