#pragma once
/// Bessel-pole PD rule for a pose axis (paper eqs. 6-8).
///
/// The pose axis j (v, vn or w) is the body-velocity loop K_j / (tau_j s + 1) followed by an
/// integrator (velocity -> position). A PD controller Kc (1 + Td s) on the position error makes
/// the closed-loop characteristic polynomial (eq. 7)
///
///   s^2 + (Kc K Td + 1) / tau s + Kc K / tau,
///
/// which is matched to the Bessel pair p, p* scaled to the settling time T_sett (eq. 6):
///
///   s^2 - 2 Re{p} / T_sett s + |p|^2 / T_sett^2,
///
/// giving (eq. 8)
///
///   Kc = tau / K |p|^2 / T_sett^2                          [(m/s)/m or (rad/s)/rad = 1/s]
///   Td = (-2 Re{p} tau / T_sett - 1) / (Kc K)              [s]
///
/// with p the order-2 Bessel pole for a 1 s settling time (-4.0530 + 2.3400j from the table).
/// Td < 0 (an infeasible PD) whenever tau < T_sett / (-2 Re{p}) = T_sett / 8.106, so a slow
/// settling time is not always available; the discrete loop at the pose rate also bounds it
/// from below. Both bounds are reported.

#include <complex>
#include <string>

#include "omnitune/tuning/bessel.h"
#include "omnitune/tuning/first_order.h"

namespace omnitune::tuning {

struct BesselPdOptions {
  /// Requested settling time T_sett [s], > 0 (0.7 in the paper).
  double settling_time = 0.7;
  /// Where the order-2 pole comes from.
  BesselSource poles = BesselSource::kTable;
  /// Pose-loop period [s] for the discrete stability bound, > 0 (0.04 s = 25 Hz in the paper);
  /// 0 skips the discrete check.
  double period = 0.04;

  /// Throws std::invalid_argument naming the field (as its command-line option).
  void Validate() const;
};

struct BesselPdResult {
  enum class Status {
    kOk,          ///< Td >= 0 and the discrete loop (if checked) is stable
    kInfeasible,  ///< Td < 0 or the discrete loop is unstable: see `message` and the range
  };
  Status status = Status::kOk;
  std::string message;  ///< empty when kOk
  double Kc = 0.0;      ///< proportional gain [1/s]
  double Td = 0.0;      ///< derivative time [s] (negative when infeasible for that reason)
  /// The design pole for the requested settling time, p / T_sett [1/s] (and its conjugate).
  std::complex<double> pole;
  /// Settling times [s] that give a feasible PD for this model: Td >= 0 up to
  /// `max_settling_time`; a stable discrete loop down to `min_settling_time` (0 if unchecked).
  double min_settling_time = 0.0;
  double max_settling_time = 0.0;
};

/// Eq. 8 for one axis. Throws std::invalid_argument for an invalid model or options; an
/// infeasible request is reported in the result.
[[nodiscard]] BesselPdResult TuneBesselPd(const FirstOrderModel& body, const BesselPdOptions& options = {});

}  // namespace omnitune::tuning
