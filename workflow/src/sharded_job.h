#pragma once
// The one shard mechanism behind validate --samples and fleet: a kind of sharded job says what
// its shard documents hold and how merge checks and joins them; a job of that kind says how to
// run a range of its items. RunShards then does what the shard options ask for.

#include <nlohmann/json.hpp>

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "omnitune/evaluation/monte_carlo.h"
#include "omnitune/workflow/shards.h"

namespace omnitune::workflow {

/// Checks the shape of a shard file's values before any is used, naming the file and the key.
class ShardShape {
 public:
  explicit ShardShape(std::string path) : path_(std::move(path)) {}

  enum class Kind { kString, kNumber, kUnsigned, kBool, kObject, kArray, kAny };

  /// parent[key], which must exist and be of `kind`.
  const nlohmann::json& Need(const nlohmann::json& parent, const std::string& where, const char* key, Kind kind) const;
  [[noreturn]] void Fail(const std::string& where, const std::string& what) const;

 private:
  std::string path_;
};

/// A kind of sharded job, as merge knows it.
struct ShardKind {
  const char* shard_format;  ///< the format of its shard documents
  const char* list;          ///< the key of the items in a shard document ("runs", "robots")
  /// Checks the header (and the rest of the first shard document besides its items).
  std::function<void(const ShardShape& x, const nlohmann::json& first)> check_header;
  /// Checks item k of a shard document.
  std::function<void(const ShardShape& x, const nlohmann::json& item, std::size_t k, const nlohmann::json& first)>
      check_item;
  /// The whole job's document from the first shard document and every item in order; checks
  /// first that the items are the whole job's (`origin`: each item's file and place).
  std::function<nlohmann::json(const nlohmann::json& first, const nlohmann::json& items,
                               const std::vector<std::string>& origin)>
      document;
};

/// The kinds merge accepts, in the order its messages name them.
[[nodiscard]] const std::vector<ShardKind>& ShardKinds();
/// The kinds of sharded jobs (montecarlo.cc, fleet.cc), the rows of ShardKinds().
[[nodiscard]] ShardKind MonteCarloShardKind();
[[nodiscard]] ShardKind FleetShardKind();

/// One sharded job.
struct ShardedJob {
  const char* shard_format;         ///< its kind's shard format
  const char* list;                 ///< its kind's list key
  nlohmann::json header;            ///< the same in every shard
  nlohmann::json extra;             ///< further keys of every shard document (an object, may be empty)
  std::size_t count = 0;            ///< items in the whole job
  /// The records of the items in `range`, in order.
  std::function<nlohmann::json(evaluation::SampleRange range)> run;
  /// Before a shard runs here (--shard, or one of --local-shards when `local`).
  std::function<void(std::size_t index, std::size_t shards, evaluation::SampleRange range, bool local)> on_shard;
  /// Before the whole job runs here in one go.
  std::function<void()> on_whole;
  /// Before the Slurm scripts are written.
  std::function<void()> before_slurm;
  /// Empty: --local-shards runs the shards here; else the message that refuses it with --slurm.
  std::string no_local_shards;
};

/// Does what `so` asks of `job`: one shard (its document written to `output`), the Slurm job
/// scripts, or the whole job here, in one go or shard by shard (--local-shards). Returns true
/// with the whole job's items in `items`, or false after writing a shard or the scripts, with
/// the exit code in `code`.
[[nodiscard]] bool RunShards(const GlobalOptions& g, const ShardOptions& so, const ShardedJob& job,
                             const std::string& output, nlohmann::json* items, int* code);

/// A word of a shell command line, quoted when it needs to be.
[[nodiscard]] std::string ShellWord(const std::string& arg);
/// Words joined into one shell command line.
[[nodiscard]] std::string ShellLine(const std::vector<std::string>& args);

}  // namespace omnitune::workflow
