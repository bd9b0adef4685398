#pragma once
// What the two calibrations (calibrate.cc: the loop on trajectory runs; physics_calibration.cc:
// the plant on step logs) share: the check that a parameter list names each parameter once, and
// the parameter covariance of a least-squares fit from its Jacobian.

#include <Eigen/Dense>

#include <stdexcept>
#include <string>
#include <vector>

namespace omnitune::evaluation::fit_support {

/// Throws std::invalid_argument when `parameters` is empty (`empty_message`) or names one twice.
template <typename Parameter>
void RequireDistinct(const std::vector<Parameter>& parameters, const std::string& empty_message) {
  if (parameters.empty()) throw std::invalid_argument(empty_message);
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    for (std::size_t j = i + 1; j < parameters.size(); ++j) {
      if (parameters[i] == parameters[j]) {
        throw std::invalid_argument(std::string("calibrate: parameter ") + ToString(parameters[i]) + " given twice");
      }
    }
  }
}

/// Variance above which a parameter counts as not determined at all (a null direction of J).
inline constexpr double kUndetermined = 1e20;

/// Covariance of the parameters from the (weighted) Jacobian J, s2 the residual variance: a
/// pseudo-inverse of J^T J, whose null directions (singular values below 1e-9 of the largest)
/// get a variance of 1e30 (see kUndetermined).
inline Eigen::MatrixXd Covariance(const Eigen::MatrixXd& J, double s2) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  const Eigen::MatrixXd& V = svd.matrixV();
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(J.cols(), J.cols());
  const double smax = s.size() > 0 ? s[0] : 0.0;
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    const double inv = s[k] > 1e-9 * smax && s[k] > 0.0 ? 1.0 / (s[k] * s[k]) : 1e30;
    cov += inv * V.col(k) * V.col(k).transpose();
  }
  return s2 * cov;
}

}  // namespace omnitune::evaluation::fit_support
