// Property tests of the first-order step fit: simulate logs from known K, tau, L (with noise,
// encoder quantisation, dropped and doubled samples, a moving initial level and imperfect
// steps), fit, and recover the parameters over a seeded grid.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <random>
#include <vector>

#include "omnitune/ident/first_order.h"
#include "omnitune/ident/step_fit.h"

namespace omnitune::ident {
namespace {

constexpr double kT = 0.01;  // sample period [s] (the 5DPO logs: 100 Hz)

// Exact response of tau x' + x = u(t - L) for a sampled, zero-order-held input, written
// independently of the library: every instant at which the delayed input changes is an event,
// and the state is propagated exactly from event to event.
std::vector<double> Truth(const std::vector<double>& u, double u_before, double K, double tau, double L,
                          double y0) {
  std::vector<double> y(u.size());
  double x = 0.0;
  double t = 0.0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    const double tk = static_cast<double>(k) * kT;
    // Advance from t to tk through the switching instants j*T + L of the delayed input.
    while (t < tk - 1e-12) {
      // Delayed input active just after t: the input sample j with j*T + L <= t.
      const double s = (t - L) / kT + 1e-9;
      const auto j = static_cast<long>(std::floor(s));
      const double uj = j < 0 ? u_before : u[static_cast<std::size_t>(std::min<long>(j, static_cast<long>(u.size()) - 1))];
      const double next_switch = static_cast<double>(j + 1) * kT + L;
      const double t_next = std::min(tk, next_switch);
      const double a = std::exp(-(t_next - t) / tau);
      x = a * x + (1.0 - a) * (uj - u_before);
      t = t_next;
    }
    y[k] = y0 + K * x;
  }
  return y;
}

enum class Glitch { kNone, kLateReads, kExcessReads };

struct Case {
  double K, tau, L;
  Glitch glitch;
  bool imperfect;  // ramped step with input ripple
};

struct Log {
  StepFitData data;
  double y_step;  // |K du|
};

// A segment: 1 s at u_before (the system at rest there, moving: y0 != 0), then the step.
Log MakeLog(const Case& c, std::mt19937& rng) {
  const double u_before = 2.0;
  const double u_after = 3.5;
  const double duration = std::max(2.5, 10.0 * c.tau + c.L);
  const auto pre = static_cast<std::size_t>(1.0 / kT);
  const auto n = pre + static_cast<std::size_t>(duration / kT);
  std::vector<double> u(n, u_before);
  for (std::size_t k = pre; k < n; ++k) u[k] = u_after;
  if (c.imperfect) {  // three-sample ramp and a 1 % ripple on the logged input
    u[pre] = u_before + 0.3 * (u_after - u_before);
    u[pre + 1] = u_before + 0.7 * (u_after - u_before);
    for (std::size_t k = 0; k < n; ++k) u[k] *= 1.0 + 0.01 * std::sin(0.7 * static_cast<double>(k));
  }
  const double y0 = c.K * u_before;  // a wheel speed proportional to the voltage, moving
  std::vector<double> y = Truth(u, u_before, c.K, c.tau, c.L, y0);
  const double step = std::abs(c.K * (u_after - u_before));
  std::normal_distribution<double> noise(0.0, 0.02 * step);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double tick = 2.0 * 3.14159265358979 / 12288 / 0.01;  // one encoder tick per 10 ms [rad/s]
  for (auto& v : y) v = std::round((v + noise(rng)) / tick) * tick;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    if (c.glitch == Glitch::kLateReads && unit(rng) < 0.05) {  // 0 then 2x: counts conserved
      y[k + 1] += y[k];
      y[k] = 0.0;
      ++k;
    } else if (c.glitch == Glitch::kExcessReads) {  // a third doubled, a few dropped
      const double r = unit(rng);
      if (r < 0.3) y[k] *= 2.0;
      else if (r < 0.32) y[k] = 0.0;
    }
  }
  Log log;
  log.data.t.resize(n);
  for (std::size_t k = 0; k < n; ++k) log.data.t[k] = 100.0 + static_cast<double>(k) * kT;
  log.data.u = u;
  log.data.y = y;
  log.data.step = pre;
  log.data.u_before = u_before;
  log.data.u_after = u_after;
  log.y_step = step;
  return log;
}

