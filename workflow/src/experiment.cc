// omnitune experiment --robot ROBOT.yaml -o plan.yaml: identification experiments designed from
// the robot's description within the stated limits.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "omnitune/control/kinematics.h"
#include "omnitune/plant/plan.h"
#include "omnitune/plant/robot.h"
#include "omnitune/tuning/imc_pi.h"
#include "omnitune/workflow/commands.h"

namespace omnitune::workflow {

namespace {

// Rounds to a multiple of q (down, or up).
double Down(double x, double q) { return std::floor(x / q + 1e-9) * q; }
double Up(double x, double q) { return std::ceil(x / q - 1e-9) * q; }

std::string N(double x) { return fmt::format("{:.4g}", x); }

}  // namespace

int RunExperiment(const ExperimentOptions& o, const GlobalOptions& g) {
  if (!o.robot.empty()) RequireFile(o.robot, "--robot");
  const plant::RobotDescription robot = o.robot.empty() ? plant::Default5dpoRobot() : plant::LoadRobot(o.robot);
  const auto positive = [](double v, const char* option, const char* unit) {
    if (!(v > 0.0) || !std::isfinite(v)) throw std::invalid_argument(fmt::format("{}: found {}, expected > 0 {}", option, v, unit));
  };
  positive(o.max_speed, "--max-speed", "m/s");
  positive(o.max_angular_speed, "--max-angular-speed", "rad/s");
  positive(o.area, "--area", "m");
  positive(o.max_time, "--max-time", "s");
  if (!(o.max_voltage >= 0.0) || !(o.max_wheel_speed >= 0.0)) {
    throw std::invalid_argument("--max-voltage, --max-wheel-speed: expected >= 0 (0: no limit of its own)");
  }
  const double supply = robot.supply_voltage;
  const double v_limit = o.max_voltage > 0.0 ? std::min(o.max_voltage, supply) : 0.8 * supply;
  // The motor as the description predicts it: free-wheel gain, the dead zone of the breakaway
  // torque (R tau_s / Kt), and a loaded time constant (a share of the robot's mass on each wheel).
  const plant::MotorParams& m = robot.motor;
  const double K = robot.WheelGain();
  const double v_dz = m.resistance * m.static_friction / m.torque_constant;
  const double n_wheels = static_cast<double>(robot.wheels.size());
  const double r = 0.5 * robot.wheels.wheel_diameter.front();
  const double N2 = robot.gear_ratio * robot.gear_ratio;
  const double tau = (robot.AxleInertia() + 1.5 * robot.TotalMass() / n_wheels * r * r) /
                     (N2 * (m.torque_constant * m.back_emf_constant / m.resistance + m.viscous_friction));
  const double hold = std::max(1.0, Up(8.0 * tau, 0.1));
  const control::OmniKinematics kin(robot.KinematicsParams());
  Note(g, fmt::format("experiment: {} predicts K {:.3g} rad/s/V, dead zone {:.3g} V, loaded tau {:.3g} s; holds of "
                      "{:.3g} s",
                      robot.name, K, v_dz, tau, hold));

  std::string plan = fmt::format("# Identification experiments for {} designed by omnitune experiment within: "
                                 "|V| <= {} V, body speed <= {} m/s and {} rad/s{}, a {} m x {} m floor, {} s in all.\n",
                                 robot.name, N(v_limit), N(o.max_speed), N(o.max_angular_speed),
                                 o.max_wheel_speed > 0.0 ? ", wheels <= " + N(o.max_wheel_speed) + " rad/s" : "",
                                 N(o.area), N(o.area), N(o.max_time));
  plan += "# Record them with the robot on the floor, away from obstacles; simulate plays them.\n";
  plan += "format: omnitune-plan/1\nname: " + robot.name + "-identification\n";
  plan += fmt::format("seed: {}\nexperiments:\n", o.seed);
  const double reach = 0.8 * o.area;  // the run must stay inside the area with a margin
  for (const control::Axis axis : {control::Axis::kV, control::Axis::kVn, control::Axis::kW}) {
    const char* name = control::AxisName(axis);
    const bool turn = axis == control::Axis::kW;
    // Wheel speeds per unit body velocity of this motion; the most loaded wheel sets the level.
    control::BodyVelocity unit{};
    (turn ? unit.w : axis == control::Axis::kV ? unit.v : unit.vn) = 1.0;
    const double w_per_unit = kin.WheelSpeeds(unit).cwiseAbs().maxCoeff();
    const double body_limit = turn ? o.max_angular_speed : o.max_speed;
    // Wheel steps: a high level for the body speed limit, a low one at 60 % of it, both above
    // twice the dead zone: the steps never start from or end at rest.
    double high = std::min(v_limit, body_limit * w_per_unit / K + v_dz);
    if (o.max_wheel_speed > 0.0) high = std::min(high, o.max_wheel_speed / K + v_dz);
    high = Down(high, 0.1);
    const double low = Down(std::max(0.6 * high, 2.0 * v_dz), 0.1);
    const std::string where = std::string("wheel_step ") + name;
    if (!(high > low)) {
      throw std::invalid_argument(fmt::format(
          "{}: the limits leave no room for steps above the dead zone (high level {} V, low level {} V = twice the "
          "predicted dead zone of {:.3g} V); raise --max-voltage or --max-speed",
          where, N(high), N(low), v_dz));
    }
    const double speed_high = std::max(0.0, K * (high - v_dz)) / w_per_unit;
    const double speed_low = std::max(0.0, K * (low - v_dz)) / w_per_unit;
    const double travel = (2.0 * speed_high + speed_low) * hold;
    if (!turn && travel > reach) {
      throw std::invalid_argument(fmt::format("{}: travels about {:.2g} m at up to {:.2g} m/s, more than the floor area "
                                              "allows ({:.2g} m of the {} m side); raise --area or lower --max-speed",
                                              where, travel, speed_high, reach, N(o.area)));
    }
    plan += fmt::format("  - {{kind: wheel_step, motion: {}, file: motors/wheel_{}.csv, levels: [{}, {}, {}], hold: {}, "
                        "lead: 0.5}}\n",
                        name, name, N(high), N(low), N(high), N(hold));
  }
  // Dead-zone staircases: from half the predicted dead zone to three times it (translations
  // carry the rollers' friction as well), two trials per motion.
  const double dz_start = Down(0.5 * v_dz, 0.05), dz_stop = Down(std::min(v_limit, 3.0 * v_dz), 0.05);
  const double dz_step = std::max(0.05, Down((dz_stop - dz_start) / 25.0, 0.05));
  for (const control::Axis axis : {control::Axis::kV, control::Axis::kVn, control::Axis::kW}) {
    const char* name = control::AxisName(axis);
    plan += fmt::format("  - {{kind: deadzone, motion: {}, file: \"deadzone/deadzone_{}_{{n}}.csv\", repeat: 2, start: {}, "
                        "step: {}, stop: {}, hold: 0.5, rest: 0.2, lead: 1.0}}\n",
                        name, name, N(dz_start), N(dz_step), N(dz_stop));
  }
  // Body steps (closed loop, the IMC wheel PI of the predicted model): 30 % and 80 % of the limit.
  const tuning::ImcPiResult pi = tuning::TuneImcPi({K, tau, 0.0});
  const double Kc = pi.Kc, Ti = pi.Ti;
  for (const control::Axis axis : {control::Axis::kV, control::Axis::kVn, control::Axis::kW}) {
    const char* name = control::AxisName(axis);
    const bool turn = axis == control::Axis::kW;
    const double limit = turn ? o.max_angular_speed : o.max_speed;
    const double sign = axis == control::Axis::kVn ? -1.0 : 1.0;
    const double a = sign * Down(0.3 * limit, 0.05), b = sign * Down(0.8 * limit, 0.05);
    const double body_hold = 1.0;
    const double travel = 2.0 * (std::abs(a) + std::abs(b)) * body_hold;
    if (!turn && travel > reach) {
      throw std::invalid_argument(fmt::format("body_step {}: travels about {:.2g} m, more than the floor area allows "
                                              "({:.2g} m of the {} m side); raise --area or lower --max-speed",
                                              name, travel, reach, N(o.area)));
    }
    plan += fmt::format("  - {{kind: body_step, motion: {}, file: body/body_{}.csv, levels: [{}, {}, {}, {}], hold: {}, "
                        "lead: 0.5, controller: {{Kc: {}, Ti: {}, v_max: {}}}}}\n",
                        name, name, N(a), N(b), N(a), N(b), N(body_hold), N(Kc), N(Ti), N(v_limit));
  }
  // The plan as simulate will read it; its experiments' durations bound the recording.
  const plant::Plan parsed = plant::ParsePlan(plan, o.output.empty() ? "plan.yaml" : o.output);
  double total = 0.0;
  for (const plant::PlannedExperiment& x : parsed.experiments) total += x.repeat * x.Duration();
  if (total > o.max_time) {
    throw std::invalid_argument(fmt::format("--max-time: the experiments take {:.0f} s, more than {} s", total,
                                            N(o.max_time)));
  }
  if (o.output.empty()) {
    std::cout << plan;
  } else {
    WriteFileAtomic(o.output, plan);
    Note(g, fmt::format("wrote {} ({} experiments, {:.0f} s of recording)", o.output, parsed.experiments.size(), total));
  }
  return kExitOk;
}

}  // namespace omnitune::workflow
