#pragma once
/// Stability margins of a sampled single-loop system, from its discrete loop transfer function.
///
/// The loop L(z) = C(z) G(z) (controller times zero-order-hold plant, negative unity feedback)
/// is held as a discrete state-space model (A, B, C, D) with sample period h [s]. Frequency
/// responses are evaluated at z = e^{j w h} for w on a dense log-spaced grid up to the Nyquist
/// frequency pi / h, and every crossing or peak is refined by bisection or golden-section search:
///
///   gain margin GM = 1 / |L(j w_pc)| at the phase crossovers (L real and negative; z = -1 at
///     Nyquist included), the smallest one above 1 (infinite when there is none);
///   phase margin PM = 180 deg + arg L(j w_gc) at the gain crossovers |L| = 1 (smallest);
///   delay margin DM = PM [rad] / w_gc: the extra pure delay [s] the loop tolerates (smallest);
///   peak sensitivity Ms = max_w |1 / (1 + L)|;
///   closed-loop bandwidth: the lowest w where |T| = |L / (1 + L)| falls below |T(0)| / sqrt(2).
///
/// Stability is decided from the closed-loop poles (eigenvalues of A - B C / (1 + D)), not from
/// the margins.

#include <Eigen/Core>

#include <complex>

#include "omnitune/tuning/first_order.h"

namespace omnitune::tuning {

/// A discrete SISO state-space system x+ = A x + B u, y = C x + D u with period h [s].
struct DiscreteSystem {
  Eigen::MatrixXd A;
  Eigen::VectorXd B;
  Eigen::RowVectorXd C;
  double D = 0.0;
  double period = 0.0;  ///< h [s], > 0
};

/// Zero-order-hold discretisation of a continuous SISO system (A, B, C) whose input is delayed
/// by `delay` [s] >= 0 (any delay: whole samples become a shift register, the fraction is exact).
[[nodiscard]] DiscreteSystem ZohDiscretize(const Eigen::MatrixXd& A, const Eigen::VectorXd& B,
                                           const Eigen::RowVectorXd& C, double period, double delay);

/// `second` after `first` (the output of `first` drives `second`).
[[nodiscard]] DiscreteSystem Series(const DiscreteSystem& first, const DiscreteSystem& second);

/// The response at angular frequency w [rad/s].
[[nodiscard]] std::complex<double> FrequencyResponse(const DiscreteSystem& sys, double w);

struct MarginOptions {
  /// Points of the log-spaced grid, >= 100.
  int grid_points = 4000;
  /// Lowest grid frequency as a fraction of Nyquist, in (0, 1).
  double min_frequency_ratio = 1e-5;
};

struct LoopMargins {
  bool stable = false;
  double spectral_radius = 0.0;   ///< largest |closed-loop pole|; < 1 when stable
  double gain_margin = 0.0;       ///< factor (infinity when no phase crossover)
  double gain_margin_db = 0.0;    ///< 20 log10 GM
  double phase_crossover = 0.0;   ///< w_pc [rad/s] of the gain margin (0 when none)
  double phase_margin_deg = 0.0;  ///< [deg] (infinity when |L| never crosses 1)
  double gain_crossover = 0.0;    ///< w_gc [rad/s] of the phase margin (0 when none)
  double delay_margin = 0.0;      ///< [s] (infinity when |L| never crosses 1)
  double peak_sensitivity = 0.0;  ///< Ms
  double peak_frequency = 0.0;    ///< [rad/s] where Ms occurs
  double bandwidth = 0.0;         ///< [rad/s] (Nyquist when |T| never drops 3 dB)
};

/// Margins of the loop `loop` (the open-loop transfer function).
[[nodiscard]] LoopMargins ComputeMargins(const DiscreteSystem& loop, const MarginOptions& options = {});

/// The wheel-speed loop: plant K e^{-Ls}/(tau s + 1) behind a ZOH at period h, discrete PI
/// u_k = Kc (e_k + h / Ti sum_{i<=k} e_i).
[[nodiscard]] DiscreteSystem WheelPiLoop(const FirstOrderModel& plant, double Kc, double Ti, double period);

/// A pose axis: body loop K e^{-Ls}/(tau s + 1) and an integrator behind a ZOH at period h,
/// discrete PD with a backward difference u_k = Kc (e_k + Td (e_k - e_{k-1}) / h).
[[nodiscard]] DiscreteSystem PosePdLoop(const FirstOrderModel& body, double Kc, double Td, double period);

}  // namespace omnitune::tuning
