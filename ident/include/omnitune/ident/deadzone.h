#pragma once
/// Dead-zone analysis of open-loop voltage staircases and the compensation block's parameters.
///
/// A trial applies a staircase of input voltages V_i [V] to the motors i of one type of motion
/// (each level held for a while, possibly back to 0 V in between) and logs the wheel speeds
/// y_i [rad/s]. For every hold of a constant input level the analysis decides whether each
/// wheel stayed at rest, then reads the trial's
///   dead zone  = the largest level at which the robot stayed at rest, and
///   breakaway  = the first (smallest) level at which it moved
/// (paper section 3.2 and Table 2: "the voltage up to which the robot remained stopped").
///
/// "At rest" is measured from the data, per output channel:
///   y0    = median of y over the zero-input holds                    [rad/s]
///   sigma = 1.4826 * median |y - y0| over the same samples (MAD)     [rad/s]
///   q     = the output's quantum (smallest step between its values; one encoder tick per
///           sample period for an encoder, ~0 for an analogue sensor)  [rad/s]
///   band  = max(q, noise_sigmas * sigma)
/// and a wheel moves during a hold when |median(y - y0)| over the settled part of the hold
/// exceeds the band: it turned for most of the hold by more than rest can produce (one quantum
/// of flicker, or noise_sigmas standard deviations). The median ignores short stick-slip bursts,
/// elastic wind-up at the start of a hold and encoder glitches (samples read as 0 or doubled).
///
/// Several wheels: the robot is at rest only if every driven wheel is at rest, so a hold
/// counts as moving as soon as one wheel moves, and the trial's dead zone is set by the first
/// wheel to move (the "deciding" channel: of the wheels moving at the breakaway hold, the one
/// with the largest |V|, then the first listed). Levels are ordered by the drive
/// s = max_i |V_i| and the dead zone and breakaway are reported as the deciding wheel's |V|.
///
/// Only holds entered from rest (every wheel at rest just before the hold) are observations of
/// static friction; the others are listed but not used. Real staircases are not always
/// consistent (friction varies, a hold can break away late or a driver can drop out), so the
/// threshold between rest and motion is the one that misclassifies the fewest used holds
/// (ties: the lowest, which is the conservative side for the compensation); the holds that
/// disagree with it are counted in `errors`.
///
/// Directions: holds are grouped by the sign of the first driven input; each direction is
/// analysed on its own and the trial reports the direction with the smaller dead zone.
///
/// Compensation (paper Algorithm 1): V0 = v0_ratio * min over motions of the median dead zone,
/// Vd = V0 * (1 - reduction); paper: 0.8 * 1.6288 V = 1.3030 V and 0.4 * V0 = 0.5212 V.

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "omnitune/ident/dataset.h"
#include "omnitune/common/statistics.h"
#include "omnitune/ident/timeseries.h"

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;

struct DeadzoneOptions {
  /// Time skipped at the start of every hold before judging rest or motion [s], > 0; at most
  /// half of a hold is skipped. Also the window before a hold that tells whether it started
  /// from rest.
  double settle_time = 0.3;
  /// Shortest constant-input run that counts as a hold [s], > 0; shorter runs are transitions.
  double min_hold = 0.5;
  /// Two input samples belong to the same level when they differ by at most this fraction of
  /// the level (floor: the same fraction of 5 % of the channel's largest |V|), in (0, 0.5).
  double level_tolerance = 0.01;
  /// Width of the at-rest band in robust standard deviations of the zero-input output, > 0.
  double noise_sigmas = 3.0;

  /// Throws std::invalid_argument naming the field, its value and the constraint.
  void Validate() const;
};

/// Outcome of one trial (or one direction of it).
enum class DeadzoneStatus {
  kOk,               ///< dead zone and breakaway found
  kNoStaircase,      ///< the input never holds a non-zero level for min_hold
  kNoRestReference,  ///< no zero-input hold to measure the at-rest noise on
  kNeverMoved,   ///< no hold entered from rest made any wheel move: dead zone above the staircase
  kNeverRested,  ///< every hold entered from rest moved (or none was entered from rest)
  kNoThreshold,  ///< every at-rest hold is above every moving one: no dead zone fits
};
[[nodiscard]] const char* ToString(DeadzoneStatus status) noexcept;

/// The at-rest band of one output channel.
struct DeadzoneNoise {
  std::string input;        ///< input channel name
  std::string output;       ///< output channel name
  double offset = 0.0;      ///< y0 [output units]
  double sigma = 0.0;       ///< robust standard deviation at zero input
  double quantum = 0.0;     ///< q, 0 if the channel takes fewer than two values
  double band = 0.0;        ///< max(q, noise_sigmas * sigma)
  std::size_t samples = 0;  ///< zero-input samples used
};