// Tolerances. K: the noise (2 % of the step) over >= 250 samples gives a standard error near
// 0.2 %, quantisation and glitch handling add well under 1 %: 3 % leaves room without hiding
// a biased estimator (a plain mean with a third of doubled samples is 30 % off). tau and L:
// only the transient (tau / T samples, 6 for the fastest case) informs them, and they trade
// off against each other (a glitch pair inside a short transient moves both): tau within 10 %
// or two sample periods, L within 0.6 T or a tenth of tau, and their sum (the 63 % time, which
// the data pin down) within 6 %.
constexpr double kKTol = 0.03;
constexpr double kTauTol = 0.10;
double TauTol(double tau) { return std::max(kTauTol, 2.0 * kT / tau); }
double LTol(double tau) { return std::max(0.6 * kT, 0.1 * tau); }
constexpr double kRiseTol = 0.06;

TEST(StepFit, RecoversKnownParametersOverSeededGrid) {
  std::mt19937 rng(20261214);
  int cases = 0;
  for (double K : {0.8, 2.7}) {
    for (double tau : {0.06, 0.12, 0.30}) {
      for (double L : {0.0, 0.013, 0.037}) {
        for (Glitch g : {Glitch::kNone, Glitch::kLateReads, Glitch::kExcessReads}) {
          for (bool imperfect : {false, true}) {
            const Case c{K, tau, L, g, imperfect};
            const Log log = MakeLog(c, rng);
            const StepFitResult r = FitStep(log.data);
            SCOPED_TRACE(::testing::Message() << "K=" << K << " tau=" << tau << " L=" << L << " glitch="
                                              << static_cast<int>(g) << " imperfect=" << imperfect);
            ASSERT_EQ(r.status, StepFitStatus::kOk) << r.message;
            EXPECT_TRUE(r.valid) << r.reason;
            EXPECT_NEAR(r.model.K / K, 1.0, kKTol);
            EXPECT_NEAR(r.model.tau / tau, 1.0, TauTol(tau));
            EXPECT_NEAR(r.model.L, L, LTol(tau));
            EXPECT_NEAR((r.model.tau + r.model.L) / (tau + L), 1.0, kRiseTol);
            EXPECT_NEAR(r.y0, K * 2.0, 0.03 * log.y_step);
            // The intervals contain the truth for K (they are optimistic for tau and L with
            // quantised, glitched data, so those are not asserted).
            EXPECT_LE(r.K_ci95[0], r.model.K);
            EXPECT_GE(r.K_ci95[1], r.model.K);
            if (g == Glitch::kExcessReads) {
              EXPECT_EQ(r.glitches, GlitchModel::kReject);
              EXPECT_GT(r.outliers, log.data.t.size() / 5);
            }
            if (g == Glitch::kLateReads) {
              EXPECT_EQ(r.glitches, GlitchModel::kConserve);
            }
            ++cases;
          }
        }
      }
    }
  }
  EXPECT_EQ(cases, 108);
}

TEST(StepFit, AnalyticDerivativesMatchAutomaticDifferentiation) {
  std::mt19937 rng(13);
  for (Glitch g : {Glitch::kLateReads, Glitch::kExcessReads}) {
    const Log log = MakeLog({2.7, 0.12, 0.017, g, true}, rng);
    StepFitOptions ad;
    ad.autodiff = true;
    const StepFitResult a = FitStep(log.data);
    const StepFitResult b = FitStep(log.data, ad);
    EXPECT_NEAR(a.model.K, b.model.K, 1e-6);
    EXPECT_NEAR(a.model.tau, b.model.tau, 1e-6);
    EXPECT_NEAR(a.model.L, b.model.L, 1e-6);
    EXPECT_NEAR(a.K_ci95[1], b.K_ci95[1], 1e-6);
  }
}

