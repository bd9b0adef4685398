#pragma once
/// ROS 1 bags (format 2.0) as a log source: the messages of one topic, decoded generically from
/// the message definition the bag stores with every connection (custom message types included,
/// no compiled message code), turned into the numeric table the CSV reader gives.
///
/// A field path names a numeric leaf of the message: `header.stamp` (a time or duration: seconds
/// as a double, sec + nsec 1e-9), `motors[2].angular_speed` (element 2 of an array of a nested
/// type), `data[0]`, `pose.pose.position.x`; booleans and integers become doubles. `@time` is the
/// bag's record (receive) time [s]. Strings cannot be columns.
///
/// Chunks must be uncompressed (`rosbag record` without --bz2/--lz4; `rosbag decompress` fixes
/// others). The file is read sequentially, so an unindexed bag (a recording that was cut off)
/// reads too; a record that runs past the end of the file is reported as truncated.
///
/// ROS bag format 2.0: http://wiki.ros.org/Bags/Format/2.0; message definitions:
/// http://wiki.ros.org/msg.

#include <string>
#include <utility>
#include <vector>

#include "omnitune/ident/csv.h"

namespace omnitune::ident {

/// A second topic of the same bag joined to the rows by time: each of its fields is linearly
/// interpolated at the row's time (`on`, a column of the rows) from its own time column (`time`,
/// one of its fields). Rows outside the second topic's time span are dropped. How a run the ROS 1
/// node recorded (`rosbag record /odom /reference`) becomes one table: the reference's messages
/// are the rows, the odometry's pose joined at their stamps.
struct BagJoin {
  std::string topic;
  std::vector<std::pair<std::string, std::string>> fields;
  std::string time = "t";  ///< which of `fields` is the joined topic's time
  std::string on = "t";    ///< which column of the rows is their time (the experiment's read.time)
  std::string where;
  std::vector<std::string> field_where;
};

struct BagOptions {
  /// The topic whose messages are the rows (`/motors`).
  std::string topic;
  /// Columns: name (an identifier, used by channels and `read.time`) -> field path.
  std::vector<std::pair<std::string, std::string>> fields;
  /// Where the options were written (manifest:line:col), for messages: the topic, and each
  /// field's path (same order as `fields`; may be empty).
  std::string where;
  std::vector<std::string> field_where;
  /// Optional: a second topic joined by time (read.join in a manifest).
  std::vector<BagJoin> join;
};

/// True for a file name ending in `.bag`.
[[nodiscard]] bool IsBagFile(const std::string& path);

/// The table: one row per message of the topic, in file order; `lines` holds the 1-based
/// message number. Throws std::invalid_argument naming the bag (and byte offset or message
/// number) or the option at fault: no such topic (the message lists the topics there are), a
/// field path that does not exist (lists the fields there are), an array index out of range, a
/// truncated or malformed bag, compressed chunks.
[[nodiscard]] CsvTable ReadBag(const std::string& path, const BagOptions& options);

/// The same on a bag held in memory; `path` names it in messages (the fuzz target's entry).
[[nodiscard]] CsvTable ReadBagBytes(std::vector<unsigned char> bytes, const std::string& path, const BagOptions& options);

/// Topics of a bag with their message types ("/motors (omnitune_sim/Motors)").
[[nodiscard]] std::vector<std::string> ListBagTopics(const std::string& path);

}  // namespace omnitune::ident
