#pragma once
/// Fit of a first-order-plus-dead-time model (first_order.h) to an arbitrary input, starting at
/// rest: the closed-loop identification of a trajectory run, where the commanded body velocity
/// u(t) (the pose controller's output) drives the measured one y(t):
///
///   tau * dx/dt + x(t) = u(t - L),   y(t) = K x(t),   x(0) = 0
///
/// u [input unit, e.g. m/s], y [output unit], K [y/u], tau [s], L [s]. Unknowns K, tau, L; the
/// model is simulated against the logged input (exact zero-order-hold discretisation with a
/// fractional dead time), so any excitation works, not only steps. A Cauchy loss at 2 robust
/// deviations of the initial residuals (encoder glitches in a measured velocity are outliers,
/// and a redescending loss is not pulled by a tenth of doubled samples the way Huber's is), from
/// the best start of a least-absolute-deviation grid over tau and L (K a weighted median).
/// 95 % intervals are +/- 1.96 standard errors from ceres::Covariance, scaled by the residual
/// variance; they assume independent residuals and are optimistic for coloured noise.

#include <array>
#include <string>
#include <vector>

#include "omnitune/ident/first_order.h"

namespace omnitune::ident {

struct ResponseFitOptions {
  /// Bounds of tau [s], 0 < tau_min < tau_max.
  double tau_min = 0.005;
  double tau_max = 5.0;
  /// Upper bound of L [s], >= 0.
  double dead_time_max = 0.5;
  /// The input is "not excited" below this standard deviation [input unit], >= 0: no fit.
  double min_input_std = 1e-3;
  /// Most solver iterations, >= 1.
  int max_iterations = 100;

  /// Throws std::invalid_argument naming the field, its value and the constraint.
  void Validate() const;
};

enum class ResponseFitStatus {
  kOk,            ///< converged
  kNotExcited,    ///< the input barely moves (standard deviation below min_input_std): not fitted
  kTooFew,        ///< fewer than 10 samples: not fitted
  kNotConverged,  ///< the solver stopped without converging (the estimate is still reported)
};
[[nodiscard]] const char* ToString(ResponseFitStatus status) noexcept;

struct ResponseFitResult {
  ResponseFitStatus status = ResponseFitStatus::kTooFew;
  FirstOrderModel model;             ///< K, tau, L (NaN when not fitted)
  std::array<double, 2> K_ci95{};    ///< 95 % interval of K
  std::array<double, 2> tau_ci95{};  ///< 95 % interval of tau [s]
  std::array<double, 2> L_ci95{};    ///< 95 % interval of L [s]
  double fit_percent = 0.0;          ///< 100 (1 - |y - y_hat| / |y - mean y|)
  double rms = 0.0;                  ///< RMS residual [output unit]
  std::size_t samples = 0;
};

/// `u` and `y` sampled every `T` [s] (> 0), the same length. Throws std::invalid_argument on
/// mismatched sizes, a bad period or bad options; a fit that cannot be made is a status.
[[nodiscard]] ResponseFitResult FitFirstOrderResponse(double T, const std::vector<double>& u,
                                                      const std::vector<double>& y,
                                                      const ResponseFitOptions& options = {});

}  // namespace omnitune::ident
