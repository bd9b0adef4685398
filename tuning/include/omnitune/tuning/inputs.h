#pragma once
/// Readers of the documents tuning consumes: ident's `omnitune-models/1` (models.json) and
/// deadzone's `omnitune-deadzone/1` (deadzone.json), formats in docs/ident.md and docs/deadzone.md.
///
/// Only what tuning needs is read, strictly: a missing or ill-typed key, a wrong `format`, a
/// non-positive K or tau or a negative L throws std::invalid_argument "<file>: <key>: found ...,
/// expected ...". Keys tuning does not use are left alone (formats may grow).

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "omnitune/control/axis.h"
#include "omnitune/ident/dataset.h"
#include "omnitune/tuning/first_order.h"

namespace omnitune::tuning {

/// Fitted spread of a model's parameters (min and max over valid segments).
struct ParameterSpread {
  double K_min = 0.0, K_max = 0.0;
  double tau_min = 0.0, tau_max = 0.0;
  double L_min = 0.0, L_max = 0.0;
};

/// One box of the uncertainty region the margins are checked over: a group's parameter ranges
/// (models.json `uncertainty`: one motor in one motion, or one body motion).
struct RegionBox {
  std::string name;  ///< "w1 in v", "body v", or "fitted spread" (old files)
  std::string motor;  ///< the group's motor ("w1"), "" for a pooled group
  ParameterSpread range;
  /// When the file gives it: the group's mean (K, tau, L), the covariance of that mean
  /// (row-major) and the region's size in standard uncertainties (`uncertainty.sigmas`); the
  /// margins are then checked on that ellipsoid instead of the box's corners.
  std::optional<std::array<double, 9>> covariance;
  std::array<double, 3> mean{};
  double sigmas = 2.0;
};

/// Run-to-run statistics of one parameter over a group's valid segments (`statistics.*.<p>`):
/// what is given of n, mean and std (a value that is absent or not a number stays empty).
struct GroupStatistic {
  double n = 0.0;
  std::optional<double> mean, std;
};
/// K, tau and L of one group (each absent when the file has no object for it).
struct GroupStatistics {
  std::optional<GroupStatistic> K, tau, L;
};

/// One valid wheel-step segment (`segments[]` with kind wheel_step and valid true): the fitted
/// values and, when the file gives them, the half-widths of their 95 % intervals.
struct WheelSegmentFit {
  std::optional<double> K, tau, L;
  std::optional<double> K_half_width, tau_half_width, L_half_width;
};

/// One motor's wheel model (`motors.<name>.model`: the fit of its own wheel steps).
struct MotorModelInput {
  std::string name;  ///< the output channel of the motor ("w1")
  FirstOrderModel model;
};

struct ModelsInput {
  std::string path;
  /// `motors`, by name: one entry per motor of the wheel steps (empty in files without it).
  std::vector<MotorModelInput> motors;
  /// `supply_voltage.value` [V] and its channel: the motors' supply in the logs (0 and "": absent).
  double supply_voltage = 0.0;
  std::string supply_channel;
  FirstOrderModel wheel;                      ///< model.wheel
  std::array<FirstOrderModel, 3> body;        ///< model.body.{v, vn, w} (when has_body)
  /// False when the file has no model.body (motor-only logs): tune gives the wheel loop only.
  bool has_body = true;
  /// model.wheel.sample_period [s]: the median sample period of the wheel steps (0: absent).
  double wheel_sample_period = 0.0;
  std::optional<ParameterSpread> wheel_spread;  ///< statistics.wheel.all (else the envelope of v, vn, w)
  std::array<std::optional<ParameterSpread>, 3> body_spread;  ///< statistics.body.{v, vn, w}
  std::optional<control::WheelLayout> robot;      ///< top-level "robot" object, when present
  /// Boxes of the wheel loop's uncertainty region: `uncertainty.wheel` when present, else one
  /// box from wheel_spread (files written before the regions existed).
  std::vector<RegionBox> wheel_region;
  /// The same per body axis (`uncertainty.body`, else body_spread).
  std::array<std::vector<RegionBox>, 3> body_region;
  /// statistics.wheel.{v, vn, w} and statistics.wheel.all as given (the Monte-Carlo spread).
  std::array<std::optional<GroupStatistics>, 3> wheel_statistics;
  std::optional<GroupStatistics> wheel_statistics_all;
  /// False when the file has no `segments` list; else its valid wheel-step segments.
  bool has_segments = false;
  std::vector<WheelSegmentFit> wheel_segments;
};

/// Reads models.json.
[[nodiscard]] ModelsInput ReadModels(const std::string& path);
/// Parses models.json text held in memory exactly as ReadModels does after reading the file;
/// `path` names it in messages (the pipeline passes ident's result this way, the fuzzers their input).
[[nodiscard]] ModelsInput ParseModels(std::string_view text, const std::string& path);

struct DeadzoneInput {
  std::string path;
  /// False for an analysis in which no trial gave a dead zone (no `compensation` block; read
  /// only with require_compensation false): V0 and Vd are then 0.
  bool has_compensation = true;
  double V0 = 0.0;  ///< compensation.V0 [V], >= 0
  double Vd = 0.0;  ///< compensation.Vd [V], 0 <= Vd <= V0
  /// statistics.{v, vn, w}: the dead zones' run-to-run statistics, as given.
  std::array<std::optional<GroupStatistic>, 3> statistics;
};

/// Reads deadzone.json. Without `compensation` it throws unless require_compensation is false.
[[nodiscard]] DeadzoneInput ReadDeadzone(const std::string& path, bool require_compensation = true);

/// Parses deadzone.json text held in memory exactly as ReadDeadzone does after reading the file.
[[nodiscard]] DeadzoneInput ParseDeadzone(std::string_view text, const std::string& path,
                                          bool require_compensation = true);

}  // namespace omnitune::tuning
