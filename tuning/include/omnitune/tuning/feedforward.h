#pragma once
/// Feed-forward of a pose axis (paper eq. 9) and the size of the future-trajectory window.
///
/// The body loop j is K_j / (tau_j s + 1); its inverse applied to the reference position gives
///
///   H_j(s) = tau_j / K_j s^2 + 1 / K_j s,
///
/// i.e. a velocity gain 1 / K_j and an acceleration gain tau_j / K_j [s] on the reference's
/// derivatives. The derivatives come from the M future trajectory points (paper section 4.2):
/// points are 0.04 m apart at the nominal speed, so at speed s [m/s] they come K_T = s / 0.04
/// per second and a time window T_w [s] holds
///
///   M = round(T_w * s / spacing)      (0.40 s: M = 5 / 8 / 10 at 0.5 / 0.75 / 1.0 m/s;
///                                      0.64 s: M = 8 / 12 / 16, the paper's real robot)

#include <string>
#include <vector>

#include "omnitune/tuning/first_order.h"

namespace omnitune::tuning {

struct FeedforwardGains {
  double velocity = 0.0;      ///< 1 / K
  double acceleration = 0.0;  ///< tau / K [s]
};

/// Eq. 9 for one axis.
[[nodiscard]] FeedforwardGains FeedforwardFor(const FirstOrderModel& body);

/// Smallest window the runtime accepts (a parabola through the window needs three points).
inline constexpr int kMinWindowSize = 3;

/// M for a time window [s] at a speed [m/s] with points `spacing` [m] apart (at least
/// kMinWindowSize). Throws std::invalid_argument naming the option for a non-positive input.
[[nodiscard]] int FutureWindowSize(double time_window, double speed, double spacing = 0.04);

}  // namespace omnitune::tuning
