#pragma once
// What every step of the workflow shares: the exit codes, the options every command sees, the
// notes and progress lines on stderr, the input checks of files and the loading of a dataset.

#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "omnitune/common/output.h"
#include "omnitune/evaluation/figures.h"
#include "omnitune/ident/dataset.h"
#include "omnitune/tuning/controller_config.h"

namespace omnitune::workflow {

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

// Files and stderr lines (common/output.h).
using common::Displayed;
using common::LinkAtTarget;
using common::OutputDescriptor;
using common::RefuseReplacingAForeignManifest;
using common::RefuseWritingOverAnInput;
using common::SetDisplayedFolder;
using common::Warn;
using common::WriteFileAtomic;
using common::WriteTree;
/// A note on stderr unless --quiet.
inline void Note(const GlobalOptions& g, const std::string& message) { common::Note(g.quiet, message); }

/// Progress of a loop on stderr (common::Progress), silenced by --quiet.
class Progress : public common::Progress {
 public:
  Progress(const GlobalOptions& g, std::string what, std::size_t total, std::string unit)
      : common::Progress(g.quiet, std::move(what), total, std::move(unit)) {}
};

/// A command's result document (JSON text without the final line break): written to `output`
/// (when not empty, atomically, with a "wrote" note), then printed with --json, or through
/// `print_tables` otherwise.
void EmitDocument(const GlobalOptions& g, const std::string& document, const std::string& output,
                  const std::function<void()>& print_tables);

/// Inside a catch block: prints the current exception as `omnitune <command>: error: ...` and
/// returns its exit code (2 bad input, 3 internal).
[[nodiscard]] int ReportCommandError(const std::string& command);

/// A manifest and every experiment's log.
struct LoadedDataset {
  ident::Dataset dataset;
  std::vector<ident::TimeSeries> logs;  ///< one per experiment, in manifest order
};
/// Loads a manifest and its logs on every core (throws std::invalid_argument on bad input);
/// `load` says what to keep of each log (ident: the used channels only).
[[nodiscard]] LoadedDataset LoadDataset(const std::string& manifest, const GlobalOptions& g,
                                        const ident::LoadOptions& load = {});

/// Creates the folder of --plots; throws std::invalid_argument naming the option.
void MakePlotsFolder(const std::string& dir);
/// Notes "wrote N figures to DIR".
void RecordFigures(const GlobalOptions& g, const std::vector<evaluation::FigureFile>& files, const std::string& dir);

/// Prints the margins of the four loops of `config` (design models) under `heading`: GM as a
/// ratio and in dB, PM [deg], DM [s], Ms.
void PrintMarginsOf(const tuning::ControllerConfig& config, const std::string& heading);

/// Throws std::invalid_argument "-o: '<path>' is the <option> input ..." when the output file
/// is one of the inputs (the same file, by any path): writing it would destroy what was read.
void RefuseOutputOverInput(const std::string& output, const std::vector<std::pair<std::string, std::string>>& inputs);

/// Throws std::invalid_argument "<option>: file '<path>' not found" unless the file exists.
void RequireFile(const std::string& path, const std::string& option);

}  // namespace omnitune::workflow
