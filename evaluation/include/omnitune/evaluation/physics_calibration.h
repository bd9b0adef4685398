#pragma once
/// Calibration of the plant's physics against the dataset's step experiments: every wheel_step
/// (open-loop voltages) and body_step (wheel PI on body-velocity references) log is replayed in
/// simulation with the log's own inputs, sample for sample; the replays are identified by the
/// same segmentation and first-order fits as the real logs (ident/models.h), and the robot's
/// physical parameters are fitted (Levenberg-Marquardt, Ceres' TinySolver, on the logarithms of
/// the parameters) so that every matched step has the same response time and gain:
///
///   r = ln((tau + L)_sim / (tau + L)_real) / s_lag,   ln(K_sim / K_real) / s_K
///
/// per valid real segment, s the relative standard error of the real fit (its 95 % interval /
/// 3.92, at least kMinRelativeSigma, the run-to-run spread a single fit does not show), each
/// through a Cauchy loss (kCauchyScale) so that a real step no plant reproduces cannot carry the
/// fit. The Jacobian is a forward difference of whole replays, computed in parallel.
///
/// Before fitting, the Jacobian at the base robot says which parameters the logs determine: a
/// parameter whose standard uncertainty (log scale, from (J^T J)^-1) exceeds
/// kMaxLogUncertainty is fixed at its base value, the worst first, until every free one passes;
/// pairs whose estimates correlate beyond kConfoundedCorrelation are named as confounded. After
/// the fit, 95 % intervals come from the Jacobian at the solution.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "omnitune/control/wheel_pi.h"
#include "omnitune/ident/dataset.h"
#include "omnitune/ident/models.h"
#include "omnitune/ident/timeseries.h"
#include "omnitune/plant/plant.h"
#include "omnitune/plant/robot.h"

