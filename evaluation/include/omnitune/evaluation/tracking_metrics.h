#pragma once
/// Trajectory-tracking error measures of the paper (section 5, eq. 16).
///
///   e_d(t)     = |p(t) - p_r(t)|                     distance to the reference at the same time [m]
///   e_t(t)     = min over the path T of |p(t) - q|   distance to the path (spatial only) [m]
///   e_theta(t) = |wrap(theta(t) - theta_r(t))|       absolute heading error [deg]
///
/// averaged and maximised over a run, and the heuristic, as intended (eq. 16 corrected):
///
///   e_h = (e_d,avg + e_t,avg + e_d,max + e_t,max) / T_d + (e_theta,avg + e_theta,max) / T_theta
///
/// with the tolerances T_d = 0.025 m and T_theta = 2.5 deg. The authors' variant `e_h_paper`,
/// which reproduces their Tables 4 and 5, takes e_t to the nearest trajectory *point* (not the
/// path between points) and the heading errors in radians over 2.5 (see NOTES.md).

#include <cstddef>
#include <vector>

#include "omnitune/trajectory/reference.h"

#include "omnitune/evaluation/design.h"

namespace omnitune::evaluation {

struct TrackingTolerances {
  /// T_d [m], > 0.
  double distance = 0.025;
  /// T_theta [deg], > 0.
  double orientation_deg = 2.5;
};

struct TrackingMetrics {
  std::size_t samples = 0;
  double e_d_avg = 0.0, e_d_max = 0.0;                  ///< [m]
  double e_t_avg = 0.0, e_t_max = 0.0;                  ///< to the path [m]
  double e_t_point_avg = 0.0, e_t_point_max = 0.0;      ///< to the nearest point (authors) [m]
  double e_theta_avg_deg = 0.0, e_theta_max_deg = 0.0;  ///< [deg]
  double e_h = 0.0;                                     ///< eq. 16 as intended
  double e_h_paper = 0.0;                               ///< the authors' variant
};

/// `robot[k]` and `reference[k]` are the measured and reference poses at the same instants;
/// `path` is the trajectory T. Throws std::invalid_argument when the sizes differ or are empty.
[[nodiscard]] TrackingMetrics ComputeTrackingMetrics(const std::vector<control::Pose>& robot,
                                                     const std::vector<control::Pose>& reference,
                                                     const std::vector<control::Pose>& path,
                                                     const TrackingTolerances& tolerances = {});

}  // namespace omnitune::evaluation
