#pragma once
// Likelihood-profile intervals of tau and L for a first-order step fit (used by step_fit.cc).
//
// With tau and L fixed, the model y = y0 + K x(tau, L) is linear in (y0, K), so the profile
//   P(tau) = min over (K, y0, L) of SSR,      P(L) = min over (K, y0, tau) of SSR
// needs only a one-dimensional search over the other time parameter (golden section) and a
// 2 x 2 least-squares solve per simulation. The 95 % interval is the set where the profile
// stays within chi2_1(0.95) = 1.96^2 residual variances of the sum of squares at the estimate
// (the Gaussian likelihood-ratio interval), found by bracketing and bisection on each side.

#include <array>
#include <cstdint>
#include <vector>

namespace omnitune::ident::internal {

struct ProfileInput {
  const std::vector<double>* u = nullptr;             // logged input
  const std::vector<double>* y = nullptr;             // output (glitch pairs merged)
  const std::vector<std::uint8_t>* keep = nullptr;    // samples in the least-squares problem
  double u_before = 0.0;
  double T = 0.0;          // sample period [s]
  double tau = 0.0;        // estimate [s]
  double L = 0.0;          // estimate [s]
  double tau_min = 0.0, tau_max = 0.0, L_max = 0.0;  // the fit's bounds [s]
  bool fit_dead_time = true;
  double variance = 0.0;   // residual variance [y^2]
  double tau_se = 0.0;     // standard errors of the local covariance [s] (first bracket steps)
  double L_se = 0.0;
};

struct ProfileResult {
  bool ok = false;
  std::array<double, 2> tau{};  // 95 % interval [s]
  std::array<double, 2> L{};    // 95 % interval [s] ({0, 0} when L is fixed)
  int simulations = 0;          // model simulations spent (the cost)
};

[[nodiscard]] ProfileResult ProfileTauL(const ProfileInput& in);

}  // namespace omnitune::ident::internal
