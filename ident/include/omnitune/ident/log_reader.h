#pragma once
// The log formats a dataset's experiments can be in, by name. Each reader turns a file into a
// CsvTable (named columns of numbers, one row per sample or message) that the dataset's time,
// channels and checks then read the same way whatever the format.

#include <string>
#include <vector>

#include "omnitune/ident/csv.h"

namespace omnitune::ident {

struct ReadSpec;

/// One log format.
struct LogReader {
  const char* name;         ///< "rosbag", "csv"
  const char* description;  ///< for messages and docs
  /// Whether this reader takes the file (by its name).
  bool (*accepts)(const std::string& path);
  /// The file as a table; `csv` is the CSV options with the used-columns filter already set.
  CsvTable (*read)(const std::string& path, const ReadSpec& read, const CsvOptions& csv);
  /// True when the time column holds absolute stamps (seconds since 1970), which the dataset
  /// shifts to start at zero.
  bool absolute_stamps;
};

/// Every reader; a file is read by the first that accepts it (CSV, last, takes any file).
[[nodiscard]] const std::vector<LogReader>& LogReaders();
/// The reader of `path`.
[[nodiscard]] const LogReader& LogReaderFor(const std::string& path);

}  // namespace omnitune::ident
