// Benchmarks of the first-order step fit (omnitune::ident::FitStep).
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "omnitune/ident/first_order.h"
#include "omnitune/ident/step_fit.h"

namespace {

using omnitune::ident::FirstOrderModel;
using omnitune::ident::StepFitData;

// One segment of n samples at 100 Hz: a fifth before the step (2 -> 3.5 V), K = 2.7 rad/s/V,
// tau = a twelfth of the segment, L = 0.02 s, noise 2 % of the step, encoder quantisation and
// glitches: late reads (0 then 2x, counts conserved) or excess reads (a third doubled).
StepFitData Segment(std::size_t n, bool excess, double tau = 0.0) {
  const double T = 0.01;
  StepFitData d;
  d.step = n / 5;
  d.u_before = 2.0;
  d.u_after = 3.5;
  for (std::size_t k = 0; k < n; ++k) {
    d.t.push_back(static_cast<double>(k) * T);
    d.u.push_back(k < d.step ? d.u_before : d.u_after);
  }
  const FirstOrderModel m{2.7, tau > 0.0 ? tau : static_cast<double>(n) * T / 12.0, 0.02};
  d.y = omnitune::ident::Simulate(m, 2.7 * d.u_before, T, d.u, d.u_before);
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.02 * 2.7 * 1.5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double tick = 2.0 * 3.14159265358979 / 12288 / 0.01;
  for (auto& v : d.y) v = std::round((v + noise(rng)) / tick) * tick;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    if (excess) {
      if (unit(rng) < 0.3) d.y[k] *= 2.0;
    } else if (unit(rng) < 0.05) {
      d.y[k + 1] += d.y[k];
      d.y[k] = 0.0;
      ++k;
    }
  }
  return d;
}

// The timed loop shared by every benchmark below: one whole FitStep per iteration.
void TimeFits(benchmark::State& state, const StepFitData& d, const omnitune::ident::StepFitOptions& o = {}) {
  for (auto _ : state) {
    auto r = omnitune::ident::FitStep(d, o);
    benchmark::DoNotOptimize(r);
  }
}

// One step segment of N samples: K, tau, L, y0 with outlier handling and the
// covariance, late-read glitches (the wheel-motor case).
void BM_FitStep(benchmark::State& state) {
  const StepFitData d = Segment(static_cast<std::size_t>(state.range(0)), false);
  TimeFits(state, d);
}
BENCHMARK(BM_FitStep)->Arg(100)->Arg(300)->Arg(1000)->Unit(benchmark::kMicrosecond);

// BM_FitStep through a ceres::Problem for every pass (StepFitOptions::tiny_solver = false): the
// cost of the Problem/Evaluator layer that the TinySolver default avoids, same numbers.
void BM_FitStepProblem(benchmark::State& state) {
  const StepFitData d = Segment(static_cast<std::size_t>(state.range(0)), false);
  omnitune::ident::StepFitOptions o;
  o.tiny_solver = false;
  TimeFits(state, d, o);
}
BENCHMARK(BM_FitStepProblem)->Arg(300)->Unit(benchmark::kMicrosecond);

// The same with a third of the samples doubled (the body-step case: rejection path).
void BM_FitStepExcessReads(benchmark::State& state) {
  const StepFitData d = Segment(static_cast<std::size_t>(state.range(0)), true);
  TimeFits(state, d);
}
BENCHMARK(BM_FitStepExcessReads)->Arg(100)->Arg(300)->Arg(1000)->Unit(benchmark::kMicrosecond);

// L fixed to zero (the paper's model).
void BM_FitStepDeadTimeZero(benchmark::State& state) {
  const StepFitData d = Segment(static_cast<std::size_t>(state.range(0)), false);
  omnitune::ident::StepFitOptions o;
  o.fit_dead_time = false;
  TimeFits(state, d, o);
}
BENCHMARK(BM_FitStepDeadTimeZero)->Arg(300)->Unit(benchmark::kMicrosecond);

// tau of 3 samples (0.03 s): the intervals of tau and L from the likelihood profile (tau < 5 T);
// BM_FitStepShortTauCovariance is the same fit with the covariance intervals, for the profile's
// cost.
void BM_FitStepShortTau(benchmark::State& state) {
  const StepFitData d = Segment(static_cast<std::size_t>(state.range(0)), false, 0.03);
  TimeFits(state, d);
}
BENCHMARK(BM_FitStepShortTau)->Arg(300)->Unit(benchmark::kMicrosecond);

void BM_FitStepShortTauCovariance(benchmark::State& state) {
  const StepFitData d = Segment(static_cast<std::size_t>(state.range(0)), false, 0.03);
  omnitune::ident::StepFitOptions o;
  o.profile_tau_periods = 0.0;
  TimeFits(state, d, o);
}
BENCHMARK(BM_FitStepShortTauCovariance)->Arg(300)->Unit(benchmark::kMicrosecond);

}  // namespace
