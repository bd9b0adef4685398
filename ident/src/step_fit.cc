#include "omnitune/ident/step_fit.h"
#include "omnitune/common/module.h"
#include "omnitune/common/statistics.h"
#include "step_cost.h"
#include "step_interval.h"

#include <ceres/tiny_solver.h>
#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;

namespace internal {

PassSummary SolveProblem(const StepFitData& data, const DelayedInput& input, double T,
                         const std::vector<std::uint8_t>& keep, double scale, bool cauchy, const Bounds& bounds,
                         const StepFitOptions& options, Params& x) {
  using Entry = void (*)(const StepFitData*, const DelayedInput*, double, const std::vector<std::uint8_t>*, double,
                         bool, const Bounds*, const StepFitOptions*, Params*, PassSummary*);
  // Looked up once (a thread-safe static); the module stays loaded for the process's life.
  static const auto solve = reinterpret_cast<Entry>(common::ModuleSymbol("omnitune_fit", "omnitune_step_fit_problem"));
  PassSummary out;
  solve(&data, &input, T, &keep, scale, cauchy, &bounds, &options, &x, &out);
  return out;
}

}  // namespace internal

namespace {

using internal::Bounds;
using internal::DelayedInput;
using internal::FunctionTolerance;
using internal::kGradientTolerance;
using internal::ParameterTolerance;
using internal::Params;
using internal::PassSummary;
using internal::SolveProblem;
using internal::StepCost;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using common::kZ95;
// RMS of a standard normal truncated at +/- 3.5 (the default band): sigma = RMS / this.
constexpr double kTruncatedRms = 0.9935;
// RMS of a standard normal truncated at +/- 3.
constexpr double kTruncatedRms3 = 0.9866;

[[noreturn]] void Bad(const std::string& field, double value, const std::string& constraint) {
  throw std::invalid_argument("StepFitOptions." + field + " = " + std::to_string(value) +
                              ": expected " + constraint);
}

// The same pass as a function for ceres::TinySolver, Ceres' dense Levenberg-Marquardt without
// the Problem/Evaluator layer (per-iteration bookkeeping, validity checks and the Jacobian copy
// were about a third of a fit). TinySolver follows the same trust-region rule as Ceres' LM
// (radius 1e4, Nielsen's update, Marquardt diagonal clamped to [1e-6, 1e32]; its Jacobi scaling
// leaves a Marquardt step unchanged) and the same step-size stop. Two of Ceres' rules it lacks
// are supplied by the function:
// - the relative function tolerance (TinySolver's is absolute): a trial point whose cost differs
//   from the current one by at most tol x cost reports the current residuals, which TinySolver
//   reads as no change and stops on without taking the step, as Ceres does;
// - bounds: Ceres projects a step that leaves the box onto it, which TinySolver cannot do. A
//   trial point outside the box ends the pass the same way, marked, and the caller solves it
//   again through the Problem from the same start (on the real logs: fits that end at L = 0).
//
// TinySolver forms J^T J and J^T r from the Jacobian it is given. The function gives it
// kParams + 1 residuals that carry the same three figures as the samples' (the J^T J, the J^T r
// and the cost), summed in the pass over the samples: with J^T J = P^T L D L^T P (pivoted
// LDL^T), the rows F = D^(1/2) L^T P, the residuals F^-T J^T r, and a last row of zeros whose
// residual holds the rest of the cost. No m x kParams Jacobian is stored, scaled or multiplied.
template <int kParams>
class TinyStepFunction {
 public:
  using Scalar = double;
  enum { NUM_RESIDUALS = kParams + 1, NUM_PARAMETERS = kParams };

  TinyStepFunction(const StepCost& cost, int residuals, const Bounds& bounds, double L_fixed, double ftol)
      : cost_(cost), bounds_(bounds), L_fixed_(L_fixed), ftol_(ftol), samples_(static_cast<std::size_t>(residuals)) {}

  /// A trial point left the box: the pass is not Ceres' and must be redone.
  [[nodiscard]] bool LeftTheBox() const { return left_box_; }
  /// A Jacobian evaluation failed. TinySolver does not look at that (it would go on from the
  /// previous point's normal equations), so the pass must be redone.
  [[nodiscard]] bool Failed() const { return failed_; }
  /// The samples' cost, 0.5 r^T r, at TinySolver's current point: where a converged pass ends
  /// (TinySolver's own figure is the equivalent residuals' squared norm, equal up to rounding).
  [[nodiscard]] double CurrentCost() const { return current_cost_; }

  // Residuals and (J not null) the column-major (kParams + 1) x kParams Jacobian.
  bool operator()(const double* z, double* r, double* J) const {
    const bool inside = z[1] >= bounds_.tau_min && z[1] <= bounds_.tau_max &&
                        (kParams == 3 || (z[kParams - 1] >= 0.0 && z[kParams - 1] <= bounds_.L_max));
    if (J == nullptr && have_current_ && (left_box_ || !inside)) {
      left_box_ = true;
      std::copy(current_, current_ + kRows, r);
      return true;
    }
    if (!inside) return false;
    const double L = kParams == 4 ? z[kParams - 1] : L_fixed_;
    if (J == nullptr) {
      // TinySolver reads a trial's residuals whatever this returns: a failed or non-finite
      // trial must show an infinite or NaN cost, so that the step is rejected.
      std::fill(r, r + kParams, 0.0);
      r[kParams] = std::numeric_limits<double>::infinity();
      if (!cost_.EvaluateAt(z, L, samples_.data(), nullptr, 1, 0, nullptr)) return false;
      double ss = 0.0;
      for (const double e : samples_) ss += e * e;
      r[kParams] = std::sqrt(ss);
      const double cost = 0.5 * ss;
      if (!std::isfinite(cost)) return false;
      if (have_current_ && std::abs(current_cost_ - cost) <= ftol_ * current_cost_) {
        std::copy(current_, current_ + kRows, r);
      }
      return true;
    }
    StepCost::NormalEquations ne{};
    if (!cost_.NormalEquationsAt(z, L, kParams == 4, ne) || !std::isfinite(0.5 * ne.rr) || !Compress(ne, r, J)) {
      failed_ = true;
      return false;
    }
    std::copy(r, r + kRows, current_);
    current_cost_ = 0.5 * ne.rr;
    have_current_ = true;
    return true;
  }

