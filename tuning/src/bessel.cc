#include "omnitune/tuning/bessel.h"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace omnitune::tuning {

namespace {

using Complex = std::complex<double>;

void SortPoles(std::vector<Complex>& poles) {
  std::sort(poles.begin(), poles.end(), [](const Complex& a, const Complex& b) {
    if (std::abs(a.real() - b.real()) > 1e-9) return a.real() < b.real();
    return a.imag() < b.imag();
  });
}

std::vector<Complex> WithConjugates(std::initializer_list<Complex> upper) {
  std::vector<Complex> out;
  for (const Complex& p : upper) {
    out.push_back(p);
    if (p.imag() != 0.0) out.push_back(std::conj(p));
  }
  SortPoles(out);
  return out;
}

// Roots of the reverse Bessel polynomial of order n (the delay-normalised Bessel filter).
std::vector<Complex> ReverseBesselRoots(int n) {
  // a_k = (2n - k)! / (2^(n - k) k! (n - k)!), by the recurrence from a_n = 1 downwards:
  // a_{k-1} = a_k (2n - k + 1) k / (2 (n - k + 1)).
  const auto idx = [](int k) { return static_cast<std::size_t>(k); };
  std::vector<double> a(idx(n) + 1);
  a[idx(n)] = 1.0;
  for (int k = n; k >= 1; --k) {
    a[idx(k - 1)] = a[idx(k)] * (2.0 * n - k + 1.0) * k / (2.0 * (n - k + 1.0));
  }
  // Companion matrix of the monic polynomial sum a_k s^k.
  Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < n; ++i) companion(i, i - 1) = 1.0;
  for (int i = 0; i < n; ++i) companion(i, n - 1) = -a[idx(i)];
  const Eigen::EigenSolver<Eigen::MatrixXd> solver(companion, /*computeEigenvectors=*/false);
  std::vector<Complex> roots;
  for (int i = 0; i < n; ++i) {
    Complex r = solver.eigenvalues()(i);
    if (std::abs(r.imag()) < 1e-12) r = Complex(r.real(), 0.0);
    roots.push_back(r);
  }
  SortPoles(roots);
  return roots;
}

}  // namespace

double SettlingTime(const std::vector<Complex>& poles, double band) {
  if (poles.empty()) throw std::invalid_argument("SettlingTime: no poles");
  // Unit step response of prod(-p) / prod(s - p): y(t) = 1 + sum_i r_i / p_i e^{p_i t}, with
  // r_i the residue of the transfer function at p_i.
  Complex gain = 1.0;
  double slowest = 0.0;
  for (const Complex& p : poles) {
    if (p.real() >= 0.0) throw std::invalid_argument("SettlingTime: pole with real part >= 0");
    gain *= -p;
    slowest = slowest == 0.0 ? -p.real() : std::min(slowest, -p.real());
  }
  std::vector<Complex> coef;
  double envelope = 0.0;
  for (std::size_t i = 0; i < poles.size(); ++i) {
    Complex den = poles[i];
    for (std::size_t j = 0; j < poles.size(); ++j) {
      if (j != i) den *= poles[i] - poles[j];
    }
    coef.push_back(gain / den);
    envelope += std::abs(coef.back());
  }
  const auto error = [&](double t) {
    Complex e = 0.0;
    for (std::size_t i = 0; i < poles.size(); ++i) e += coef[i] * std::exp(poles[i] * t);
    return std::abs(e.real());
  };
  // Beyond t_end the envelope keeps the error inside the band.
  const double t_end = std::log(std::max(envelope / band, 1.0 + 1e-12)) / slowest;
  constexpr int kSamples = 20000;
  double last_out = -1.0;
  for (int k = 0; k <= kSamples; ++k) {
    const double t = t_end * k / kSamples;
    if (error(t) > band) last_out = t;
  }
  if (last_out < 0.0) return 0.0;
  double lo = last_out;
  double hi = std::min(t_end, last_out + t_end / kSamples);
  for (int it = 0; it < 100 && hi - lo > 1e-14 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (error(mid) > band ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::vector<Complex> TableBesselPoles(int order) {
  switch (order) {
    case 1: return WithConjugates({{-4.6200, 0.0}});
    case 2: return WithConjugates({{-4.0530, 2.3400}});
    case 3: return WithConjugates({{-5.0093, 0.0}, {-3.9668, 3.7845}});
    case 4: return WithConjugates({{-4.0156, 5.0723}, {-5.5281, 1.6553}});
    case 5: return WithConjugates({{-6.4480, 0.0}, {-4.1104, 6.3142}, {-5.9186, 3.0999}});
    default:
      throw std::invalid_argument(fmt::format(
          "--bessel-order: found {}, the table of Bessel poles covers orders 1 to {} (use computed poles)",
          order, kBesselTableMaxOrder));
  }
}

std::vector<Complex> ComputedBesselPoles(int order) {
  if (order < 1 || order > kBesselMaxOrder) {
    throw std::invalid_argument(
        fmt::format("--bessel-order: found {}, expected an order from 1 to {}", order, kBesselMaxOrder));
  }
  std::vector<Complex> poles = ReverseBesselRoots(order);
  // Poles p settle in T; poles p * T settle in 1 s.
  const double t_settle = SettlingTime(poles);
  for (Complex& p : poles) p *= t_settle;
  return poles;
}

std::vector<Complex> BesselPoles(int order, BesselSource source) {
  return source == BesselSource::kTable ? TableBesselPoles(order) : ComputedBesselPoles(order);
}

}  // namespace omnitune::tuning
