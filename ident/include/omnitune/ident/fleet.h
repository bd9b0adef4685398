#pragma once
/// Robust fleet statistics: which robots of a fleet lie outside its usual range.
///
/// For one parameter over the fleet's robots x_1..x_n: the median m and the median absolute
/// deviation MAD = median |x_i - m|. The robust z-score of a robot is
///
///   z_i = (x_i - m) / (1.4826 MAD)        (1.4826 MAD estimates the standard deviation of a normal)
///
/// and a robot is an outlier for the parameter when |z_i| > z_max (3.5, Iglewicz and Hoaglin
/// 1993) and its deviation |x_i - m| also exceeds max(min_relative |m|, min_absolute): the
/// second condition keeps a fleet of nearly identical robots (MAD close to 0, z huge for any
/// difference) from flagging differences that do not matter. A MAD of 0 counts as an infinite
/// z for any non-zero deviation.

#include <cstddef>
#include <vector>

namespace omnitune::ident {

struct RobustSummary {
  std::size_t n = 0;
  double median = 0.0;
  double mad = 0.0;  ///< median absolute deviation from the median
  double min = 0.0, max = 0.0;
};

/// Throws std::invalid_argument when `values` is empty or holds a non-finite value.
[[nodiscard]] RobustSummary SummarizeRobust(const std::vector<double>& values);

struct OutlierRule {
  /// Largest |robust z| of a usual robot, > 0.
  double z_max = 3.5;
  /// Smallest deviation relative to the median that can flag, >= 0.
  double min_relative = 0.1;
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// (x - median) / (1.4826 MAD); +-infinity when MAD is 0 and x differs, 0 when x is the median.
[[nodiscard]] double RobustZ(double x, const RobustSummary& s) noexcept;

/// The rule of the header comment, with the parameter's own absolute floor [its unit].
[[nodiscard]] bool IsOutlier(double x, const RobustSummary& s, const OutlierRule& rule,
                             double min_absolute = 0.0) noexcept;

}  // namespace omnitune::ident
