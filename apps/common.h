#pragma once
// Shared plumbing of the command line: exit codes, output documents, atomic files.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace omnitune::app {

/// Exit codes of the interface contract (README, docs/interfaces.md).
enum ExitCode : int {
  kExitOk = 0,          ///< done
  kExitRejected = 1,    ///< ran, but the result fails its own acceptance
  kExitBadInput = 2,    ///< bad usage or bad input (std::invalid_argument)
  kExitInternal = 3,    ///< internal error, or a capability not built yet
};

/// The most worker threads `-j/--jobs` accepts (0: every core); more would only fail to start.
inline constexpr int kMaxJobs = 1024;

/// Thrown by a command whose capability does not exist yet (exit 3).
class NotBuiltError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Options every command sees.
struct GlobalOptions {
  bool json = false;     ///< print the result document as JSON on stdout
  bool quiet = false;    ///< no progress on stderr
  std::vector<std::string> argv;  ///< the command line as given (for job scripts)
};

/// A command's body: returns an exit code; throws std::invalid_argument for bad input.
using CommandFn = std::function<int()>;

/// Each cmd_*.cc registers its subcommand and sets `run` to its body when selected.
struct Registry {
  GlobalOptions global;
  std::vector<std::pair<CLI::App*, CommandFn>> commands;
  void Add(CLI::App* sub, CommandFn fn) { commands.emplace_back(sub, std::move(fn)); }
};

void RegisterInspect(CLI::App& app, Registry& reg);
void RegisterIdent(CLI::App& app, Registry& reg);
void RegisterDeadzone(CLI::App& app, Registry& reg);
void RegisterTune(CLI::App& app, Registry& reg);
void RegisterSimulate(CLI::App& app, Registry& reg);
void RegisterValidate(CLI::App& app, Registry& reg);
void RegisterSweep(CLI::App& app, Registry& reg);
void RegisterAutotune(CLI::App& app, Registry& reg);
void RegisterExport(CLI::App& app, Registry& reg);
void RegisterPipeline(CLI::App& app, Registry& reg);
void RegisterScore(CLI::App& app, Registry& reg);
void RegisterCalibrate(CLI::App& app, Registry& reg);
void RegisterMerge(CLI::App& app, Registry& reg);
void RegisterFleet(CLI::App& app, Registry& reg);

/// Writes `content` to `path` atomically: a temporary file in the same folder, flushed, then
/// renamed over the target. A failure leaves no partial file and keeps the old one. An existing
/// character device or FIFO (/dev/null, /dev/stdout, a pipe with a reader) is written in place,
/// never replaced; a folder, socket or block device is refused (std::invalid_argument).
/// With kWriteThrough (user-named outputs), a symbolic link is followed and the file it ends at
/// is written (the link stays), and a path naming one of this process's descriptors
/// (/dev/stdout, /dev/fd/N, /proc/self/fd/N), or `-`, is written to that descriptor (`-`:
/// stdout). With kReplace (the
/// files of an output folder) a link at the target is replaced, so nothing lands outside it.
enum class LinkAtTarget { kWriteThrough, kReplace };
void WriteFileAtomic(const std::string& path, const std::string& content,
                     LinkAtTarget link = LinkAtTarget::kWriteThrough);

/// Writes files below `root` (paths relative to it), all or none: every target is checked first
/// (not a folder, not an input of this run, no file where a folder must go), and a failure part-way
/// removes what this call created.
void WriteTree(const std::string& root, const std::vector<std::pair<std::string, std::string>>& files);

/// A folder a command records a dataset into (`simulate -o`, `validate --record`) may be new,
/// empty, or an earlier recording: a `dataset.yaml` in it that does not hold `marker` (the text
/// `writer` puts in its manifests) is someone else's and is not replaced (std::invalid_argument
/// naming `option`).
void RefuseReplacingAForeignManifest(const std::string& option, const std::string& dir, const std::string& marker,
                                     const std::string& writer);

