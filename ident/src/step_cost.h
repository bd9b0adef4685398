#pragma once
// The step fit's residuals and the types of one solver pass, shared by the library (step_fit.cc:
// the TinySolver passes and the covariance) and the fitting module (step_fit_problem.cc, in
// libomnitune_fit.so: the passes through a ceres::Problem). Internal to omnitune::ident.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "omnitune/ident/first_order.h"
#include "omnitune/ident/step_fit.h"

namespace omnitune::ident::internal {

// Residuals of the kept samples (or all, when keep is empty) of the simulated model, divided
// by a fixed scale. Parameters: p = {K, tau, y0}, l = {L}.
class StepResidual {
 public:
  StepResidual(const StepFitData& data, double T, const std::vector<std::uint8_t>& keep, double scale,
               bool cauchy)
      : data_(data), T_(T), keep_(keep), inv_scale_(1.0 / scale), cauchy_(cauchy) {}

  template <typename S>
  bool operator()(const S* p, const S* l, S* r) const {
    std::size_t j = 0;
    const double* y = data_.y.data();
    SimulateFirstOrder(p[0], p[1], l[0], p[2], T_, data_.u, data_.u_before, data_.u.size(),
                       [&](std::size_t k, const S& yk) {
                         if (!keep_.empty() && keep_[k] == 0) return;
                         const S e = (y[k] - yk) * inv_scale_;
                         if (!cauchy_) {
                           r[j++] = e;
                           return;
                         }
                         // Per-sample Cauchy loss: 0.5 r^2 = log(1 + e^2) (a loss function on
                         // this one block would act on the sum of squares, not per sample).
                         using std::log;
                         using std::sqrt;
                         const S q = e * e;
                         const S g = ScalarValue(q) < 1e-8 ? S(1.0) - 0.5 * q : log(S(1.0) + q) / q;
                         r[j++] = e * sqrt(2.0 * g);
                       });
    return true;
  }

 private:
  const StepFitData& data_;
  double T_;
  const std::vector<std::uint8_t>& keep_;
  double inv_scale_;
  bool cauchy_;
};

// The input relative to its level before the step, u[k] - u_before, behind n + 1 zeros, so that
// the delayed input of any sample, k - D - 1 >= -(n + 1), is a plain load: no branch per sample
// in the simulations of the cost and of the grid start. Built once per FitStep.
class DelayedInput {
 public:
  DelayedInput(const std::vector<double>& u, double u_before) : pad_(u.size() + 1), v_(2 * u.size() + 1, 0.0) {
    for (std::size_t k = 0; k < u.size(); ++k) v_[pad_ + k] = u[k] - u_before;
  }
  /// Pointer p with p[k] = u[k] - u_before for k >= 0 and 0 for -(n + 1) <= k < 0.
  [[nodiscard]] const double* Origin() const { return v_.data() + pad_; }
  /// The whole-sample delay D clipped to n: beyond it every delayed input is zero anyway.
  [[nodiscard]] std::ptrdiff_t Clip(std::ptrdiff_t D) const {
    return std::min(D, static_cast<std::ptrdiff_t>(pad_) - 1);
  }

 private:
  std::size_t pad_;
  std::vector<double> v_;
};

// The same residuals with analytic derivatives: the state's sensitivities to tau and L are
// propagated with it (forward sensitivity of the exact discretisation, first_order.h), which
// is several times cheaper than automatic differentiation through the recursion. The whole-
// sample part of the delay is piecewise constant in L, as in the templated version.
class StepCost {
 public:
  StepCost(const StepFitData& data, const DelayedInput& input, double T, const std::vector<std::uint8_t>& keep,
           double scale, bool cauchy, int residuals)
      : data_(data), input_(input), cache_(cauchy ? static_cast<std::size_t>(residuals) : 0), residuals_(residuals),
        T_(T), keep_(keep), inv_scale_(1.0 / scale), cauchy_(cauchy) {}

  /// The number of residuals: the kept samples.
  [[nodiscard]] int residuals() const { return residuals_; }

  /// Residuals at {K, tau, y0} = p and L, and the Jacobian entries that are asked for: the
  /// derivative of residual j by p[c] goes to jp[j * row_stride + c * col_stride], by L to jl[j].
  bool EvaluateAt(const double* p, double L, double* residuals, double* jp, std::ptrdiff_t row_stride,
                  std::ptrdiff_t col_stride, double* jl) const {
    // The loops are instantiated per case (loss, kept subset, which Jacobians) so that none of
    // these tests runs per sample.
    const bool masked = !keep_.empty();
    const Strides st{p, L, row_stride, col_stride};
    if (jp == nullptr && jl == nullptr) return Dispatch<Derivatives::kNone>(masked, st, residuals, jp, jl, nullptr);
    // With L fixed (--dead-time zero) no L column is asked for: its sensitivity is not carried.
    if (jl == nullptr) return Dispatch<Derivatives::kWithoutL>(masked, st, residuals, jp, jl, nullptr);
    return Dispatch<Derivatives::kWithL>(masked, st, residuals, jp, jl, nullptr);
  }

