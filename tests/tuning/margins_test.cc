// Margins of sampled loops against closed forms derived here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "omnitune/tuning/margins.h"
#include "testing/constants.h"

namespace omnitune::tuning {
namespace {

using omnitune::testing::kPi;
// Crossings are refined by bisection to ~1e-13 relative; 1e-8 leaves room for the grid.
constexpr double kRefined = 1e-8;

// A static gain k sampled at h: no states, D = k.
DiscreteSystem StaticGain(double k, double h) {
  DiscreteSystem p;
  p.period = h;
  p.A = Eigen::MatrixXd::Zero(0, 0);
  p.B = Eigen::VectorXd::Zero(0);
  p.C = Eigen::RowVectorXd::Zero(0);
  p.D = k;
  return p;
}

// The continuous integrator g/s behind a ZOH at period h, under a proportional gain kp:
// L(z) = k / (z - 1) with k = kp g h. With z = e^{j theta}:
//   |e^{j theta} - 1| = 2 sin(theta / 2), arg(e^{j theta} - 1) = pi / 2 + theta / 2, so
//   gain crossover theta_c = 2 asin(k / 2), PM = pi / 2 - asin(k / 2), DM = PM / w_c;
//   the only phase crossover is Nyquist (z = -1, L = -k / 2): GM = 2 / k;
//   |S|^2 = 2x / (2x (1 - k) + k^2) with x = 1 - cos theta grows with x: Ms = 2 / (2 - k);
//   |T|^2 = k^2 / (2x (1 - k) + k^2) = 1/2 at x = k^2 / (2 (1 - k)): the bandwidth;
//   closed-loop pole z = 1 - k.
TEST(Margins, SampledIntegratorClosedForm) {
  const double h = 0.04, g = 2.0;
  for (double k : {0.1, 0.3, 0.5, 0.8}) {
    const DiscreteSystem p = StaticGain(k / (g * h), h);  // the proportional controller
    const DiscreteSystem plant = ZohDiscretize(Eigen::MatrixXd::Zero(1, 1), Eigen::VectorXd::Constant(1, g),
                                               Eigen::RowVectorXd::Ones(1), h, 0.0);
    const LoopMargins m = ComputeMargins(Series(p, plant));
    const double wc = 2.0 * std::asin(k / 2.0) / h;
    const double pm = kPi / 2.0 - std::asin(k / 2.0);
    EXPECT_TRUE(m.stable);
    EXPECT_NEAR(m.spectral_radius, 1.0 - k, 1e-12);
    EXPECT_NEAR(m.gain_margin, 2.0 / k, kRefined * 2.0 / k) << k;
    EXPECT_NEAR(m.phase_crossover, kPi / h, 1e-9);
    EXPECT_NEAR(m.gain_crossover, wc, kRefined * wc) << k;
    EXPECT_NEAR(m.phase_margin_deg, pm * 180.0 / kPi, kRefined * 90.0) << k;
    EXPECT_NEAR(m.delay_margin, pm / wc, kRefined * pm / wc) << k;
    EXPECT_NEAR(m.peak_sensitivity, 2.0 / (2.0 - k), 1e-9) << k;
    const double x = k * k / (2.0 * (1.0 - k));
    if (x <= 2.0) {
      const double wb = std::acos(1.0 - x) / h;
      EXPECT_NEAR(m.bandwidth, wb, 1e-6 * wb) << k;
    }
  }
}

// One whole sample of input delay: L(z) = k / (z (z - 1)), closed-loop z^2 - z + k: stable
// exactly for k < 1; the Nyquist point gives L(-1) = k / 2 > 0 (no crossing there), the phase
// crossover is at z = e^{j pi/3} where z (z - 1) = -1: GM = 1 / k.
TEST(Margins, SampleDelayStabilityBoundary) {
  const double h = 0.01;
  const auto loop = [&](double k) {
    return Series(StaticGain(k / h, h), ZohDiscretize(Eigen::MatrixXd::Zero(1, 1), Eigen::VectorXd::Ones(1), Eigen::RowVectorXd::Ones(1), h, h));
  };
  const LoopMargins a = ComputeMargins(loop(0.5));
  EXPECT_TRUE(a.stable);
  EXPECT_NEAR(a.gain_margin, 2.0, 1e-8);
  EXPECT_NEAR(a.phase_crossover, kPi / 3.0 / h, 1e-6);
  EXPECT_TRUE(ComputeMargins(loop(0.99)).stable);
  const LoopMargins b = ComputeMargins(loop(1.01));
  EXPECT_FALSE(b.stable);
  EXPECT_LT(b.gain_margin, 1.0);
}

// ZOH with a fractional delay theta against the hand-derived first-order difference equation
// y_{k+1} = a y_k + K (1 - e^{-(h-theta)/tau}) u_k + K (e^{-(h-theta)/tau} - a) u_{k-1}.
TEST(Margins, FractionalDelayZoh) {
  const double K = 2.0, tau = 0.2, h = 0.01, theta = 0.004;
  const DiscreteSystem s = ZohDiscretize(Eigen::MatrixXd::Constant(1, 1, -1.0 / tau), Eigen::VectorXd::Constant(1, K / tau),
                                         Eigen::RowVectorXd::Ones(1), h, theta);
  const double a = std::exp(-h / tau), e = std::exp(-(h - theta) / tau);
  for (double w : {0.3, 10.0, 200.0}) {
    const std::complex<double> z = std::exp(std::complex<double>(0.0, w * h));
    const std::complex<double> expected = K * ((1.0 - e) + (e - a) / z) / (z - a);
    EXPECT_LT(std::abs(FrequencyResponse(s, w) - expected), 1e-12) << w;
  }
}

// The integrator k / (z - 1) behind d whole samples of delay, L(z) = k z^-d / (z - 1): the
// delay leaves |L| unchanged, so the gain crossover is the integrator's, theta_c = 2 asin(k / 2),
// and it takes d theta_c of phase: PM = pi / 2 - asin(k / 2) - d theta_c. With d = 40 the loop
// has 41 states, past the direct solve: this checks the Hessenberg path against the closed form.
TEST(Margins, LongSampleDelayClosedForm) {
  const double h = 0.001, k = 0.02;
  const int d = 40;
  const DiscreteSystem loop = Series(StaticGain(k / h, h), ZohDiscretize(Eigen::MatrixXd::Zero(1, 1), Eigen::VectorXd::Ones(1),
                                                      Eigen::RowVectorXd::Ones(1), h, d * h));
  ASSERT_EQ(loop.A.rows(), d + 1);
  const LoopMargins m = ComputeMargins(loop);
  const double theta_c = 2.0 * std::asin(k / 2.0);
  const double pm = kPi / 2.0 - std::asin(k / 2.0) - d * theta_c;
  EXPECT_TRUE(m.stable);
  EXPECT_NEAR(m.gain_crossover, theta_c / h, kRefined * theta_c / h);
  EXPECT_NEAR(m.phase_margin_deg, pm * 180.0 / kPi, kRefined * 90.0);
  // The response the margins were found on agrees with the direct solve at the crossover.
  const std::complex<double> direct = FrequencyResponse(loop, m.gain_crossover);
  EXPECT_NEAR(std::abs(direct), 1.0, 1e-9);
}

// One state per delayed sample: a dead time of thousands of periods is refused, not allocated.
TEST(Margins, DeadTimeOfTooManyPeriodsIsRefused) {
  EXPECT_THROW((void)ZohDiscretize(Eigen::MatrixXd::Zero(1, 1), Eigen::VectorXd::Ones(1), Eigen::RowVectorXd::Ones(1),
                                   1e-9, 0.01),
               std::invalid_argument);
  EXPECT_NO_THROW((void)ZohDiscretize(Eigen::MatrixXd::Zero(1, 1), Eigen::VectorXd::Ones(1),
                                      Eigen::RowVectorXd::Ones(1), 1e-4, 0.02));
}

TEST(Margins, WheelPiOfThePaperIsStable) {
  const LoopMargins m = ComputeMargins(WheelPiLoop({2.737442, 0.208736, 0.0}, 0.547957, 0.208736, 0.01));
  EXPECT_TRUE(m.stable);
  // Continuous IMC with L = 0 gives L(s) = 1 / (tau_cl s): PM 90 deg at 1 / tau_cl. The
  // rectangular integral sum including e_k acts as an extra proportional h / (2 Ti) = 2.4 % and
  // the ZOH adds w h / 2 of lag, so the discrete loop crosses within 3 % and a few degrees.
  EXPECT_NEAR(m.gain_crossover, 1.0 / 0.139157, 0.03 / 0.139157);
  EXPECT_NEAR(m.phase_margin_deg, 90.0, 3.0);
  std::printf("wheel PI: GM %g PM %g DM %g Ms %g bw %g\n", m.gain_margin, m.phase_margin_deg, m.delay_margin,
              m.peak_sensitivity, m.bandwidth);
  EXPECT_LT(m.peak_sensitivity, 1.2);
}

}  // namespace
}  // namespace omnitune::tuning
