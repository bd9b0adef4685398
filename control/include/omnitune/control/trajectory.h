#pragma once
/// A trajectory: poses in the world frame at a constant time step (paper section 2).
///
/// T = {P_0, ..., P_{N-1}}, P_k = (x_k [m], y_k [m], theta_k [rad]) in the world frame W, point k
/// due at t_k = k * dt at the nominal speed. Played at a speed scale s, the trajectory index at
/// time t is (paper eq. 10)
///
///   u = K_T (t - t_start),   K_T = s / dt   [points/s]
///
/// (the authors' files: dt = 0.04 s, so K_T = 25 s points per second). Orientations may be given
/// wrapped or unwrapped; consecutive orientations are taken along the shortest turn.
/// Reading trajectory files is left to the modules above control (control takes plain structs).

#include <vector>

namespace omnitune::control {

/// A planar pose: position [m] and heading [rad], in the frame its name gives (world by default).
struct Pose {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

struct Trajectory {
  /// The poses P_k in the world frame; at least one, all finite.
  std::vector<Pose> poses;
  /// dt [s]: time between consecutive poses at the nominal speed, finite and > 0.
  double dt = 0.04;

  /// Throws std::invalid_argument naming the field (and pose index) at fault.
  void Validate() const;

  /// Duration [s] of the trajectory at the speed scale (time from P_0 to P_{N-1}).
  [[nodiscard]] double Duration(double speed_scale = 1.0) const noexcept;
};

/// Angle wrapped to (-pi, pi] [rad].
[[nodiscard]] double WrapAngle(double angle) noexcept;

}  // namespace omnitune::control
