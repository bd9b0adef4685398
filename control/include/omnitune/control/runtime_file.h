#pragma once
/// Reading and writing the runtime file (`omnitune-runtime/1`) in the four forms `omnitune
/// export` produces, with one key schema shared by the writers and the reader:
///
/// - ROS 2 parameter file: `<node>: {ros__parameters: {<tree>}}` (node `/**`, `name`, `/ns/name`);
/// - ROS 1 parameter YAML (for `rosparam load`): `<namespace>: {<tree>}` or the tree at the top;
/// - JSON: the tree as one object;
/// - C/C++ header: one constant per key, `<prefix>_<name>` (e.g. `omnitune_wheel_pi_Kc`), enums
///   as `int` with named constants whose values are the library's enum values.
///
/// The tree (dotted keys): format, generator.{tool,version,source}, robot.{wheel_angles_deg,
/// wheel_distance, wheel_diameter, wheel_signs}, wheel_pi.{Kc, Ti, period, v_max, anti_windup,
/// back_calculation_gain, reset_on_zero_reference, K, tau, L, tau_cl}, dead_zone.{V0, Vd},
/// pose.{period, settling_time, derivative_filter_tau, frame_rotation_term,
/// paper_acceleration_scale}, pose.{v,vn,w}.{Kc, Td, K, tau, ff_velocity_gain,
/// ff_acceleration_gain}, feedforward.{mode, time_window, point_spacing, window_speeds, window_M,
/// window_min, window_max}, trajectory.dt. docs/control.md lists types, units and defaults.
///
/// Numbers are written as the shortest text that reads back to the same double, always with a
/// decimal point (`24.0`, `5.0e-05`), so that YAML 1.1 (rosparam) and ROS 2 type them as floats
/// and every value reloads bit for bit.
///
/// The reader is a small hand-written parser of exactly these forms (block mappings with scalar
/// and flow-list values, JSON objects, the header's constant definitions): no YAML or JSON
/// library, so omnitune::control stays Eigen-only. Errors throw std::invalid_argument
/// "file:line:column: key: found ..., expected ...". Reading allocates; nothing here is per tick.

#include <map>
#include <string>
#include <vector>

#include "omnitune/control/runtime_config.h"

namespace omnitune::control {

enum class RuntimeFileFormat {
  kAuto,    ///< from the extension (.h/.hpp header, .json JSON) or the text, else YAML
  kYaml,    ///< ROS 2 or ROS 1 parameter YAML (the root is found by its keys)
  kJson,
  kHeader,
};

/// How a value was typed by its source.
enum class ConfigType {
  kUntyped,  ///< YAML plain scalar, JSON number, header literal: typed by its text
  kString,   ///< quoted string, or a string from a typed source
  kDouble,
  kInt,
  kBool,
  kNull,
};

struct ConfigScalar {
  ConfigType type = ConfigType::kUntyped;
  std::string text;  ///< the value's text (for kDouble/kInt/kBool: its spelling)
  int line = 0;      ///< 1-based; 0 when the source has no lines (a parameter server)
  int column = 0;
};

struct ConfigEntry {
  bool is_list = false;
  std::vector<ConfigScalar> items;  ///< one item for a scalar
  int line = 0;
  int column = 0;
};

/// A parsed source: dotted key -> value. Sources without a file (the ROS 1 node reading the
/// parameter server) fill it themselves and call RuntimeConfigFromTable.
using ConfigTable = std::map<std::string, ConfigEntry>;

/// Builds the configuration from a table; `source` names it in messages. Unknown keys, missing
/// required keys, wrong types, inconsistent derived values (ff gains) and invalid values
/// (RuntimeConfig::Check) throw std::invalid_argument with the location.
[[nodiscard]] RuntimeConfig RuntimeConfigFromTable(const ConfigTable& table, const std::string& source);

struct LoadOptions {
  RuntimeFileFormat format = RuntimeFileFormat::kAuto;
  /// Identifier prefix of the header's constants (export --prefix).
  std::string header_prefix = "omnitune";
};

/// Parses text in the given form into a table (YAML: the ROS root removed).
[[nodiscard]] ConfigTable ParseRuntimeTable(const std::string& text, const std::string& source,
                                            const LoadOptions& options = {});

/// Reads a runtime file.
[[nodiscard]] RuntimeConfig LoadRuntimeConfig(const std::string& path, const LoadOptions& options = {});
[[nodiscard]] RuntimeConfig ParseRuntimeConfig(const std::string& text, const std::string& source,
                                               const LoadOptions& options = {});

struct WriteOptions {
  /// generator.version and generator.source (the configuration the file was made from).
  std::string tool_version;
  std::string source;
  /// Extra lines: comments in YAML and the header, generator.notes in JSON.
  std::vector<std::string> notes;
  /// ROS 2 node name (`/**`, `name`, `/ns/name`; `*` / `**` segments allowed).
  std::string ros2_node = "omni_controller";
  /// ROS 1 namespace (`name`, `/ns/name`); empty: the tree at the top level.
  std::string ros1_namespace = "omni_controller";
  /// Header identifier prefix (a C identifier).
  std::string header_prefix = "omnitune";
  /// Firmware export (tuning/firmware.h): Q16.16 fixed point instead of 32-bit float.
  bool fixed_point = false;
};

/// The writers validate the configuration and the names (std::invalid_argument naming the key or
/// option, e.g. `--node: found 'a b', expected ...`).
[[nodiscard]] std::string WriteRuntimeRos2(const RuntimeConfig& config, const WriteOptions& options = {});
[[nodiscard]] std::string WriteRuntimeRos1(const RuntimeConfig& config, const WriteOptions& options = {});
[[nodiscard]] std::string WriteRuntimeJson(const RuntimeConfig& config, const WriteOptions& options = {});
[[nodiscard]] std::string WriteRuntimeHeader(const RuntimeConfig& config, const WriteOptions& options = {});

/// Shortest round-trip text of a finite double with a decimal point (`24.0`, `5.0e-05`).
[[nodiscard]] std::string FormatRuntimeDouble(double x);

}  // namespace omnitune::control
