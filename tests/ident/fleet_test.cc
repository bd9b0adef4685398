// Robust fleet statistics: median, MAD, robust z and the outlier rule of ident/fleet.h.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "omnitune/ident/fleet.h"

namespace omnitune::ident {
namespace {

TEST(Fleet, MedianAndMad) {
  const RobustSummary s = SummarizeRobust({1.0, 2.0, 3.0, 4.0, 100.0});
  EXPECT_EQ(s.n, 5u);
  EXPECT_DOUBLE_EQ(s.median, 3.0);
  EXPECT_DOUBLE_EQ(s.mad, 1.0);  // deviations 2, 1, 0, 1, 97
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 100.0);
  EXPECT_THROW((void)SummarizeRobust({}), std::invalid_argument);
  EXPECT_THROW((void)SummarizeRobust({1.0, std::numeric_limits<double>::quiet_NaN()}), std::invalid_argument);
}

TEST(Fleet, RobustZAndTheRule) {
  const RobustSummary s = SummarizeRobust({1.0, 2.0, 3.0, 4.0, 100.0});
  EXPECT_NEAR(RobustZ(100.0, s), 97.0 / 1.4826, 1e-12);
  EXPECT_EQ(RobustZ(3.0, s), 0.0);
  const OutlierRule rule;  // z > 3.5 and more than 10 % off the median
  EXPECT_TRUE(IsOutlier(100.0, s, rule));
  EXPECT_FALSE(IsOutlier(4.0, s, rule));
  // z = 4 / 1.4826 = 2.7: not an outlier however large the relative deviation.
  EXPECT_FALSE(IsOutlier(7.0, s, rule));
  // A MAD of 0: any difference has an infinite z, but the relative floor still applies.
  const RobustSummary flat = SummarizeRobust({1.6, 1.6, 1.6, 1.6, 1.7});
  EXPECT_EQ(flat.mad, 0.0);
  EXPECT_TRUE(std::isinf(RobustZ(1.7, flat)));
  EXPECT_FALSE(IsOutlier(1.7, flat, rule));  // 6 % off
  EXPECT_TRUE(IsOutlier(2.6, flat, rule));   // 63 % off
  // The absolute floor of the parameter.
  const RobustSummary small = SummarizeRobust({0.004, 0.005, 0.006, 0.005, 0.012});
  EXPECT_TRUE(IsOutlier(0.012, small, rule));
  EXPECT_FALSE(IsOutlier(0.012, small, rule, 0.01));
  OutlierRule bad;
  bad.z_max = 0.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  bad = {};
  bad.min_relative = -1.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace omnitune::ident