namespace omnitune::evaluation {

/// The physical parameters calibrate can fit on step logs.
enum class PlantParameter {
  kChassisMass,      ///< chassis.mass [kg]
  kYawInertia,       ///< chassis.yaw_inertia [kg m^2]
  kMotorResistance,  ///< motor.resistance [ohm]
  kRotorInertia,     ///< motor.rotor_inertia [kg m^2]
  kViscousFriction,  ///< motor.viscous_friction [N m s/rad]
  kMotorFriction,    ///< motor.coulomb_friction [N m], static_friction scaled with it (their ratio kept)
  kRollerFriction,   ///< floor.roller_friction [-], roller_static_friction scaled with it
  kFloorFriction,    ///< floor.friction [-]
};
inline constexpr PlantParameter kAllPlantParameters[] = {
    PlantParameter::kChassisMass,     PlantParameter::kYawInertia,     PlantParameter::kMotorResistance,
    PlantParameter::kRotorInertia,    PlantParameter::kViscousFriction, PlantParameter::kMotorFriction,
    PlantParameter::kRollerFriction,  PlantParameter::kFloorFriction};
[[nodiscard]] const char* ToString(PlantParameter p) noexcept;
[[nodiscard]] const char* UnitOf(PlantParameter p) noexcept;
[[nodiscard]] std::optional<PlantParameter> ParsePlantParameter(const std::string& name) noexcept;
/// The robot description's value of `p`, and setting it (kMotorFriction scales the static
/// friction by the same factor as the Coulomb friction).
[[nodiscard]] double PlantValue(const plant::RobotDescription& robot, PlantParameter p);
void SetPlantValue(plant::RobotDescription& robot, PlantParameter p, double value);

inline constexpr double kMinRelativeSigma = 0.03;
/// Scale of the Cauchy loss on the weighted residuals (in standard errors).
inline constexpr double kCauchyScale = 3.0;
inline constexpr double kMaxLogUncertainty = 0.35;  ///< about +-40 % at one standard uncertainty
inline constexpr double kConfoundedCorrelation = 0.95;
/// A fitted parameter may move at most this factor from its base value either way.
inline constexpr double kMaxPlantFactor = 4.0;

struct PhysicsCalibrationOptions {
  std::vector<PlantParameter> parameters;  ///< at least one, no repeats
  /// The wheel PI the body-step logs were recorded with (the runs' controller).
  control::WheelPiParams pi;
  int max_iterations = 12;  ///< Levenberg-Marquardt iterations, >= 1
  double relative_step = 0.05;  ///< forward-difference step of ln(parameter), in (0, 0.5]
  plant::PlantKind plant = plant::PlantKind::kBullet;
  std::uint64_t seed = 1;
  int threads = 0;  ///< 0: every hardware thread; the results do not depend on it
  ident::IdentOptions ident;
  /// Called after every evaluation (one replay of every step log, or 1 + parameters for a
  /// Jacobian) with the replays so far and the mean squared weighted residual there.
  std::function<void(int, double)> progress;
  void Validate() const;  ///< throws std::invalid_argument naming the field
};

/// One real step matched with its replays.
struct StepMatch {
  std::size_t experiment = 0;  ///< index in the dataset
  std::string file, kind, motion, output;
  double t_step = 0.0;  ///< [s]
  double real_lag = 0.0, real_K = 0.0;  ///< tau + L [s], K
  double sigma_lag = 0.0, sigma_K = 0.0;  ///< relative weights used
  double before_lag = 0.0, before_K = 0.0, after_lag = 0.0, after_K = 0.0;  ///< NaN: no valid replay step
};

struct PlantParameterResult {
  PlantParameter parameter{};
  double before = 0.0, after = 0.0;
  double lo = 0.0, hi = 0.0;  ///< 95 % interval (before = after = lo = hi when fixed)
  double log_uncertainty = 0.0;  ///< at the base robot, before fitting
  bool determined = true;   ///< false: fixed at its base value (see note)
  bool at_bound = false;    ///< stopped at kMaxPlantFactor from the base value
  std::string note;
};

struct PhysicsCalibrationResult {
  plant::RobotDescription robot;  ///< the base robot with the fitted parameters
  std::vector<PlantParameterResult> parameters;
  std::vector<std::string> confounded;  ///< "a and b (correlation 0.97)"
  std::vector<double> singular_values;  ///< of the weighted Jacobian at the base robot
  std::vector<StepMatch> steps;
  std::vector<std::string> notes;  ///< experiments not replayed, and why
  double cost_before = 0.0, cost_after = 0.0;  ///< mean squared weighted residual
  int iterations = 0, replays = 0;
  bool converged = false;
  std::string message;  ///< the stop criterion in words
};

/// Replays one step experiment of `dataset` (its log `real`) on `robot`: the same time base,
/// input channels copied, the wheel-speed channels (outputs of a wheel step, body_velocity of a
/// body step) from the simulated encoders. Throws std::invalid_argument (naming the file) when
/// the log cannot be replayed: its sample period is not the robot's, a wheel step without a
/// motion or with voltages that do not follow the motion's pattern, channels per wheel missing.
/// The body velocity (v, vn, w) of a body step comes from the replayed wheel speeds through the
/// dataset's robot block, as LoadExperiment computes it for the real log.
[[nodiscard]] ident::TimeSeries ReplayStepLog(const ident::Dataset& dataset, const ident::ExperimentSpec& experiment,
                                              const ident::TimeSeries& real,
                                              const plant::RobotDescription& robot, const control::WheelPiParams& pi,
                                              plant::PlantKind plant, std::uint64_t seed);

/// Fits the parameters of `base` to the step experiments among `dataset`'s (logs in manifest
/// order, one per experiment; other kinds are ignored). Throws std::invalid_argument for bad
/// options, no step experiment that can be replayed, or none of the parameters determined.
[[nodiscard]] PhysicsCalibrationResult CalibratePhysics(const ident::Dataset& dataset,
                                                        const std::vector<ident::TimeSeries>& logs,
                                                        const plant::RobotDescription& base,
                                                        const PhysicsCalibrationOptions& options);

}  // namespace omnitune::evaluation
