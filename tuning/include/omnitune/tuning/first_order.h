#pragma once
/// First-order-plus-dead-time model of a loop's plant:
///
///   G(s) = K e^{-L s} / (tau s + 1)
///
/// K: static gain (unit of output per unit of input, e.g. rad/s/V for a wheel motor, 1 for a
/// body-velocity loop), tau [s] time constant > 0, L [s] dead time >= 0. Paper section 3:
/// wheel motors (Table 1) and closed-loop body velocities v, vn, w (Table 3) are modelled so.

#include <string>

namespace omnitune::tuning {

struct FirstOrderModel {
  double K = 1.0;    ///< static gain, > 0
  double tau = 1.0;  ///< time constant [s], > 0
  double L = 0.0;    ///< dead time [s], >= 0

  /// Throws std::invalid_argument "<what>.K: ..." naming the field, its value and the constraint.
  void Validate(const std::string& what) const;
};

}  // namespace omnitune::tuning
