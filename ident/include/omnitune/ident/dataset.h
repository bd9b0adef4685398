#pragma once
/// The dataset manifest (`format: omnitune-dataset/1`, YAML) and the loading of its logs.
///
/// A manifest names CSV logs, how to read them, derived channels (muparser expressions over
/// columns and other channels), optional body-velocity channels v, vn, w computed from wheel
/// speeds through the inverse of paper eq. 3-4, and the experiments to analyse. See
/// INTERFACES.md for the format.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "omnitune/control/kinematics.h"
#include "omnitune/ident/bag_reader.h"
#include "omnitune/ident/csv.h"
#include "omnitune/ident/timeseries.h"

namespace omnitune::ident {

enum class ExperimentKind {
  kWheelStep,  ///< open-loop voltage steps of the wheel motors: input voltage, output wheel speed
  kBodyStep,   ///< closed-loop body-velocity reference steps: input reference, output v/vn/w
  kDeadzone,   ///< open-loop voltage staircases: input voltage, output wheel speed
};

/// The type of motion an experiment excites.
enum class Motion { kV, kVn, kW };

[[nodiscard]] const char* ToString(ExperimentKind kind) noexcept;
[[nodiscard]] const char* ToString(Motion motion) noexcept;
/// Parses "v", "vn", "w"; std::nullopt otherwise.
[[nodiscard]] std::optional<Motion> ParseMotion(const std::string& text) noexcept;

/// The robot section of a manifest.
struct RobotSpec {
  /// "omni3" (paper layout, angles -60/60/180 deg) or "omni" (angles given).
  std::string kinematics = "omni3";
  /// Wheel geometry, one entry per wheel, already expanded from scalars.
  std::vector<double> wheel_angles_deg;
  std::vector<double> wheel_distance;  ///< l [m]
  std::vector<double> wheel_diameter;  ///< D [m]
  std::vector<double> wheel_signs;     ///< +1 / -1

  [[nodiscard]] control::OmniKinematicsParams KinematicsParams() const;
};

/// A derived channel: `name: expression`, with the manifest location for messages.
struct ChannelDef {
  std::string name;
  std::string expression;
  std::string where;  ///< "manifest.yaml:12:5"
  /// True for a manifest-wide channel: skipped in a log that lacks what it refers to (an
  /// error only if something needs it); per-experiment channels are always strict.
  bool optional = false;
};

struct ReadSpec {
  CsvOptions csv;
  std::string time = "t";  ///< name of the time column [s]
  BagOptions bag;          ///< a `.bag` log: read.topic and read.fields (bag_reader.h)
};

struct ExperimentSpec {
  std::size_t index = 0;
  ExperimentKind kind = ExperimentKind::kWheelStep;
  Motion motion = Motion::kV;
  std::string file;  ///< as written in the manifest
  std::string path;  ///< resolved against the manifest's folder
  std::vector<std::string> input;
  std::vector<std::string> output;
  std::optional<std::pair<double, double>> window;  ///< [t0, t1] in the log's time base
  ReadSpec read;
  std::vector<ChannelDef> channels;       ///< manifest channels, overridden per experiment
  std::vector<std::string> body_velocity;  ///< wheel-speed channels (empty: none)
  std::string where;                      ///< manifest location of this experiment
};

struct Dataset {
  std::string path;  ///< the manifest file
  std::string name;
  std::optional<RobotSpec> robot;
  std::vector<ExperimentSpec> experiments;
};

/// Parses and validates a manifest. Throws std::invalid_argument "file:line:col: key: what,
/// expected ..." for unknown keys or kinds, missing or ill-typed values.
[[nodiscard]] Dataset LoadManifest(const std::string& path);

/// Reads one experiment's log: columns (by name, by position as col1.., and for a header
/// like `t (s)` also by its leading identifier `t`), derived channels in dependency order,
/// body-velocity channels v, vn, w, then the window. Checks that time strictly increases,
/// that every value is finite and that the input and output channels exist. Throws
/// std::invalid_argument naming the file, line, column or manifest key on any failure.
[[nodiscard]] TimeSeries LoadExperiment(const Dataset& dataset, const ExperimentSpec& experiment);

/// Fewest samples an experiment (after its window) may have.
inline constexpr std::size_t kMinSamples = 10;

}  // namespace omnitune::ident