 private:
  static constexpr int kRows = kParams + 1;
  using Square = Eigen::Matrix<double, kParams, kParams>;
  using Vector = Eigen::Matrix<double, kParams, 1>;

  // The kRows residuals and Jacobian rows that stand for the samples' (see above).
  static bool Compress(const StepCost::NormalEquations& ne, double* r, double* J) {
    Square A;
    Vector b;
    for (int i = 0; i < kParams; ++i) {
      b(i) = ne.g[i];
      for (int j = i; j < kParams; ++j) A(i, j) = A(j, i) = ne.h[4 * i + j];
    }
    if (!A.allFinite() || !b.allFinite()) return false;
    const Eigen::LDLT<Square> ldlt(A);
    if (ldlt.info() != Eigen::Success) return false;
    const Vector root = ldlt.vectorD().cwiseMax(0.0).cwiseSqrt();
    const Square P = ldlt.transpositionsP() * Square::Identity();
    const Square F = root.asDiagonal() * Square(ldlt.matrixU()) * P;
    const Vector w = ldlt.matrixL().solve(ldlt.transpositionsP() * b);
    double explained = 0.0;
    for (int i = 0; i < kParams; ++i) {
      r[i] = root(i) > 0.0 ? w(i) / root(i) : 0.0;
      explained += r[i] * r[i];
    }
    r[kParams] = std::sqrt(std::max(ne.rr - explained, 0.0));
    for (int c = 0; c < kParams; ++c) {
      for (int i = 0; i < kParams; ++i) J[c * kRows + i] = F(i, c);
      J[c * kRows + kParams] = 0.0;
    }
    return true;
  }

