// The registry of log formats: a new format is its reader (returning a CsvTable, with an
// in-memory entry point for its fuzz target) and one row here.
#include "omnitune/ident/log_reader.h"

#include "omnitune/ident/bag_reader.h"
#include "omnitune/ident/dataset.h"

namespace omnitune::ident {

namespace {

bool AnyFile(const std::string&) { return true; }

CsvTable ReadBagLog(const std::string& path, const ReadSpec& read, const CsvOptions&) { return ReadBag(path, read.bag); }

CsvTable ReadCsvLog(const std::string& path, const ReadSpec&, const CsvOptions& csv) { return ReadCsv(path, csv); }

}  // namespace

const std::vector<LogReader>& LogReaders() {
  static const std::vector<LogReader> readers = {
      {"rosbag", "ROS 1 bag (format 2.0; uncompressed, bz2 or lz4 chunks), one row per message of read.topic",
       &IsBagFile, &ReadBagLog, true},
      {"csv", "delimited text with a header of column names (or read.columns), one row per sample", &AnyFile,
       &ReadCsvLog, false},
  };
  return readers;
}

const LogReader& LogReaderFor(const std::string& path) {
  for (const LogReader& r : LogReaders()) {
    if (r.accepts(path)) return r;
  }
  return LogReaders().back();
}

}  // namespace omnitune::ident
