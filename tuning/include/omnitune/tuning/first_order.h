#pragma once
/// The plant model of a loop, G(s) = K e^{-L s} / (tau s + 1): the first-order model that ident
/// fits (wheel motors, paper Table 1; closed-loop body velocities, Table 3) is the one tuning
/// designs against, so tuning uses ident's type.

#include "omnitune/ident/first_order.h"

namespace omnitune::tuning {

using ident::FirstOrderModel;

}  // namespace omnitune::tuning
