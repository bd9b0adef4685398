#pragma once
/// Reference velocity and acceleration from the future window of M trajectory points
/// (paper section 4.2, eqs. 10-15).
///
/// The window F = {P_{l+0}, ..., P_{l+M-1}} starts at the current trajectory point l = floor(u);
/// points past the end are padded with the final pose P_{N-1}, and orientations are unwrapped
/// along the window (each step taken as the shortest turn). Positions are indexed j = 0..M-1 in
/// the normalised time domain u, so the derivatives returned are per point (d/du) and per point
/// squared (d2/du2); multiply by K_T and K_T^2 for time derivatives (see PoseController).
///
/// Estimators, per coordinate h in (x, y, theta):
/// - kQuadratic (the correct one, used by the `full` and `velocity` feed-forward modes): the
///   unconstrained least-squares fit P_j ~ c0 + c1 j + c2 j^2 / 2, evaluated at the current
///   position j = frac = u - l: velocity c1 + c2 frac, acceleration c2. Exact for any
///   trajectory that is a polynomial of degree <= 2 in time (constant velocity, constant
///   acceleration), as long as no padding is involved.
/// - kPaper (the authors' code): velocity = slope b1 of the unconstrained line of eq. 15, i.e.
///   the velocity at the window centre (M-1)/2 points ahead; acceleration = a2 of eqs. 11-13, the
///   fit of a2 j^2/2 constrained through P_l with the forward difference a1 = P_{l+1} - P_l as
///   initial slope. For a parabola P_j = v0 j + a j^2 / 2 the forward difference is v0 + a/2, and
///   a2 = a (1 - S3/S4) with S3 = sum j^3 and S4 = sum j^4 over the window: biased low by
///   S3/S4 (16.8 % at M = 8, 10.9 % at M = 12, 5.3 % at M = 24).
///
/// The pseudo-inverses depend on M only; they are computed at construction, never per call.
///
/// Sousa, Costa, Sobreira, Moreira, "A Feed Forward Trajectory Control Algorithm for
/// Omnidirectional Robots", eqs. 10-15.

#include <Eigen/Core>

#include "omnitune/control/trajectory.h"

namespace omnitune::control {

/// Largest future window M supported; fixed so per-tick buffers never touch the heap.
inline constexpr int kMaxWindow = 64;
/// Smallest window: three points determine a second-degree polynomial.
inline constexpr int kMinWindow = 3;

enum class WindowEstimator {
  /// Unconstrained quadratic least squares, evaluated at the current point.
  kQuadratic,
  /// The authors' estimates: line slope (eq. 15) and constrained quadratic (eqs. 11-13).
  kPaper,
};

/// Derivatives in the index domain u, world frame: (x, y, theta) per point and per point^2.
struct WindowDerivatives {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
};

class WindowDifferentiator {
 public:
  /// M in [kMinWindow, kMaxWindow]; throws std::invalid_argument otherwise.
  explicit WindowDifferentiator(int window,
                                WindowEstimator estimator = WindowEstimator::kQuadratic);

  [[nodiscard]] int window() const noexcept { return window_; }
  [[nodiscard]] WindowEstimator estimator() const noexcept { return estimator_; }

  /// Derivatives at u = index + frac of the trajectory `poses[0..count-1]` (count >= 1),
  /// frac in [0, 1). Indices past the end are padded with the final pose. Never allocates.
  [[nodiscard]] WindowDerivatives Compute(const Pose* poses, int count, int index,
                                          double frac) const noexcept;

  /// The window Compute fits at `index`: M rows (x, y, unwrapped theta), padded past the end.
  /// Exposed for tests and plots; fills `out` (M x 3) and never allocates.
  using WindowMatrix = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxWindow, 3>;
  void Gather(const Pose* poses, int count, int index, WindowMatrix* out) const noexcept;

 private:
  using Rows = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxWindow>;
  int window_;
  WindowEstimator estimator_;
  // kQuadratic: rows of pinv([1, j, j^2/2]) (3 x M).
  // kPaper: row 0 = slope row of pinv([1, j]); row 1 = q_j / sum q^2 with q_j = j^2 / 2 (eq. 13).
  Rows rows_;
  double paper_sum_w_ = 0.0;   // sum_j q_j / sum q^2
  double paper_sum_wj_ = 0.0;  // sum_j j q_j / sum q^2
};

}  // namespace omnitune::control
