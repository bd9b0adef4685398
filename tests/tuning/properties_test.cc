// Property tests over seeded parameter grids: IMC gives the requested closed-loop time
// constant, the PD closed loop has the scaled Bessel poles, computed Bessel poles match the table.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>

#include "omnitune/tuning/bessel.h"
#include "omnitune/tuning/bessel_pd.h"
#include "omnitune/tuning/imc_pi.h"

namespace omnitune::tuning {
namespace {

// Simulates the continuous loop plant K/(tau s + 1) under PI Kc (1 + 1/(Ti s)) for a unit
// reference step with RK4 and returns the largest deviation from 1 - exp(-t / tau_cl).
double ImcDeviation(const FirstOrderModel& m, const ImcPiResult& pi) {
  // States: y (plant output) and q (integral of the error).
  const auto f = [&](const Eigen::Vector2d& x) {
    const double e = 1.0 - x(0);
    const double u = pi.Kc * (e + x(1) / pi.Ti);
    return Eigen::Vector2d((m.K * u - x(0)) / m.tau, e);
  };
  const double dt = pi.tau_cl / 2000.0;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  double worst = 0.0;
  for (int k = 1; k <= 10000; ++k) {
    const Eigen::Vector2d k1 = f(x), k2 = f(x + dt / 2 * k1), k3 = f(x + dt / 2 * k2), k4 = f(x + dt * k3);
    x += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    worst = std::max(worst, std::abs(x(0) - (1.0 - std::exp(-k * dt / pi.tau_cl))));
  }
  return worst;
}

TEST(ImcProperty, ClosedLoopHasRequestedTimeConstant) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> K(0.2, 5.0), tau(0.02, 2.0), speedup(0.5, 4.0);
  for (int i = 0; i < 40; ++i) {
    const FirstOrderModel m{K(rng), tau(rng), 0.0};
    const ImcPiResult pi = TuneImcPi(m, {0.0, speedup(rng)});
    // RK4 at tau_cl / 2000 is accurate far below this; a wrong tau_cl shows at the 1e-2 level.
    EXPECT_LT(ImcDeviation(m, pi), 1e-6) << "K " << m.K << " tau " << m.tau;
  }
}

TEST(PdProperty, ClosedLoopPolesAreScaledBesselPoles) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> K(0.5, 2.0), tau(0.05, 0.5), frac(0.2, 1.0);
  for (int i = 0; i < 40; ++i) {
    FirstOrderModel m{K(rng), tau(rng), 0.0};
    // Settling times inside the Td >= 0 range T <= 8.106 tau.
    BesselPdOptions o;
    o.settling_time = frac(rng) * 8.106 * m.tau;
    o.period = 0.0;
    const BesselPdResult r = TuneBesselPd(m, o);
    ASSERT_EQ(r.status, BesselPdResult::Status::kOk) << r.message;
    // Continuous loop: velocity' = (K u - velocity) / tau, position' = velocity,
    // u = Kc (e + Td e') with e = -position for a zero reference.
    Eigen::Matrix2d a;
    a << (-1.0 - m.K * r.Kc * r.Td) / m.tau, -m.K * r.Kc / m.tau, 1.0, 0.0;
    const Eigen::Vector2cd poles = a.eigenvalues();
    const std::complex<double> expected = std::complex<double>(-4.0530, 2.3400) / o.settling_time;
    const std::complex<double> upper = poles(0).imag() > 0 ? poles(0) : poles(1);
    EXPECT_LT(std::abs(upper - expected), 1e-9 * std::abs(expected));
  }
}

TEST(PdProperty, InfeasibleSettlingTimeGivesRange) {
  // tau = 0.0908 (axis w): Td >= 0 needs T_sett <= 8.106 tau = 0.736 s.
  BesselPdOptions o;
  o.settling_time = 0.8;
  const BesselPdResult r = TuneBesselPd({1.0, 0.090826, 0.0}, o);
  EXPECT_EQ(r.status, BesselPdResult::Status::kInfeasible);
  EXPECT_LT(r.Td, 0.0);
  EXPECT_NEAR(r.max_settling_time, 8.106 * 0.090826, 1e-9);
  EXPECT_GT(r.min_settling_time, 0.0);
  EXPECT_LT(r.min_settling_time, r.max_settling_time);
  EXPECT_NE(r.message.find("Td"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("feasible settling times"), std::string::npos) << r.message;

  // Too fast for a 25 Hz loop: infeasible from below.
  o.settling_time = 0.5 * r.min_settling_time;
  const BesselPdResult fast = TuneBesselPd({1.0, 0.090826, 0.0}, o);
  EXPECT_EQ(fast.status, BesselPdResult::Status::kInfeasible);
  EXPECT_NE(fast.message.find("unstable"), std::string::npos) << fast.message;
  o.settling_time = 1.01 * r.min_settling_time;
  EXPECT_EQ(TuneBesselPd({1.0, 0.090826, 0.0}, o).status, BesselPdResult::Status::kOk);
}

TEST(PdProperty, RejectsBadOptions) {
  BesselPdOptions o;
  o.settling_time = -1.0;
  try {
    (void)TuneBesselPd({1.0, 0.1, 0.0}, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--settling-time"), std::string::npos);
  }
  EXPECT_THROW((void)TuneBesselPd({1.0, 0.0, 0.0}, {}), std::invalid_argument);
  EXPECT_THROW((void)TuneImcPi({-1.0, 0.2, 0.0}, {}), std::invalid_argument);
}

TEST(Bessel, ComputedPolesMatchTable) {
  // The table is printed to 4 decimals; the brief asks for agreement within 0.5 %.
  constexpr double kRelative = 0.005;
  for (int n = 1; n <= kBesselTableMaxOrder; ++n) {
    const auto table = TableBesselPoles(n);
    const auto computed = ComputedBesselPoles(n);
    ASSERT_EQ(table.size(), static_cast<std::size_t>(n));
    ASSERT_EQ(computed.size(), table.size());
    for (std::size_t i = 0; i < table.size(); ++i) {
      EXPECT_LT(std::abs(computed[i] - table[i]), kRelative * std::abs(table[i]))
          << "order " << n << " pole " << i << ": computed " << computed[i] << " table " << table[i];
    }
    // The table's poles settle (1 %) in 1 s, to the same accuracy.
    EXPECT_NEAR(SettlingTime(table), 1.0, kRelative) << "order " << n;
    EXPECT_NEAR(SettlingTime(computed), 1.0, 1e-9) << "order " << n;
  }
  EXPECT_EQ(ComputedBesselPoles(8).size(), 8u);
  EXPECT_THROW((void)TableBesselPoles(6), std::invalid_argument);
  EXPECT_THROW((void)ComputedBesselPoles(0), std::invalid_argument);
}

TEST(Bessel, FirstOrderSettlingTimeClosedForm) {
  // e^{-a t} = 0.01 at t = ln(100) / a.
  EXPECT_NEAR(SettlingTime({{-2.0, 0.0}}), std::log(100.0) / 2.0, 1e-9);
}

TEST(Bessel, ComputedPolesGiveNearlyThePapersGains) {
  BesselPdOptions o;
  o.poles = BesselSource::kComputed;
  const BesselPdResult r = TuneBesselPd({1.0, 0.121203, 0.0}, o);
  EXPECT_NEAR(r.Kc, 5.4176, 0.01 * 5.4176);
}

}  // namespace
}  // namespace omnitune::tuning
