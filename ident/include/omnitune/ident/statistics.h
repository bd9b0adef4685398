#pragma once
/// Summary statistics of a sample (the paper's Tables 1-3 report n, mean, std, median, min, max).

#include <cstddef>
#include <vector>

namespace omnitune::ident {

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

/// Statistics of `values` (all zero when empty).
[[nodiscard]] SummaryStatistics Summarise(std::vector<double> values);

}  // namespace omnitune::ident