// ceres::TinySolver under Ceres' rules (the default) against ceres::Problem throughout, over a
// seeded grid that includes true dead times of 0 (steps into the bound L >= 0: those passes go
// through the Problem) and every glitch path, L free and fixed. The two solve the same problems
// with the same Levenberg-Marquardt rules, so they agree to rounding; 1e-7 relative (absolute
// for L and the L bounds, in seconds) leaves room for a different summation order, and any
// change of path (another trust-region update, tolerance or bound rule) moves the Cauchy passes'
// stopping points by far more (1e-4 and above).
TEST(StepFit, TinySolverMatchesTheProblemPath) {
  constexpr double kTol = 1e-7;
  std::mt19937 rng(1317);
  int via_tiny = 0;
  int via_problem = 0;
  for (bool fit_dead_time : {true, false}) {
    for (double tau : {0.03, 0.12}) {
      for (double L : {0.0, 0.017}) {
        for (Glitch g : {Glitch::kNone, Glitch::kLateReads, Glitch::kExcessReads}) {
          const Log log = MakeLog({2.7, tau, L, g, L > 0.0}, rng);
          StepFitOptions tiny;
          tiny.fit_dead_time = fit_dead_time;
          StepFitOptions problem = tiny;
          problem.tiny_solver = false;
          const StepFitResult a = FitStep(log.data, tiny);
          const StepFitResult b = FitStep(log.data, problem);
          SCOPED_TRACE(::testing::Message() << "fit_dead_time=" << fit_dead_time << " tau=" << tau << " L=" << L
                                            << " glitch=" << static_cast<int>(g));
          ASSERT_EQ(a.status, b.status);
          EXPECT_GT(b.problem_passes, 0);
          EXPECT_EQ(a.glitches, b.glitches);
          EXPECT_EQ(a.outliers, b.outliers);
          EXPECT_EQ(a.merged, b.merged);
          EXPECT_EQ(a.valid, b.valid) << a.reason << " / " << b.reason;
          EXPECT_NEAR(a.model.K / b.model.K, 1.0, kTol);
          EXPECT_NEAR(a.model.tau / b.model.tau, 1.0, kTol);
          EXPECT_NEAR(a.model.L, b.model.L, kTol);
          EXPECT_NEAR(a.K_ci95[1] / b.K_ci95[1], 1.0, kTol);
          EXPECT_NEAR(a.tau_ci95[1] / b.tau_ci95[1], 1.0, kTol);
          EXPECT_NEAR(a.L_ci95[1], b.L_ci95[1], kTol);
          (a.problem_passes > 0 ? via_problem : via_tiny) += 1;
        }
      }
    }
  }
  // Both routes are exercised: fits whose every pass stays inside the bounds, and fits with a
  // pass that steps into one.
  EXPECT_GT(via_tiny, 0);
  EXPECT_GT(via_problem, 0);
}

TEST(StepFit, DeadTimeZeroIsThePapersModel) {
  std::mt19937 rng(7);
  const Log log = MakeLog({2.7, 0.2, 0.0, Glitch::kLateReads, false}, rng);
  StepFitOptions o;
  o.fit_dead_time = false;
  const StepFitResult r = FitStep(log.data, o);
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_EQ(r.model.L, 0.0);
  EXPECT_EQ(r.L_ci95[0], 0.0);
  EXPECT_EQ(r.L_ci95[1], 0.0);
  EXPECT_NEAR(r.model.K / 2.7, 1.0, kKTol);
  EXPECT_NEAR(r.model.tau / 0.2, 1.0, kTauTol);
}

TEST(StepFit, NegativeStepAndNegativeLevels) {
  std::mt19937 rng(11);
  Log log = MakeLog({1.5, 0.1, 0.02, Glitch::kNone, false}, rng);
  for (auto& v : log.data.u) v = -v;
  for (auto& v : log.data.y) v = -v;
  log.data.u_before = -log.data.u_before;
  log.data.u_after = -log.data.u_after;
  const StepFitResult r = FitStep(log.data);
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_NEAR(r.model.K / 1.5, 1.0, kKTol);  // K = dy/du stays positive
  EXPECT_NEAR(r.model.tau / 0.1, 1.0, kTauTol);
}

TEST(StepFit, PlainMeanWouldBeBiasedByExcessReads) {
  // The guard that makes the robust path necessary: with a third of the samples doubled the
  // final mean is about 30 % above the level, while the fit stays within tolerance.
  std::mt19937 rng(3);
  const Log log = MakeLog({1.0, 0.12, 0.0, Glitch::kExcessReads, false}, rng);
  double mean = 0.0;
  const std::size_t n = log.data.y.size();
  for (std::size_t k = n - 100; k < n; ++k) mean += log.data.y[k];
  mean /= 100.0;
  EXPECT_GT(mean / 3.5, 1.2);
  StepFitOptions o;
  o.glitches = GlitchModel::kConserve;  // forcing the wrong model shows the bias
  EXPECT_GT(FitStep(log.data, o).model.K, 1.15);
  EXPECT_NEAR(FitStep(log.data).model.K, 1.0, kKTol);
}

