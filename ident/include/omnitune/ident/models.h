#pragma once
/// Step-response identification of a whole dataset: segmentation and fit of every
/// (input, output) pair of every step experiment, statistics per kind and motion (the paper's
/// Tables 1 and 3) and the chosen models, written as `omnitune-models/1` (docs/ident.md).
///
/// Model choice (Sousa et al., Sections 3 and 4):
///   wheel, rule paper:  the mean over motions (v, vn, w) of the per-motion means (Table 1);
///   wheel, rule mean / median: the pooled mean / median of all valid wheel segments;
///   body,  rule paper / median: the per-motion median (Table 3); rule mean: per-motion mean.

#include <array>
#include <limits>
#include <map>
#include <optional>
#include <functional>
#include <string>
#include <vector>

#include "omnitune/ident/dataset.h"
#include "omnitune/ident/first_order.h"
#include "omnitune/ident/plot.h"
#include "omnitune/common/statistics.h"
#include "omnitune/ident/step_fit.h"
#include "omnitune/ident/step_segment.h"
#include "omnitune/ident/timeseries.h"
#include "omnitune/ident/zero_step.h"

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;

enum class ModelRule { kPaper, kMean, kMedian };

[[nodiscard]] const char* ToString(ModelRule rule) noexcept;
/// Parses "paper", "mean", "median"; std::nullopt otherwise.
[[nodiscard]] std::optional<ModelRule> ParseModelRule(const std::string& text) noexcept;

struct IdentOptions {
  SegmentOptions segment;
  StepFitOptions fit;
  ModelRule wheel_rule = ModelRule::kPaper;
  ModelRule body_rule = ModelRule::kPaper;
  /// Half-width of the uncertainty regions (UncertaintyGroup) in standard uncertainties of the
  /// group's mean, > 0 (2: about 95 % per parameter for a normal estimate).
  double region_sigmas = 2.0;
  /// Threads fitting the segments (0: every core). Each segment is fitted on its own, so the
  /// report does not depend on it.
  int threads = 0;

  /// Throws std::invalid_argument naming the field at fault.
  void Validate() const;
};

/// One step found in one (input, output) pair.
struct SegmentReport {
  std::size_t experiment = 0;
  std::string file;  ///< as written in the manifest
  ExperimentKind kind = ExperimentKind::kWheelStep;
  control::Axis motion = control::Axis::kV;
  std::string input;
  std::string output;
  StepSegment segment;
  StepFitResult fit;
  bool has_motion = true;  ///< false for a wheel_step experiment without `motion`
  bool valid = false;  ///< segment and fit both valid
  std::string reason;  ///< the first reason it is not ("" when valid)
  /// Fit data kept for plots: time, input and output of the fit window.
  StepFitData data;
  /// With the dead time fitted, the model choice of DeadTimeChoice: the segment fitted again
  /// with L = 0 (bounded to 1 us in the same solver), and both fits' scores over the `compared`
  /// samples, sum ln(1 + (e / s)^2), e the residual and s the holds' noise floor (hold_sigma);
  /// NaN and 0 otherwise.
  double score_free_l = std::numeric_limits<double>::quiet_NaN();
  double score_zero_l = std::numeric_limits<double>::quiet_NaN();
  std::size_t compared = 0;
  /// Over-actuated robots (more wheels than the three body velocities), wheel steps with a
  /// motion: the share of the wheel speeds held after the step that no body motion explains,
  /// |w - J J+ w| / |w| (J the kinematics). A wheel that slips or an encoder that lies shows
  /// here (with four wheels the residual has one dimension, shared by every wheel, so it does
  /// not say which); above kMaxKinematicResidual ident flags the segment (wheel steps recorded
  /// with the wheels off the floor have no such constraint, so it is not left out). NaN when not computed.
  double kinematic_residual = std::numeric_limits<double>::quiet_NaN();
};

/// Kinematic residual above which ident flags a wheel-step segment (a share of the wheel speeds).
inline constexpr double kMaxKinematicResidual = 0.03;

/// Whether one group's data support a dead time: an Akaike information criterion of its valid
/// segments fitted with L free against L = 0, summed over the segments,
///   dAIC = sum_i (S0_i - S1_i) - 2 m
/// with S the score sum_k ln(1 + (e_k / s_i)^2) of a fit's residuals e_k in units of the
/// segment's noise floor s_i (the -2 log-likelihood of a Cauchy error, close to the Gaussian z^2
/// for residuals of the noise's size and robust to encoder spikes), m segments, one parameter
/// each. dAIC >= kDeadTimeSupported: the data support the dead time; dAIC < kDeadTimeNotSupported:
/// L = 0 fits as well (the simpler model); between: weak support.
struct DeadTimeChoice {
  std::string kind, motion, motor;  ///< the group, as UncertaintyGroup
  std::size_t segments = 0;
  double delta_aic = 0.0;
  std::string verdict;  ///< "supported", "weak" or "not supported"
};
inline constexpr double kDeadTimeSupported = 10.0;
inline constexpr double kDeadTimeNotSupported = 2.0;

struct ParameterStatistics {
  SummaryStatistics K, tau, L;
};

/// statistics[kind]["v" | "vn" | "w" | "all"], kind "wheel" or "body"; valid segments only.
using StatisticsTable = std::map<std::string, std::map<std::string, ParameterStatistics>>;