  /// What a Gauss-Newton solver needs of the Jacobian J (columns K, tau, y0, L) at {K, tau,
  /// y0} = p and L, summed over the samples instead of stored: h = J^T J (row-major 4 x 4, the
  /// upper triangle filled), g = J^T r and rr = r^T r. Without L (with_L false) its row and
  /// column are zero.
  struct NormalEquations {
    double h[16];
    double g[4];
    double rr;
  };
  bool NormalEquationsAt(const double* p, double L, bool with_L, NormalEquations& out) const {
    const bool masked = !keep_.empty();
    const Strides st{p, L, 0, 0};
    return with_L ? Dispatch<Derivatives::kNormalWithL>(masked, st, nullptr, nullptr, nullptr, &out)
                  : Dispatch<Derivatives::kNormalWithoutL>(masked, st, nullptr, nullptr, nullptr, &out);
  }

 private:
  // kNormal*: the sums of NormalEquations, no residual or Jacobian stored.
  enum class Derivatives { kNone, kWithoutL, kWithL, kNormalWithoutL, kNormalWithL };
  using V2 = double __attribute__((vector_size(16)));  // GCC and clang vector extensions
  struct Strides {
    const double* p;
    double L;
    std::ptrdiff_t row, col;
  };

  template <Derivatives kDerivatives>
  bool Dispatch(bool masked, const Strides& st, double* residuals, double* jp, double* jl,
                NormalEquations* normal) const {
    if (cauchy_) return masked ? Run<true, true, kDerivatives>(st, residuals, jp, jl, normal)
                               : Run<true, false, kDerivatives>(st, residuals, jp, jl, normal);
    return masked ? Run<false, true, kDerivatives>(st, residuals, jp, jl, normal)
                  : Run<false, false, kDerivatives>(st, residuals, jp, jl, normal);
  }

