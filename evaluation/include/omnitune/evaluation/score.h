#pragma once
/// Scoring of recorded trajectory runs (manifest experiments of kind `trajectory_run`) with the
/// paper's error measures (tracking_metrics.h, eq. 16), the e_h(M) curves per trajectory and
/// speed (the paper's Fig. 11 and Table 5), and the closed-loop identification of each run: the
/// commanded body velocity (the pose controller's output, robot frame) to the measured one, a
/// first-order model per axis (ident/response_fit.h) to set beside the step-identified body
/// models (paper Table 3).
///
/// A run is scored over its active rows (read.active non-zero, every row without it) within its
/// span: e_d between the robot's and the reference pose of the same row, e_t to the reference
/// poses of the run (the points the controller visited, as the authors measured it), the same
/// convention as the simulated runs of validation.h, so real and simulated figures compare.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "omnitune/control/kinematics.h"
#include "omnitune/control/trajectory.h"
#include "omnitune/ident/dataset.h"
#include "omnitune/ident/response_fit.h"
#include "omnitune/ident/timeseries.h"
#include "omnitune/evaluation/tracking_metrics.h"

#include "omnitune/evaluation/design.h"

namespace omnitune::evaluation {

/// The samples of one trajectory run that count.
struct RecordedRun {
  std::size_t experiment = 0;  ///< index in the manifest
  std::string file;            ///< as written in the manifest
  std::string path;            ///< resolved
  std::string where;           ///< manifest location, for messages
  std::string trajectory;      ///< square | square-th | eight | the reference file as written
  double speed = 0.0;          ///< nominal speed [m/s]
  int window = 0;              ///< M
  double period = 0.0;         ///< median sample period [s]
  std::vector<double> t;       ///< time [s] of the active rows
  std::vector<control::Pose> robot, reference;  ///< world frame
  std::vector<control::BodyVelocity> command, velocity;  ///< robot frame; empty if not logged
  /// The reference trajectory the run followed (generated or read), one pose every 0.04 s at
  /// 1 m/s.
  std::vector<control::Pose> trajectory_poses;
};

/// Reads a reference file of `x, y, theta` lines [m, m, rad] (comma, space or tab separated;
/// blank lines and lines starting with # ignored). Throws std::invalid_argument "path:line:
/// what" on a malformed line or an empty file.
[[nodiscard]] std::vector<control::Pose> ReadReferenceFile(const std::string& path);

/// The reference trajectory of a run spec: generated for square, square-th, eight, else read.
[[nodiscard]] std::vector<control::Pose> RunTrajectory(const ident::TrajectoryRunSpec& spec);

/// Extracts the active rows of a trajectory run's log. Throws std::invalid_argument naming the
/// file and the manifest key when the run has fewer than 10 active samples, or is shorter than
/// its trajectory at its speed (by more than two sample periods and 2 %).
/// `drop_first` active rows are left out first: the authors' own analysis of their logs lost the
/// data row glued to the header line, and dropping it (1) reproduces their Table 5 to its last
/// printed digit; the default keeps every row.
[[nodiscard]] RecordedRun ExtractRecordedRun(const ident::ExperimentSpec& spec, const ident::TimeSeries& log,
                                             std::size_t drop_first = 0);

/// A closed-loop fit counts (in the pooled model and in calibration) when it converged and
/// explains at least half of the output's variation (fit percent >= 50): a barely excited
/// axis otherwise gives a model of its noise.
inline constexpr double kClosedLoopMinFitPercent = 50.0;
[[nodiscard]] inline bool UsableClosedLoopFit(const ident::ResponseFitResult& f) noexcept {
  return f.status == ident::ResponseFitStatus::kOk && f.fit_percent >= kClosedLoopMinFitPercent;
}

/// Closed-loop identification of one axis (v, vn, w).
struct ClosedLoopFits {
  std::array<ident::ResponseFitResult, 3> axes;
};

struct ScoredRun {
  TrackingMetrics metrics;
  std::optional<ClosedLoopFits> closed_loop;  ///< when the run logged command and velocity
};

/// Metrics of a recorded run, and its closed-loop fits when it has the velocity channels.
[[nodiscard]] ScoredRun ScoreRun(const RecordedRun& run, const TrackingTolerances& tolerances = {});

/// One point of an e_h(M) curve: the mean over the runs with that M.
struct CurvePoint {
  int M = 0;
  double e_h = 0.0;
  double e_h_paper = 0.0;
  int runs = 0;
};

struct ScoreCurve {
  std::string trajectory;
  double speed = 0.0;
  std::vector<CurvePoint> points;  ///< by increasing M
  int optimal_M = 0;               ///< argmin of e_h
  int optimal_M_paper = 0;         ///< argmin of e_h_paper
  double e_h_min = 0.0, e_h_paper_min = 0.0;
};

/// One scored run, for BuildCurves.
struct CurveSample {
  std::string trajectory;
  double speed = 0.0;
  int M = 0;
  double e_h = 0.0, e_h_paper = 0.0;
};

/// Groups samples by trajectory and speed (speeds equal within 1e-6 m/s), in first-seen order.
[[nodiscard]] std::vector<ScoreCurve> BuildCurves(const std::vector<CurveSample>& samples);

}  // namespace omnitune::evaluation
