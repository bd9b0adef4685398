#include "omnitune/control/window_derivatives.h"

#include <Eigen/QR>
#include <algorithm>
#include <string>

#include "check.h"

namespace omnitune::control {

namespace {
int CheckedWindow(int window) {
  if (window < kMinWindow || window > kMaxWindow) {
    internal::ThrowInvalid("feedforward", "window", static_cast<double>(window),
                           "an integer in [" + std::to_string(kMinWindow) + ", " +
                               std::to_string(kMaxWindow) + "]");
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
  WindowMatrix w;
  Gather(poses, count, index, &w);
  const Eigen::Matrix3d c = rows_ * w;  // row i: coefficient i for (x, y, theta)
  WindowDerivatives d;
  if (estimator_ == WindowEstimator::kQuadratic) {
    d.velocity = (c.row(1) + frac * c.row(2)).transpose();
    d.acceleration = c.row(2).transpose();
  } else {
    d.velocity = c.row(0).transpose();
    // a2 = sum_j w_j (P_j - P_0 - a1 j), a1 = P_1 - P_0 (eq. 12), expanded over the precomputed sums.
    const Eigen::RowVector3d p0 = w.row(0);
    const Eigen::RowVector3d a1 = w.row(1) - w.row(0);
    d.acceleration = (c.row(1) - paper_sum_w_ * p0 - paper_sum_wj_ * a1).transpose();
  }
  return d;
}

}  // namespace omnitune::control
