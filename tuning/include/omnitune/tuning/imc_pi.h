#pragma once
/// IMC PI rule for a first-order-plus-dead-time plant (paper eq. 5; Rivera, Morari and
/// Skogestad 1986):
///
///   Kc = tau / (K (tau_cl + L))      [input unit per output unit, e.g. V/(rad/s)]
///   Ti = tau                         [s]
///
/// K, tau [s], L [s]: the plant (FirstOrderModel); tau_cl [s]: the requested closed-loop time
/// constant, given directly or as tau / speed-up (the paper uses speed-up 1.5, which gives
/// Kc = 1.5 / K for L = 0). With L = 0 the continuous closed loop is exactly 1 / (tau_cl s + 1).

#include <string>

#include "omnitune/tuning/first_order.h"

namespace omnitune::tuning {

struct ImcPiOptions {
  /// Closed-loop time constant [s]; > 0 to use it, 0 to derive it from `speedup`.
  double tau_cl = 0.0;
  /// tau_cl = tau / speedup when tau_cl is 0; > 0 (1.5 in the paper).
  double speedup = 1.5;

  /// Throws std::invalid_argument naming the field (as its command-line option).
  void Validate() const;
};

struct ImcPiResult {
  double tau_cl = 0.0;  ///< closed-loop time constant used [s]
  double Kc = 0.0;      ///< proportional gain [input unit / output unit]
  double Ti = 0.0;      ///< integral time [s]
};

/// Eq. 5. Throws std::invalid_argument on an invalid model or options; it cannot otherwise fail.
[[nodiscard]] ImcPiResult TuneImcPi(const FirstOrderModel& plant, const ImcPiOptions& options = {});

}  // namespace omnitune::tuning