/// One hold of a constant input level.
struct DeadzoneHold {
  double t_start = 0.0;          ///< first sample [s, log time base]
  double t_end = 0.0;            ///< last sample [s]
  std::vector<double> level;     ///< median input per pair [V]
  std::vector<double> response;  ///< |median(y - y0)| over the settled part, per pair
  std::vector<bool> moving;      ///< response > band, per driven pair
  bool zero = false;             ///< every input at 0 V
  int direction = 0;             ///< sign of the first driven input (0 for a zero hold)
  double drive = 0.0;            ///< s = max_i |level_i| [V]
  bool moved = false;            ///< some driven wheel moved
  bool from_rest = false;        ///< every wheel at rest just before the hold
  bool used = false;             ///< counted in the rest/motion threshold
  bool disagrees = false;        ///< used, and on the wrong side of the chosen threshold
};

/// The result for one direction of a staircase.
struct DeadzoneDirection {
  int sign = 1;
  DeadzoneStatus status = DeadzoneStatus::kNeverMoved;
  std::string message;
  double dead_zone = 0.0;          ///< deciding wheel's |V| at the largest at-rest level [V]
  double breakaway = 0.0;          ///< deciding wheel's |V| at the first moving level [V]
  std::size_t channel = 0;         ///< index of the deciding pair
  std::size_t dead_zone_hold = 0;  ///< index into holds
  std::size_t breakaway_hold = 0;
  std::size_t used = 0;    ///< holds used for the threshold
  std::size_t errors = 0;  ///< used holds on the wrong side of it
};

struct DeadzoneTrialResult {
  DeadzoneStatus status = DeadzoneStatus::kNoStaircase;
  std::string message;               ///< why it failed, or notes on an inconsistent staircase
  double dead_zone = 0.0;            ///< of the reported direction [V]
  double breakaway = 0.0;            ///< [V]
  int direction = 1;                 ///< the reported direction
  std::string channel;               ///< deciding output channel
  std::string input;                 ///< its input channel
  std::size_t errors = 0;            ///< holds that disagree with the threshold, reported direction
  std::vector<DeadzoneNoise> noise;  ///< one per pair
  std::vector<DeadzoneHold> holds;   ///< every hold, in time order
  std::vector<DeadzoneDirection> directions;

  [[nodiscard]] bool ok() const noexcept { return status == DeadzoneStatus::kOk; }
};

/// Analyses one staircase log: `inputs[i]` (voltage [V]) drives the wheel whose speed is
/// `outputs[i]`. Throws std::invalid_argument when the lists are empty or of different
/// lengths, a channel is missing (naming the log), or the options are invalid; a staircase
/// that shows no dead zone is reported in the result's status.
[[nodiscard]] DeadzoneTrialResult AnalyseDeadzone(const TimeSeries& log,
                                                  const std::vector<std::string>& inputs,
                                                  const std::vector<std::string>& outputs,
                                                  const DeadzoneOptions& options = {});

/// The group a dead-zone trial is counted in: its motion's name ("v", "vn", "w"), or
/// kMotorsGroup for a trial without a motion (motor-only staircases).
inline constexpr const char* kMotorsGroup = "motors";
[[nodiscard]] std::string DeadzoneGroup(bool has_motion, control::Axis motion);

/// Paper Table 2: statistics of the trials' dead zones [V] per group (DeadzoneGroup: per type
/// of motion, "motors" for trials without one; groups without trials are absent).
[[nodiscard]] std::map<std::string, SummaryStatistics> SummariseDeadzones(
    const std::vector<std::pair<std::string, double>>& dead_zones);

/// Parameters of the compensation block (paper Algorithm 1, section 3.2).
struct CompensationOptions {
  /// V0 = v0_ratio * the smallest per-motion median dead zone, in (0, 1]. Paper: 0.8; the
  /// authors' simulator used 0.9.
  double v0_ratio = 0.8;
  /// Vd = V0 * (1 - reduction): the dead zone is reduced by this fraction, in [0, 1) so that
  /// Vd > 0 and the motors can still stop. Paper: 0.6.
  double reduction = 0.6;

  void Validate() const;
};

enum class CompensationStatus {
  kOk,             ///< V0 and Vd computed, V0 below every trial's dead zone
  kV0NotBelowAll,  ///< computed, but V0 >= some trial's dead zone: the robot may not stop there
  kNoTrials,       ///< no dead zone to compute from
};

struct CompensationResult {
  CompensationStatus status = CompensationStatus::kNoTrials;
  std::string message;
  double V0 = 0.0;                  ///< [V]
  double Vd = 0.0;                  ///< [V]
  std::string from_motion;          ///< the group (motion) with the smallest median
  double median = 0.0;              ///< that median [V]
  double min_dead_zone = 0.0;       ///< smallest trial dead zone over all motions [V]
  std::string min_motion;           ///< the group (motion) of that trial
};

/// V0 and Vd from the per-motion statistics (SummariseDeadzones, or the paper's Table 2):
/// the smallest median sets V0, the smallest `min` is checked against it. Throws
/// std::invalid_argument on invalid options.
[[nodiscard]] CompensationResult ComputeCompensation(
    const std::map<std::string, SummaryStatistics>& statistics, const CompensationOptions& options = {});

}  // namespace omnitune::ident
