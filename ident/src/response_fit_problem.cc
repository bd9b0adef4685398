// The closed-loop response fit (response_fit.h) through ceres::Problem and ceres::Covariance, in
// the fitting module (libomnitune_fit.so): FitFirstOrderResponse checks its input, then calls
// omnitune_fit_response here.
#include "omnitune/ident/response_fit.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "omnitune/common/statistics.h"

namespace omnitune::ident {

using common::Median;
using common::WeightedMedian;
using common::Summarise;
using common::SummaryStatistics;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using common::kZ95;

// Residuals y_k - K x_k of the simulated model; parameters p = {K, tau, L}. With a scale > 0
// each residual carries its own Cauchy loss, 0.5 r^2 = log(1 + (e / scale)^2) (a Ceres loss
// function on this single block would act on the sum of squares, not per sample).
struct ResponseResidual {
  const std::vector<double>& u;
  const std::vector<double>& y;
  double T;
  double scale = 0.0;

  template <typename S>
  bool operator()(const S* p, S* r) const {
    SimulateFirstOrder(p[0], p[1], p[2], S(0.0), T, u, 0.0, u.size(), [&](std::size_t k, const S& yk) {
      const S e = S(y[k]) - yk;
      if (scale <= 0.0) {
        r[k] = e;
        return;
      }
      using std::log;
      using std::sqrt;
      const S z = e / scale;
      const S q = z * z;
      const S g = ScalarValue(q) < 1e-8 ? S(1.0) - 0.5 * q : log(S(1.0) + q) / q;
      r[k] = z * sqrt(2.0 * g);
    });
    return true;
  }
};

// Sum of absolute residuals of y - K x for a unit-gain simulation x, with K the minimiser
// (the weighted median of y / x, weights |x|): a start that outliers do not pull.
double GridCost(const std::vector<double>& u, const std::vector<double>& y, double T, double tau,
                double L, double* K) {
  std::vector<double> x(u.size());
  SimulateFirstOrder(1.0, tau, L, 0.0, T, u, 0.0, u.size(), [&](std::size_t k, double v) { x[k] = v; });
  std::vector<std::pair<double, double>> ratios;  // (y / x, |x|)
  double total = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (std::abs(x[k]) < 1e-12) continue;
    ratios.emplace_back(y[k] / x[k], std::abs(x[k]));
    total += std::abs(x[k]);
  }
  if (ratios.empty()) {
    *K = 1.0;
    return std::numeric_limits<double>::infinity();
  }
  // The weighted median by selection (common::WeightedMedianBySort is the sorting reference): this
  // grid runs some 650 times per fit, and a full sort each time was a quarter of calibrate's time.
  *K = WeightedMedian(ratios);
  double cost = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) cost += std::abs(y[k] - *K * x[k]);
  return cost;
}

}  // namespace