  const StepCost& cost_;
  Bounds bounds_;
  double L_fixed_;
  double ftol_;
  mutable std::vector<double> samples_;  // a trial point's residuals
  // Residuals and cost at TinySolver's current point (its last Jacobian evaluation).
  mutable double current_[static_cast<std::size_t>(kRows)] = {};
  mutable double current_cost_ = 0.0;
  mutable bool have_current_ = false;
  mutable bool left_box_ = false;
  mutable bool failed_ = false;
};

// TinySolver::Solve leaves its cost unset when the first evaluation fails (its gradient norm
// stays -1, and the pass falls back); GCC's flow analysis flags that inside the Ceres header.
#if !defined(__clang__)  // the warning group is GCC's; clang warns about an unknown group
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
// One pass with TinySolver from x. Returns nullopt when the Problem must do it: a step left the
// box, a failed first evaluation, or no convergence within the iterations.
template <int kParams>
std::optional<PassSummary> SolveTiny(const StepCost& cost, int m, bool cauchy, const Bounds& bounds,
                                     const StepFitOptions& options, Params& x) {
  using Solver = ceres::TinySolver<TinyStepFunction<kParams>>;
  const TinyStepFunction<kParams> f(cost, m, bounds, x.l[0], FunctionTolerance(cauchy));
  Solver solver;
  solver.options.max_num_iterations = options.max_iterations + 1;  // its loop counts from 1
  // Only an unchanged cost (the function's relative rule, above) stops on the cost change.
  solver.options.function_tolerance = std::numeric_limits<double>::denorm_min();
  solver.options.parameter_tolerance = ParameterTolerance(cauchy);
  solver.options.gradient_tolerance = kGradientTolerance;
  solver.options.cost_threshold = 0.0;  // Ceres has no absolute cost stop
  typename Solver::Parameters z;
  z << x.p[0], x.p[1], x.p[2];
  if constexpr (kParams == 4) z(3) = x.l[0];
  const auto& summary = solver.Solve(f, &z);
  if (f.LeftTheBox() || f.Failed() || summary.status == Solver::HIT_MAX_ITERATIONS || summary.gradient_max_norm < 0.0 ||
      !std::isfinite(summary.final_cost) || !z.allFinite()) {
    return std::nullopt;
  }
  x.p[0] = z(0);
  x.p[1] = z(1);
  x.p[2] = z(2);
  if constexpr (kParams == 4) x.l[0] = z(3);
  PassSummary out;
  out.converged = true;
  out.iterations = summary.iterations;
  out.final_cost = f.CurrentCost();  // the point of the last Jacobian evaluation, where it stopped
  out.message = "converged (TinySolver)";
  return out;
}
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif

// One solve from x: TinySolver with the analytic cost, the Problem for automatic
// differentiation (the cross-check) or when TinySolver leaves the answer to it.
PassSummary Solve(const StepFitData& data, const DelayedInput& input, double T,
                  const std::vector<std::uint8_t>& keep, double scale, bool cauchy, const Bounds& bounds,
                  const StepFitOptions& options, Params& x) {
  if (options.tiny_solver && !options.autodiff) {
    std::size_t m = data.y.size();
    if (!keep.empty()) m = static_cast<std::size_t>(std::count(keep.begin(), keep.end(), std::uint8_t{1}));
    const StepCost cost(data, input, T, keep, scale, cauchy, static_cast<int>(m));
    Params trial = x;
    const std::optional<PassSummary> tiny = options.fit_dead_time
                                                ? SolveTiny<4>(cost, static_cast<int>(m), cauchy, bounds, options, trial)
                                                : SolveTiny<3>(cost, static_cast<int>(m), cauchy, bounds, options, trial);
    if (tiny) {
      x = trial;
      return *tiny;
    }
  }
  PassSummary out = SolveProblem(data, input, T, keep, scale, cauchy, bounds, options, x);
  out.problem = true;
  return out;
}

std::vector<double> Model(const StepFitData& data, double T, const Params& x) {
  std::vector<double> y(data.u.size());
  SimulateFirstOrder(x.p[0], x.p[1], x.l[0], x.p[2], T, data.u, data.u_before, data.u.size(),
                     [&y](std::size_t k, double v) { y[k] = v; });
  return y;
}

// Running median of width 5 at i (clipped to [b, e)), for the initial guess only.
double Smoothed(const std::vector<double>& v, std::size_t b, std::size_t e, std::size_t i) {
  const std::size_t lo = i >= b + 2 ? i - 2 : b;
  const std::size_t hi = std::min(e, i + 3);
  std::array<double, 5> w{};
  std::size_t m = 0;
  for (std::size_t k = lo; k < hi; ++k) w[m++] = v[k];
  std::sort(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(m));
  return m % 2 == 1 ? w[m / 2] : 0.5 * (w[m / 2 - 1] + w[m / 2]);
}

std::string Format(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

const char* ToString(GlitchModel model) noexcept {
  switch (model) {
    case GlitchModel::kAuto: return "auto";
    case GlitchModel::kConserve: return "conserve";
    case GlitchModel::kReject: return "reject";
  }
  return "?";
}

std::optional<GlitchModel> ParseGlitchModel(const std::string& text) noexcept {
  if (text == "auto") return GlitchModel::kAuto;
  if (text == "conserve") return GlitchModel::kConserve;
  if (text == "reject") return GlitchModel::kReject;
  return std::nullopt;
}

const char* ToString(StepFitStatus status) noexcept {
  switch (status) {
    case StepFitStatus::kOk: return "ok";
    case StepFitStatus::kNoResponse: return "no response";
    case StepFitStatus::kTooFew: return "too few samples";
    case StepFitStatus::kNotConverged: return "not converged";
  }
  return "?";
}

void StepFitOptions::Validate() const {
  if (!(dead_time_max > 0.0) || !std::isfinite(dead_time_max)) Bad("dead_time_max", dead_time_max, "> 0 [s]");
  if (!(tau_min_periods > 0.0) || !std::isfinite(tau_min_periods)) Bad("tau_min_periods", tau_min_periods, "> 0");
  if (!(tau_max_factor > 0.0) || !std::isfinite(tau_max_factor)) Bad("tau_max_factor", tau_max_factor, "> 0");
  if (!(pre_window >= 0.0) || !std::isfinite(pre_window)) Bad("pre_window", pre_window, ">= 0 [s]");
  if (!(outlier_threshold > 1.0) || !std::isfinite(outlier_threshold)) Bad("outlier_threshold", outlier_threshold, "> 1");
  if (!(excess_tolerance > 0.0) || !std::isfinite(excess_tolerance)) Bad("excess_tolerance", excess_tolerance, "> 0");
  if (max_iterations < 1) Bad("max_iterations", max_iterations, ">= 1");
  if (!(min_fit_percent < 100.0)) Bad("min_fit_percent", min_fit_percent, "< 100");
  if (!(max_residual_ratio >= 1.0)) Bad("max_residual_ratio", max_residual_ratio, ">= 1");
  if (!(min_step_snr >= 0.0) || !std::isfinite(min_step_snr)) Bad("min_step_snr", min_step_snr, ">= 0");
  if (!(min_tau_periods >= 0.0) || !std::isfinite(min_tau_periods)) Bad("min_tau_periods", min_tau_periods, ">= 0");
  if (!(settle_taus >= 0.0) || !std::isfinite(settle_taus)) Bad("settle_taus", settle_taus, ">= 0");
  if (!(max_outlier_fraction > 0.0 && max_outlier_fraction <= 1.0)) Bad("max_outlier_fraction", max_outlier_fraction, "in (0, 1]");
  if (!(still_fraction >= 0.0 && still_fraction < 1.0)) Bad("still_fraction", still_fraction, "in [0, 1)");
  if (!(profile_tau_periods >= 0.0)) Bad("profile_tau_periods", profile_tau_periods, ">= 0 (infinity: always)");
}

StepFitData MakeStepFitData(const std::vector<double>& t, const std::vector<double>& u,
                            const std::vector<double>& y, const StepSegment& segment, double pre_window) {
  if (t.size() != u.size() || t.size() != y.size() || segment.end > t.size() ||
      segment.begin >= segment.end || segment.level_begin > segment.begin) {
    throw std::invalid_argument("MakeStepFitData: segment [" + std::to_string(segment.begin) + ", " +
                                std::to_string(segment.end) + ") does not fit a log of " +
                                std::to_string(t.size()) + " samples");
  }
  const std::size_t half = segment.level_begin + (segment.begin - segment.level_begin + 1) / 2;
  std::size_t first = segment.begin;
  while (first > half && t[segment.begin] - t[first - 1] <= pre_window + 1e-9) --first;
  StepFitData d;
  const auto b = static_cast<std::ptrdiff_t>(first);
  const auto e = static_cast<std::ptrdiff_t>(segment.end);
  d.t.assign(t.begin() + b, t.begin() + e);
  d.u.assign(u.begin() + b, u.begin() + e);
  d.y.assign(y.begin() + b, y.begin() + e);
  d.step = segment.begin - first;
  d.u_before = segment.u_before;
  d.u_after = segment.u_after;
  return d;
}

StepFitResult FitStep(const StepFitData& data, const StepFitOptions& options) {
  options.Validate();
  const std::size_t n = data.t.size();
  if (data.u.size() != n || data.y.size() != n || data.step >= std::max<std::size_t>(n, 1)) {
    throw std::invalid_argument("FitStep: t, u, y must have equal lengths and the step index must lie inside them");
  }
  StepFitResult res;
  res.model = {kNaN, kNaN, kNaN};
  res.K_ci95 = res.tau_ci95 = res.L_ci95 = {kNaN, kNaN};
  res.covariance.fill(kNaN);
  res.samples = n;
  const std::size_t s = data.step;
  const double du = data.u_after - data.u_before;
  if (n - s < 5 || !(std::abs(du) > 0.0)) {
    res.status = StepFitStatus::kTooFew;
    res.message = n - s < 5 ? "fewer than 5 samples after the step" : "the input does not change";
    res.reason = res.message;
    return res;
  }
  // Sample period and segment duration.
  std::vector<double> dts;
  for (std::size_t k = 1; k < n; ++k) dts.push_back(data.t[k] - data.t[k - 1]);
  const double T = Median(dts);
  res.sample_period = T;
  const double duration = data.t[n - 1] - data.t[s] + T;

  // 1. Initial guess from the data: the levels before and at the end of the segment.
  const std::size_t tail_len = std::max<std::size_t>(5, (n - s) * 3 / 10);
  const std::vector<double> tail(data.y.end() - static_cast<std::ptrdiff_t>(std::min(tail_len, n - s)), data.y.end());
  const ClusterEstimate fin = ClusterLevel(tail);
  const std::vector<double> pre =
      s >= 5 ? std::vector<double>(data.y.begin(), data.y.begin() + static_cast<std::ptrdiff_t>(s))
             : std::vector<double>(data.y.begin() + static_cast<std::ptrdiff_t>(s),
                                   data.y.begin() + static_cast<std::ptrdiff_t>(s + 3));
  const ClusterEstimate start = ClusterLevel(pre);
  const double y_final = fin.level;
  const double y_start = start.level;
  double sigma0 = std::max(fin.sigma, s >= 5 ? start.sigma : 0.0);
  const double dy = y_final - y_start;
  const double still = std::max(3.0 * sigma0, options.still_fraction * data.output_scale);
  // (sigma0 is floored below, after this test, so an exactly flat output still counts as still.)
  if (std::abs(dy) <= still) {
    res.status = StepFitStatus::kNoResponse;
    res.message = "output does not move (change " + Format(dy) + " within " + Format(still) + ")";
    res.reason = "output does not move (inside the dead zone)";
    return res;
  }
  // Floor: quantised (or noise-free) data give a zero cluster deviation.
  const double tiny = 1e-9 * std::max(1.0, std::abs(y_final) + std::abs(y_start));
  double quantum = std::numeric_limits<double>::infinity();
  {
    std::vector<double> sorted = tail;
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t k = 1; k < sorted.size(); ++k) {
      const double gap = sorted[k] - sorted[k - 1];
      if (gap > 1e-9 * (std::abs(sorted[k]) + 1e-300)) quantum = std::min(quantum, gap);
    }
    if (!std::isfinite(quantum)) quantum = 0.0;
  }
  sigma0 = std::max({sigma0, 0.01 * std::abs(dy), 0.5 * quantum, tiny});
  const Bounds bounds{options.tau_min_periods * T, std::max(options.tau_max_factor * duration, 10.0 * T),
                      std::min(options.dead_time_max, 0.5 * duration)};
  double t10 = kNaN;
  double t63 = kNaN;
  {
    for (std::size_t k = 0; s + k < n; ++k) {
      const double p = (Smoothed(data.y, s, n, s + k) - y_start) / dy;
      const double tk = data.t[s + k] - data.t[s];
      if (std::isnan(t10) && p >= 0.1) t10 = tk;
      if (std::isnan(t63) && p >= 0.632) {
        t63 = tk;
        break;
      }
    }
  }
  if (std::isnan(t63)) t63 = 0.3 * duration;
  if (std::isnan(t10)) t10 = 0.0;
  Params x{};
  double tau0 = t63;
  double L0 = 0.0;
  if (options.fit_dead_time) {
    tau0 = (t63 - t10) / (1.0 - 0.1054);
    L0 = std::clamp(t10 - 0.1054 * tau0, 0.0, 0.9 * bounds.L_max);
  }
  tau0 = std::clamp(tau0, 1.5 * bounds.tau_min, 0.9 * bounds.tau_max);
  const DelayedInput input(data.u, data.u_before);
  // The crossings of glitched data can be far off: keep the best of them and a coarse grid
  // of tau (and L) by a truncated quadratic cost (a cheap redescending stand-in for the
  // Cauchy cost), so the mode-seeking pass starts in the right basin.
  {
    const double inv = 1.0 / (1.5 * std::max(sigma0, 1e-4 * std::abs(dy)));
    // The recursion of SimulateFirstOrder for a batch of candidates at once (independent
    // recursions side by side keep the processor's pipelines full), abandoned once every one
    // of them costs more than the best so far. The choice is the one of a candidate-by-candidate
    // scan: a candidate is kept only if its complete cost is below the best before it, and a
    // candidate abandoned here already costs at least the best at the start of its batch.
    const double K0 = dy / du;
    constexpr std::size_t kBatch = 4;
    constexpr std::size_t kCheckEvery = 16;
    struct Candidate {
      double tau, L;
    };
    // Every candidate's state stays exactly zero up to the first sample whose input differs
    // from the level before the step, so the samples before it add the same to every cost:
    // they are left out. The scaled data, (y - y_start) / (1.5 sigma), are shared by all.
    const double* input0 = input.Origin();
    std::size_t first_move = 0;
    while (first_move < n && input0[first_move] == 0.0) ++first_move;
    std::vector<double> scaled(n);
    for (std::size_t k = 0; k < n; ++k) scaled[k] = (data.y[k] - y_start) * inv;
    const double gain = K0 * inv;
    // Two candidates per vector (GCC and clang vector extensions; SSE2 on x86-64): the two
    // sub-steps of the exact discretisation folded into one, x' = A x + c1 u1 + c2 u2.
    using V2 = double __attribute__((vector_size(16)));
    constexpr std::size_t kVectors = kBatch / 2;
    const auto robust_costs = [&](const Candidate* cand, std::size_t m, double bound, double* c) {
      V2 a[kVectors], w1[kVectors], w2[kVectors], state[kVectors], cost[kVectors], previous[kVectors];
      const double* v2[kBatch];
      for (std::size_t i = 0; i < kBatch; ++i) {
        // Unused lanes repeat the first candidate (their cost is not read).
        const Candidate& cd = cand[i < m ? i : 0];
        const double delay = cd.L / T;
        const double whole = std::floor(delay);
        const double f = delay - whole;
        const std::ptrdiff_t D = input.Clip(static_cast<std::ptrdiff_t>(std::max(0.0, std::min(whole, 1e9))));
        const double a1 = std::exp(-f * T / cd.tau);
        const double a2 = std::exp(-(1.0 - f) * T / cd.tau);
        const std::size_t j = i / 2, lane = i % 2;  // candidate i is lane i % 2 of vector i / 2
        a[j][lane] = a1 * a2;
        w1[j][lane] = a2 * (1.0 - a1);
        w2[j][lane] = 1.0 - a2;
        v2[i] = input0 - D;  // v2[i][k] = input(k - D); input(k - D - 1) is the previous one
        previous[j][lane] = v2[i][static_cast<std::ptrdiff_t>(first_move) - 1];
        state[j][lane] = 0.0;
        cost[j][lane] = 0.0;
      }
      const V2 cap{9.0, 9.0};
      const V2 g{gain, gain};
      const auto lanes = [&] {
        for (std::size_t i = 0; i < kBatch; ++i) c[i] = cost[i / 2][i % 2];
      };
      for (std::size_t k0 = first_move; k0 < n; k0 += kCheckEvery) {
        const std::size_t k1 = std::min(n, k0 + kCheckEvery);
        for (std::size_t k = k0; k < k1; ++k) {
          const V2 yk{scaled[k], scaled[k]};
          for (std::size_t j = 0; j < kVectors; ++j) {
            const V2 e = yk - g * state[j];
            const V2 e2 = e * e;
            cost[j] += cap < e2 ? cap : e2;  // std::min(e2, 9)
            const V2 current{v2[2 * j][k], v2[2 * j + 1][k]};
            state[j] = a[j] * state[j] + (w1[j] * previous[j] + w2[j] * current);
            previous[j] = current;
          }
        }
        lanes();
        bool all_above = true;
        for (std::size_t i = 0; i < m; ++i) all_above = all_above && c[i] >= bound;
        if (all_above) return;
      }
      lanes();
    };
    double best = 0.0;
    {
      const Candidate first{tau0, L0};
      double c[kBatch];
      robust_costs(&first, 1, std::numeric_limits<double>::infinity(), c);
      best = c[0];
    }
    const double lo = std::max(2.0 * bounds.tau_min, T);
    const double hi = std::max(lo * 1.01, std::min(0.5 * bounds.tau_max, duration / 3.0));
    constexpr int kTau = 12;
    // Several dead times per tau (a multi-start over L): the tau/L trade-off of a short
    // transient has more than one basin, the grid picks the global one.
    const double Ls[] = {0.0, 1.0 * T, 2.0 * T, 3.0 * T, 5.0 * T, 8.0 * T};
    std::vector<Candidate> grid;
    grid.reserve(kTau * std::size(Ls));
    for (int i = 0; i < kTau; ++i) {
      const double tau = lo * std::pow(hi / lo, static_cast<double>(i) / (kTau - 1));
      for (double L : Ls) {
        if (L > 0.0 && (!options.fit_dead_time || L > 0.9 * bounds.L_max)) continue;
        grid.push_back({tau, L});
      }
    }
    for (std::size_t b = 0; b < grid.size(); b += kBatch) {
      const std::size_t m = std::min(kBatch, grid.size() - b);
      double c[kBatch];
      robust_costs(grid.data() + b, m, best, c);
      for (std::size_t i = 0; i < m; ++i) {
        if (c[i] < best) {
          best = c[i];
          tau0 = grid[b + i].tau;
          L0 = grid[b + i].L;
        }
      }
    }
  }
  x.p[0] = dy / du;
  x.p[1] = tau0;
  x.p[2] = y_start;
  x.l[0] = L0;

  // 2. Mode-seeking pass over all samples (Cauchy loss at 1.5 noise deviations).
  const std::vector<std::uint8_t> all;
  PassSummary summary = Solve(data, input, T, all, 1.5 * sigma0, true, bounds, options, x);
  res.iterations += summary.iterations;
  res.problem_passes += summary.problem ? 1 : 0;
  // Glitch model: conserved counts leave the mean residual of the mode-seeking model near zero
  // (a short read cancels a long one), excess reads push it up by the doubled fraction.
  {
    const std::vector<double> yh = Model(data, T, x);
    double sum_r = 0.0;
    double sum_y = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      sum_r += (data.y[k] - yh[k]) * (yh[k] >= 0.0 ? 1.0 : -1.0);
      sum_y += std::abs(yh[k]);
    }
    res.excess = sum_r / std::max(sum_y, static_cast<double>(n) * std::abs(dy));
  }
  res.glitches = options.glitches;
  if (res.glitches == GlitchModel::kAuto) {
    res.glitches = res.excess > options.excess_tolerance ? GlitchModel::kReject : GlitchModel::kConserve;
  }

