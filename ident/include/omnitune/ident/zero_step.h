#pragma once
/// The dead zone implied by the steps from and to zero of wheel-step experiments.
///
/// Model: dry (Coulomb) friction as a dead zone on the input u [input unit, e.g. V],
///   u_e = sign(u) max(|u| - V_dz, 0),   tau dx/dt + x = u_e(t - L),   y = K x,
/// with V_dz [input unit] the dead zone, K [output/input] the gain outside it. A step between
/// two non-zero levels of the same sign (both outside the zone) changes u_e by exactly the
/// input's change, so those steps give K (FitStep, Table 1 of the paper). A step from 0 to A
/// (|A| > V_dz) changes u_e from 0 to sign(A) (|A| - V_dz): the output rises to
/// K (|A| - V_dz) sign(A); a step from A to 0 decays from there to 0. Both are first-order
/// steps of the effective input, so the first-order fit against the logged input returns the
/// apparent gain K_a = K (|A| - V_dz) / |A|, and with the motor's K
///   V_dz = |A| (1 - K_a / K).
/// A step whose output does not move (|A| <= V_dz) is counted, not used.
///
/// Uncertainty. One step: first-order propagation of the standard errors of K_a (its fit) and
/// of K (the standard uncertainty of the motor's mean gain). Per motor and pooled: the mean of
/// the steps' V_dz and a 95 % interval of that mean from their spread (Student t with n - 1
/// degrees of freedom, only with n >= min_steps), which includes the run-to-run variation of
/// the friction, larger than one fit's noise.
///
/// What it measures: the kinetic (Coulomb) friction, as an input offset of the moving motor.
/// The staircase analysis (deadzone.h) measures the breakaway from rest (static friction),
/// which is larger on a real motor; both are reported, the compensation uses the staircase.

#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace omnitune::ident {

/// A motor's gain outside the dead zone, from its valid steps between non-zero levels: of the
/// same motion when it has some, else of all its motions, else the pooled wheel gain.
struct MotorGain {
  double K = 0.0;   ///< [output/input], > 0
  double u = 0.0;   ///< standard uncertainty of K, >= 0
  std::string source;  ///< "motor+motion", "motor" or "pooled"
};

/// One fitted step from or to zero.
struct ZeroStep {
  std::size_t segment = 0;  ///< index into IdentReport::segments
  std::string motor;        ///< output channel
  std::string motion;       ///< "v", "vn", "w", or "" (an experiment without motion)
  bool from_zero = true;    ///< true: 0 -> A, false: A -> 0
  double level = 0.0;       ///< A, the non-zero input level [input unit]
  double K_apparent = 0.0;  ///< fitted dy / du [output/input]
  double K_apparent_se = 0.0;  ///< its standard error
  MotorGain gain;           ///< the motor's gain outside the dead zone
};

/// V_dz of one step.
struct ZeroStepDeadZone {
  ZeroStep step;
  double V_dz = 0.0;  ///< [input unit]
  std::array<double, 2> V_dz_ci95{};  ///< from the standard errors of K_a and K
};

/// The dead zone over a group of steps (one motor, or all).
struct DeadZoneSummary {
  std::size_t n = 0;          ///< steps used
  std::size_t from_zero = 0;  ///< of which 0 -> A
  std::size_t to_zero = 0;    ///< of which A -> 0
  double mean = 0.0;          ///< [input unit]
  double median = 0.0;
  double std = 0.0;           ///< sample standard deviation (0 for n < 2)
  double min = 0.0;
  double max = 0.0;
  /// 95 % interval of the mean (Student t); NaN, NaN with fewer than min_steps steps.
  std::array<double, 2> mean_ci95{};
};

struct StepDeadZoneOptions {
  /// Fewest steps for an interval of the mean, >= 2.
  std::size_t min_steps = 3;
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

struct StepDeadZoneReport {
  std::vector<ZeroStepDeadZone> steps;            ///< in segment order
  std::map<std::string, DeadZoneSummary> motors;  ///< by output channel
  /// By motion, every motor pooled (the staircase analysis is per motion too: with the robot on
  /// the floor, translations add the rollers' friction); steps without a motion are left out.
  std::map<std::string, DeadZoneSummary> motions;
  DeadZoneSummary all;                            ///< every motor pooled (n = 0: none)
  std::size_t inside = 0;  ///< steps from/to zero whose output did not move (|A| <= V_dz)
};

/// V_dz of every step (steps with a non-finite level or apparent gain are skipped) and the
/// summaries. Throws std::invalid_argument for a gain that is not finite and > 0 (or whose
/// uncertainty is not finite and >= 0), naming the step's segment.
[[nodiscard]] StepDeadZoneReport EstimateStepDeadZone(const std::vector<ZeroStep>& steps,
                                                      const StepDeadZoneOptions& options = {});

/// Two-sided 95 % quantile of Student's t with `dof` >= 1 degrees of freedom.
[[nodiscard]] double StudentT95(std::size_t dof);

}  // namespace omnitune::ident
