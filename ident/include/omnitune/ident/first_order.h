#pragma once
/// First-order-plus-dead-time (FOPDT) model of a step response, and its exact discretisation.
///
///   tau * dx/dt + x(t) = u(t - L) - u_before,        y(t) = y0 + K * x(t),   x(t0) = 0
///
/// u [input unit, e.g. V or m/s] the logged input, u_before its level before the step,
/// y [output unit, e.g. rad/s] the output, y0 the output level before the step (the system is
/// at rest relative to y0 and u_before when the simulation starts, which need not be at zero),
/// K [output/input] the static gain dy/du, tau [s] the time constant, L [s] the dead time.
/// This is the model of the paper's Tables 1 and 3 (the authors fixed L = 0) and the plant of
/// the IMC rule, paper eq. 5.
///
/// Discretisation: the input is held constant between samples (zero-order hold) and the state
/// is propagated exactly, so the model has no discretisation error for a ZOH input. A dead time
/// L = (D + f) T with D whole sample periods and a fraction f in [0, 1) splits every period
/// into a part with the older input and a part with the newer one, each propagated exactly:
///
///   x' = a1 x + (1 - a1) u[k - D - 1],  x[k+1] = a2 x' + (1 - a2) u[k - D],
///   a1 = exp(-f T / tau),  a2 = exp(-(1 - f) T / tau)
///
/// which is continuous and piecewise smooth in L (a fitted dead time need not be a whole number
/// of samples). Sousa, Costa, Sobreira, Moreira, "A Feed Forward Trajectory Control Algorithm
/// for Omnidirectional Robots", Section 3.

#include <cmath>
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

namespace omnitune::ident {

/// A fitted first-order model.
struct FirstOrderModel {
  double K = 1.0;    ///< static gain dy/du [output unit / input unit]
  double tau = 0.1;  ///< time constant [s], > 0
  double L = 0.0;    ///< dead time [s], >= 0

  /// Throws std::invalid_argument "<what>.K: ..." naming the field, its value and the constraint
  /// (K finite and > 0, tau finite and > 0, L finite and >= 0).
  void Validate(const std::string& what) const;
};

/// The value of a scalar: itself for a number, the `.a` part of an automatic-differentiation
/// type (ceres::Jet).
template <typename Scalar>
[[nodiscard]] double ScalarValue(const Scalar& s) noexcept {
  if constexpr (std::is_arithmetic_v<Scalar>) {
    return static_cast<double>(s);
  } else {
    return s.a;
  }
}

/// Simulates the model over the first n samples of `u` (uniform sampling, period T [s] > 0),
/// starting at rest, and calls sink(k, y_k) with y_k = y0 + K x[k] for every k in order. Inputs
/// before the first sample equal u_before. Templated on the scalar so the fit can differentiate
/// it (ceres::Jet); `Scalar` must support exp and the arithmetic operators, and L >= 0.
template <typename Scalar, typename Input, typename Sink>
void SimulateFirstOrder(const Scalar& K, const Scalar& tau, const Scalar& L, const Scalar& y0,
                        double T, const Input& u, double u_before, std::size_t n, Sink&& sink) {
  using std::exp;
  // Whole-sample delay from the value (not differentiated); the fraction carries the derivative.
  const Scalar delay = L / T;
  const double whole = std::floor(ScalarValue(delay));
  const Scalar f = delay - whole;
  const auto D = static_cast<std::ptrdiff_t>(whole);
  const Scalar a1 = exp(-f * T / tau);
  const Scalar a2 = exp(-(1.0 - f) * T / tau);
  const auto input = [&](std::ptrdiff_t k) -> double {
    return k < 0 ? 0.0 : static_cast<double>(u[static_cast<std::size_t>(k)]) - u_before;
  };
  Scalar x = Scalar(0.0);
  for (std::size_t k = 0; k < n; ++k) {
    sink(k, y0 + K * x);
    const auto kk = static_cast<std::ptrdiff_t>(k);
    const Scalar xm = a1 * x + (1.0 - a1) * input(kk - D - 1);
    x = a2 * xm + (1.0 - a2) * input(kk - D);
  }
}

/// Simulates `model` (plain doubles): y0 + K x over the samples of `u` with period T [s].
[[nodiscard]] std::vector<double> Simulate(const FirstOrderModel& model, double y0, double T,
                                           const std::vector<double>& u, double u_before);

}  // namespace omnitune::ident
