#pragma once
/// Automatic tuning: what the paper swept by hand (section 5.1: the window size M for each speed,
/// with a fixed settling time), searched with NLopt on simulated runs. The decision variables are
/// the pose settling time T_sett [s] (the PD gains follow from eqs. 6-8 for each value) and the
/// feed-forward time window [s] (M = round(window x speed / spacing) for each speed); the
/// objective is the mean of the heuristic e_h (eq. 16 as intended) over the validation cases.
/// A derivative-free local search (NLopt's Subplex, LN_SBPLX) copes with the plateaus that the
/// rounding of M makes; the bounds are the feasible settling-time range of every axis and
/// [min_window, max_window].
///
/// Optionally (search_lead) the feed-forward lead [s] (control::PoseControllerParams::
/// feedforward_lead) is searched too, in [0, max_lead]: on a robot whose loop carries a delay or a
/// lag (a calibrated robot description, docs/calibrate.md), the feed-forward then anticipates it.
/// Constraints, as penalties: every pose loop's peak sensitivity Ms (the body model K, tau, L of
/// the configuration with the redesigned PD, at the pose period) at most max_ms, and the mean
/// share of saturated wheel-voltage ticks at most max_saturation. The PD stays a Bessel design.

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "omnitune/evaluation/validation.h"

#include "omnitune/evaluation/design.h"
#include "omnitune/evaluation/monte_carlo.h"

namespace omnitune::evaluation {

struct AutotuneOptions {
  /// Validation cases of the objective (their window field is ignored).
  std::vector<ValidationCase> cases;
  ValidationOptions validation;
  /// Bounds of the time window [s], 0 < min_window < max_window.
  double min_window = 0.10;
  double max_window = 1.00;
  /// Largest number of objective evaluations (each runs every case), > 0.
  int max_evaluations = 40;
  /// Time-window grid of the first stage: this many windows evenly over [min_window,
  /// max_window] (at most half of max_evaluations; fewer than 2: no grid), evaluated in one
  /// parallel batch; the local search then starts from the best of them.
  int grid_points = 8;
  /// Relative tolerance on the decision variables, > 0.
  double xtol_rel = 1e-3;
  /// Also search the settling time (otherwise only the window).
  bool search_settling_time = true;
  /// Also search the feed-forward lead [s] in [0, max_lead], 0 < max_lead <= 1.
  bool search_lead = false;
  double max_lead = 0.4;
  /// Where the lead search starts [s], in [0, max_lead]; negative: the robot's known loop delay
  /// (loop.command_latency + pose_latency + reference_lag), which is what the lead is for.
  double lead_start = -1.0;
  /// Bound on every pose loop's Ms, > 1 (0: the configuration's margins.max_ms, else 2).
  double max_ms = 0.0;
  /// Bound on the mean share of saturated wheel ticks over the cases, in (0, 1].
  double max_saturation = 0.05;
  /// Monte-Carlo objective: every evaluation also runs each case on `draws` plants drawn from
  /// `spread` around the robot (DrawPlant(spread, draw_seed, d), d = 0 .. draws - 1, the same
  /// plants at every evaluation), and the objective is the mean e_h over the nominal and the drawn
  /// runs, so that the gains are not fitted to one nominal robot. 0: the nominal robot only.
  int draws = 0;
  PlantSpread spread;
  std::uint64_t draw_seed = 1;

  void Validate() const;
  /// Worker threads for the runs of one evaluation (0: every hardware thread); the result does
  /// not depend on it.
  int threads = 0;
  /// Called after every evaluation with its number (from 1) and objective (for progress lines).
  std::function<void(int evaluation, double objective)> progress;
};

struct AutotuneResult {
  enum class Status {
    kImproved,     ///< a better configuration than the starting one was found
    kNoImprovement,///< the starting configuration is (locally) the best
  };
  Status status = Status::kNoImprovement;
  std::string message;
  ControllerConfig config;   ///< the best configuration
  double initial_objective = 0.0;
  double objective = 0.0;    ///< mean e_h of `config`
  double settling_time = 0.0;
  double time_window = 0.0;
  double lead = 0.0;          ///< feed-forward lead [s] of `config`
  double worst_pose_ms = 0.0; ///< largest pose-loop Ms of `config`
  double saturation = 0.0;    ///< mean share of saturated wheel ticks of `config`
  int evaluations = 0;
  int simulations = 0;        ///< simulated runs in all: the starting point and every simulated evaluation
  /// Every evaluation: the decision values and the objective (1e6: infeasible or rejected).
  struct Step {
    double time_window = 0.0, settling_time = 0.0, lead = 0.0, objective = 0.0;
    std::string note;  ///< why a point was rejected
    bool simulated = false;  ///< the cases were run (false: rejected before, e.g. by the Ms bound)
  };
  std::vector<Step> path;
  std::vector<ValidationResult> runs;  ///< the cases run with `config` (on the nominal robot)
  /// With draws: the objective's parts, mean e_h of `config` on the nominal robot and on the
  /// drawn plants (NaN without draws).
  double nominal_objective = 0.0;
  double drawn_objective = std::numeric_limits<double>::quiet_NaN();
};

/// Starts from `config`; throws std::invalid_argument for invalid options or configuration.
[[nodiscard]] AutotuneResult Autotune(const ControllerConfig& config, const plant::RobotDescription& robot,
                                      const AutotuneOptions& options);

/// The configuration with the PD gains redesigned for `settling_time` (eqs. 6-8, the axes' K and
/// tau as designed) and the window table recomputed for `time_window`. Throws
/// std::invalid_argument when the settling time is infeasible for an axis.
[[nodiscard]] ControllerConfig Retune(const ControllerConfig& config, double settling_time, double time_window);
/// The same with the feed-forward lead [s] set too.
[[nodiscard]] ControllerConfig Retune(const ControllerConfig& config, double settling_time, double time_window,
                                      double lead);

/// Largest peak sensitivity Ms over the three pose loops of `config` (inf when one is unstable).
[[nodiscard]] double WorstPoseMs(const ControllerConfig& config);

}  // namespace omnitune::evaluation
