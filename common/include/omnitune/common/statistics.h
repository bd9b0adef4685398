#pragma once
/// Summary statistics of a sample (the paper's Tables 1-3 report n, mean, std, median, min, max).

#include <cstddef>
#include <utility>
#include <vector>

namespace omnitune::common {

/// The two-sided 95 % quantile of the standard normal distribution.
inline constexpr double kZ95 = 1.959963984540054;

struct SummaryStatistics {
  std::size_t n = 0;
  double mean = 0.0;
  double std = 0.0;     ///< sample standard deviation (n - 1 in the denominator; 0 for n < 2)
  double median = 0.0;
  double min = 0.0;
  double max = 0.0;
};

/// Median of `values` (the mean of the two middle values for an even count; NaN when empty).
/// Linear time (selection, no full sort).
[[nodiscard]] double Median(std::vector<double> values);

/// Weighted median of (value, weight > 0) pairs: the smallest value v whose pairs with values
/// <= v carry at least half of the total weight (NaN when empty). Expected linear time
/// (three-way quickselect); WeightedMedianBySort is the plain reference (a full sort, then the
/// running sum), kept for the tests. The pairs are reordered.
[[nodiscard]] double WeightedMedian(std::vector<std::pair<double, double>>& pairs);
[[nodiscard]] double WeightedMedianBySort(std::vector<std::pair<double, double>> pairs);

/// Statistics of `values` (all zero when empty).
[[nodiscard]] SummaryStatistics Summarise(std::vector<double> values);

/// Distribution of one metric over samples.
struct Distribution {
  std::size_t n = 0;
  double median = 0.0;
  double p95 = 0.0;    ///< 95th percentile (linear interpolation between order statistics)
  double worst = 0.0;  ///< the largest value
  double mean = 0.0;
};

/// Distribution of `values` (not empty, else std::invalid_argument; larger is worse): median and
/// 95th percentile by linear interpolation between order statistics, largest value, mean.
[[nodiscard]] Distribution DistributionOf(std::vector<double> values);

}  // namespace omnitune::common
