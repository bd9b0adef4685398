#pragma once
/// Simulated experiments: runs a plan (plan.h) on a plant (plant.h) and records logs in the layout
/// of the real 5DPO logs, plus the omnitune-dataset/1 manifest that reads them.
///
/// The robot's firmware is modelled at the encoder sample period T (0.01 s): at t_k it reads the
/// encoders (ticks of the last period, with the glitches of robot.encoder: a missed read returns 0
/// and its ticks arrive with the next read; a doubled read returns twice the count), computes the
/// wheel voltages (open loop, or the wheel PI on the wheel-speed references), converts them to
/// PWM with the logged battery voltage, logs the row and holds the PWM until t_{k+1}.
///
/// Log layouts (N wheels; the real robot has N = 3):
/// - wheel_step: a header row, then `t (s), vbatt (V), pwm1..N (max: pwm_max), filtO1..N (tk/cyc),
///   o1..N (tk/cyc), filtWWh1..N (rad/s), wWh1..N (rad/s), filtVWh1..N (m/s), vWh1..N (m/s),
///   filtV (m/s), filtVn (m/s), filtW (rad/s), v (m/s), vn (m/s), w (rad/s)`; filt* are the raw
///   values through a centred 5-sample median (as the authors pre-filtered).
/// - body_step and deadzone: no header, `t, enc1..N, pwm1..N, w_ref1..N, v_ref, vn_ref, w_ref,
///   vbatt` (ticks per period, PWM counts, wheel and body references, battery voltage).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "omnitune/control/kinematics.h"
#include "omnitune/plant/plan.h"
#include "omnitune/plant/plant.h"
#include "omnitune/plant/robot.h"

namespace omnitune::plant {

/// One recorded experiment: what the log holds and the ground truth at every sample.
struct ExperimentLog {
  PlanKind kind = PlanKind::kWheelStep;
  control::Axis motion = control::Axis::kV;
  std::string file;  ///< relative path of the log
  int trial = 1;
  std::uint64_t seed = 0;
  std::vector<int> driven;  ///< wheels (0-based) the motion drives: the experiment's channels

  std::vector<double> t;                          ///< sample times [s]
  std::vector<std::vector<std::int64_t>> counts;  ///< [k][i] ticks read at t_k (with glitches)
  std::vector<std::vector<int>> pwm;              ///< [k][i] PWM held from t_k
  std::vector<control::WheelVector>
      wheel_ref;  ///< [k] wheel-speed references [rad/s] (0 open loop)
  std::vector<control::BodyVelocity> body_ref;  ///< [k] body references (0 open loop)
  std::vector<double> vbatt;                    ///< [k] logged battery voltage [V]

  std::vector<control::WheelVector> true_wheel_speed;  ///< [k] at t_k [rad/s]
  std::vector<control::BodyVelocity> true_velocity;    ///< [k] at t_k, robot frame
  std::vector<Pose2> true_pose;                        ///< [k] at t_k
  std::vector<control::WheelVector> voltage;           ///< [k] applied from t_k [V]
};

/// The wheel pattern of a motion: wheel-speed direction of a unit motion, scaled so that the
/// largest entry is +/-1 (for the 5DPO robot v: (1, -1, 0), vn: (0.5, 0.5, -1), w: (1, 1, 1)).
[[nodiscard]] control::WheelVector MotionPattern(const RobotDescription& robot, control::Axis motion);

/// Seed of trial `trial` (1-based) of experiment `index` of a plan with seed `plan_seed`.
[[nodiscard]] std::uint64_t TrialSeed(std::uint64_t plan_seed, std::size_t index,
                                      int trial) noexcept;

/// The robot's side of one planned trial, sample by sample, as the firmware does it: from the
/// encoder counts read at t_k (and the battery voltage) to the voltages held until t_{k+1} (the
/// open-loop levels, or the wheel PI on the body references), with the log row recorded. It
/// holds no plant: RunExperiment drives it with a simulated one, the ROS 1 node with a robot
/// behind topics (apps/ros1), so both record the same log of the same plan.
class ExperimentFirmware {
 public:
  /// Throws std::invalid_argument if robot or experiment do not validate.
  ExperimentFirmware(const RobotDescription& robot, const PlannedExperiment& experiment, int trial,
                     std::uint64_t seed);
  /// Samples in the trial (the schedule: lead, levels, lead, one closing 0 V sample).
  [[nodiscard]] std::size_t samples() const noexcept { return schedule_.size(); }
  /// Samples done so far.
  [[nodiscard]] std::size_t done() const noexcept { return log_.t.size(); }
  [[nodiscard]] bool finished() const noexcept { return done() >= samples(); }
  /// The schedule's level at sample k: [V] (wheel_step, deadzone) or [m/s, rad/s] (body_step).
  [[nodiscard]] double Level(std::size_t k) const { return schedule_.at(k); }
  /// One sample (not after finished()): the counts read now (one per wheel) and the logged battery
  /// voltage [V]; returns the voltages applied until the next sample [V] (from the PWM, as the
  /// motor driver applies them).
  control::WheelVector Step(const std::vector<std::int64_t>& counts, double vbatt);
  /// The log so far (ground-truth fields empty: the caller knows them or not).
  [[nodiscard]] const ExperimentLog& log() const noexcept { return log_; }
  [[nodiscard]] ExperimentLog& log() noexcept { return log_; }