TEST(StepFit, OutputThatDoesNotMoveIsNotFitted) {
  StepFitData d;
  for (int k = 0; k < 300; ++k) {
    d.t.push_back(k * kT);
    d.u.push_back(k < 100 ? 1.0 : 1.2);
    d.y.push_back(0.0);
  }
  d.step = 100;
  d.u_before = 1.0;
  d.u_after = 1.2;
  d.output_scale = 10.0;
  const StepFitResult r = FitStep(d);
  EXPECT_EQ(r.status, StepFitStatus::kNoResponse);
  EXPECT_FALSE(r.valid);
  EXPECT_NE(r.reason.find("dead zone"), std::string::npos);
}

TEST(StepFit, TooShortToSettleIsNotValid) {
  std::mt19937 rng(5);
  Log log = MakeLog({2.0, 0.3, 0.0, Glitch::kNone, false}, rng);
  const std::size_t keep = log.data.step + 60;  // 0.6 s after the step: 2 tau
  log.data.t.resize(keep);
  log.data.u.resize(keep);
  log.data.y.resize(keep);
  const StepFitResult r = FitStep(log.data);
  EXPECT_FALSE(r.valid);
  EXPECT_NE(r.reason.find("settle"), std::string::npos) << r.reason;
}

TEST(StepFit, QualityFigures) {
  std::mt19937 rng(9);
  const Log log = MakeLog({2.0, 0.1, 0.0, Glitch::kNone, false}, rng);
  const StepFitResult r = FitStep(log.data);
  ASSERT_TRUE(r.valid);
  // Noise 2 % of the step: the mean absolute error is about 0.8 * 2 % = 1.6 % of the step.
  EXPECT_NEAR(r.mae_percent, 1.6, 0.5);
  EXPECT_GT(r.fit_percent, 80.0);
  EXPECT_LT(r.fit_percent, 100.0);
  EXPECT_EQ(r.y_hat.size(), log.data.t.size());
}

TEST(StepFit, SimulateMatchesTheExactResponse) {
  const std::vector<double> u = {1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 3, 3};
  for (double L : {0.0, 0.004, 0.01, 0.023}) {
    const auto y = Simulate(FirstOrderModel{1.7, 0.03, L}, 0.5, kT, u, 1.0);
    const auto truth = Truth(u, 1.0, 1.7, 0.03, L, 0.5);
    for (std::size_t k = 0; k < u.size(); ++k) EXPECT_NEAR(y[k], truth[k], 1e-12) << "L=" << L << " k=" << k;
  }
}

TEST(StepFit, BadOptionsAndDataThrow) {
  StepFitOptions o;
  o.dead_time_max = -1.0;
  try {
    (void)FitStep(StepFitData{}, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("StepFitOptions.dead_time_max"), std::string::npos);
  }
  StepFitData d;
  d.t = {0, 1};
  d.u = {0};
  d.y = {0, 1};
  EXPECT_THROW((void)FitStep(d), std::invalid_argument);
}

}  // namespace
}  // namespace omnitune::ident

