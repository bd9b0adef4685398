#pragma once
// The command line's plumbing: the subcommands' registry and Main.

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "omnitune/workflow/context.h"

namespace omnitune::app {

// The workflow's names (exit codes, GlobalOptions, the steps and commands) are the front end's.
using namespace omnitune::workflow;  // NOLINT(google-build-using-namespace): the app is the workflow's front end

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
void RegisterCheck(CLI::App& app, Registry& reg);
void RegisterExperiment(CLI::App& app, Registry& reg);

/// Runs the whole command line; returns the process exit code.
int Main(int argc, char** argv);

/// The allocator settings of the omnitune process (Main calls it first; the benchmarks too, so
/// that they measure what the command does): memory freed after one log is kept for the next
/// instead of going back to the kernel, which would fault and zero it in again page by page.
/// A log's columns (tens of MB) then come from the heap, not from a fresh mapping each.
void KeepFreedMemoryForReuse();

/// A command's default output (the option not given) never replaces an existing file: throws
/// std::invalid_argument telling to give -o explicitly.
void RefuseImplicitOverwrite(const CLI::Option& option, const std::string& path);

}  // namespace omnitune::app