 private:
  const RobotDescription& robot_;
  PlannedExperiment experiment_;
  control::OmniKinematics kin_;
  control::WheelVector pattern_;
  std::vector<control::WheelPi> pis_;
  double ticks_to_speed_ = 0.0;
  std::vector<double> schedule_;
  ExperimentLog log_;
};

/// Runs one trial. Throws std::invalid_argument if robot or experiment do not validate.
[[nodiscard]] ExperimentLog RunExperiment(const RobotDescription& robot,
                                          const PlannedExperiment& experiment, int trial,
                                          std::uint64_t seed, PlantKind plant = PlantKind::kBullet);

/// The CSV text of a log (layout above).
[[nodiscard]] std::string FormatLog(const RobotDescription& robot, const ExperimentLog& log);

/// The omnitune-dataset/1 manifest that reads the logs of a plan's trials (`logs` as recorded,
/// in plan order); `recorded_by` is the header comment's first words ("Recorded in the Bullet
/// simulation by omnitune simulate").
/// `robot_file`, when given, is written as `simulated_robot` (the robot description the logs were
/// recorded from, relative to the manifest's folder).
[[nodiscard]] std::string PlanManifest(const RobotDescription& robot, const Plan& plan,
                                       const std::vector<ExperimentLog>& logs, const std::string& robot_label,
                                       const std::string& plan_label, const std::string& recorded_by,
                                       const std::string& robot_file = "");

/// The limits a plan is played within on a robot (the ROS 1 node's required parameters).
struct PlanLimits {
  double max_voltage = 0.0;        ///< largest |motor voltage| [V], > 0
  double max_speed = 0.0;          ///< largest body speed reference [m/s], > 0
  double max_angular_speed = 0.0;  ///< largest body rotation reference [rad/s], > 0
  double max_wheel_speed = 0.0;    ///< largest wheel-speed reference [rad/s], > 0
  double area = 0.0;               ///< side of the square floor area centred on the start [m], > 0
};
/// Every experiment of `plan` within `limits` on `robot`: open-loop levels and staircases within
/// max_voltage, the body steps' references within the speeds (their wheel speeds within
/// max_wheel_speed) and their travel (the levels times the holds, summed, from the start) within
/// half the area. Throws std::invalid_argument "plan.yaml:7:5: experiments[6] (body_step v):
/// travels 1.3 m, more than the area's half side of 1 m (~area = 2 m)" naming the experiment
/// and the limit; and for a limit that is not > 0.
void CheckPlanLimits(const RobotDescription& robot, const Plan& plan, const PlanLimits& limits);

/// What `omnitune simulate` writes: (relative path, content), the manifest `dataset.yaml` last.
struct SimulatedDataset {
  std::vector<std::pair<std::string, std::string>> files;
  std::vector<ExperimentLog> logs;
};

/// Runs every trial of the plan and formats the logs and the manifest. `robot_label` and
/// `plan_label` go into the manifest's header comment.
/// `robot_file` as PlanManifest's.
[[nodiscard]] SimulatedDataset SimulatePlan(const RobotDescription& robot, const Plan& plan,
                                            PlantKind plant = PlantKind::kBullet,
                                            const std::string& robot_label = "",
                                            const std::string& plan_label = "",
                                            const std::string& robot_file = "");

}  // namespace omnitune::plant
