#include "omnitune/ident/fleet.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "omnitune/common/statistics.h"

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;

RobustSummary SummarizeRobust(const std::vector<double>& values) {
  if (values.empty()) throw std::invalid_argument("fleet statistics: no values");
  for (double v : values) {
    if (!std::isfinite(v)) throw std::invalid_argument("fleet statistics: a value is not finite");
  }
  RobustSummary s;
  s.n = values.size();
  s.median = Median(values);
  std::vector<double> dev;
  dev.reserve(values.size());
  for (double v : values) dev.push_back(std::abs(v - s.median));
  s.mad = Median(dev);
  s.min = *std::min_element(values.begin(), values.end());
  s.max = *std::max_element(values.begin(), values.end());
  return s;
}

void OutlierRule::Validate() const {
  if (!(z_max > 0.0) || !std::isfinite(z_max)) {
    throw std::invalid_argument("outlier rule: z_max = " + std::to_string(z_max) + ", expected > 0");
  }
  if (!(min_relative >= 0.0) || !std::isfinite(min_relative)) {
    throw std::invalid_argument("outlier rule: min_relative = " + std::to_string(min_relative) + ", expected >= 0");
  }
}

double RobustZ(double x, const RobustSummary& s) noexcept {
  constexpr double kNormalScale = 1.4826;
  const double d = x - s.median;
  if (d == 0.0) return 0.0;
  if (s.mad == 0.0) return d > 0 ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
  return d / (kNormalScale * s.mad);
}

bool IsOutlier(double x, const RobustSummary& s, const OutlierRule& rule, double min_absolute) noexcept {
  const double d = std::abs(x - s.median);
  return std::abs(RobustZ(x, s)) > rule.z_max && d > std::max(rule.min_relative * std::abs(s.median), min_absolute);
}

}  // namespace omnitune::ident
