#include "omnitune/evaluation/tracking_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "omnitune/control/axis.h"

namespace omnitune::evaluation {

namespace {
using control::kPi;

}  // namespace

TrackingMetrics ComputeTrackingMetrics(const std::vector<control::Pose>& robot,
                                       const std::vector<control::Pose>& reference,
                                       const std::vector<control::Pose>& path,
                                       const TrackingTolerances& tol) {
  if (robot.empty() || robot.size() != reference.size()) {
    throw std::invalid_argument("tracking metrics: " + std::to_string(robot.size()) + " robot poses and " +
                                std::to_string(reference.size()) + " reference poses, expected the same non-zero count");
  }
  if (path.empty()) throw std::invalid_argument("tracking metrics: the trajectory is empty");
  if (!(tol.distance > 0.0) || !(tol.orientation_deg > 0.0)) {
    throw std::invalid_argument("tracking metrics: tolerances must be > 0");
  }
  TrackingMetrics m;
  m.samples = robot.size();
  double th_avg_rad = 0.0, th_max_rad = 0.0;
  for (std::size_t k = 0; k < robot.size(); ++k) {
    const control::Pose& p = robot[k];
    const double ed = std::hypot(p.x - reference[k].x, p.y - reference[k].y);
    const double eth = std::abs(control::WrapAngle(p.theta - reference[k].theta));
    double et_point = std::numeric_limits<double>::infinity();
    double et_path = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < path.size(); ++i) {
      et_point = std::min(et_point, std::hypot(p.x - path[i].x, p.y - path[i].y));
      if (i + 1 < path.size()) {
        const double dx = path[i + 1].x - path[i].x, dy = path[i + 1].y - path[i].y;
        const double len2 = dx * dx + dy * dy;
        const double f = len2 > 0.0 ? std::clamp(((p.x - path[i].x) * dx + (p.y - path[i].y) * dy) / len2, 0.0, 1.0) : 0.0;
        et_path = std::min(et_path, std::hypot(p.x - path[i].x - f * dx, p.y - path[i].y - f * dy));
      }
    }
    if (path.size() == 1) et_path = et_point;
    m.e_d_avg += ed;
    m.e_d_max = std::max(m.e_d_max, ed);
    m.e_t_avg += et_path;
    m.e_t_max = std::max(m.e_t_max, et_path);
    m.e_t_point_avg += et_point;
    m.e_t_point_max = std::max(m.e_t_point_max, et_point);
    th_avg_rad += eth;
    th_max_rad = std::max(th_max_rad, eth);
  }
  const double n = static_cast<double>(m.samples);
  m.e_d_avg /= n;
  m.e_t_avg /= n;
  m.e_t_point_avg /= n;
  th_avg_rad /= n;
  m.e_theta_avg_deg = th_avg_rad * 180.0 / kPi;
  m.e_theta_max_deg = th_max_rad * 180.0 / kPi;
  m.e_h = (m.e_d_avg + m.e_t_avg + m.e_d_max + m.e_t_max) / tol.distance +
          (m.e_theta_avg_deg + m.e_theta_max_deg) / tol.orientation_deg;
  m.e_h_paper = (m.e_d_avg + m.e_t_point_avg + m.e_d_max + m.e_t_point_max) / tol.distance +
                (th_avg_rad + th_max_rad) / tol.orientation_deg;  // their radians over "2.5"
  return m;
}

}  // namespace omnitune::evaluation
