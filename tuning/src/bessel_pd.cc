#include "omnitune/tuning/bessel_pd.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "omnitune/tuning/margins.h"

namespace omnitune::tuning {

namespace {

struct Gains {
  double Kc, Td;
};

Gains Eq8(const FirstOrderModel& m, std::complex<double> p1, double t_sett) {
  const double mag2 = std::norm(p1);
  const double Kc = m.tau / m.K * mag2 / (t_sett * t_sett);
  const double Td = (-2.0 * p1.real() * m.tau / t_sett - 1.0) / (Kc * m.K);
  return {Kc, Td};
}

bool DiscreteStable(const FirstOrderModel& m, std::complex<double> p1, double t_sett, double period) {
  const Gains g = Eq8(m, p1, t_sett);
  const DiscreteSystem loop = PosePdLoop(m, g.Kc, std::max(g.Td, 0.0), period);
  const Eigen::MatrixXd a_cl = loop.A - loop.B * loop.C / (1.0 + loop.D);
  return Eigen::EigenSolver<Eigen::MatrixXd>(a_cl, false).eigenvalues().cwiseAbs().maxCoeff() < 1.0;
}

}  // namespace

void BesselPdOptions::Validate() const {
  if (!std::isfinite(settling_time) || settling_time <= 0.0) {
    throw std::invalid_argument(fmt::format("--settling-time: found {}, expected a settling time > 0 s", settling_time));
  }
  if (!std::isfinite(period) || period < 0.0) {
    throw std::invalid_argument(fmt::format("--pose-period: found {}, expected a period > 0 s", period));
  }
}

BesselPdResult TuneBesselPd(const FirstOrderModel& body, const BesselPdOptions& options) {
  body.Validate("body model");
  options.Validate();
  std::complex<double> p1;
  for (const auto& p : BesselPoles(2, options.poles)) {
    if (p.imag() > 0.0) p1 = p;
  }
  BesselPdResult r;
  const double t = options.settling_time;
  const Gains g = Eq8(body, p1, t);
  r.Kc = g.Kc;
  r.Td = g.Td;
  r.pole = p1 / t;
  // Td >= 0  <=>  T_sett <= -2 Re{p} tau.
  r.max_settling_time = -2.0 * p1.real() * body.tau;
  if (options.period > 0.0) {
    // Shortest settling time whose discrete loop is stable: scan down from the upper bound,
    // then bisect between the last stable and the first unstable value.
    double hi = r.max_settling_time;
    double lo = hi;
    if (DiscreteStable(body, p1, hi, options.period)) {
      while (lo > 1e-6 && DiscreteStable(body, p1, lo, options.period)) lo *= 0.8;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (DiscreteStable(body, p1, mid, options.period) ? hi : lo) = mid;
      }
      r.min_settling_time = hi;
    } else {
      r.min_settling_time = std::numeric_limits<double>::infinity();
    }
  }
  const auto range = [&] {
    if (r.min_settling_time >= r.max_settling_time) {
      return fmt::format("no settling time is feasible for tau = {:.6g} s at a period of {:.6g} s", body.tau,
                         options.period);
    }
    return fmt::format("feasible settling times for tau = {:.6g} s: {:.4g} s to {:.4g} s", body.tau,
                       r.min_settling_time, r.max_settling_time);
  };
  if (r.Td < 0.0) {
    r.status = BesselPdResult::Status::kInfeasible;
    r.message = fmt::format("settling time {:.6g} s gives Td = {:.6g} s < 0 (needs tau >= T_sett / {:.4f}); {}", t,
                            r.Td, -2.0 * p1.real(), range());
  } else if (options.period > 0.0 && t < r.min_settling_time) {
    r.status = BesselPdResult::Status::kInfeasible;
    r.message = fmt::format("settling time {:.6g} s makes the discrete loop at {:.6g} s unstable; {}", t,
                            options.period, range());
  }
  return r;
}

}  // namespace omnitune::tuning
