#include "omnitune/common/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace omnitune::common {

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto mid = static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  const double hi = v[static_cast<std::size_t>(mid)];
  if (v.size() % 2 == 1) return hi;
  return 0.5 * (*std::max_element(v.begin(), v.begin() + mid) + hi);
}

double WeightedMedianBySort(std::vector<std::pair<double, double>> pairs) {
  if (pairs.empty()) return std::numeric_limits<double>::quiet_NaN();
  double total = 0.0;
  for (const auto& p : pairs) total += p.second;
  std::sort(pairs.begin(), pairs.end());
  double acc = 0.0;
  for (const auto& [value, weight] : pairs) {
    acc += weight;
    if (acc >= 0.5 * total) return value;
  }
  return pairs.back().first;
}

double WeightedMedian(std::vector<std::pair<double, double>>& pairs) {
  if (pairs.empty()) return std::numeric_limits<double>::quiet_NaN();
  double total = 0.0;
  for (const auto& p : pairs) total += p.second;
  double need = 0.5 * total;  // weight still to reach within [lo, hi)
  std::size_t lo = 0, hi = pairs.size();
  while (hi - lo > 1) {
    // Pivot: the median of three values; then a three-way partition of [lo, hi) into values below,
    // equal to and above it.
    const double a = pairs[lo].first, b = pairs[lo + (hi - lo) / 2].first, c = pairs[hi - 1].first;
    const double pivot = std::max(std::min(a, b), std::min(std::max(a, b), c));
    std::size_t lt = lo, i = lo, gt = hi;
    while (i < gt) {
      if (pairs[i].first < pivot) {
        std::swap(pairs[lt++], pairs[i++]);
      } else if (pairs[i].first > pivot) {
        std::swap(pairs[i], pairs[--gt]);
      } else {
        ++i;
      }
    }
    double below = 0.0, equal = 0.0;
    for (std::size_t k = lo; k < lt; ++k) below += pairs[k].second;
    for (std::size_t k = lt; k < gt; ++k) equal += pairs[k].second;
    if (lt > lo && below >= need) {
      hi = lt;
    } else if (below + equal >= need || gt == hi) {
      return pivot;
    } else {
      need -= below + equal;
      lo = gt;
    }
  }
  return pairs[lo].first;
}

SummaryStatistics Summarise(std::vector<double> values) {
  SummaryStatistics s;
  s.n = values.size();
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  const double n = static_cast<double>(s.n);
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
  double ss = 0.0;
  for (double v : values) ss += (v - s.mean) * (v - s.mean);
  s.std = s.n > 1 ? std::sqrt(ss / (n - 1.0)) : 0.0;
  const std::size_t mid = s.n / 2;
  s.median = (s.n % 2 == 1) ? values[mid] : 0.5 * (values[mid - 1] + values[mid]);
  s.min = values.front();
  s.max = values.back();
  return s;
}

Distribution DistributionOf(std::vector<double> values) {
  if (values.empty()) throw std::invalid_argument("DistributionOf: no values");
  std::sort(values.begin(), values.end());
  Distribution d;
  d.n = values.size();
  const auto quantile = [&](double q) {
    const double pos = q * static_cast<double>(values.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const std::size_t hi = std::min(lo + 1, values.size() - 1);
    const double f = pos - static_cast<double>(lo);
    return values[lo] + f * (values[hi] - values[lo]);
  };
  d.median = quantile(0.5);
  d.p95 = quantile(0.95);
  d.worst = values.back();
  double sum = 0.0;
  for (double v : values) sum += v;
  d.mean = sum / static_cast<double>(values.size());
  return d;
}

}  // namespace omnitune::common