  // 3. Least squares: on all samples when counts are conserved, else on the samples within
  //    the band of the current model, repeated until the kept set settles.
  std::vector<std::uint8_t> keep(n, 1);
  // The last least-squares problem, for the covariance: its data and kept samples.
  const StepFitData* cov_data = nullptr;
  std::vector<std::uint8_t> cov_keep;
  double sigma = sigma0;
  if (res.glitches == GlitchModel::kReject) {
    // The deviation of the samples within 3 cluster deviations of the mode-seeking model (once:
    // growing it further would let near glitch clusters, 1.2x and 1.33x in vn, into the band),
    // a second mode-seeking pass at that scale, then the band of kept samples. The estimate is
    // the redescending one: a least-squares refit on the band would be pulled by the skewed
    // edge of the band (glitch clusters lie on one side), by 2-4 % on the 5DPO body logs.
    for (int pass = 0; pass < 2; ++pass) {
      const std::vector<double> yh = Model(data, T, x);
      std::vector<double> absr(n);
      for (std::size_t k = 0; k < n; ++k) absr[k] = std::abs(data.y[k] - yh[k]);
      if (pass == 0) {
        double ss = 0.0;
        double cnt = 0.0;
        for (std::size_t k = 0; k < n; ++k) {
          if (absr[k] > 3.0 * sigma0) continue;
          ss += absr[k] * absr[k];
          cnt += 1.0;
        }
        if (cnt >= 4.0) sigma = std::max(sigma0, std::sqrt(ss / cnt) / kTruncatedRms3);
        summary = Solve(data, input, T, all, 1.5 * std::max(sigma, quantum), true, bounds, options, x);
        res.iterations += summary.iterations;
        res.problem_passes += summary.problem ? 1 : 0;
        continue;
      }
      for (std::size_t k = 0; k < n; ++k) keep[k] = absr[k] <= options.outlier_threshold * sigma ? 1 : 0;
      const auto kept = static_cast<std::size_t>(std::count(keep.begin(), keep.end(), std::uint8_t{1}));
      if (kept >= 8) {
        cov_data = &data;
        cov_keep = keep;
      }
    }
  }
  // With conserved counts: the deviation of the samples within the band of the mode-seeking
  // model (grown until consistent with the band), then late-read pairs merged: two samples off
  // the band, of opposite sign, at most two apart, whose residuals cancel (a 0 next to a 2x)
  // are replaced by their mean. Every sample is kept: least squares is then unbiased.
  StepFitData work = data;
  std::vector<std::uint8_t> good = keep;
  if (res.glitches == GlitchModel::kConserve || cov_data == nullptr) {
    const std::vector<double> yh = Model(data, T, x);
    std::vector<double> r(n);
    std::vector<double> absr(n);
    for (std::size_t k = 0; k < n; ++k) {
      r[k] = data.y[k] - yh[k];
      absr[k] = std::abs(r[k]);
    }
    double sg = sigma0;
    for (int it = 0; it < 8; ++it) {
      double ss = 0.0;
      double cnt = 0.0;
      const double limit = options.outlier_threshold * sg;
      for (std::size_t k = 0; k < n; ++k) {
        // Without a branch: which samples are in is data, not a pattern (adding zeros is exact).
        const bool in = !(absr[k] > limit);
        ss += in ? absr[k] * absr[k] : 0.0;
        cnt += in ? 1.0 : 0.0;
      }
      if (cnt < 4.0) break;
      const double next = std::max(std::sqrt(ss / cnt) / kTruncatedRms, tiny);
      if (next == sg) break;  // a fixed point: the remaining passes would repeat it
      sg = next;
    }
    const double band = options.outlier_threshold * sg;
    for (std::size_t k = 0; k < n; ++k) good[k] = absr[k] <= band ? 1 : 0;
    for (std::size_t k = 0; k + 1 < n; ++k) {
      if (good[k] != 0) continue;
      for (std::size_t j = k + 1; j <= std::min(n - 1, k + 2); ++j) {
        if (good[j] != 0 || (r[k] > 0.0) == (r[j] > 0.0) || std::abs(r[k] + r[j]) > band) continue;
        work.y[k] = work.y[j] = 0.5 * (data.y[k] + data.y[j]);
        good[k] = good[j] = 1;
        ++res.merged;
        break;
      }
    }
    std::fill(keep.begin(), keep.end(), std::uint8_t{1});
    sigma = sg;
    summary = Solve(work, input, T, all, sigma, false, bounds, options, x);  // all kept: no mask
    cov_data = &work;
    cov_keep = keep;
    res.iterations += summary.iterations;
    res.problem_passes += summary.problem ? 1 : 0;
  }