/// Throws std::invalid_argument when `path` is a file this run has read (common::InputFileAt):
/// an output never replaces an input. WriteFileAtomic calls it; writers of several files call it
/// for each before writing any.
void RefuseWritingOverAnInput(const std::string& path);

/// Progress and diagnostics on stderr (silenced by --quiet).
void Note(const GlobalOptions& g, const std::string& message);
/// Warnings always go to stderr.
void Warn(const std::string& message);

/// Prints `doc` as JSON on stdout (for --json).
void PrintJson(const nlohmann::json& doc);

/// A command's result document: written to `output` (when not empty, atomically, with a
/// "wrote" note), then printed as JSON with --json or through `print_tables` otherwise.
void EmitDocument(const GlobalOptions& g, const nlohmann::json& doc, const std::string& output,
                  const std::function<void()>& print_tables);

/// Runs the whole command line; returns the process exit code.
int Main(int argc, char** argv);

/// The allocator settings of the omnitune process (Main calls it first; the benchmarks too, so
/// that they measure what the command does): memory freed after one log is kept for the next
/// instead of going back to the kernel, which would fault and zero it in again page by page.
/// A log's columns (tens of MB) then come from the heap, not from a fresh mapping each.
void KeepFreedMemoryForReuse();

/// Paths in messages: while the pipeline works in its temporary folder, messages name the
/// output folder the results will be moved to (set `from` empty to stop).
void SetDisplayedFolder(const std::string& from, const std::string& to);
/// `text` with the temporary folder replaced as set by SetDisplayedFolder.
[[nodiscard]] std::string Displayed(const std::string& text);

/// Progress of a loop of `total` items on stderr: on a terminal, one line rewritten in place
/// (count, rate, time left) from the first second on; otherwise a plain line every 5 s; both
/// end with a closing line (count and time); nothing with --quiet. Tick() is thread-safe.
class Progress {
 public:
  Progress(const GlobalOptions& g, std::string what, std::size_t total, std::string unit);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void Tick();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace omnitune::app

#include "omnitune/ident/dataset.h"
#include "omnitune/tuning/figures.h"

namespace omnitune::app {

/// Loads a manifest and every experiment's log (throws std::invalid_argument on bad input);
/// `load` says what to keep of each log (ident: the used channels only).
struct LoadedDataset {
  ident::Dataset dataset;
  std::vector<ident::TimeSeries> logs;  ///< one per experiment, in manifest order
};
[[nodiscard]] LoadedDataset LoadDataset(const std::string& manifest, const GlobalOptions& g,
                                        const ident::LoadOptions& load = {});

/// Creates the folder of --plots; throws std::invalid_argument naming the option.
void MakePlotsFolder(const std::string& dir);
/// Notes "wrote N figures to DIR" (the steps return the files; the pipeline's report lists them).
void RecordFigures(const GlobalOptions& g, const std::vector<tuning::FigureFile>& files, const std::string& dir);

/// Prints the margins of the four loops of `config` (design models) under `heading`: GM as a
/// ratio and in dB, PM [deg], DM [s], Ms.
void PrintMarginsOf(const tuning::ControllerConfig& config, const std::string& heading);

/// A command's default output (the option not given) never replaces an existing file: throws
/// std::invalid_argument telling to give -o explicitly.
void RefuseImplicitOverwrite(const CLI::Option& option, const std::string& path);

/// Throws std::invalid_argument "-o: '<path>' is the <option> input ..." when the output file
/// is one of the inputs (the same file, by any path): writing it would destroy what was read.
void RefuseOutputOverInput(const std::string& output, const std::vector<std::pair<std::string, std::string>>& inputs);

/// Throws std::invalid_argument "<option>: file '<path>' not found" unless the file exists.
void RequireFile(const std::string& path, const std::string& option);

/// Reads a whole JSON document, with the file and position in any parse error.
[[nodiscard]] nlohmann::json ReadJsonFile(const std::string& path);

}  // namespace omnitune::app
