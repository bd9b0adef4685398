#pragma once
/// Runtime configurations generated from a controller configuration (`omnitune export`).
///
/// The configuration is mapped to the runtime's own aggregate (RuntimeConfigFrom) and written by
/// omnitune::control's writers (control/runtime_file.h), which share one key schema with the
/// runtime's loader: every runtime setting is in every format, numbers reload bit for bit.
/// - ROS 2 parameter file: `<node>: {ros__parameters: {...}}`, node `name`, `/ns/name` or `/**`.
/// - ROS 1 parameter YAML: the same tree under a namespace key (for `rosparam load`); floats
///   always with a decimal point (`5.0e-05`), which YAML 1.1 reads as floats.
/// - C/C++ header: `static constexpr` (C++) / `static const` (C) values with units in comments,
///   enums as `#define <PREFIX>_FEEDFORWARD_MODE_FULL 0` etc. (the library's enum values).
/// - JSON: the same tree as one object.
///
/// Before writing, CheckForExport recomputes the nominal margins of every loop from the models and
/// gains in the file (the stored margins block is not trusted: gains may have been edited).

#include <string>
#include <utility>
#include <vector>

#include "omnitune/control/runtime_file.h"
#include "omnitune/tuning/controller_config.h"

namespace omnitune::tuning {

/// What export found when re-checking a configuration.
struct ExportCheck {
  /// False when a loop is unstable or its Ms exceeds max_ms (the stored bound, else 2).
  bool accepted = true;
  /// Why it is not accepted, one line per loop.
  std::vector<std::string> failures;
  /// Non-fatal findings (a stored margins block that does not match the gains).
  std::vector<std::string> warnings;
  /// The recomputed margins, one line per loop (written into the file as notes).
  std::vector<std::string> notes;
};

/// Recomputes the nominal discrete-time margins (wheel PI at wheel_pi.period, pose PD per axis at
/// pose.period) from the models in the configuration. Throws std::invalid_argument when a model
/// is unusable (e.g. wheel_pi.K <= 0).
[[nodiscard]] ExportCheck CheckForExport(const ControllerConfig& config);

/// The formats; `options` names the node / namespace / prefix and carries the version, source
/// and notes recorded in the file. Throw std::invalid_argument for an invalid configuration or name.
[[nodiscard]] std::string ExportRos2(const ControllerConfig& config, const control::WriteOptions& options);
[[nodiscard]] std::string ExportRos1(const ControllerConfig& config, const control::WriteOptions& options);
[[nodiscard]] std::string ExportHeader(const ControllerConfig& config, const control::WriteOptions& options);
[[nodiscard]] std::string ExportJson(const ControllerConfig& config, const control::WriteOptions& options);

/// One export format of the registry: its `--format` name, what it is, the file name the pipeline
/// gives it, and its writer.
struct ExportFormat {
  const char* name;
  const char* description;
  const char* pipeline_file;  ///< a file, or the folder of a format that writes several files
  /// The one file's text (nullptr for a format of several files).
  std::string (*write)(const ControllerConfig& config, const control::WriteOptions& options);
  /// The files (name, text) of a format written into a folder, else nullptr.
  std::vector<std::pair<std::string, std::string>> (*write_files)(const ControllerConfig& config,
                                                                  const control::WriteOptions& options) = nullptr;
  /// True when it takes a controller of the wheel loops alone (no pose loop).
  bool wheel_only = false;
};
/// Every format, in the order `export --help` and the pipeline list them (tuning/src/export.cc).
/// A new format is a writer and a row there.
[[nodiscard]] const std::vector<ExportFormat>& ExportFormats();
/// The format named `name`, or nullptr.
[[nodiscard]] const ExportFormat* FindExportFormat(const std::string& name);
/// "ros2, ros1, header or json", for messages.
[[nodiscard]] std::string ExportFormatChoices();

/// Shorthands with default options and the given ROS 2 node, ROS 1 namespace (empty: top level),
/// header prefix.
[[nodiscard]] std::string ExportRos2(const ControllerConfig& config, const std::string& node = "omni_controller");
[[nodiscard]] std::string ExportRos1(const ControllerConfig& config, const std::string& ns = "omni_controller");
[[nodiscard]] std::string ExportHeader(const ControllerConfig& config, const std::string& prefix = "omnitune");

}  // namespace omnitune::tuning
