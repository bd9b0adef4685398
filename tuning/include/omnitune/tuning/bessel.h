#pragma once
/// Bessel pole locations scaled to a 1 s settling time (1 % band).
///
/// The classic table (Franklin, Powell and Emami-Naeini, "Feedback Control of Dynamic
/// Systems") lists, for each order n, the poles of the all-pole filter prod(-p_i)/prod(s - p_i)
/// whose unit step response stays within 1 % of its final value after t = 1 s. The paper uses
/// order 2, p = -4.0530 +/- 2.3400j [1/s] (section 3). Poles for a settling time T_sett [s] are
/// p / T_sett.
///
/// `ComputedBesselPoles` derives them for any order: the roots of the reverse Bessel polynomial
/// theta_n(s) = sum_k (2n-k)! / (2^(n-k) k! (n-k)!) s^k, scaled so that the step response's 1 %
/// settling time is 1 s (found from the closed-form step response by bisection).

#include <complex>
#include <vector>

namespace omnitune::tuning {

enum class BesselSource {
  kTable,     ///< the printed 4-digit table (orders 1 to 5)
  kComputed,  ///< computed from the Bessel polynomial (any order 1 to 10)
};

/// Largest order of the printed table.
inline constexpr int kBesselTableMaxOrder = 5;
/// Largest order `ComputedBesselPoles` accepts (beyond it the roots lose accuracy).
inline constexpr int kBesselMaxOrder = 10;

/// Poles for a 1 s settling time from the table; throws std::invalid_argument for an order
/// outside 1..kBesselTableMaxOrder. Sorted: real part ascending, then imaginary part ascending.
[[nodiscard]] std::vector<std::complex<double>> TableBesselPoles(int order);

/// Poles for a 1 s settling time computed from the Bessel polynomial (same order of listing).
/// Throws std::invalid_argument for an order outside 1..kBesselMaxOrder.
[[nodiscard]] std::vector<std::complex<double>> ComputedBesselPoles(int order);

/// One of the two above.
[[nodiscard]] std::vector<std::complex<double>> BesselPoles(int order, BesselSource source);

/// The 1 % settling time [s] of the unit step response of prod(-p_i) / prod(s - p_i), poles
/// distinct with negative real parts.
[[nodiscard]] double SettlingTime(const std::vector<std::complex<double>>& poles, double band = 0.01);

}  // namespace omnitune::tuning
