#include "omnitune/ident/timeseries.h"

#include <algorithm>
#include <stdexcept>

namespace omnitune::ident {

void TimeSeries::SetChannel(const std::string& name, std::vector<double> values) {
  if (values.size() != time_.size()) {
    throw std::invalid_argument(source_ + ": channel '" + name + "' has " +
                                std::to_string(values.size()) + " samples, expected " +
                                std::to_string(time_.size()));
  }
  const auto it = index_.find(name);
  if (it != index_.end()) {
    values_[it->second] = std::move(values);
    return;
  }
  index_.emplace(name, values_.size());
  names_.push_back(name);
  values_.push_back(std::move(values));
}

bool TimeSeries::HasChannel(const std::string& name) const noexcept {
  return index_.count(name) != 0;
}

const std::vector<double>& TimeSeries::Channel(const std::string& name) const {
  const auto it = index_.find(name);
  if (it == index_.end()) {
    std::string known;
    for (const auto& n : names_) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument(source_ + ": no channel '" + name + "'; known channels: " + known);
  }
  return values_[it->second];
}

TimeSeries TimeSeries::Slice(double t0, double t1) const {
  const auto begin = std::lower_bound(time_.begin(), time_.end(), t0);
  const auto end = std::upper_bound(time_.begin(), time_.end(), t1);
  const auto b = static_cast<std::size_t>(begin - time_.begin());
  const auto e = static_cast<std::size_t>(std::max(begin, end) - time_.begin());
  TimeSeries out(source_);
  out.time_.assign(time_.begin() + static_cast<std::ptrdiff_t>(b),
                   time_.begin() + static_cast<std::ptrdiff_t>(e));
  out.names_ = names_;
  out.index_ = index_;
  out.values_.reserve(values_.size());
  for (const auto& v : values_) {
    out.values_.emplace_back(v.begin() + static_cast<std::ptrdiff_t>(b),
                             v.begin() + static_cast<std::ptrdiff_t>(e));
  }
  return out;
}

double TimeSeries::MedianPeriod() const {
  if (time_.size() < 2) return 0.0;
  std::vector<double> dt(time_.size() - 1);
  for (std::size_t i = 1; i < time_.size(); ++i) dt[i - 1] = time_[i] - time_[i - 1];
  auto mid = dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2);
  std::nth_element(dt.begin(), mid, dt.end());
  return *mid;
}

}  // namespace omnitune::ident