  res.model = {x.p[0], x.p[1], x.l[0]};
  res.y0 = x.p[2];
  res.cost = summary.final_cost;
  res.y_hat = Model(work, T, x);
  res.inlier = good;
  res.status = summary.converged ? StepFitStatus::kOk : StepFitStatus::kNotConverged;
  res.message = summary.message;
  res.outliers = n - static_cast<std::size_t>(std::count(good.begin(), good.end(), std::uint8_t{1}));

  // Quality over the kept samples from the step on.
  {
    double se = 0.0;
    double sa = 0.0;
    double mean = 0.0;
    double cnt = 0.0;
    for (std::size_t k = s; k < n; ++k) {
      if (good[k] == 0) continue;
      mean += work.y[k];
      cnt += 1.0;
    }
    mean /= std::max(cnt, 1.0);
    double sv = 0.0;
    double ssr_all = 0.0;
    double cnt_all = 0.0;
    double ssr_fit = 0.0;
    double cnt_fit = 0.0;
    // With conserved counts the glitch pairs cancel within a sample or two, so they add far
    // less to the parameters' variance than their share of the residuals: the variance comes
    // from the samples within the band.
    const std::vector<std::uint8_t>& basis = res.glitches == GlitchModel::kConserve ? good : keep;
    double cnt_basis = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      if (keep[k] != 0) cnt_fit += 1.0;
      if (basis[k] == 0) continue;
      const double e = (work.y[k] - res.y_hat[k]) / sigma;
      ssr_fit += e * e;
      cnt_basis += 1.0;
    }
    ssr_fit *= cnt_fit / std::max(cnt_basis, 1.0);
    for (std::size_t k = 0; k < n; ++k) {
      if (good[k] == 0) continue;
      const double e = work.y[k] - res.y_hat[k];
      ssr_all += e * e;
      cnt_all += 1.0;
      if (k < s) continue;
      se += e * e;
      sa += std::abs(e);
      sv += (work.y[k] - mean) * (work.y[k] - mean);
    }
    res.fit_percent = sv > 0.0 ? 100.0 * (1.0 - std::sqrt(se / sv)) : 0.0;
    const double step = std::abs(res.model.K * du);
    const double final_level = std::abs(res.y0 + res.model.K * du);
    res.mae_percent = step > 0.0 ? 100.0 * sa / std::max(cnt, 1.0) / step : kNaN;
    res.mae_ss_percent = final_level > 0.0 ? 100.0 * sa / std::max(cnt, 1.0) / final_level : kNaN;
    res.noise_sigma = std::sqrt(ssr_all / std::max(cnt_all, 1.0));
    // The holds (before the step, and after L + 4 tau) against the transient between: the
    // same kept samples, the same model, so a model that fits leaves a ratio about 1.
    {
      double ss_hold = 0.0, n_hold = 0.0, ss_tr = 0.0, n_tr = 0.0;
      const double settled = res.model.L + options.settle_taus * res.model.tau;
      for (std::size_t k = 0; k < n; ++k) {
        if (good[k] == 0) continue;
        const double e = work.y[k] - res.y_hat[k];
        if (k < s || data.t[k] - data.t[s] > settled) {
          ss_hold += e * e;
          n_hold += 1.0;
        } else {
          ss_tr += e * e;
          n_tr += 1.0;
        }
      }
      // Floor: 1 % of the step, so that on clean (simulated) data a model error within 2 % of
      // the step is not called a poor fit.
      const double floor = std::max(0.01 * std::abs(res.model.K * du), tiny);
      res.hold_sigma = n_hold >= 3.0 ? std::max(std::sqrt(ss_hold / n_hold), floor) : std::max(sigma0, floor);
      res.residual_ratio = n_tr >= 3.0 ? std::sqrt(ss_tr / n_tr) / res.hold_sigma : kNaN;
      res.step_snr = std::abs(res.model.K * du) / res.hold_sigma;
    }

