#pragma once
/// Fit of a first-order-plus-dead-time model (first_order.h) to one step segment.
///
/// Unknowns: K [y/u], tau [s], L [s] (or L = 0 fixed, the paper's model) and y0 [y], the output
/// level before the step. The model is simulated against the logged input over the segment
/// (exact ZOH discretisation, fractional dead time), so a step that is not perfectly sharp or an
/// input with ripple still fits; a short pre-step window is included so y0 is seen at rest.
///
/// Raw encoder speeds contain dropped (0) and doubled (2x, even 3x) samples; in the 5DPO
/// body-step logs up to a third of the samples at speed, all on the same side of the truth,
/// which biases a Huber or Cauchy fit whose scale is near the noise, and a least-squares fit
/// by 30 %. The fit therefore runs in passes:
///   1. initial guess from the data: output levels by ClusterLevel (the densest cluster nearest
///      zero), tau and L from the 10 % and 63 % crossings and a coarse grid of tau and L;
///   2. a mode-seeking fit over all samples with a per-sample Cauchy loss at 1.5 robust
///      deviations;
///   3. the glitch model (GlitchModel; kAuto decides from the mean residual of step 2: late
///      reads cancel, excess reads do not), then
///      kConserve: late-read pairs (two off-band samples of opposite sign at most two apart
///        whose residuals cancel) merged into their mean, least squares on every sample;
///      kReject: a second mode-seeking pass at the deviation of the samples near the model; the
///        redescending estimate is kept (a least-squares refit on the band is pulled by the
///        glitch clusters at one edge of the band) and samples off the band are the outliers.
/// 95 % intervals are +/- 1.96 standard errors from ceres::Covariance of the least-squares
/// problem at the estimate (kept samples), scaled by the residual variance of the samples
/// within the band; they assume independent residuals and are optimistic for coloured noise.
/// Where tau < profile_tau_periods sample periods, the intervals of tau and L are likelihood
/// profiles instead (re-fit with the parameter fixed; the sum of squares within 1.96^2
/// residual variances of its value at the estimate).
///
/// Quality (over the kept samples from the step on): fit percent
///   100 (1 - ||y - y_hat|| / ||y - mean(y)||)      (System Identification Toolbox convention),
/// the mean absolute error relative to the step size |K (u_after - u_before)| (the paper,
/// Section 3, reports it relative to the steady-state speed; that figure is given too).

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "omnitune/ident/first_order.h"
#include "omnitune/ident/step_segment.h"

namespace omnitune::ident {

/// What the dropped (0) and doubled (2x, 3x) samples of raw encoder speeds are.
enum class GlitchModel {
  /// Decide per segment from the settled output: if its mean exceeds its level by more than
  /// `excess_tolerance`, kReject, else kConserve.
  kAuto,
  /// Late reads: a short count is made up by a long one, so counts are conserved and every
  /// sample is kept (plain least squares is unbiased; the 5DPO motor-step logs).
  kConserve,
  /// Excess reads: doubled samples without a matching short one (the 5DPO body-step logs, whose
  /// mean is 30-40 % high): samples outside the band of the model are rejected.
  kReject,
};

[[nodiscard]] const char* ToString(GlitchModel model) noexcept;
/// Parses "auto", "conserve", "reject"; std::nullopt otherwise.
[[nodiscard]] std::optional<GlitchModel> ParseGlitchModel(const std::string& text) noexcept;

struct StepFitOptions {
  /// True: fit the dead time L; false: L = 0 (the paper's model).
  bool fit_dead_time = true;
  /// Upper bound of L [s], > 0 (also capped at half the segment).
  double dead_time_max = 0.5;
  /// Lower bound of tau in sample periods, > 0.
  double tau_min_periods = 0.2;
  /// Upper bound of tau as a multiple of the segment's duration, > 0.
  double tau_max_factor = 2.0;
  /// Pre-step output included in the fit [s], >= 0 (capped at half of the level before).
  double pre_window = 2.0;
  /// Samples with |residual| > this many robust deviations are outliers, > 1.
  double outlier_threshold = 3.5;
  /// How glitched samples are treated (see GlitchModel).
  GlitchModel glitches = GlitchModel::kAuto;
  /// kAuto: the glitches are excess reads when the mean of the settled output exceeds its level
  /// by more than this fraction of max(|level|, |step|), > 0.
  double excess_tolerance = 0.10;
  /// Derivatives by automatic differentiation (ceres::Jet through the simulation) instead of
  /// the analytic forward sensitivities; the same numbers, slower (kept as a cross-check).
  bool autodiff = false;
  /// Solve each pass with ceres::TinySolver under Ceres' Levenberg-Marquardt rules, through a
  /// ceres::Problem only when a step meets a bound of tau or L (and always with autodiff);
  /// false: through a ceres::Problem throughout (the same numbers to about 1e-9, slower, kept
  /// as a cross-check).
  bool tiny_solver = true;
  /// Most solver iterations per pass, >= 1.
  int max_iterations = 100;
  /// Segment validity: fit percent below this is a poor fit [%], < 100. Off by default
  /// (-infinity): on raw encoder data a long hold makes the fit percent measure the noise, not
  /// the fit; the residual against the holds' own noise (max_residual_ratio) judges instead.
  double min_fit_percent = -std::numeric_limits<double>::infinity();
  /// Segment validity: the RMS residual over the transient (from the step to L + settle_taus
  /// tau) may be at most this many times the noise floor of the segment's own holds (the level
  /// before the step and the settled end, same model, same kept samples), >= 1. A model that
  /// fits the transient leaves the noise there too (ratio about 1).
  double max_residual_ratio = 3.0;
  /// Segment validity: the step |K du| must be at least this many noise deviations of the
  /// holds, >= 0.
  double min_step_snr = 5.0;
  /// Segment validity: tau must span at least this many sample periods, >= 0 (a shorter
  /// transient is over within one sample and tells nothing about tau).
  double min_tau_periods = 0.5;
  /// Segment validity: the segment must last at least L + settle_taus * tau, >= 0.
  double settle_taus = 4.0;
  /// Segment validity: at most this fraction of the samples may be outliers, in (0, 1].
  double max_outlier_fraction = 0.75;
  /// The output "does not move" (inside the dead zone) when its change is below
  /// max(3 noise deviations, still_fraction * output_scale), in [0, 1).
  double still_fraction = 0.02;
  /// The 95 % intervals of tau and L come from the likelihood profile (re-fit with the parameter
  /// fixed, the interval where the sum of squares stays within 1.96^2 residual variances of its
  /// minimum) instead of the local covariance when tau is below this many sample periods, >= 0
  /// (0: never, infinity: always). A transient of a few samples makes tau and L trade off
  /// non-linearly, so the linearised interval is unreliable there; the profile costs about a
  /// thousand model simulations (docs/ident.md).
  double profile_tau_periods = 5.0;

