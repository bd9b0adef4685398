#pragma once
/// A small time series: one time base and named, equally long channels.

#include <cstddef>
#include <string>
#include <unordered_map>
#include <vector>

namespace omnitune::ident {

class TimeSeries {
 public:
  TimeSeries() = default;
  /// `source` names where the data came from (a file path), for messages.
  explicit TimeSeries(std::string source) : source_(std::move(source)) {}

  [[nodiscard]] const std::string& source() const noexcept { return source_; }
  [[nodiscard]] std::size_t size() const noexcept { return time_.size(); }
  [[nodiscard]] bool empty() const noexcept { return time_.empty(); }

  /// Time [s] of every sample, strictly increasing.
  [[nodiscard]] const std::vector<double>& time() const noexcept { return time_; }
  void set_time(std::vector<double> t) { time_ = std::move(t); }

  /// Adds or replaces a channel; throws std::invalid_argument if its length is not size().
  void SetChannel(const std::string& name, std::vector<double> values);
  [[nodiscard]] bool HasChannel(const std::string& name) const noexcept;
  /// Throws std::invalid_argument naming the source and the known channels if absent.
  [[nodiscard]] const std::vector<double>& Channel(const std::string& name) const;
  /// Channel names in the order they were added.
  [[nodiscard]] const std::vector<std::string>& channel_names() const noexcept { return names_; }

  /// Keeps the samples with t0 <= t <= t1.
  [[nodiscard]] TimeSeries Slice(double t0, double t1) const;

  /// Median sample period [s] (0 with fewer than two samples).
  [[nodiscard]] double MedianPeriod() const;

  /// What reading the log changed in it (rows left out, and why), for the user.
  [[nodiscard]] const std::vector<std::string>& notes() const noexcept { return notes_; }
  void AddNote(std::string note) { notes_.push_back(std::move(note)); }

 private:
  std::string source_;
  std::vector<double> time_;
  std::vector<std::string> names_;
  std::vector<std::vector<double>> values_;
  std::unordered_map<std::string, std::size_t> index_;
  std::vector<std::string> notes_;
};

}  // namespace omnitune::ident