// The fit of checked input (FitFirstOrderResponse has checked the options, T and the sizes).
ResponseFitResult FitChecked(double T, const std::vector<double>& u, const std::vector<double>& y,
                             const ResponseFitOptions& options) {
  ResponseFitResult result;
  result.samples = u.size();
  result.model = {kNaN, kNaN, kNaN};
  if (u.size() < 10) return result;
  const SummaryStatistics su = Summarise(u);
  if (!(su.std >= options.min_input_std) || su.std == 0.0) {
    result.status = ResponseFitStatus::kNotExcited;
    return result;
  }

  // Start: a least-absolute-deviation grid over tau (log-spaced) and L (whole and half samples).
  double best = std::numeric_limits<double>::infinity();
  double p[3] = {1.0, 0.1, 0.0};
  const double L_max = std::min(options.dead_time_max, 0.25 * T * static_cast<double>(u.size()));
  for (int i = 0; i <= 24; ++i) {
    const double tau = options.tau_min * std::pow(options.tau_max / options.tau_min, i / 24.0);
    for (double L = 0.0; L <= L_max + 1e-12; L += 0.5 * T) {
      double K = 1.0;
      const double c = GridCost(u, y, T, tau, L, &K);
      if (c < best) {
        best = c;
        p[0] = K;
        p[1] = tau;
        p[2] = L;
      }
    }
  }
  // Passes of a Cauchy fit, the loss scale re-estimated each time from the robust deviation of
  // the residuals (the least-squares start is biased by outliers, so one pass stays near it).
  ceres::Solver::Summary summary;
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<double> r0(u.size());
    ResponseResidual{u, y, T}(p, r0.data());
    std::vector<double> dev(r0.size());
    const double med = Median(r0);
    for (std::size_t k = 0; k < r0.size(); ++k) dev[k] = std::abs(r0[k] - med);
    // Floored at 1 % of the output's spread: a noise-free log would otherwise give a scale of 0.
    const double sigma = std::max({1.4826 * Median(dev), 0.01 * Summarise(y).std, 1e-12});
    ceres::Problem problem;
    auto* cost = new ceres::AutoDiffCostFunction<ResponseResidual, ceres::DYNAMIC, 3>(
        new ResponseResidual{u, y, T, 2.0 * sigma}, static_cast<int>(u.size()));
    problem.AddResidualBlock(cost, nullptr, p);
    problem.SetParameterLowerBound(p, 1, options.tau_min);
    problem.SetParameterUpperBound(p, 1, options.tau_max);
    problem.SetParameterLowerBound(p, 2, 0.0);
    problem.SetParameterUpperBound(p, 2, std::max(L_max, 1e-9));
    ceres::Solver::Options so;
    so.max_num_iterations = options.max_iterations;
    so.linear_solver_type = ceres::DENSE_QR;
    so.num_threads = 1;
    ceres::Solve(so, &problem, &summary);
  }
  result.status = summary.termination_type == ceres::CONVERGENCE ? ResponseFitStatus::kOk
                                                                 : ResponseFitStatus::kNotConverged;
  result.model = {p[0], p[1], p[2]};

  std::vector<double> r(u.size());
  ResponseResidual{u, y, T}(p, r.data());
  double ss = 0.0, sy = 0.0;
  const double ym = Summarise(y).mean;
  for (std::size_t k = 0; k < r.size(); ++k) {
    ss += r[k] * r[k];
    sy += (y[k] - ym) * (y[k] - ym);
  }
  result.rms = std::sqrt(ss / static_cast<double>(r.size()));
  result.fit_percent = sy > 0.0 ? 100.0 * (1.0 - std::sqrt(ss / sy)) : 0.0;

  // Intervals from the plain least-squares problem at the estimate.
  ceres::Problem ls;
  double q[3] = {p[0], p[1], p[2]};
  ls.AddResidualBlock(new ceres::AutoDiffCostFunction<ResponseResidual, ceres::DYNAMIC, 3>(
                          new ResponseResidual{u, y, T}, static_cast<int>(u.size())),
                      nullptr, q);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{q, q}};
  double c[9];
  const double dof = std::max(1.0, static_cast<double>(u.size()) - 3.0);
  const double s2 = ss / dof;
  auto interval = [&](double v, double var) {
    const double h = kZ95 * std::sqrt(std::max(var * s2, 0.0));
    return std::array<double, 2>{v - h, v + h};
  };
  if (covariance.Compute(blocks, &ls) && covariance.GetCovarianceBlock(q, q, c)) {
    result.K_ci95 = interval(p[0], c[0]);
    result.tau_ci95 = interval(p[1], c[4]);
    result.L_ci95 = interval(p[2], c[8]);
  } else {
    result.K_ci95 = {kNaN, kNaN};
    result.tau_ci95 = {kNaN, kNaN};
    result.L_ci95 = {kNaN, kNaN};
  }
  return result;
}

}  // namespace omnitune::ident

extern "C" __attribute__((visibility("default"))) void omnitune_fit_response(
    double T, const std::vector<double>* u, const std::vector<double>* y,
    const omnitune::ident::ResponseFitOptions* options, omnitune::ident::ResponseFitResult* result) {
  *result = omnitune::ident::FitChecked(T, *u, *y, *options);
}
