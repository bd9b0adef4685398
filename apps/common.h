#pragma once
// Shared plumbing of the command line: exit codes, output documents, atomic files.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "omnitune/common/output.h"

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

// Files and stderr lines (common/output.h).
using common::LinkAtTarget;
using common::OutputDescriptor;
using common::RefuseReplacingAForeignManifest;
using common::RefuseWritingOverAnInput;
using common::Warn;
using common::WriteFileAtomic;
using common::WriteTree;
/// A note on stderr unless --quiet.
inline void Note(const GlobalOptions& g, const std::string& message) { common::Note(g.quiet, message); }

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

using common::Displayed;
using common::SetDisplayedFolder;

/// Progress of a loop on stderr (common::Progress), silenced by --quiet.
class Progress : public common::Progress {
 public:
  Progress(const GlobalOptions& g, std::string what, std::size_t total, std::string unit)
      : common::Progress(g.quiet, std::move(what), total, std::move(unit)) {}
};

}  // namespace omnitune::app

#include "omnitune/ident/dataset.h"
#include "omnitune/evaluation/figures.h"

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
void RecordFigures(const GlobalOptions& g, const std::vector<evaluation::FigureFile>& files, const std::string& dir);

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
