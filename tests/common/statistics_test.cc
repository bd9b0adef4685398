// common/statistics.h: the weighted median used by the closed-loop response fit's start grid.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "omnitune/common/statistics.h"

namespace {

// The selection weighted median against the sorting reference, with ties and uneven weights.
TEST(WeightedMedian, AgreesWithTheSortingReference) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> value(0, 20);  // few distinct values: many ties
  std::uniform_real_distribution<double> weight(0.01, 3.0);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<std::pair<double, double>> pairs(1 + static_cast<std::size_t>(trial % 97));
    for (auto& p : pairs) p = {trial % 3 == 0 ? value(rng) * 0.5 : weight(rng) * 10.0, weight(rng)};
    const double reference = omnitune::common::WeightedMedianBySort(pairs);
    EXPECT_EQ(omnitune::common::WeightedMedian(pairs), reference) << "trial " << trial;
  }
  std::vector<std::pair<double, double>> none;
  EXPECT_TRUE(std::isnan(omnitune::common::WeightedMedian(none)));
  // One heavy value carries the median whatever the others.
  std::vector<std::pair<double, double>> heavy = {{5.0, 0.1}, {1.0, 0.1}, {3.0, 10.0}, {4.0, 0.1}};
  EXPECT_EQ(omnitune::common::WeightedMedian(heavy), 3.0);
}

}  // namespace