    // Covariance of the last least-squares fit, scaled by its residual variance.
    const double p = options.fit_dead_time ? 4.0 : 3.0;
    const double s2 = ssr_fit / std::max(cnt_fit - p, 1.0);  // residuals were divided by sigma
    // (J^T J)^+ of the last least-squares problem at the estimate, from the analytic Jacobian
    // (eigenvalues below 1e-14 of the largest dropped, as ceres::Covariance's DENSE_SVD does).
    if (cov_data != nullptr) {
      const auto m = static_cast<std::size_t>(std::count(cov_keep.begin(), cov_keep.end(), std::uint8_t{1}));
      const StepCost cost(*cov_data, input, T, cov_keep, sigma, false, static_cast<int>(m));
      std::vector<double> r(m), jp(3 * m), jl(m);
      // Row-major as Ceres' blocks: 3 entries per residual for {K, tau, y0}, one for L.
      (void)cost.EvaluateAt(x.p, x.l[0], r.data(), jp.data(), 3, 1, jl.data());
      const int np = options.fit_dead_time ? 4 : 3;
      Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
      for (std::size_t k = 0; k < m; ++k) {
        const double g[4] = {jp[3 * k], jp[3 * k + 1], jp[3 * k + 2], jl[k]};
        for (int i = 0; i < np; ++i) {
          for (int j = 0; j < np; ++j) H(i, j) += g[i] * g[j];
        }
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H.topLeftCorner(np, np));
      const Eigen::VectorXd ev = eig.eigenvalues();
      const double top = ev.maxCoeff();
      Eigen::VectorXd inv = Eigen::VectorXd::Zero(np);
      for (int i = 0; i < np; ++i) inv(i) = ev(i) > 1e-14 * top && top > 0.0 ? 1.0 / ev(i) : 0.0;
      const Eigen::MatrixXd C = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose() * s2;
      if (top > 0.0 && C.allFinite()) {
        // (K, tau, L) out of (K, tau, y0, L).
        const int idx[3] = {0, 1, 3};
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) {
            res.covariance[static_cast<std::size_t>(3 * i + j)] =
                (idx[i] < np && idx[j] < np) ? C(idx[i], idx[j]) : 0.0;
          }
        }
        const double seK = std::sqrt(std::max(res.covariance[0], 0.0));
        const double seT = std::sqrt(std::max(res.covariance[4], 0.0));
        res.K_ci95 = {res.model.K - kZ95 * seK, res.model.K + kZ95 * seK};
        res.tau_ci95 = {res.model.tau - kZ95 * seT, res.model.tau + kZ95 * seT};
        if (options.fit_dead_time) {
          const double seL = std::sqrt(std::max(res.covariance[8], 0.0));
          res.L_ci95 = {std::max(0.0, res.model.L - kZ95 * seL), res.model.L + kZ95 * seL};
        } else {
          res.L_ci95 = {0.0, 0.0};
        }
        // A transient of few samples: the tau/L trade-off makes the local (linearised) interval
        // unreliable; the likelihood profile follows the actual cost (step_interval.h).
        if (res.model.tau < options.profile_tau_periods * T) {
          internal::ProfileInput pin;
          pin.u = &cov_data->u;
          pin.y = &cov_data->y;
          pin.keep = &cov_keep;
          pin.u_before = cov_data->u_before;
          pin.T = T;
          pin.tau = res.model.tau;
          pin.L = res.model.L;
          pin.tau_min = bounds.tau_min;
          pin.tau_max = bounds.tau_max;
          pin.L_max = bounds.L_max;
          pin.fit_dead_time = options.fit_dead_time;
          pin.variance = s2 * sigma * sigma;
          pin.tau_se = seT;
          pin.L_se = std::sqrt(std::max(res.covariance[8], 0.0));
          const internal::ProfileResult prof = internal::ProfileTauL(pin);
          if (prof.ok) {
            res.tau_ci95 = prof.tau;
            res.L_ci95 = prof.L;
            res.profile_intervals = true;
          }
        }
      }
    }
  }

  // Validity.
  const double rel = 1e-6;
  const auto& m = res.model;
  if (res.status != StepFitStatus::kOk) {
    res.reason = "fit did not converge";
  } else if (m.tau <= bounds.tau_min * (1.0 + rel) || m.tau >= bounds.tau_max * (1.0 - rel)) {
    res.reason = "tau at its bound";
  } else if (options.fit_dead_time && m.L >= bounds.L_max * (1.0 - rel)) {
    res.reason = "dead time at its bound";
  } else if (std::isnan(res.K_ci95[0]) || std::isnan(res.tau_ci95[0])) {
    res.reason = "covariance not available";
  } else if (res.K_ci95[1] - res.K_ci95[0] > std::abs(m.K)) {
    res.reason = "confidence interval of K wider than K";
  } else if (res.tau_ci95[1] - res.tau_ci95[0] > m.tau) {
    res.reason = "confidence interval of tau wider than tau";
  } else if (static_cast<double>(res.outliers) > options.max_outlier_fraction * static_cast<double>(n)) {
    res.reason = "too many outliers (" + std::to_string(res.outliers) + " of " + std::to_string(n) + ")";
  } else if (res.residual_ratio > options.max_residual_ratio) {
    res.reason = "poor fit (residual " + Format(res.residual_ratio) + " x the noise of its holds)";
  } else if (res.step_snr < options.min_step_snr) {
    res.reason = "step too small against the noise (" + Format(res.step_snr) + " noise deviations)";
  } else if (m.tau < options.min_tau_periods * T) {
    res.reason = "transient shorter than " + Format(options.min_tau_periods) + " sample period";
  } else if (res.fit_percent < options.min_fit_percent) {
    res.reason = "poor fit (" + Format(res.fit_percent) + " %)";
  } else if (duration < m.L + options.settle_taus * m.tau) {
    res.reason = "too short to settle (" + Format(duration) + " s < L + " + Format(options.settle_taus) + " tau)";
  }
  res.valid = res.reason.empty();
  return res;
}

}  // namespace omnitune::ident
