#pragma once
/// Figures of the tuning results, drawn with ident's plot helper (PLplot, PNG): the paths of
/// validation runs and recorded runs against their references with the errors over time, the
/// e_h(M) curves of a sweep or of recorded runs (the paper's Fig. 11), and a Nyquist plot of
/// every loop of a controller with its margins. Every function writes its files into an
/// existing folder and returns what it wrote, with a one-line caption per file (what the
/// report shows under the figure). Not thread-safe (PLplot keeps global state).
///
/// Errors drawn over time: the distance error e_d(t) = |p(t) - p_ref(t)| [m] between the
/// robot's position and the reference's at the same tick, and the heading error
/// theta(t) - theta_ref(t) wrapped to (-180, 180] deg.

#include <string>
#include <vector>

#include "omnitune/control/trajectory.h"
#include "omnitune/ident/plot.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/evaluation/score.h"
#include "omnitune/evaluation/validation.h"

#include "omnitune/evaluation/design.h"

namespace omnitune::evaluation {

/// One figure file: its path and what it shows.
struct FigureFile {
  std::string path;
  std::string caption;
  /// The panels drawn in the file, as data (for report.html's interactive charts); empty when
  /// the writer does not give them.
  std::vector<ident::Plot> panels;
};

/// One run to draw: robot and reference poses at the same ticks (world frame).
struct RunTrace {
  std::string title;                 ///< e.g. "square at 0.50 m/s, M = 5"
  std::string source;                ///< the log file of a recorded run ("" for none)
  std::vector<double> t;             ///< [s]
  std::vector<control::Pose> robot;  ///< [m, m, rad]
  std::vector<control::Pose> reference;
};

/// The trace of a validation run kept with ValidationOptions::keep_trace.
[[nodiscard]] RunTrace TraceOf(const ValidationResult& run);
/// A recorded run's active rows.
[[nodiscard]] RunTrace TraceOf(const RecordedRun& run);

/// Per run, `dir/<stem>_<NN>.png` (NN: the run's index, as in the tables): three panels, the
/// path in the plane (equal scales) with the reference, e_d(t) [mm] and the heading error [deg].
/// Throws std::invalid_argument when `dir` is not a folder.
[[nodiscard]] std::vector<FigureFile> WriteRunFigures(const std::string& dir, const std::string& stem,
                                                      const std::vector<RunTrace>& runs);

/// `path`: one panel per trajectory, e_h against M [points], one curve per speed, the best M of
/// each curve marked. `what` names the source in the caption ("simulated sweep", "recorded
/// runs"); `paper_metric` draws e_h_paper instead of e_h.
[[nodiscard]] FigureFile WriteCurveFigure(const std::string& path, const std::vector<ScoreCurve>& curves,
                                          const std::string& what, bool paper_metric = false);

/// The e_h(M) curves of simulated runs (sweep): grouped by trajectory and speed.
[[nodiscard]] std::vector<ScoreCurve> CurvesOf(const std::vector<ValidationResult>& runs);

/// `path`: the Nyquist plot L(j w), w up to the Nyquist frequency, of the wheel PI loop and of
/// the three pose loops of `config` (a panel each, the loops of margins.h on the design models),
/// with the critical point -1, the unit circle and the circle |1 + L| = 1 / max_ms that a loop
/// meeting the Ms bound stays outside of; titles give Ms, GM (ratio and dB) and PM.
[[nodiscard]] FigureFile WriteMarginFigure(const std::string& path, const ControllerConfig& config);

}  // namespace omnitune::evaluation
