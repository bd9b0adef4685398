// The step fit's passes through a ceres::Problem, in the fitting module (libomnitune_fit.so):
// the analytic cost as a ceres::CostFunction, or automatic differentiation (the cross-check).
// ident reaches it through internal::SolveProblem (step_fit.cc) only when a pass needs it, so
// Ceres' solver and its libraries (SuiteSparse, BLAS, LAPACK, glog) are mapped only then.
#include <ceres/ceres.h>
#include <glog/logging.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "step_cost.h"

namespace omnitune::ident::internal {

namespace {

// Ceres reports through glog on stderr: a residual block that evaluates to NaN prints every
// residual, and a pathological log gave 130 KB of it. The fits report their own status, so only
// fatal messages are let through, set when the module is loaded.
[[maybe_unused]] const bool kQuietCeres = [] {
  FLAGS_minloglevel = google::GLOG_FATAL;
  return true;
}();

// StepCost as Ceres sees it: two parameter blocks, {K, tau, y0} and {L}.
class StepCostFunction final : public ceres::CostFunction {
 public:
  explicit StepCostFunction(std::unique_ptr<StepCost> cost) : cost_(std::move(cost)) {
    set_num_residuals(cost_->residuals());
    mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    double* jp = jacobians != nullptr ? jacobians[0] : nullptr;
    double* jl = jacobians != nullptr ? jacobians[1] : nullptr;
    // Ceres' blocks are row-major: 3 entries per residual for {K, tau, y0}, one for L.
    return cost_->EvaluateAt(parameters[0], parameters[1][0], residuals, jp, 3, 1, jl);
  }

 private:
  std::unique_ptr<StepCost> cost_;
};

PassSummary SolveWithCeres(const StepFitData& data, const DelayedInput& input, double T,
                         const std::vector<std::uint8_t>& keep, double scale, bool cauchy, const Bounds& bounds,
                         const StepFitOptions& options, Params& x) {
  std::size_t m = data.y.size();
  if (!keep.empty()) m = static_cast<std::size_t>(std::count(keep.begin(), keep.end(), std::uint8_t{1}));
  auto problem = std::make_unique<ceres::Problem>();
  ceres::CostFunction* cost = nullptr;
  if (options.autodiff) {
    cost = new ceres::AutoDiffCostFunction<StepResidual, ceres::DYNAMIC, 3, 1>(
        new StepResidual(data, T, keep, scale, cauchy), static_cast<int>(m));
  } else {
    cost = new StepCostFunction(std::make_unique<StepCost>(data, input, T, keep, scale, cauchy, static_cast<int>(m)));
  }
  problem->AddResidualBlock(cost, nullptr, x.p, x.l);
  problem->SetParameterLowerBound(x.p, 1, bounds.tau_min);
  problem->SetParameterUpperBound(x.p, 1, bounds.tau_max);
  if (options.fit_dead_time) {
    problem->SetParameterLowerBound(x.l, 0, 0.0);
    problem->SetParameterUpperBound(x.l, 0, bounds.L_max);
  } else {
    problem->SetParameterBlockConstant(x.l);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;  // n x 4: the normal equations are tiny
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = FunctionTolerance(cauchy);
  so.gradient_tolerance = kGradientTolerance;
  so.parameter_tolerance = ParameterTolerance(cauchy);
  // No Jacobi scaling of the columns: with 3-4 parameters the Levenberg-Marquardt diagonal
  // already regularises by the same column norms, and the scaling was 5 % of the fit's time
  // (perf, BM_FitStep/300); the real-log fits agree with the scaled ones to 1e-7 relative.
  so.jacobi_scaling = false;
  so.logging_type = ceres::SILENT;
  so.num_threads = 1;
  // With bounds, Ceres follows every successful trust-region step by a projected-gradient
  // line search (about a quarter of the fit's time, measured with perf on BM_FitStep/300);
  // the steps are clipped to the bounds anyway, and the bounds here are rarely active.
  so.max_num_line_search_step_size_iterations = 0;
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem.get(), &summary);
  PassSummary out;
  out.converged = summary.termination_type == ceres::CONVERGENCE || summary.termination_type == ceres::USER_SUCCESS;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.final_cost = summary.final_cost;
  out.message = summary.message;
  return out;
}

}  // namespace

}  // namespace omnitune::ident::internal

extern "C" __attribute__((visibility("default"))) void omnitune_step_fit_problem(
    const omnitune::ident::StepFitData* data, const omnitune::ident::internal::DelayedInput* input, double T,
    const std::vector<std::uint8_t>* keep, double scale, bool cauchy, const omnitune::ident::internal::Bounds* bounds,
    const omnitune::ident::StepFitOptions* options, omnitune::ident::internal::Params* x,
    omnitune::ident::internal::PassSummary* out) {
  *out = omnitune::ident::internal::SolveWithCeres(*data, *input, T, *keep, scale, cauchy, *bounds, *options, *x);
}
