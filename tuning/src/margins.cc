#include "omnitune/tuning/margins.h"

#include <Eigen/Dense>
#include <fmt/format.h>
#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <stdexcept>
#include <vector>

#include "constants.h"
#include "omnitune/common/golden_section.h"

namespace omnitune::tuning {

namespace {

using Complex = std::complex<double>;
using internal::kPi;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxDelaySamples = 200.0;

// e^{A t} and (integral_0^t e^{A s} ds) B from one exponential of the augmented matrix.
void ExpIntegral(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, double t, Eigen::MatrixXd& phi,
                 Eigen::VectorXd& gamma) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + 1, n + 1);
  m.topLeftCorner(n, n) = A * t;
  m.topRightCorner(n, 1) = B * t;
  const Eigen::MatrixXd e = m.exp();
  phi = e.topLeftCorner(n, n);
  gamma = e.topRightCorner(n, 1);
}

double Bisect(const std::function<double(double)>& f, double lo, double hi) {
  double flo = f(lo);
  for (int it = 0; it < 200 && hi - lo > 1e-13 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    const double fm = f(mid);
    if ((fm > 0.0) == (flo > 0.0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

// Maximum of f on [lo, hi] by golden-section search (f unimodal there).
double GoldenMax(const std::function<double(double)>& f, double lo, double hi) {
  common::GoldenSectionOptions options;
  options.max_iterations = 200;
  options.relative_tolerance = 1e-12;
  options.ties_keep_left = false;  // a tie keeps the upper part, as f(c) > f(d) alone keeps the lower
  return common::GoldenSectionMinimise([&f](double x) { return -f(x); }, lo, hi, options).centre();
}

// L(e^{jwh}) = C (zI - A)^{-1} B + D for many frequencies. A loop with a long dead time has one
// state per delayed sample (a 1 kHz wheel log with L = 0.02 s gives 20), and a dense solve per
// frequency then costs n^3: with A reduced once to Hessenberg form, A = Q H Q^T, each frequency
// is a Hessenberg solve of cost n^2. Small loops (every configuration at the usual periods) keep
// the direct solve, so their margins are unchanged to the last bit.
class FrequencyEvaluator {
 public:
  explicit FrequencyEvaluator(const DiscreteSystem& sys) : sys_(sys) {
    const Eigen::Index n = sys.A.rows();
    if (n <= kDirectStates) return;
    const Eigen::HessenbergDecomposition<Eigen::MatrixXd> hd(sys.A);
    const Eigen::MatrixXd q = hd.matrixQ();
    h_ = hd.matrixH();
    b_ = q.transpose() * sys.B;
    c_ = sys.C * q;
    hessenberg_ = true;
  }

  Complex operator()(double w) const {
    if (!hessenberg_) return FrequencyResponse(sys_, w);
    const Eigen::Index n = h_.rows();
    const Complex z = std::exp(Complex(0.0, w * sys_.period));
    Eigen::MatrixXcd m = -h_.cast<Complex>();
    m.diagonal().array() += z;
    Eigen::VectorXcd x = b_.cast<Complex>();
    // Gaussian elimination with partial pivoting: one subdiagonal entry per column.
    for (Eigen::Index k = 0; k + 1 < n; ++k) {
      if (std::abs(m(k + 1, k)) > std::abs(m(k, k))) {
        m.row(k).tail(n - k).swap(m.row(k + 1).tail(n - k));
        std::swap(x(k), x(k + 1));
      }
      if (m(k + 1, k) == Complex(0.0)) continue;
      const Complex f = m(k + 1, k) / m(k, k);
      m.row(k + 1).tail(n - k) -= f * m.row(k).tail(n - k);
      x(k + 1) -= f * x(k);
    }
    for (Eigen::Index k = n; k-- > 0;) {
      const Complex rest = k + 1 < n ? (m.row(k).tail(n - k - 1) * x.tail(n - k - 1))(0) : Complex(0.0);
      x(k) = (x(k) - rest) / m(k, k);
    }
    return (c_.cast<Complex>() * x)(0) + sys_.D;
  }

 private:
  static constexpr Eigen::Index kDirectStates = 8;
  const DiscreteSystem& sys_;
  bool hessenberg_ = false;
  Eigen::MatrixXd h_;
  Eigen::VectorXd b_;
  Eigen::RowVectorXd c_;
};

double WrapDeg(double deg) {
  while (deg > 180.0) deg -= 360.0;
  while (deg <= -180.0) deg += 360.0;
  return deg;
}

}  // namespace

DiscreteSystem ZohDiscretize(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, const Eigen::RowVectorXd& C,
                             double period, double delay) {
  if (!(period > 0.0) || !std::isfinite(period)) {
    throw std::invalid_argument(fmt::format("period: found {}, expected > 0 s", period));
  }
  if (!(delay >= 0.0) || !std::isfinite(delay)) {
    throw std::invalid_argument(fmt::format("delay: found {}, expected >= 0 s", delay));
  }
  // One state per delayed sample: bounded, so that a tiny period under a long dead time (1e-9 s
  // under 0.01 s) is refused instead of allocating billions of states.
  if (delay > kMaxDelaySamples * period) {
    throw std::invalid_argument(fmt::format(
        "dead time {} s is {:.3g} periods of {} s, expected at most {} periods (a longer period or a shorter dead time)",
        delay, delay / period, period, kMaxDelaySamples));
  }
  const Eigen::Index n = A.rows();
  if (A.cols() != n || B.size() != n || C.size() != n) throw std::invalid_argument("ZohDiscretize: sizes differ");
  // delay = d h + theta with 0 <= theta < h (a fraction within 1e-9 of a sample is rounded).
  long d = static_cast<long>(std::floor(delay / period));
  double theta = delay - static_cast<double>(d) * period;
  if (theta < 1e-9 * period) theta = 0.0;
  if (theta > period * (1.0 - 1e-9)) {
    ++d;
    theta = 0.0;
  }
  // x_{k+1} = Phi x_k + G0 u_{k-d} + G1 u_{k-d-1}: the input held over the last (h - theta)
  // of the interval is u_{k-d}, over the first theta it is u_{k-d-1}.
  Eigen::MatrixXd phi, phi_rest;
  Eigen::VectorXd gamma_full, g0, g_theta;
  ExpIntegral(A, B, period, phi, gamma_full);
  ExpIntegral(A, B, period - theta, phi_rest, g0);
  Eigen::MatrixXd phi_theta;
  ExpIntegral(A, B, theta, phi_theta, g_theta);
  const Eigen::VectorXd g1 = phi_rest * g_theta;
  const Eigen::Index m = static_cast<Eigen::Index>(d) + (theta > 0.0 ? 1 : 0);  // register u_{k-1}..u_{k-m}
  DiscreteSystem s;
  s.period = period;
  s.A = Eigen::MatrixXd::Zero(n + m, n + m);
  s.B = Eigen::VectorXd::Zero(n + m);
  s.C = Eigen::RowVectorXd::Zero(n + m);
  s.A.topLeftCorner(n, n) = phi;
  s.C.head(n) = C;
  if (d == 0) {
    s.B.head(n) = g0;
  } else {
    s.A.block(0, n + d - 1, n, 1) = g0;
  }
  if (theta > 0.0) s.A.block(0, n + d, n, 1) = g1;
  if (m > 0) {
    s.B(n) = 1.0;
    for (Eigen::Index i = 1; i < m; ++i) s.A(n + i, n + i - 1) = 1.0;
  }
  return s;
}

DiscreteSystem Series(const DiscreteSystem& first, const DiscreteSystem& second) {
  const Eigen::Index n1 = first.A.rows(), n2 = second.A.rows();
  DiscreteSystem s;
  s.period = first.period;
  s.A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  s.A.topLeftCorner(n1, n1) = first.A;
  s.A.bottomLeftCorner(n2, n1) = second.B * first.C;
  s.A.bottomRightCorner(n2, n2) = second.A;
  s.B.resize(n1 + n2);
  s.B << first.B, second.B * first.D;
  s.C.resize(n1 + n2);
  s.C << second.D * first.C, second.C;
  s.D = second.D * first.D;
  return s;
}

Complex FrequencyResponse(const DiscreteSystem& sys, double w) {
  const Eigen::Index n = sys.A.rows();
  if (n == 0) return sys.D;
  const Complex z = std::exp(Complex(0.0, w * sys.period));
  const Eigen::MatrixXcd m = z * Eigen::MatrixXcd::Identity(n, n) - sys.A.cast<Complex>();
  const Eigen::VectorXcd x = m.partialPivLu().solve(sys.B.cast<Complex>());
  return (sys.C.cast<Complex>() * x)(0) + sys.D;
}

LoopMargins ComputeMargins(const DiscreteSystem& loop, const MarginOptions& options) {
  if (options.grid_points < 100) throw std::invalid_argument("MarginOptions.grid_points: expected >= 100");
  if (!(options.min_frequency_ratio > 0.0 && options.min_frequency_ratio < 1.0)) {
    throw std::invalid_argument("MarginOptions.min_frequency_ratio: expected a value in (0, 1)");
  }
  LoopMargins r;
  const Eigen::Index n = loop.A.rows();
  // Closed-loop poles of u = r - y.
  if (n > 0) {
    const Eigen::MatrixXd a_cl = loop.A - loop.B * loop.C / (1.0 + loop.D);
    const Eigen::EigenSolver<Eigen::MatrixXd> eig(a_cl, false);
    r.spectral_radius = eig.eigenvalues().cwiseAbs().maxCoeff();
  }
  r.stable = r.spectral_radius < 1.0;

  const FrequencyEvaluator response(loop);
  const double w_nyq = kPi / loop.period;
  const int npts = options.grid_points;
  std::vector<double> w(static_cast<std::size_t>(npts));
  std::vector<Complex> l(w.size());
  for (int k = 0; k < npts; ++k) {
    const double frac = 1.0 - static_cast<double>(k) / (npts - 1);
    w[static_cast<std::size_t>(k)] = k == npts - 1 ? w_nyq : w_nyq * std::pow(options.min_frequency_ratio, frac);
    l[static_cast<std::size_t>(k)] = response(w[static_cast<std::size_t>(k)]);
  }
  const auto L = [&](double x) { return response(x); };

  // Gain crossovers: log|L| changes sign.
  r.phase_margin_deg = kInf;
  r.delay_margin = kInf;
  const auto log_mag = [&](double x) { return std::log(std::abs(L(x))); };
  for (std::size_t k = 0; k + 1 < w.size(); ++k) {
    const double a = std::log(std::abs(l[k])), b = std::log(std::abs(l[k + 1]));
    if ((a > 0.0) == (b > 0.0)) continue;
    const double wc = Bisect(log_mag, w[k], w[k + 1]);
    const double pm = WrapDeg(180.0 + std::arg(L(wc)) * 180.0 / kPi);
    if (pm < r.phase_margin_deg) {
      r.phase_margin_deg = pm;
      r.gain_crossover = wc;
    }
    r.delay_margin = std::min(r.delay_margin, std::max(0.0, pm * kPi / 180.0 / wc));
  }

  // Phase crossovers: L real and negative (Im L changes sign where Re L < 0; Nyquist included).
  std::vector<std::pair<double, double>> crossings;  // (w, |L|)
  const auto im = [&](double x) { return L(x).imag(); };
  for (std::size_t k = 0; k + 1 < w.size(); ++k) {
    if ((l[k].imag() > 0.0) == (l[k + 1].imag() > 0.0)) continue;
    if (l[k].real() >= 0.0 && l[k + 1].real() >= 0.0) continue;
    const double wp = Bisect(im, w[k], w[k + 1]);
    const Complex lp = L(wp);
    if (lp.real() < 0.0) crossings.emplace_back(wp, std::abs(lp));
  }
  if (l.back().real() < 0.0 && std::abs(l.back().imag()) <= 1e-9 * std::abs(l.back())) {
    crossings.emplace_back(w_nyq, std::abs(l.back()));
  }
  r.gain_margin = kInf;
  double worst_unstable = kInf;
  for (const auto& [wp, mag] : crossings) {
    const double gm = 1.0 / mag;
    if (mag < 1.0 && gm < r.gain_margin) {
      r.gain_margin = gm;
      r.phase_crossover = wp;
    } else if (mag >= 1.0 && gm < worst_unstable) {
      worst_unstable = gm;
      if (r.gain_margin == kInf) r.phase_crossover = wp;
    }
  }
  if (r.gain_margin == kInf && worst_unstable < kInf) r.gain_margin = worst_unstable;
  r.gain_margin_db = 20.0 * std::log10(r.gain_margin);

  // Peak sensitivity.
  const auto sens = [&](double x) { return 1.0 / std::abs(1.0 + L(x)); };
  std::size_t kmax = 0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (1.0 / std::abs(1.0 + l[k]) > 1.0 / std::abs(1.0 + l[kmax])) kmax = k;
  }
  r.peak_frequency = w[kmax];
  r.peak_sensitivity = 1.0 / std::abs(1.0 + l[kmax]);
  if (kmax > 0 && kmax + 1 < w.size()) {
    const double wm = GoldenMax(sens, w[kmax - 1], w[kmax + 1]);
    if (sens(wm) > r.peak_sensitivity) {
      r.peak_frequency = wm;
      r.peak_sensitivity = sens(wm);
    }
  }

  // Closed-loop bandwidth: |T| falls 3 dB below its low-frequency value.
  const auto comp = [&](const Complex& x) { return std::abs(x / (1.0 + x)); };
  const double ref = comp(l.front()) / std::sqrt(2.0);
  r.bandwidth = w_nyq;
  for (std::size_t k = 0; k + 1 < w.size(); ++k) {
    if (comp(l[k + 1]) < ref) {
      r.bandwidth = Bisect([&](double x) { return comp(L(x)) - ref; }, w[k], w[k + 1]);
      break;
    }
  }
  return r;
}

DiscreteSystem WheelPiLoop(const FirstOrderModel& plant, double Kc, double Ti, double period) {
  plant.Validate("wheel model");
  if (!(Ti > 0.0)) throw std::invalid_argument(fmt::format("wheel_pi.Ti: found {}, expected > 0 s", Ti));
  // Integrator state q_k = sum_{i<k} e_i: u_k = Kc (1 + h/Ti) e_k + Kc h/Ti q_k.
  DiscreteSystem pi;
  pi.period = period;
  pi.A = Eigen::MatrixXd::Ones(1, 1);
  pi.B = Eigen::VectorXd::Ones(1);
  pi.C = Eigen::RowVectorXd::Constant(1, Kc * period / Ti);
  pi.D = Kc * (1.0 + period / Ti);
  const Eigen::MatrixXd a = Eigen::MatrixXd::Constant(1, 1, -1.0 / plant.tau);
  const Eigen::VectorXd b = Eigen::VectorXd::Constant(1, plant.K / plant.tau);
  const Eigen::RowVectorXd c = Eigen::RowVectorXd::Ones(1);
  return Series(pi, ZohDiscretize(a, b, c, period, plant.L));
}

DiscreteSystem PosePdLoop(const FirstOrderModel& body, double Kc, double Td, double period) {
  body.Validate("body model");
  // State q_k = e_{k-1}: u_k = Kc (1 + Td/h) e_k - Kc Td/h q_k.
  DiscreteSystem pd;
  pd.period = period;
  pd.A = Eigen::MatrixXd::Zero(1, 1);
  pd.B = Eigen::VectorXd::Ones(1);
  pd.C = Eigen::RowVectorXd::Constant(1, -Kc * Td / period);
  pd.D = Kc * (1.0 + Td / period);
  // States (velocity, position): velocity' = (K u - velocity) / tau, position' = velocity.
  Eigen::MatrixXd a(2, 2);
  a << -1.0 / body.tau, 0.0, 1.0, 0.0;
  Eigen::VectorXd b(2);
  b << body.K / body.tau, 0.0;
  Eigen::RowVectorXd c(2);
  c << 0.0, 1.0;
  return Series(pd, ZohDiscretize(a, b, c, period, body.L));
}

}  // namespace omnitune::tuning
