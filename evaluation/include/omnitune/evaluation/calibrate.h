#pragma once
/// Calibration of the simulated closed loop against recorded trajectory runs (score.h): the
/// loop parameters of the robot description (plant/robot.h, LoopParams: command latency, pose
/// latency, wheel-reference lag) are searched (NLopt, derivative-free, bounded) so that the
/// simulation, replaying every run with the controller it was recorded with (its trajectory,
/// speed and M), reproduces the run's error measures. The cost is the mean over runs of
///
///   sum_m w_m ln(sim_m / real_m)^2,   m in {e_d,avg, e_d,max, e_t,avg, e_t,max (to the visited
///   points), e_theta,avg, e_theta,max, e_h_paper},   w = 1 except w(e_theta) = 0.5, w(e_h) = 2
///
/// plus, for runs that logged the commanded and measured body velocity, the squared log ratio
/// of the closed-loop time constant tau + L (simulated against fitted, per axis fitted on both).
/// Log ratios weigh a run at 0.5 m/s like one at 1 m/s, and the e_h(M) curve's shape (both
/// its minimum and its flanks) is what gets matched, not only its lowest point.
///
/// PredictRuns replays runs on a given robot and compares per trajectory and speed: the optimal
/// M (by e_h_paper), e_h_paper at the real optimum, and the median relative error of e_h_paper
/// over the whole curve.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "omnitune/control/pose_controller.h"
#include "omnitune/plant/plant.h"
#include "omnitune/plant/robot.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/evaluation/score.h"
#include "omnitune/evaluation/validation.h"

#include "omnitune/evaluation/design.h"

namespace omnitune::evaluation {

/// The loop parameters calibrate can fit.
enum class LoopParameter { kCommandLatency, kPoseLatency, kReferenceLag };
[[nodiscard]] const char* ToString(LoopParameter p) noexcept;
/// Parses command_latency, pose_latency, reference_lag; std::nullopt otherwise.
[[nodiscard]] std::optional<LoopParameter> ParseLoopParameter(const std::string& name) noexcept;

struct CalibrationOptions {
  /// Parameters to fit (the others keep the base robot's values); at least one, no repeats.
  /// By default a delay and a lag, which shape the loop differently; a pose latency acts on
  /// the tracking errors almost exactly like a command latency, so fitting both at once leaves
  /// their split undetermined (add it when the runs log what tells them apart).
  std::vector<LoopParameter> parameters = {LoopParameter::kCommandLatency, LoopParameter::kReferenceLag};
  /// Upper bounds [s] of the latencies and of the reference lag, in (0, 1].
  double max_latency = 0.3;
  double max_reference_lag = 0.5;
  /// Largest number of cost evaluations (each replays every run), >= 1.
  int max_evaluations = 30;
  /// Feed-forward the runs were recorded with (nullopt: the configuration's mode).
  std::optional<control::FeedForwardMode> feedforward;
  /// Plant and seed of the replays.
  plant::PlantKind plant = plant::PlantKind::kBullet;
  std::uint64_t seed = 1;
  /// Worker threads (0: all hardware threads); the results do not depend on it.
  int threads = 0;
  /// Tolerated mismatch between the controller's pose period and a run's sample period,
  /// relative, in (0, 1).
  double period_tolerance = 0.05;
  /// Called after every evaluation with its number, the parameter values and the cost.
  std::function<void(int, const plant::LoopParams&, double)> progress;

  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// Checks that `config` can replay the runs: its pose period matches every run's sample period
/// and every run's M is a valid window. Throws std::invalid_argument naming the run's file.
void CheckRunsMatchController(const std::vector<RecordedRun>& runs, const ControllerConfig& config,
                              double period_tolerance = 0.05);

/// Replays one recorded run in simulation: its trajectory, speed and M, with `mode`.
[[nodiscard]] ValidationResult ReplayRun(const ControllerConfig& config, const plant::RobotDescription& robot,
                                         const RecordedRun& run, control::FeedForwardMode mode,
                                         const ValidationOptions& options);

/// The simulated counterpart of a recorded run (its trace as a RecordedRun), for ScoreRun.
[[nodiscard]] RecordedRun AsRecordedRun(const RecordedRun& real, const ValidationResult& sim);

/// Cost of one run (see the header comment); `sim_closed_loop` may be null.
[[nodiscard]] double RunCost(const ScoredRun& real, const ScoredRun& sim);

struct CalibrationRun {
  std::size_t experiment = 0;
  std::string file, trajectory;
  double speed = 0.0;
  int window = 0;
  TrackingMetrics real, before, after;
  double cost_before = 0.0, cost_after = 0.0;
};

struct CalibrationStep {
  int evaluation = 0;
  plant::LoopParams loop;
  double cost = 0.0;
};

/// What the runs say about one fitted loop parameter at the solution: from a forward-difference
/// Jacobian of the per-run, per-measure log ratios (one more replay of every run per parameter),
/// its standard uncertainty and 95 % interval (the residual variance scaling), and whether the
/// search ended at a bound of its box.
struct LoopParameterFit {
  LoopParameter parameter{};
  double value = 0.0, sigma = 0.0, lo = 0.0, hi = 0.0;  ///< [s]
  bool at_lower = false, at_upper = false;
  bool determined = true;  ///< sigma at most a quarter of the box
};

struct CalibrationResult {
  plant::RobotDescription robot;  ///< the base robot with the fitted loop parameters
  plant::LoopParams before, after;
  double cost_before = 0.0, cost_after = 0.0;
  int evaluations = 0;
  std::string message;  ///< NLopt's stop reason
  std::string start;    ///< where the search started, when not from the base robot's loop
  std::vector<CalibrationRun> runs;
  std::vector<CalibrationStep> path;  ///< every evaluation, in order
  /// The fitted parameters at the solution (empty when nothing was searched), and the pairs whose
  /// estimates correlate beyond 0.9 ("command_latency and reference_lag (correlation -0.95)").
  std::vector<LoopParameterFit> fits;
  std::vector<std::string> confounded;
};

/// Fits the loop parameters of `base` to `runs`. Throws std::invalid_argument for bad options,
/// no runs, or runs the controller does not match.
[[nodiscard]] CalibrationResult Calibrate(const std::vector<RecordedRun>& runs, const ControllerConfig& config,
                                          const plant::RobotDescription& base, const CalibrationOptions& options);

/// Real against simulated, per trajectory and speed.
struct CurvePrediction {
  std::string trajectory;
  double speed = 0.0;
  int real_optimal_M = 0, sim_optimal_M = 0;       ///< by e_h_paper
  double real_at_optimum = 0.0, sim_at_optimum = 0.0;  ///< e_h_paper at the real optimal M
  double optimum_error = 0.0;       ///< |sim - real| / real at the real optimum
  double median_curve_error = 0.0;  ///< median over M of |sim - real| / real
  std::vector<CurvePoint> real, sim;
};

struct PredictionResult {
  std::vector<CurvePrediction> curves;
  std::vector<ScoredRun> real, sim;  ///< per run, in input order
};

/// Compares the metrics of real runs with those of their simulated replays (the same order).
[[nodiscard]] std::vector<CurvePrediction> CompareCurves(const std::vector<RecordedRun>& runs,
                                                         const std::vector<TrackingMetrics>& real,
                                                         const std::vector<TrackingMetrics>& sim);

/// Replays every run on `robot` (in parallel) and compares.
[[nodiscard]] PredictionResult PredictRuns(const std::vector<RecordedRun>& runs, const ControllerConfig& config,
                                           const plant::RobotDescription& robot, const CalibrationOptions& options);

}  // namespace omnitune::evaluation