/// One parameter of an uncertainty region: the group's mean, the standard uncertainty of that
/// mean, and the region [lo, hi] = mean -/+ region_sigmas * u (lo clipped to K, tau > 0, L >= 0).
struct ParameterRegion {
  double mean = 0.0;
  double u = 0.0;
  double lo = 0.0;
  double hi = 0.0;
};

/// The plant of one group of segments: one motor (output channel) in one motion for wheel
/// steps, one motion for body steps. Its standard uncertainty per parameter combines the
/// run-to-run spread and the fits' own intervals:
///   u = sqrt((s^2 + se^2) / n)
/// with n the group's valid segments, s their sample standard deviation (0 for n = 1) and se
/// the RMS of their standard errors (95 % half-width / 1.96). The same in full: the covariance
/// of the group's mean (K, tau, L) is (S + mean of the fits' covariances) / n, S the sample
/// covariance of the fits, so the tau/L trade-off of a fit (negatively correlated estimates)
/// is kept. The tuning step checks its margins on the ellipsoid of region_sigmas standard
/// uncertainties of every group (never on points that mix groups).
struct UncertaintyGroup {
  std::string kind;    ///< "wheel" or "body"
  std::string motion;  ///< "v", "vn", "w", or "" (wheel steps without motion)
  std::string motor;   ///< output channel (wheel), "" (body)
  std::size_t n = 0;
  ParameterRegion K, tau, L;
  std::array<double, 9> covariance{};  ///< of the mean (K, tau, L), row-major
};

/// Per-motor results of the wheel steps: statistics by motion ("all" pooled) and the model by
/// the wheel rule applied to that motor's segments only.
struct MotorReport {
  std::map<std::string, ParameterStatistics> statistics;
  FirstOrderModel model;
};

struct IdentReport {
  std::vector<SegmentReport> segments;
  StatisticsTable statistics;
  std::optional<FirstOrderModel> wheel_model;      ///< absent without valid wheel segments
  std::map<std::string, FirstOrderModel> body_model;  ///< per motion with valid segments
  /// Wheel steps per motor (output channel), with valid segments.
  std::map<std::string, MotorReport> motors;
  /// Uncertainty regions, wheel groups first (by motor, then motion), then body motions.
  std::vector<UncertaintyGroup> uncertainty;
  /// With the dead time fitted: per group of `uncertainty`, whether its data support it.
  std::vector<DeadTimeChoice> dead_time;
  IdentOptions options;
  /// The dead zone implied by the wheel steps from and to zero (zero_step.h): each fitted step
  /// whose fit passes the validity criteria, against its motor's gain (the pooled wheel gain
  /// for a motor without valid non-zero steps). These steps do not enter K, tau or L.
  StepDeadZoneReport step_dead_zone;
  /// Experiments skipped (dead-zone staircases are not step experiments), with why.
  std::vector<std::string> notes;
  /// The motors' supply voltage [V]: the median of a supply channel (kSupplyChannelNames) over
  /// the wheel-step logs that have one, and its name ("" when no log has one).
  std::string supply_channel;
  double supply_voltage = 0.0;

  [[nodiscard]] std::size_t valid_count() const;
};

/// Segments and fits every wheel_step and body_step experiment of `dataset` (logs as loaded by
/// LoadExperiment, in manifest order), then the statistics and models.
[[nodiscard]] IdentReport Identify(const Dataset& dataset, const std::vector<TimeSeries>& logs,
                                   const IdentOptions& options = {});

/// The `omnitune-models/1` JSON document (docs/ident.md), plus a top-level "robot" object
/// copied from the manifest (scalars when all wheels agree, wheel_angles when not omni3).
[[nodiscard]] std::string ModelsJson(const IdentReport& report, const Dataset& dataset);

/// What PlotSegments draws.
struct SegmentPlotOptions {
  /// Also one larger page per segment (`segment_<NNN>.png`); the overview pages always.
  bool segments = false;
  /// Called after each file (files written so far, files in all), e.g. for a progress line.
  std::function<void(std::size_t, std::size_t)> progress;
  /// Worker processes drawing the files (common::ProcessParallelFor; PLplot keeps global state,
  /// so threads cannot share it): 0 every core, 1 one after the other in this process.
  int processes = 0;
};

/// Draws the segments (data, kept and rejected samples, model) to `dir/overview.png` (paged as
/// overview_<k>.png, 11 segments a page) and, with options.segments, each to
/// `dir/segment_<NNN>.png` (through plot.h), in options.processes worker processes. Returns the
/// files written (overview pages first). Throws std::invalid_argument when `dir` is not a folder
/// or a file cannot be written.
std::vector<std::string> PlotSegments(const IdentReport& report, const std::string& dir,
                                      const SegmentPlotOptions& options = {});

/// The overview's tiles, one per segment in report order (kOverviewTilesPerPage to a page), as
/// data for other renderers (report.html's interactive charts).
inline constexpr std::size_t kOverviewTilesPerPage = 11;
[[nodiscard]] std::vector<Plot> SegmentOverviewTiles(const IdentReport& report);

/// Human-readable tables: one line per segment, the statistics, the chosen models.
[[nodiscard]] std::string ModelsTable(const IdentReport& report);

}  // namespace omnitune::ident