  template <bool kCauchy, bool kMasked, Derivatives kDerivatives>
  bool Run(const Strides& st, double* residuals, double* jp, double* jl, NormalEquations* normal) const {
    constexpr bool kJacobian = kDerivatives != Derivatives::kNone;
    constexpr bool kNormal = kDerivatives == Derivatives::kNormalWithoutL || kDerivatives == Derivatives::kNormalWithL;
    constexpr bool kLColumn = kDerivatives == Derivatives::kWithL || kDerivatives == Derivatives::kNormalWithL;
    const double K = st.p[0];
    const double tau = st.p[1];
    const double y0 = st.p[2];
    const double L = st.L;
    const std::ptrdiff_t rs = st.row;
    const std::ptrdiff_t cs = st.col;
    const double delay = L / T_;
    const double whole = std::floor(delay);
    const double f = delay - whole;
    if (!(whole >= 0.0)) return false;  // L < 0 lies outside its bounds (or is NaN)
    const std::ptrdiff_t D = input_.Clip(static_cast<std::ptrdiff_t>(std::min(whole, 1e9)));
    const double a1 = std::exp(-f * T_ / tau);
    const double a2 = std::exp(-(1.0 - f) * T_ / tau);
    const double a1_tau = a1 * f * T_ / (tau * tau);
    const double a2_tau = a2 * (1.0 - f) * T_ / (tau * tau);
    const double a1_L = -a1 / tau;
    const double a2_L = a2 / tau;
    // v1[k] = input(k - D - 1), v2[k] = input(k - D).
    const double* v2 = input_.Origin() - D;
    const double* v1 = v2 - 1;
    const double* y = data_.y.data();
    const std::uint8_t* keep = keep_.data();
    const std::size_t n = data_.u.size();
    // Ceres evaluates the residuals of a trial point, then, if it accepts it, the residuals and
    // the Jacobian at that same point: the Cauchy residuals (a log1p and a sqrt each) are kept
    // from the first evaluation and reused by the second.
    const double params[4] = {K, tau, y0, L};
    const bool reuse = kCauchy && kJacobian && cached_ && std::equal(params, params + 4, cached_params_);
    double* cache = kCauchy ? cache_.data() : nullptr;
    double x = 0.0, xt = 0.0, xl = 0.0;
    std::size_t j = 0;
    // The sums of NormalEquations, two entries per vector: rows K and tau of J^T J times the
    // (K, tau) and (y0, L) columns, rows y0 and L times (y0, L), and J^T r.
    V2 h_k01{0.0, 0.0}, h_k23{0.0, 0.0}, h_t01{0.0, 0.0}, h_t23{0.0, 0.0}, h_y23{0.0, 0.0}, h_l23{0.0, 0.0};
    V2 g01{0.0, 0.0}, g23{0.0, 0.0};
    double rr = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      if (!kMasked || keep[k] != 0) {
        const double e = (y[k] - (y0 + K * x)) * inv_scale_;
        double r = e;
        double dr = 1.0;  // dr/de
        if constexpr (kCauchy) {
          // r = sign(e) sqrt(2 log(1 + e^2)), dr/de = 2 e / ((1 + e^2) r) (-> sqrt 2 as e -> 0).
          const double q = e * e;
          if (q < 1e-8) {
            r = std::sqrt(2.0) * e * (1.0 - 0.25 * q);
            if constexpr (kJacobian) dr = std::sqrt(2.0) * (1.0 - 0.75 * q);
          } else {
            r = reuse ? cache[j] : std::copysign(std::sqrt(2.0 * std::log1p(q)), e);
            if constexpr (kJacobian) dr = 2.0 * e / ((1.0 + q) * r);
          }
          cache[j] = r;
        }
        if constexpr (!kNormal) residuals[j] = r;
        if constexpr (kJacobian) {
          const double c = -dr * inv_scale_;  // d r / d y_hat
          if constexpr (kNormal) {
            const V2 a{c * x, c * K * xt};  // the K and tau entries of the row
            const V2 b{c, kLColumn ? c * K * xl : 0.0};
            h_k01 += a * a[0];
            h_k23 += b * a[0];
            h_t01 += a * a[1];
            h_t23 += b * a[1];
            h_y23 += b * b[0];
            h_l23 += b * b[1];
            g01 += a * r;
            g23 += b * r;
            rr += r * r;
          } else {
            if (jp != nullptr) {
              double* row = jp + static_cast<std::ptrdiff_t>(j) * rs;
              row[0] = c * x;
              row[cs] = c * K * xt;
              row[2 * cs] = c;
            }
            if (jl != nullptr) jl[j] = c * K * xl;
          }
        }
        ++j;
      }
      const double u1 = v1[k];
      const double u2 = v2[k];
      const double xm = a1 * x + (1.0 - a1) * u1;
      if constexpr (kJacobian) {
        const double xmt = a1_tau * (x - u1) + a1 * xt;
        xt = a2_tau * (xm - u2) + a2 * xmt;
        if constexpr (kLColumn) {
          const double xml = a1_L * (x - u1) + a1 * xl;
          xl = a2_L * (xm - u2) + a2 * xml;
        }
      }
      x = a2 * xm + (1.0 - a2) * u2;
    }
    if constexpr (kCauchy) {
      std::copy(params, params + 4, cached_params_);
      cached_ = true;
    }
    if constexpr (kNormal) {
      // Row-major, upper triangle: (K: 0-3), (tau: 5-7), (y0: 10-11), (L: 15).
      const double upper[16] = {h_k01[0], h_k01[1], h_k23[0], h_k23[1],  //
                                0.0,      h_t01[1], h_t23[0], h_t23[1],  //
                                0.0,      0.0,      h_y23[0], h_y23[1],  //
                                0.0,      0.0,      0.0,      h_l23[1]};
      std::copy(upper, upper + 16, normal->h);
      const double g[4] = {g01[0], g01[1], g23[0], g23[1]};
      std::copy(g, g + 4, normal->g);
      normal->rr = rr;
    }
    return true;
  }

  const StepFitData& data_;
  const DelayedInput& input_;
  // The last Cauchy residuals and their parameters (Ceres evaluates on one thread here).
  mutable std::vector<double> cache_;
  mutable double cached_params_[4] = {0.0, 0.0, 0.0, 0.0};
  mutable bool cached_ = false;
  int residuals_;
  double T_;
  const std::vector<std::uint8_t>& keep_;
  double inv_scale_;
  bool cauchy_;
};

struct Params {
  double p[3];  // K, tau, y0
  double l[1];  // L
};

struct Bounds {
  double tau_min, tau_max, L_max;
};

// What a pass reports: the figures FitStep keeps of it.
struct PassSummary {
  bool converged = false;
  int iterations = 0;
  double final_cost = std::numeric_limits<double>::quiet_NaN();
  std::string message;
  bool problem = false;  // solved through a ceres::Problem
};

// The stopping rules of both solvers: the mode-seeking passes only place the least-squares pass
// (or the band) in the right basin, so a looser stop saves iterations there; the final
// least-squares pass converges tightly.
inline double FunctionTolerance(bool cauchy) { return cauchy ? 1e-6 : 1e-9; }
inline double ParameterTolerance(bool cauchy) { return cauchy ? 1e-6 : 1e-9; }
inline constexpr double kGradientTolerance = 1e-12;

// One solve from x through a ceres::Problem (bounds as Ceres' box constraints), in the fitting
// module: `keep` empty: all samples; `cauchy`: per-sample Cauchy loss at `scale`, else least
// squares.
PassSummary SolveProblem(const StepFitData& data, const DelayedInput& input, double T,
                         const std::vector<std::uint8_t>& keep, double scale, bool cauchy, const Bounds& bounds,
                         const StepFitOptions& options, Params& x);

}  // namespace omnitune::ident::internal
