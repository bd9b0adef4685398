#include "omnitune/control/window_derivatives.h"

#include <Eigen/QR>
#include <algorithm>
#include <string>

#include "check.h"

namespace omnitune::control {

namespace {
int CheckedWindow(int window) {
  if (window < kMinWindow || window > kMaxWindow) {
    internal::ThrowInvalid(
        "feedforward", "window", static_cast<double>(window),
        "an integer in [" + std::to_string(kMinWindow) + ", " + std::to_string(kMaxWindow) + "]");
  }
  return window;
}
}  // namespace

WindowDifferentiator::WindowDifferentiator(int window, WindowEstimator estimator)
    : window_(CheckedWindow(window)), estimator_(estimator) {
  const int m = window_;
  rows_.setZero(3, m);
  if (estimator_ == WindowEstimator::kQuadratic) {
    // pinv of the design [1, j, j^2/2] through QR (better conditioned than the normal equations).
    Eigen::MatrixXd design(m, 3);
    for (int j = 0; j < m; ++j) {
      const double u = static_cast<double>(j);
      design(j, 0) = 1.0;
      design(j, 1) = u;
      design(j, 2) = 0.5 * u * u;
    }
    const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(m, m);
    rows_ = design.colPivHouseholderQr().solve(identity);
  } else {
    // Eq. 15: slope of the least-squares line through (j, P_j), closed form.
    const double mean = 0.5 * static_cast<double>(m - 1);
    double sxx = 0.0;
    for (int j = 0; j < m; ++j) sxx += (j - mean) * (j - mean);
    // Eq. 13: a2 = pinv(q) r with q_j = j^2/2, r_j = P_j - P_0 - a1 j.
    double sqq = 0.0;
    for (int j = 0; j < m; ++j) sqq += 0.25 * static_cast<double>(j) * j * j * j;
    for (int j = 0; j < m; ++j) {
      const double u = static_cast<double>(j);
      rows_(0, j) = (u - mean) / sxx;
      rows_(1, j) = 0.5 * u * u / sqq;
      paper_sum_w_ += rows_(1, j);
      paper_sum_wj_ += u * rows_(1, j);
    }
  }
}

void WindowDifferentiator::Gather(const Pose* poses, int count, int index,
                                  WindowMatrix* out) const noexcept {
  const int m = window_;
  out->resize(m, 3);
  const int last = count - 1;
  int k = std::clamp(index, 0, last);
  double theta = poses[k].theta;
  for (int j = 0; j < m; ++j) {
    const int next = std::min(index + j, last);
    const Pose& p = poses[std::max(next, 0)];
    if (j > 0) theta += WrapAngle(p.theta - poses[k].theta);  // unwrap: shortest turn per step
    k = std::max(next, 0);
    (*out)(j, 0) = p.x;
    (*out)(j, 1) = p.y;
    (*out)(j, 2) = theta;
  }
}

WindowDerivatives WindowDifferentiator::Compute(const Pose* poses, int count, int index,
                                                double frac) const noexcept {
  // One pass over the window: gather (padding, unwrapping) fused with the product rows_ * W,
  // so no M x 3 buffer is written and read back. Same rules as Gather.
  const int m = window_;
  const int last = count - 1;
  int k = std::clamp(index, 0, last);
  double theta = poses[k].theta;
  double c[3][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  double first[3] = {0.0, 0.0, 0.0};
  double second[3] = {0.0, 0.0, 0.0};
  const double* r = rows_.data();  // column-major 3 x M: column j holds the three weights
  for (int j = 0; j < m; ++j) {
    const int next = std::max(std::min(index + j, last), 0);
    const Pose& p = poses[next];
    if (j > 0) theta += WrapAngle(p.theta - poses[k].theta);
    k = next;
    const double value[3] = {p.x, p.y, theta};
    if (j == 0) std::copy(value, value + 3, first);
    if (j == 1) std::copy(value, value + 3, second);
    for (int i = 0; i < 3; ++i) {
      const double weight = r[3 * j + i];
      for (int h = 0; h < 3; ++h) c[i][h] += weight * value[h];
    }
  }
  WindowDerivatives d;
  for (int h = 0; h < 3; ++h) {
    if (estimator_ == WindowEstimator::kQuadratic) {
      d.velocity[h] = c[1][h] + frac * c[2][h];
      d.acceleration[h] = c[2][h];
    } else {
      // a2 = sum_j w_j (P_j - P_0 - a1 j), a1 = P_1 - P_0 (eq. 12), over the precomputed sums.
      d.velocity[h] = c[0][h];
      d.acceleration[h] =
          c[1][h] - paper_sum_w_ * first[h] - paper_sum_wj_ * (second[h] - first[h]);
    }
  }
  return d;
}

}  // namespace omnitune::control