  /// Throws std::invalid_argument naming the field, its value and the constraint.
  void Validate() const;
};

/// The samples of one segment with its pre-step window.
struct StepFitData {
  std::vector<double> t;  ///< time [s], strictly increasing, about uniform
  std::vector<double> u;  ///< logged input
  std::vector<double> y;  ///< logged output
  std::size_t step = 0;   ///< index of the jump within t/u/y
  double u_before = 0.0;  ///< input level before the jump
  double u_after = 0.0;   ///< input level after the jump
  /// Typical output magnitude of the experiment (for the "does not move" test); 0: unused.
  double output_scale = 0.0;
};

/// Cuts the fit data of `segment` from a log's channels: the segment plus up to `pre_window`
/// seconds before the jump, never reaching back past the middle of the level before.
[[nodiscard]] StepFitData MakeStepFitData(const std::vector<double>& t, const std::vector<double>& u,
                                          const std::vector<double>& y, const StepSegment& segment,
                                          double pre_window);

enum class StepFitStatus {
  kOk,           ///< converged; see `valid` for whether the segment is usable
  kNoResponse,   ///< the output does not move (a step inside the dead zone): not fitted
  kTooFew,       ///< fewer than 5 samples after the jump, or a zero input step: not fitted
  kNotConverged, ///< the solver stopped without converging
};

[[nodiscard]] const char* ToString(StepFitStatus status) noexcept;

struct StepFitResult {
  StepFitStatus status = StepFitStatus::kTooFew;
  std::string message;
  FirstOrderModel model;       ///< K, tau, L (NaN when not fitted)
  double y0 = 0.0;             ///< fitted output level before the step
  std::array<double, 2> K_ci95{};    ///< 95 % interval of K
  std::array<double, 2> tau_ci95{};  ///< 95 % interval of tau [s]
  std::array<double, 2> L_ci95{};    ///< 95 % interval of L [s] (0, 0 when fixed)
  /// True when tau_ci95 and L_ci95 are likelihood-profile intervals (profile_tau_periods), false
  /// when they are +/- 1.96 standard errors of the covariance.
  bool profile_intervals = false;
  /// Covariance of (K, tau, L), row-major, from the same computation as the intervals (the L
  /// row and column are 0 when L is fixed; NaN when not available).
  std::array<double, 9> covariance{};
  double fit_percent = 0.0;    ///< NRMSE fit over the kept samples from the step on [%]
  double mae_percent = 0.0;    ///< mean |y - y_hat| over kept samples / |K du| [%]
  double mae_ss_percent = 0.0; ///< the same relative to the final level |y0 + K du| [%]
  double noise_sigma = 0.0;    ///< RMS residual of the kept samples [y]
  /// Noise floor of the segment's holds [y]: RMS residual of the kept samples before the step
  /// and after L + settle_taus tau.
  double hold_sigma = 0.0;
  double residual_ratio = 0.0; ///< RMS residual over the transient / hold_sigma (NaN: < 3 samples)
  double step_snr = 0.0;       ///< |K du| / hold_sigma
  double sample_period = 0.0;  ///< T used [s] (median period)
  std::size_t samples = 0;     ///< samples in the fit (with the pre-step window)
  std::size_t outliers = 0;    ///< samples off the band of the model (dropped when kReject)
  std::size_t merged = 0;      ///< late-read pairs merged (kConserve)
  GlitchModel glitches = GlitchModel::kAuto;  ///< the model used (kConserve or kReject)
  double excess = 0.0;         ///< (|mean| - |level|) / max(|level|, |step|) of the settled output
  int iterations = 0;          ///< solver iterations over all passes
  int problem_passes = 0;      ///< passes solved through a ceres::Problem (see tiny_solver)
  double cost = 0.0;           ///< final least-squares cost (0.5 sum of squared scaled residuals)
  bool valid = false;          ///< usable for the statistics
  std::string reason;          ///< why not valid ("" when valid)
  std::vector<double> y_hat;   ///< the model over the fit samples
  std::vector<std::uint8_t> inlier;  ///< 1 for kept samples
};

/// Fits one segment. Never throws for data that merely fits badly (that is in the result);
/// throws std::invalid_argument for inconsistent data (lengths, step index) or bad options.
[[nodiscard]] StepFitResult FitStep(const StepFitData& data, const StepFitOptions& options = {});

}  // namespace omnitune::ident
