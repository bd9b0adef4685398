#pragma once
/// The dataset manifest (`format: omnitune-dataset/1`, YAML) and the loading of its logs.
///
/// A manifest names CSV logs, how to read them, derived channels (muparser expressions over
/// columns and other channels), optional body-velocity channels v, vn, w computed from wheel
/// speeds through the inverse of paper eq. 3-4, and the experiments to analyse. See
/// docs/dataset.md for the format.

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "omnitune/control/axis.h"
#include "omnitune/control/kinematics.h"
#include "omnitune/ident/bag_reader.h"
#include "omnitune/ident/csv.h"
#include "omnitune/ident/timeseries.h"

namespace YAML {
class Node;
}

namespace omnitune::ident {

/// Reads a mecanum `robot:` block (kinematics: mecanum; half_length, half_width [m]; roller_angles
/// [deg], one magnitude or four; wheel_diameter [m]; wheel_signs) of the document `path`: the
/// one reader of the dataset's and the controller document's robot blocks. Throws
/// std::invalid_argument at the key at fault.
void ReadMecanumBlock(const std::string& path, const YAML::Node& node, control::WheelLayout* robot);

/// Channel (or column) names that carry the supply voltage of the motors [V] (a battery's):
/// ident reports the median of the first one a wheel-step log has, which tune takes as --v-max.
/// The identifier a column header starts with ("vbatt" of "vbatt (V)"; the whole name when it
/// is one).
[[nodiscard]] std::string LeadingIdentifier(const std::string& name);

inline constexpr const char* kSupplyChannelNames[] = {"supply_voltage", "vbatt", "v_batt", "vbat",
                                                      "battery_voltage", "v_supply", "vsupply"};


enum class ExperimentKind {
  kWheelStep,  ///< open-loop voltage steps of the wheel motors: input voltage, output wheel speed
  kBodyStep,   ///< closed-loop body-velocity reference steps: input reference, output v/vn/w
  kDeadzone,   ///< open-loop voltage staircases: input voltage, output wheel speed
  /// A closed-loop trajectory run: the robot's pose and the reference it was asked to follow
  /// (and optionally the commanded and measured body velocities), scored and calibrated against.
  kTrajectoryRun,
};

[[nodiscard]] const char* ToString(ExperimentKind kind) noexcept;

/// A derived channel: `name: expression`, with the manifest location for messages.
struct ChannelDef {
  std::string name;
  std::string expression;
  std::string where;  ///< "manifest.yaml:12:5"
  /// True for a manifest-wide channel: skipped in a log that lacks what it refers to (an
  /// error only if something needs it); per-experiment channels are always strict.
  bool optional = false;
  /// `name: {from_filename: 'regex'}`: the channel is the number that the regex's first group
  /// captures in the log's file name (a constant over the log); `expression` is then empty.
  std::string from_filename;
};

struct ReadSpec {
  CsvOptions csv;
  /// The time [s]: a column name, or an expression of columns (`secs + nsecs * 1e-9`), whose
  /// values are then shifted to start at zero.
  std::string time = "t";
  /// Optional expression of columns giving each row's logged sample period [s]: the time base
  /// is then the first time stamp plus the running sum of the periods (row k's period is the
  /// time from row k-1 to row k), so that jitter in the time stamps stays out of the fits.
  std::string sample_period;
  /// Name of the preset the options came from (empty: none). Presets: `5dpo-trajectory-log`
  /// (the 5DPO logger: 11 metadata lines, the first data row glued to the header, time in
  /// `time (s)`, rows with `traj (bool)` = 1 active).
  std::string preset;
  /// Channel that marks the rows of a trajectory run that count (non-zero: the trajectory is
  /// being played); empty: every row of the run (within its span).
  std::string active;
  BagOptions bag;          ///< a `.bag` log: read.topic and read.fields (bag_reader.h)
};

/// What a trajectory run recorded: channel names, by position.
struct TrajectoryRunSpec {
  /// "square", "square-th", "eight", or a reference file of `x, y, theta` lines (one point
  /// every 0.04 s at 1 m/s); `reference_path` is the file resolved against the manifest.
  std::string trajectory;
  std::string reference_path;
  double speed = 0.0;  ///< nominal speed [m/s], > 0
  int window = 0;      ///< M, the future-window size the run used
  std::vector<std::string> pose;       ///< x [m], y [m], theta [rad] of the robot (world frame)
  std::vector<std::string> reference;  ///< x_r, y_r, theta_r of the reference (world frame)
  std::vector<std::string> command;    ///< optional: commanded v, vn [m/s], w [rad/s] (robot frame)
  std::vector<std::string> velocity;   ///< optional: measured v, vn [m/s], w [rad/s] (robot frame)
};

struct ExperimentSpec {
  std::size_t index = 0;
  ExperimentKind kind = ExperimentKind::kWheelStep;
  control::Axis motion = control::Axis::kV;
  /// False when a wheel_step or deadzone experiment gives no `motion` (motor-only runs): its
  /// segments are grouped by motor only, its dead zone in the group "motors" (DeadzoneGroup),
  /// and `motion` is then meaningless.
  bool has_motion = true;
  std::string file;  ///< as written in the manifest
  std::string path;  ///< resolved against the manifest's folder
  std::vector<std::string> input;
  std::vector<std::string> output;
  /// [t0, t1] in the log's time base (key `window`; `span` for a trajectory run, whose
  /// `window` is M).
  std::optional<std::pair<double, double>> window;
  ReadSpec read;
  TrajectoryRunSpec run;  ///< kind trajectory_run only
  std::vector<ChannelDef> channels;       ///< manifest channels, overridden per experiment
  std::vector<std::string> body_velocity;  ///< wheel-speed channels (empty: none)
  std::string where;                      ///< manifest location of this experiment
};

struct Dataset {
  std::string path;  ///< the manifest file
  std::string name;
  std::optional<control::WheelLayout> robot;
  /// `simulated_robot`: the robot description (omnitune-robot/1) a simulated dataset was recorded
  /// from, resolved against the manifest's folder ("" when not given); the pipeline validates on
  /// it unless --robot names another.
  std::string simulated_robot;
  std::vector<ExperimentSpec> experiments;
};

/// Known read presets.
[[nodiscard]] std::vector<std::string> ReadPresets();

/// Parses and validates a manifest. Throws std::invalid_argument "file:line:col: key: what,
/// expected ..." for unknown keys or kinds, missing or ill-typed values.
[[nodiscard]] Dataset LoadManifest(const std::string& path);

/// Bounds of a manifest, far above any robot's dataset. A 355 KB manifest of 3,000 channels and
/// 3,000 experiments on one small log asked `inspect` for 24 GB and was killed by the system: each
/// experiment evaluates and holds every channel that applies to it.
inline constexpr std::size_t kMaxExperiments = 10'000;
/// Derived channels of one experiment, the manifest's and its own together.
inline constexpr std::size_t kMaxChannels = 1'000;
/// Channel definitions over all experiments (the sum of each experiment's channels): the
/// derived values of one log row, summed over the dataset.
inline constexpr std::size_t kMaxChannelUses = 1'000'000;

/// How ParseManifest treats the files a manifest names.
struct ManifestOptions {
  /// True: every log (and trajectory reference file) must exist and not be a folder, as
  /// LoadManifest requires. False: the names are only checked as paths (length, encoding), for
  /// a manifest whose logs are parsed from memory too (LoadExperimentText; the fuzz targets).
  bool check_files = true;
};

/// Parses and validates manifest text held in memory, exactly as LoadManifest does after
/// reading the file; `path` names it in messages and relative log paths resolve against its
/// folder.
[[nodiscard]] Dataset ParseManifest(std::string_view text, const std::string& path,
                                    const ManifestOptions& options = {});

/// What LoadExperiment keeps of a log.
struct LoadOptions {
  /// False: every column and every channel becomes a channel of the series (inspect, plots).
  /// True: only the channels the experiment uses (its input and output; for a trajectory run
  /// its pose, reference, command, velocity and active channels) and the time base are kept.
  /// Columns no channel is computed from are checked (every cell a finite number) but never
  /// stored; every channel is still computed and checked, then dropped if unused. The checks
  /// and the used channels are the same either way; the memory is that of the used channels
  /// and their sources (ident on large logs).
  bool only_used = false;
};

/// Reads one experiment's log: columns (by name, by position as col1.., and for a header
/// like `t (s)` also by its leading identifier `t`), derived channels in dependency order,
/// body-velocity channels v, vn, w, then the window. Checks that time strictly increases,
/// that every value is finite and that the input and output channels exist. Throws
/// std::invalid_argument naming the file, line, column or manifest key on any failure.
[[nodiscard]] TimeSeries LoadExperiment(const Dataset& dataset, const ExperimentSpec& experiment,
                                        const LoadOptions& options = {});

/// LoadExperiment with the log's CSV text held in memory (`experiment.path` names it in
/// messages); the same checks and channels.
[[nodiscard]] TimeSeries LoadExperimentText(const Dataset& dataset, const ExperimentSpec& experiment,
                                            std::string_view csv_text, const LoadOptions& options = {});

/// Fewest samples an experiment (after its window) may have.
inline constexpr std::size_t kMinSamples = 10;

}  // namespace omnitune::ident
