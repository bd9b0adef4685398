// Shards, Slurm job scripts and merge: the one mechanism behind every sharded job.
#include "sharded_job.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <sys/wait.h>
#include <unistd.h>

#include "json_io.h"
#include "omnitune/common/input_check.h"
#include "omnitune/common/parallel.h"

namespace omnitune::workflow {

namespace fs = std::filesystem;

std::string ShellWord(const std::string& arg) {
  if (!arg.empty() && arg.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=,:+@%") ==
                          std::string::npos) {
    return arg;
  }
  std::string out = "'";
  for (char c : arg) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string ShellLine(const std::vector<std::string>& args) {
  std::string out;
  for (const auto& a : args) out += (out.empty() ? "" : " ") + ShellWord(a);
  return out;
}

void ParseShard(const std::string& text, std::size_t* index, std::size_t* count) {
  const auto slash = text.find('/');
  std::size_t i = 0, n = 0;
  bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size();
  if (ok) {
    try {
      std::size_t a = 0, b = 0;
      const std::string left = text.substr(0, slash), right = text.substr(slash + 1);
      ok = left.find_first_not_of("0123456789") == std::string::npos &&
           right.find_first_not_of("0123456789") == std::string::npos;
      if (ok) {
        i = std::stoul(left, &a);
        n = std::stoul(right, &b);
      }
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok || n == 0 || i >= n) {
    throw std::invalid_argument("--shard: '" + common::Excerpt(text) + "', expected i/n with 0 <= i < n");
  }
  *index = i;
  *count = n;
}

std::vector<std::string> JobCommand(const std::vector<std::string>& argv) {
  static const std::vector<std::string> kWithValue = {"--shard",  "--slurm", "--shards", "--slurm-cpus",
                                                      "--sbatch-option", "--slurm-prologue", "-o", "--output",
                                                      "-j",       "--jobs"};
  static const std::vector<std::string> kFlags = {"--submit", "--local-shards", "--json"};
  std::vector<std::string> out;
  for (std::size_t i = 1; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (std::find(kFlags.begin(), kFlags.end(), a) != kFlags.end()) continue;
    if (std::find(kWithValue.begin(), kWithValue.end(), a) != kWithValue.end()) {
      ++i;
      continue;
    }
    bool joined = false;
    for (const auto& w : kWithValue) {
      if (w.size() > 2 && a.rfind(w + "=", 0) == 0) joined = true;
    }
    if (a.size() > 2 && (a.rfind("-o", 0) == 0 || a.rfind("-j", 0) == 0) && a[1] != '-') joined = true;
    if (!joined) out.push_back(a);
  }
  return out;
}

namespace {

std::string SelfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("omnitune") : p.string();
}

// Runs a shell command, returns its exit status and its stdout.
int RunCapture(const std::string& command, std::string* out) {
  FILE* p = ::popen(command.c_str(), "r");
  if (p == nullptr) return -1;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) *out += buf;
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

int WriteSlurmJob(const GlobalOptions& g, const ShardOptions& o, std::size_t shards,
                  const std::vector<std::string>& command, const std::string& output) {
  if (output.empty()) throw std::invalid_argument("--slurm: needs -o (the merged document's path)");
  RefuseWritingOverAnInput(output);  // the merge job would replace an input of this run
  if (shards == 0) throw std::invalid_argument("--slurm: needs --shards N (N >= 1 array tasks)");
  const std::string dir = fs::absolute(o.slurm).lexically_normal().string();
  const std::string cwd = fs::current_path().string();
  const std::string exe = SelfExe();
  const std::string out_abs = fs::absolute(output).lexically_normal().string();
  // A job script is lines of shell: a path with a line break would end a comment or a command
  // there and run the rest.
  for (const auto& [what, path] : {std::pair<const char*, const std::string&>{"--slurm", dir}, {"the working folder", cwd},
                                   {"-o", out_abs}, {"the omnitune executable", exe}}) {
    if (path.find_first_of("\n\r") != std::string::npos) {
      throw std::invalid_argument(std::string(what) + ": '" + common::Excerpt(path, 200) +
                                  "' holds a line break, which a job script cannot carry; expected a path without one");
    }
  }
  std::error_code ec;
  fs::create_directories(o.slurm, ec);
  if (ec || !fs::is_directory(o.slurm)) throw std::invalid_argument("--slurm: cannot create folder '" + o.slurm + "'");
  std::string extra;
  for (const auto& opt : o.sbatch_options) {
    if (opt.empty() || opt.find('\n') != std::string::npos) {
      throw std::invalid_argument("--sbatch-option: '" + common::Excerpt(opt) + "', expected one line");
    }
    extra += "#SBATCH --" + (opt.rfind("--", 0) == 0 ? opt.substr(2) : opt) + "\n";
  }
  std::string prologue;
  for (const auto& line : o.prologue) {
    if (line.find('\n') != std::string::npos) {
      throw std::invalid_argument("--slurm-prologue: '" + common::Excerpt(line) + "', expected one line");
    }
    prologue += line + "\n";
  }
  std::vector<std::string> task = {exe};
  task.insert(task.end(), command.begin(), command.end());
  const std::string array = fmt::format(
      "#!/bin/sh\n"
      "# omnitune: {} shards of one job; each array task runs one shard.\n"
      "#SBATCH --job-name=omnitune-shards\n"
      "#SBATCH --array=0-{}\n"
      "#SBATCH --cpus-per-task={}\n"
      "#SBATCH --chdir={}\n"
      "#SBATCH --output={}/task_%a.log\n"
      "{}"
      "set -e\n"
      "{}"
      "exec {} --shard \"$SLURM_ARRAY_TASK_ID/{}\" -j \"${{SLURM_CPUS_PER_TASK:-{}}}\" -o {}/shard_$SLURM_ARRAY_TASK_ID.json\n",
      shards, shards - 1, o.slurm_cpus, ShellWord(cwd), ShellWord(dir), extra, prologue, ShellLine(task), shards, o.slurm_cpus,
      ShellWord(dir));
  std::vector<std::string> merge_cmd = {exe, "merge", "-o", out_abs};
  std::string merge_line = ShellLine(merge_cmd);
  merge_line += fmt::format(" {}/shard_*.json", ShellWord(dir));
  const std::string merge = fmt::format(
      "#!/bin/sh\n"
      "# omnitune: merges the {} shards into {}.\n"
      "#SBATCH --job-name=omnitune-merge\n"
      "#SBATCH --cpus-per-task=1\n"
      "#SBATCH --chdir={}\n"
      "#SBATCH --output={}/merge.log\n"
      "{}"
      "set -e\n"
      "{}"
      "exec {}\n",
      shards, out_abs, ShellWord(cwd), ShellWord(dir), extra, prologue, merge_line);
  const std::string array_path = (fs::path(dir) / "array.sbatch").string();
  const std::string merge_path = (fs::path(dir) / "merge.sbatch").string();
  WriteFileAtomic(array_path, array);
  WriteFileAtomic(merge_path, merge);
  Note(g, fmt::format("wrote {} and {}", array_path, merge_path));
  if (!o.submit) {
    std::cout << fmt::format("# submit with:\njob=$(sbatch --parsable {})\nsbatch --dependency=afterok:$job {}\n",
                             ShellWord(array_path), ShellWord(merge_path));
    return kExitOk;
  }
  // sbatch --parsable prints "<job id>[;<cluster>]"; anything else is refused before it could reach
  // the next command line, and sbatch's own reason (stderr too) is in the message.
  const auto submit = [&](const std::string& args, const std::string& script) {
    std::string printed;
    const int status = RunCapture("sbatch --parsable " + args + ShellWord(script) + " 2>&1", &printed);
    const std::string reason = common::Excerpt(printed.substr(0, printed.find_last_not_of(" \n") + 1), 400);
    if (status != 0) {
      throw std::invalid_argument("--submit: sbatch " + (status == 127 ? std::string("not found") : "refused " + script) +
                                  " (exit " + std::to_string(status) + "): " + reason);
    }
    const std::string id = printed.substr(0, printed.find_first_of(";\n"));
    if (id.empty() || id.size() > 20 || id.find_first_not_of("0123456789") != std::string::npos) {
      throw std::invalid_argument("--submit: sbatch printed '" + reason + "' for " + script +
                                  ", expected a job id (digits); nothing more submitted");
    }
    return id;
  };
  const std::string id = submit("", array_path);
  const std::string merge_id = submit("--dependency=afterok:" + id + " ", merge_path);
  std::cout << fmt::format("submitted array job {} ({} tasks) and merge job {} (after it) -> {}\n", id, shards,
                           merge_id, out_abs);
  return kExitOk;
}
const nlohmann::json& ShardShape::Need(const nlohmann::json& parent, const std::string& where, const char* key,
                                       Kind kind) const {
  if (!parent.is_object()) Fail(where, "expected an object");
  const auto it = parent.find(key);
  const std::string at = where.empty() ? key : where + "." + key;
  if (it == parent.end()) Fail(at, "missing");
  const nlohmann::json& v = *it;
  const bool ok = kind == Kind::kString     ? v.is_string()
                  : kind == Kind::kNumber   ? v.is_number()
                  : kind == Kind::kUnsigned ? v.is_number_unsigned()
                  : kind == Kind::kBool     ? v.is_boolean()
                  : kind == Kind::kObject   ? v.is_object()
                  : kind == Kind::kArray    ? v.is_array()
                                            : true;
  if (!ok) {
    static const char* const names[] = {"a string", "a number", "a non-negative integer", "true or false",
                                        "an object", "a list", "a value"};
    Fail(at, "found " + common::Describe(v) + ", expected " + names[static_cast<int>(kind)]);
  }
  return v;
}

void ShardShape::Fail(const std::string& where, const std::string& what) const {
  throw std::invalid_argument(path_ + ": " + where + ": " + what);
}

const std::vector<ShardKind>& ShardKinds() {
  static const std::vector<ShardKind> kinds = {MonteCarloShardKind(), FleetShardKind()};
  return kinds;
}

namespace {

nlohmann::json ShardDocument(const ShardedJob& job, std::size_t i, std::size_t n, evaluation::SampleRange range,
                             nlohmann::json items) {
  nlohmann::json doc = job.extra.is_object() ? job.extra : nlohmann::json::object();
  doc["format"] = job.shard_format;
  doc["header"] = job.header;
  doc["shard"] = {{"index", i}, {"count", n}, {"first", range.first}, {"last", range.last}};
  doc[job.list] = std::move(items);
  return doc;
}

}  // namespace

bool RunShards(const GlobalOptions& g, const ShardOptions& so, const ShardedJob& job, const std::string& output,
               nlohmann::json* items, int* code) {
  *code = kExitOk;
  if (!so.shard.empty()) {
    std::size_t i = 0, n = 0;
    ParseShard(so.shard, &i, &n);
    const evaluation::SampleRange range = evaluation::ShardRange(job.count, i, n);
    if (output.empty()) throw std::invalid_argument("--shard: needs -o (the shard document)");
    if (job.on_shard) job.on_shard(i, n, range, false);
    WriteFileAtomic(output, DocumentText(ShardDocument(job, i, n, range, job.run(range))) + "\n");
    Note(g, "wrote " + output);
    return false;
  }
  const bool local = so.local && job.no_local_shards.empty();
  if (!so.slurm.empty() && !local) {
    if (so.local) throw std::invalid_argument(job.no_local_shards);
    (void)evaluation::ShardRange(job.count, 0, so.shards == 0 ? 1 : so.shards);
    if (job.before_slurm) job.before_slurm();
    *code = WriteSlurmJob(g, so, so.shards, JobCommand(g.argv), output);
    return false;
  }
  *items = nlohmann::json::array();
  if (local) {
    // The shards of the Slurm job, here: each on every core, written, read back and merged.
    if (so.slurm.empty() || so.shards == 0) throw std::invalid_argument("--local-shards: needs --slurm DIR and --shards N");
    (void)evaluation::ShardRange(job.count, 0, so.shards);
    std::error_code ec;
    fs::create_directories(so.slurm, ec);
    if (ec || !fs::is_directory(so.slurm)) throw std::invalid_argument("--slurm: cannot create folder '" + so.slurm + "'");
    for (std::size_t i = 0; i < so.shards; ++i) {
      const evaluation::SampleRange range = evaluation::ShardRange(job.count, i, so.shards);
      if (job.on_shard) job.on_shard(i, so.shards, range, true);
      const std::string path = (fs::path(so.slurm) / fmt::format("shard_{}.json", i)).string();
      WriteFileAtomic(path, DocumentText(ShardDocument(job, i, so.shards, range, job.run(range))) + "\n");
      const nlohmann::json shard = ReadJsonFile(path);
      for (const auto& r : shard.at(job.list)) items->push_back(r);
    }
  } else {
    if (job.on_whole) job.on_whole();
    // Through the text form, exactly as a shard's items reach merge.
    *items = nlohmann::json::parse(DocumentText(job.run({0, job.count})));
  }
  return true;
}

int RunMerge(const std::vector<std::string>& paths, const std::string& output, const GlobalOptions& g) {
  struct Shard {
    std::string path;
    nlohmann::json doc;
  };
  std::vector<Shard> shards;
  for (const auto& p : paths) {
    RequireFile(p, "SHARDS");
    shards.push_back({p, ReadJsonFile(p)});
  }
  const auto& first = shards.front();
  const std::string format = first.doc.is_object() ? first.doc.value("format", "") : "";
  const ShardKind* kind = nullptr;
  std::string formats;
  for (const ShardKind& k : ShardKinds()) {
    if (format == k.shard_format) kind = &k;
    formats += std::string(formats.empty() ? "" : " or ") + k.shard_format;
  }
  if (kind == nullptr) {
    throw std::invalid_argument(first.path + ": format: '" + common::Excerpt(format) + "', expected " + formats);
  }
  const char* list = kind->list;
  std::size_t count = 0;
  // By index: a map, not a vector of `count` slots, since the count is the file's word (a count of
  // 2^64 - 1 asked for a vector that size).
  std::map<std::size_t, const Shard*> by_index;
  for (const auto& s : shards) {
    const auto& d = s.doc;
    if (!d.is_object() || d.value("format", "") != format) {
      throw std::invalid_argument(s.path + ": format: expected " + format + " like " + first.path);
    }
    for (const char* key : {"header", "shard", list}) {
      if (!d.contains(key)) throw std::invalid_argument(s.path + ": key '" + key + "' missing");
    }
    // Every key besides the shard's place and its items is the job's: the same in every shard.
    bool same = true;
    for (const nlohmann::json* doc : {&d, &first.doc}) {
      for (const auto& [key, value] : doc->items()) {
        if (key == "format" || key == "shard" || key == list) continue;
        same = same && d.value(key, nlohmann::json()) == first.doc.value(key, nlohmann::json());
      }
    }
    if (!same) throw std::invalid_argument(s.path + ": header: differs from " + first.path + "'s (shards of another job?)");
    const auto& sh = d["shard"];
    if (!sh.contains("index") || !sh["index"].is_number_unsigned() || !sh.contains("count") ||
        !sh["count"].is_number_unsigned()) {
      throw std::invalid_argument(s.path + ": shard: expected index and count (non-negative integers)");
    }
    const auto n = sh["count"].get<std::size_t>(), i = sh["index"].get<std::size_t>();
    if (count == 0) count = n;
    if (n != count || i >= n) {
      throw std::invalid_argument(fmt::format("{}: shard: {}/{}, expected i/{} with i < {}", s.path, i, n, count, count));
    }
    if (const auto at = by_index.find(i); at != by_index.end()) {
      throw std::invalid_argument(fmt::format("{}: shard {}/{} also in {}", s.path, i, n, at->second->path));
    }
    by_index[i] = &s;
  }
  // The first index without a shard: a gap among the given ones, or the one after them.
  std::size_t expected = 0;
  for (const auto& [i, s] : by_index) {
    if (i != expected) break;
    ++expected;
  }
  if (expected < count) throw std::invalid_argument(fmt::format("SHARDS: shard {}/{} missing", expected, count));
  kind->check_header(ShardShape(first.path), first.doc);
  nlohmann::json items = nlohmann::json::array();
  std::vector<std::string> origin;  // per item: "<shard file>: <list>[k]", for messages
  for (const auto& [index, s] : by_index) {
    const ShardShape x(s->path);
    if (!s->doc[list].is_array()) x.Fail(list, "found " + common::Describe(s->doc[list]) + ", expected a list");
    std::size_t k = 0;
    for (const auto& r : s->doc[list]) {
      kind->check_item(x, r, k++, first.doc);
      items.push_back(r);
      origin.push_back(fmt::format("{}: {}[{}]", s->path, list, k - 1));
    }
  }
  const nlohmann::json doc = kind->document(first.doc, items, origin);
  EmitDocument(g, DocumentText(doc), output, [&]() {
    std::cout << fmt::format("merged {} shards ({} {}) into {}\n", count, items.size(), list,
                             output.empty() ? "(no -o given)" : output);
  });
  return kExitOk;
}

}  // namespace omnitune::workflow