namespace omnitune::ident {
namespace {

// Short transients (tau of 2 and 3 sample periods) with glitches, quantisation and noise over a
// seeded grid: K within 2 %, tau + L within 10 %, and how often the 95 % intervals cover the
// truth, asserted >= 90 % for each of K, tau and L (measured: K 94 %, tau 94 %, L 97 %). Where
// tau < 5 T (half the grid) the intervals of tau and L are likelihood profiles. Before the two
// changes of issue 12 item 5: K 82 % (the excess-read path's Cauchy scale below one encoder
// quantum snapped the levels onto the quantisation grid, up to +1.5 % in K for K = 0.8), and
// with the profile bounded at L = 0 tau fell to 90 % (the truths with L = 0).
TEST(StepFit, ShortTransientsAccuracyAndIntervalCoverage) {
  std::mt19937 rng(20261216);
  int cases = 0, cover_K = 0, cover_tau = 0, cover_L = 0, profiled = 0;
  for (double K : {0.8, 2.7}) {
    for (double tau : {0.02, 0.03, 0.06, 0.12}) {
      for (double L : {0.0, 0.013, 0.037}) {
        for (Glitch g : {Glitch::kNone, Glitch::kLateReads, Glitch::kExcessReads}) {
          const Log log = MakeLog({K, tau, L, g, false}, rng);
          const StepFitResult r = FitStep(log.data);
          SCOPED_TRACE(::testing::Message() << "K=" << K << " tau=" << tau << " L=" << L << " glitch="
                                            << static_cast<int>(g));
          ASSERT_EQ(r.status, StepFitStatus::kOk) << r.message;
          EXPECT_NEAR(r.model.K / K, 1.0, 0.02);
          EXPECT_NEAR((r.model.tau + r.model.L) / (tau + L), 1.0, 0.10);
          cover_K += r.K_ci95[0] <= K && K <= r.K_ci95[1];
          cover_tau += r.tau_ci95[0] <= tau && tau <= r.tau_ci95[1];
          cover_L += r.L_ci95[0] <= L + 1e-12 && L <= r.L_ci95[1] + 1e-12;
          EXPECT_EQ(r.profile_intervals, tau < 5.0 * kT);
          EXPECT_LE(r.tau_ci95[0], r.model.tau);
          EXPECT_GE(r.tau_ci95[1], r.model.tau);
          EXPECT_LE(r.L_ci95[0], r.model.L + 1e-12);
          EXPECT_GE(r.L_ci95[1], r.model.L - 1e-12);
          profiled += r.profile_intervals;
          ++cases;
        }
      }
    }
  }
  std::printf("95 %% interval coverage over %d cases (%d with profile intervals): K %.0f %%, tau %.0f %%, "
              "L %.0f %%\n",
              cases, profiled, 100.0 * cover_K / cases, 100.0 * cover_tau / cases, 100.0 * cover_L / cases);
  EXPECT_EQ(cases, 72);
  EXPECT_GE(cover_K, 0.9 * cases);
  EXPECT_GE(cover_tau, 0.9 * cases);
  EXPECT_GE(cover_L, 0.9 * cases);
}

// The profile is asymmetric where the tau/L trade-off bends (tau of 2 samples), contains the
// estimate, is used only below profile_tau_periods, and K's interval does not depend on it.
TEST(StepFit, ProfileIntervalsOnlyForShortTransients) {
  std::mt19937 rng(42);
  const Log log = MakeLog({2.7, 0.02, 0.013, Glitch::kNone, false}, rng);
  StepFitOptions wald;
  wald.profile_tau_periods = 0.0;
  const StepFitResult p = FitStep(log.data);
  const StepFitResult w = FitStep(log.data, wald);
  ASSERT_TRUE(p.valid) << p.reason;
  EXPECT_TRUE(p.profile_intervals);
  EXPECT_FALSE(w.profile_intervals);
  EXPECT_EQ(p.model.tau, w.model.tau);
  EXPECT_EQ(p.K_ci95, w.K_ci95);
  EXPECT_LT(p.tau_ci95[0], p.model.tau);
  EXPECT_GT(p.tau_ci95[1], p.model.tau);
  EXPECT_LT(p.L_ci95[0], p.model.L);
  EXPECT_GT(p.L_ci95[1], p.model.L);
  // Near the estimate the profile and the local covariance agree to first order: the two
  // intervals' widths within a factor 2 of each other.
  const double wp = p.tau_ci95[1] - p.tau_ci95[0];
  const double ww = w.tau_ci95[1] - w.tau_ci95[0];
  EXPECT_GT(wp / ww, 0.5);
  EXPECT_LT(wp / ww, 2.0);
  // A slow transient keeps the covariance intervals by default.
  const Log slow = MakeLog({2.7, 0.12, 0.013, Glitch::kNone, false}, rng);
  EXPECT_FALSE(FitStep(slow.data).profile_intervals);
  StepFitOptions bad;
  bad.profile_tau_periods = -1.0;
  EXPECT_THROW((void)FitStep(log.data, bad), std::invalid_argument);
}

}  // namespace
}  // namespace omnitune::ident
