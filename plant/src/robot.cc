#include "omnitune/plant/robot.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "omnitune/common/input_check.h"
#include "omnitune/common/yaml_reader.h"

namespace omnitune::plant {

namespace yaml = common::yaml;

namespace {

using control::kPi;

std::string Num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

void Check(bool ok, const std::string& key, double value, const std::string& constraint) {
  if (!ok) throw std::invalid_argument(key + " = " + Num(value) + ", expected " + constraint);
}

}  // namespace

double RobotDescription::TotalMass() const noexcept {
  return chassis_mass + wheel_mass * static_cast<double>(wheels.size());
}

double RobotDescription::TotalYawInertia() const noexcept {
  double j = chassis_yaw_inertia;
  for (const double l : wheels.wheel_distance) j += wheel_mass * l * l;
  return j;
}

double RobotDescription::AxleInertia() const noexcept {
  return wheel_inertia + gear_ratio * gear_ratio * motor.rotor_inertia;
}

double RobotDescription::WheelGain() const noexcept {
  const MotorParams& m = motor;
  return m.torque_constant / (gear_ratio * (m.torque_constant * m.back_emf_constant +
                                            m.resistance * m.viscous_friction));
}

double RobotDescription::WheelTimeConstant() const noexcept {
  const MotorParams& m = motor;
  const double damping = m.torque_constant * m.back_emf_constant / m.resistance + m.viscous_friction;
  return AxleInertia() / (gear_ratio * gear_ratio * damping);
}

double RobotDescription::DivergedWheelSpeed() const noexcept {
  return 10.0 * supply_voltage / (motor.back_emf_constant * gear_ratio);
}

void ThrowDiverged(const RobotDescription& robot, double t, int wheel, double speed) {
  throw std::invalid_argument(fmt::format(
      "{}the simulation diverged at t = {:.4g} s: wheel {} {}, beyond 10 times its no-load speed ({:.4g} rad/s "
      "at supply.voltage); expected a physically consistent robot (the motor constants, gearbox.ratio, the masses "
      "and inertias, and physics.step for them)",
      robot.path.empty() ? std::string() : robot.path + ": ", t, wheel + 1,
      std::isfinite(speed) ? fmt::format("turns at {:.4g} rad/s", speed) : std::string("has no finite speed"),
      robot.DivergedWheelSpeed() / 10.0));
}

int RobotDescription::StepsPerSample() const noexcept {
  return static_cast<int>(std::lround(sample_period / physics_step));
}

control::OmniKinematicsParams RobotDescription::KinematicsParams() const { return wheels.KinematicsParams(); }

double RobotDescription::RelativePhysicsCost() const noexcept {
  const double steps = 0.002 / physics_step;
  return steps * std::max(1.0, static_cast<double>(solver_iterations + rest_solver_iterations) / 50.0);
}

void CheckPhysicsWork(const RobotDescription& robot, double simulated, double limit, const std::string& what) {
  const double cost = robot.RelativePhysicsCost();
  if (simulated * cost <= limit) return;
  throw std::invalid_argument(fmt::format(
      "{}: physics.step = {} s with {} + {} solver iterations costs {:.3g} times the default physics (0.002 s, "
      "up to 50 iterations in all) per simulated second, so its {:.3g} s of simulated time would take as long as {:.3g} s at the "
      "default, expected at most {} s (a coarser physics.step, fewer solver iterations or a shorter run)",
      what, robot.physics_step, robot.solver_iterations, robot.rest_solver_iterations, cost, simulated,
      simulated * cost, limit));
}

bool RobotDescription::IsOmni3() const noexcept {
  return wheels.size() == 3 && wheels.wheel_angles_deg[0] == -60.0 && wheels.wheel_angles_deg[1] == 60.0 &&
         wheels.wheel_angles_deg[2] == 180.0;
}

void RobotDescription::Validate() const {
  if (wheels.size() < 3 || wheels.size() > static_cast<std::size_t>(control::kMaxWheels)) {
    throw std::invalid_argument("wheels.count = " + std::to_string(wheels.size()) +
                                ", expected between 3 and " + std::to_string(control::kMaxWheels));
  }
  for (std::size_t i = 0; i < wheels.size(); ++i) {
    const std::string w = "wheels[" + std::to_string(i) + "].";
    Check(std::isfinite(wheels.wheel_angles_deg[i]), w + "angle", wheels.wheel_angles_deg[i],
          "a finite angle [deg]");
    Check(wheels.wheel_distance[i] >= 0.01 && wheels.wheel_distance[i] <= control::kMaxWheelDistance,
          w + "distance", wheels.wheel_distance[i], "in [0.01, 10] m");
    Check(wheels.wheel_diameter[i] >= 0.005 && wheels.wheel_diameter[i] <= control::kMaxWheelDiameter,
          w + "diameter", wheels.wheel_diameter[i], "in [0.005, 2] m");
    Check(wheels.wheel_signs[i] == 1.0 || wheels.wheel_signs[i] == -1.0, w + "sign", wheels.wheel_signs[i], "+1 or -1");
  }
  // Lower bounds too: a mass of 1e-300 kg ran to exit 0 with a robot that never moved.
  Check(wheel_mass >= 1e-3 && wheel_mass <= 100, "wheels.mass", wheel_mass, "in [0.001, 100] kg");
  Check(wheel_inertia >= 1e-8 && wheel_inertia <= 10, "wheels.inertia", wheel_inertia, "in [1e-8, 10] kg m^2");
  Check(chassis_mass >= 0.01 && chassis_mass <= 1e4, "chassis.mass", chassis_mass, "in [0.01, 10000] kg");
  Check(chassis_yaw_inertia >= 1e-6 && chassis_yaw_inertia <= 1e4, "chassis.yaw_inertia", chassis_yaw_inertia,
        "in [1e-6, 10000] kg m^2");
  Check(chassis_tilt_inertia >= 1e-6 && chassis_tilt_inertia <= 1e4, "chassis.tilt_inertia", chassis_tilt_inertia,
        "in [1e-6, 10000] kg m^2");
  Check(com_height >= 1e-3 && com_height <= 5, "chassis.com_height", com_height, "in [0.001, 5] m");
  Check(gear_ratio >= 0.1 && gear_ratio <= 1e4, "gearbox.ratio", gear_ratio, "in [0.1, 10000]");
  Check(motor.resistance >= 1e-3 && motor.resistance <= 1e3, "motor.resistance", motor.resistance,
        "in [0.001, 1000] ohm");
  Check(motor.torque_constant >= 1e-4 && motor.torque_constant <= 100, "motor.torque_constant",
        motor.torque_constant, "in [0.0001, 100] N m/A");
  Check(motor.back_emf_constant >= 1e-4 && motor.back_emf_constant <= 100, "motor.back_emf_constant",
        motor.back_emf_constant, "in [0.0001, 100] V s/rad");
  Check(motor.rotor_inertia >= 0 && motor.rotor_inertia <= 1, "motor.rotor_inertia", motor.rotor_inertia,
        "in [0, 1] kg m^2");
  Check(motor.viscous_friction >= 0 && motor.viscous_friction <= 100, "motor.viscous_friction",
        motor.viscous_friction, "in [0, 100] N m s/rad");
  Check(motor.coulomb_friction >= 0 && motor.coulomb_friction <= 1e3, "motor.coulomb_friction",
        motor.coulomb_friction, "in [0, 1000] N m");
  Check(motor.static_friction <= 1e3, "motor.static_friction", motor.static_friction, "in [0, 1000] N m");
  Check(motor.static_friction >= motor.coulomb_friction, "motor.static_friction",
        motor.static_friction,
        ">= motor.coulomb_friction (" + Num(motor.coulomb_friction) + " N m)");
  // Resistance 0.001 ohm or Kt = 100 N m/A, each within its range, made the explicit motor
  // torque diverge to 9e18 encoder ticks with exit 0; viscous_friction 100 gave NaN speeds.
  if (!(WheelTimeConstant() >= physics_step)) {
    throw std::invalid_argument(fmt::format(
        "motor: the wheel's time constant J / (N^2 (Kt Ke / R + b)) = {:.3g} s (axle inertia {:.3g} kg m^2, "
        "gearbox.ratio {}, Kt {} N m/A, Ke {} V s/rad, resistance {} ohm, viscous_friction {} N m s/rad) is "
        "shorter than physics.step = {} s, so the simulation would diverge; expected at least one physics step "
        "(a finer physics.step, or the constants of a real motor)",
        WheelTimeConstant(), AxleInertia(), gear_ratio, motor.torque_constant, motor.back_emf_constant,
        motor.resistance, motor.viscous_friction, physics_step));
  }
  Check(supply_voltage >= 0.1 && supply_voltage <= 1e3, "supply.voltage", supply_voltage, "in [0.1, 1000] V");
  Check(pwm_max > 0 && pwm_max <= 1000000, "supply.pwm_max", pwm_max, "in [1, 1000000]");
  Check(vbatt_resolution >= 0 && vbatt_resolution <= 100, "supply.vbatt_resolution", vbatt_resolution,
        "in [0, 100] V");
  Check(vbatt_noise >= 0 && vbatt_noise <= 100, "supply.vbatt_noise", vbatt_noise, "in [0, 100] V");
  Check(encoder_pulses > 0 && encoder_pulses <= 10000000, "encoder.pulses_per_rev", encoder_pulses,
        "in [1, 10000000]");
  Check(sample_period >= 1e-4 && sample_period <= 1.0, "encoder.sample_period", sample_period,
        "in [1e-4, 1] s");
  Check(glitch_missed >= 0 && glitch_missed < 0.5, "encoder.glitch_missed", glitch_missed,
        "in [0, 0.5)");
  Check(glitch_double >= 0 && glitch_double < 0.5, "encoder.glitch_double", glitch_double,
        "in [0, 0.5)");
  Check(floor_friction > 0 && floor_friction <= 10, "floor.friction", floor_friction, "in (0, 10]");
  Check(roller_friction >= 0 && roller_friction <= 10, "floor.roller_friction", roller_friction, "in [0, 10]");
  Check(roller_static_friction <= 10, "floor.roller_static_friction", roller_static_friction, "in [0, 10]");
  Check(roller_static_friction >= roller_friction, "floor.roller_static_friction",
        roller_static_friction, ">= floor.roller_friction (" + Num(roller_friction) + ")");
  Check(friction_spread >= 0 && friction_spread <= 0.5, "floor.friction_spread", friction_spread,
        "in [0, 0.5]");
  Check(physics_step >= 1e-5 && physics_step <= 0.01, "physics.step", physics_step,
        "in [1e-5, 0.01] s");
  Check(std::fabs(sample_period / physics_step - StepsPerSample()) < 1e-6 && StepsPerSample() >= 1,
        "encoder.sample_period", sample_period,
        "a whole multiple of physics.step (" + Num(physics_step) + " s)");
  Check(solver_iterations >= 1 && solver_iterations <= 1000, "physics.solver_iterations",
        solver_iterations, "in [1, 1000]");
  Check(rest_solver_iterations >= 1 && rest_solver_iterations <= 1000,
        "physics.rest_solver_iterations", rest_solver_iterations, "in [1, 1000]");
  Check(loop.command_latency >= 0 && loop.command_latency <= 1.0, "loop.command_latency",
        loop.command_latency, "in [0, 1] s");
  Check(loop.pose_latency >= 0 && loop.pose_latency <= 1.0, "loop.pose_latency", loop.pose_latency,
        "in [0, 1] s");
  Check(loop.reference_lag >= 0 && loop.reference_lag <= 2.0, "loop.reference_lag",
        loop.reference_lag, "in [0, 2] s");
  Check(loop.pose_noise >= 0 && loop.pose_noise <= 1.0, "loop.pose_noise", loop.pose_noise,
        "in [0, 1] m");
  Check(loop.heading_noise >= 0 && loop.heading_noise <= 1.0, "loop.heading_noise",
        loop.heading_noise, "in [0, 1] rad");
  try {
    KinematicsParams().Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(wheels.IsMecanum() ? "wheels.roller_angles: " : "wheels.angles: ") + e.what());
  }
}

namespace {

using yaml::Fail;
using yaml::GetDouble;

// A number at `map[key]`, required or defaulted, with a constraint checked at its position.
struct Reader {
  const std::string& path;

  double Num(const YAML::Node& map, const std::string& prefix, const std::string& key,
             const char* unit, bool required, double fallback) const {
    const YAML::Node n = map[key];
    if (!n) {
      if (required)
        Fail(path, map, yaml::Join(prefix, key),
             std::string("missing, expected a number [") + unit + "]");
      return fallback;
    }
    return GetDouble(path, n, yaml::Join(prefix, key));
  }
  double Positive(const YAML::Node& map, const std::string& prefix, const std::string& key,
                  const char* unit, bool required = true, double fallback = 0.0) const {
    const double v = Num(map, prefix, key, unit, required, fallback);
    if (map[key] && !(v > 0)) {
      Fail(path, map[key], yaml::Join(prefix, key),
           "found " + yaml::Describe(map[key]) + ", expected a value > 0 [" + unit + "]");
    }
    return v;
  }
  double NonNegative(const YAML::Node& map, const std::string& prefix, const std::string& key,
                     const char* unit, bool required = true, double fallback = 0.0) const {
    const double v = Num(map, prefix, key, unit, required, fallback);
    if (map[key] && !(v >= 0)) {
      Fail(path, map[key], yaml::Join(prefix, key),
           "found " + yaml::Describe(map[key]) + ", expected a value >= 0 [" + unit + "]");
    }
    return v;
  }
  YAML::Node Section(const YAML::Node& root, const std::string& key,
                     const std::set<std::string>& allowed, bool required = true) const {
    const YAML::Node n = root[key];
    if (!n) {
      if (required)
        Fail(path, root, key, "missing section, expected a mapping with " + List(allowed));
      return YAML::Node(YAML::NodeType::Map);
    }
    yaml::CheckKeys(path, n, key, allowed);
    return n;
  }
  static std::string List(const std::set<std::string>& keys) {
    std::string s;
    for (const auto& k : keys) s += (s.empty() ? "" : ", ") + k;
    return s;
  }
};

}  // namespace

namespace {

// wheels: of kinematics omni (N omni wheels at their mounting angles).
void ReadOmniWheels(const std::string& path, const YAML::Node& w, control::WheelLayout* layout) {
  const YAML::Node angles =
      yaml::Require(path, w, "wheels", "angles", "the list of mounting angles [deg]");
  const std::vector<double> a = yaml::GetList(path, angles, "wheels.angles");
  std::size_t n = a.size();
  if (w["count"]) {
    const int count = yaml::GetInt(path, w["count"], "wheels.count");
    if (count < 3 || count > control::kMaxWheels) {
      Fail(path, w["count"], "wheels.count",
           "found " + std::to_string(count) + ", expected between 3 and " +
               std::to_string(control::kMaxWheels));
    }
    if (static_cast<std::size_t>(count) != n) {
      Fail(path, angles, "wheels.angles",
           "has " + std::to_string(n) + " entries but wheels.count is " + std::to_string(count) +
               ", expected one mounting angle per wheel");
    }
  }
  if (n < 3 || n > static_cast<std::size_t>(control::kMaxWheels)) {
    Fail(path, angles, "wheels.angles",
         "has " + std::to_string(n) + " entries, expected between 3 and " +
             std::to_string(control::kMaxWheels) + " wheels");
  }
  const auto dist = yaml::GetPerWheel(
      path, yaml::Require(path, w, "wheels", "distance", "a length [m] or one per wheel"),
      "wheels.distance", n);
  const auto diam = yaml::GetPerWheel(
      path, yaml::Require(path, w, "wheels", "diameter", "a length [m] or one per wheel"),
      "wheels.diameter", n);
  const auto signs = w["signs"] ? yaml::GetPerWheel(path, w["signs"], "wheels.signs", n)
                                : std::vector<double>(n, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    auto at = [&](const char* key) { return w[key].IsSequence() ? w[key][i] : w[key]; };
    if (!(dist[i] > 0))
      Fail(path, at("distance"), "wheels.distance" + idx,
           "found " + yaml::Describe(at("distance")) + ", expected a length > 0 [m]");
    if (!(diam[i] > 0))
      Fail(path, at("diameter"), "wheels.diameter" + idx,
           "found " + yaml::Describe(at("diameter")) + ", expected a length > 0 [m]");
    if (signs[i] != 1.0 && signs[i] != -1.0)
      Fail(path, at("signs"), "wheels.signs" + idx,
           "found " + yaml::Describe(at("signs")) + ", expected +1 or -1");
    layout->Add(a[i], dist[i], diam[i], signs[i]);
  }
}

// wheels: of kinematics mecanum (four wheels at the corners of a rectangle, rolling along X).
void ReadMecanumWheels(const std::string& path, const YAML::Node& w, control::WheelLayout* layout) {
  for (const char* key : {"angles", "distance"}) {
    if (w[key]) {
      Fail(path, w[key], std::string("wheels.") + key,
           "a mecanum robot's wheels sit at (+-half_length, +-half_width), expected those keys instead");
    }
  }
  if (w["count"] && !(w["count"].IsScalar() && w["count"].Scalar() == "4")) {
    Fail(path, w["count"], "wheels.count", "found " + yaml::Describe(w["count"]) + ", expected 4 for mecanum");
  }
  yaml::MecanumKeys keys;
  keys.diameter = "diameter";
  keys.signs = "signs";
  auto m = yaml::GetMecanum(path, w, "wheels", keys, control::MecanumHalfSizeProblem, control::MecanumRollerProblem,
                            control::MecanumRollers);
  layout->SetMecanum(m.half_length, m.half_width, std::move(m.roller_angles_deg), std::move(m.diameter),
                     std::move(m.signs));
}

}  // namespace

RobotDescription LoadRobot(const std::string& path) {
  std::error_code exists_error;
  if (!std::filesystem::exists(path, exists_error))
    throw std::invalid_argument(path + ": robot description not found");
  return ParseRobot(common::ReadTextFile(path, "robot description", common::kMaxConfigBytes), path);
}

RobotDescription ParseRobot(std::string_view text, const std::string& path) {
  const YAML::Node root = common::LoadYamlText(text, path, "robot description");
  yaml::CheckKeys(path, root, "",
                  {"format", "name", "wheels", "chassis", "gearbox", "motor", "supply", "encoder",
                   "floor", "physics", "loop"});
  const YAML::Node format = yaml::Require(path, root, "", "format", "'omnitune-robot/1'");
  if (yaml::GetString(path, format, "format") != "omnitune-robot/1") {
    Fail(path, format, "format",
         "found " + yaml::Describe(format) + ", expected 'omnitune-robot/1'");
  }
  const Reader r{path};
  RobotDescription d;
  d.path = path;
  if (root["name"]) d.name = yaml::GetString(path, root["name"], "name");

  const YAML::Node w = r.Section(root, "wheels",
                                 {"count", "kinematics", "angles", "distance", "diameter", "signs", "mass", "inertia",
                                  "half_length", "half_width", "roller_angles"});
  std::string kinematics = "omni";
  if (w["kinematics"]) {
    kinematics = yaml::GetString(path, w["kinematics"], "wheels.kinematics");
    if (kinematics != "omni" && kinematics != "omni3" && kinematics != control::kMecanum) {
      Fail(path, w["kinematics"], "wheels.kinematics",
           "found " + yaml::Describe(w["kinematics"]) + ", expected omni (wheels at the angles given) or mecanum");
    }
  }
  if (kinematics == control::kMecanum) {
    ReadMecanumWheels(path, w, &d.wheels);
  } else {
    for (const char* key : {"half_length", "half_width", "roller_angles"}) {
      if (w[key]) Fail(path, w[key], std::string("wheels.") + key, "is a mecanum key, expected wheels.kinematics: mecanum");
    }
    ReadOmniWheels(path, w, &d.wheels);
    d.wheels.kinematics = d.IsOmni3() ? "omni3" : "omni";
  }
  d.wheel_mass = r.Positive(w, "wheels", "mass", "kg");
  d.wheel_inertia = r.Positive(w, "wheels", "inertia", "kg m^2");

  const YAML::Node c =
      r.Section(root, "chassis", {"mass", "yaw_inertia", "tilt_inertia", "com_height"});
  d.chassis_mass = r.Positive(c, "chassis", "mass", "kg");
  d.chassis_yaw_inertia = r.Positive(c, "chassis", "yaw_inertia", "kg m^2");
  d.chassis_tilt_inertia =
      r.Positive(c, "chassis", "tilt_inertia", "kg m^2", false, 0.7 * d.chassis_yaw_inertia);
  d.com_height = r.Positive(c, "chassis", "com_height", "m", false, 0.1);

  const YAML::Node g = r.Section(root, "gearbox", {"ratio"});
  d.gear_ratio = r.Positive(g, "gearbox", "ratio", "motor turns per wheel turn");

  const YAML::Node m =
      r.Section(root, "motor",
                {"resistance", "torque_constant", "back_emf_constant", "rotor_inertia",
                 "viscous_friction", "coulomb_friction", "static_friction"});
  d.motor.resistance = r.Positive(m, "motor", "resistance", "ohm");
  d.motor.torque_constant = r.Positive(m, "motor", "torque_constant", "N m/A");
  d.motor.back_emf_constant = r.Positive(m, "motor", "back_emf_constant", "V s/rad");
  d.motor.rotor_inertia = r.NonNegative(m, "motor", "rotor_inertia", "kg m^2", false, 0.0);
  d.motor.viscous_friction = r.NonNegative(m, "motor", "viscous_friction", "N m s/rad", false, 0.0);
  d.motor.coulomb_friction = r.NonNegative(m, "motor", "coulomb_friction", "N m", false, 0.0);
  d.motor.static_friction =
      r.NonNegative(m, "motor", "static_friction", "N m", false, d.motor.coulomb_friction);
  if (d.motor.static_friction < d.motor.coulomb_friction) {
    Fail(path, m["static_friction"], "motor.static_friction",
         "found " + yaml::Describe(m["static_friction"]) + ", expected >= motor.coulomb_friction");
  }

  const YAML::Node s =
      r.Section(root, "supply", {"voltage", "pwm_max", "vbatt_resolution", "vbatt_noise"});
  d.supply_voltage = r.Positive(s, "supply", "voltage", "V");
  if (s["pwm_max"]) {
    d.pwm_max = yaml::GetInt(path, s["pwm_max"], "supply.pwm_max");
    if (d.pwm_max <= 0)
      Fail(path, s["pwm_max"], "supply.pwm_max",
           "found " + yaml::Describe(s["pwm_max"]) + ", expected an integer > 0");
  }
  d.vbatt_resolution = r.NonNegative(s, "supply", "vbatt_resolution", "V", false, 0.0);
  d.vbatt_noise = r.NonNegative(s, "supply", "vbatt_noise", "V", false, 0.0);

  const YAML::Node e = r.Section(
      root, "encoder", {"pulses_per_rev", "sample_period", "glitch_missed", "glitch_double"});
  {
    const YAML::Node p =
        yaml::Require(path, e, "encoder", "pulses_per_rev", "ticks per motor revolution");
    d.encoder_pulses = yaml::GetInt(path, p, "encoder.pulses_per_rev");
    if (d.encoder_pulses <= 0)
      Fail(path, p, "encoder.pulses_per_rev",
           "found " + yaml::Describe(p) + ", expected an integer > 0");
  }
  d.sample_period = r.Positive(e, "encoder", "sample_period", "s", false, 0.01);
  d.glitch_missed = r.NonNegative(e, "encoder", "glitch_missed", "probability", false, 0.0);
  d.glitch_double = r.NonNegative(e, "encoder", "glitch_double", "probability", false, 0.0);

  const YAML::Node f = r.Section(
      root, "floor", {"friction", "roller_friction", "roller_static_friction", "friction_spread"});
  d.floor_friction = r.Positive(f, "floor", "friction", "coefficient");
  d.roller_friction = r.NonNegative(f, "floor", "roller_friction", "coefficient", false, 0.0);
  d.roller_static_friction =
      r.NonNegative(f, "floor", "roller_static_friction", "coefficient", false, d.roller_friction);
  d.friction_spread = r.NonNegative(f, "floor", "friction_spread", "relative std", false, 0.0);

  const YAML::Node ph =
      r.Section(root, "physics", {"step", "solver_iterations", "rest_solver_iterations"}, false);
  d.physics_step = r.Positive(ph, "physics", "step", "s", false, 0.002);
  if (ph["solver_iterations"])
    d.solver_iterations = yaml::GetInt(path, ph["solver_iterations"], "physics.solver_iterations");
  if (ph["rest_solver_iterations"]) {
    d.rest_solver_iterations =
        yaml::GetInt(path, ph["rest_solver_iterations"], "physics.rest_solver_iterations");
  }

  const YAML::Node lp = r.Section(
      root, "loop",
      {"command_latency", "pose_latency", "reference_lag", "pose_noise", "heading_noise"}, false);
  d.loop.command_latency = r.NonNegative(lp, "loop", "command_latency", "s", false, 0.0);
  d.loop.pose_latency = r.NonNegative(lp, "loop", "pose_latency", "s", false, 0.0);
  d.loop.reference_lag = r.NonNegative(lp, "loop", "reference_lag", "s", false, 0.0);
  d.loop.pose_noise = r.NonNegative(lp, "loop", "pose_noise", "m", false, 0.0);
  d.loop.heading_noise = r.NonNegative(lp, "loop", "heading_noise", "rad", false, 0.0);

  try {
    d.Validate();
  } catch (const std::invalid_argument& ex) {
    throw std::invalid_argument(common::LocatedByLeadingKey(root, path, ex.what()));
  }
  return d;
}

std::string WriteRobotYaml(const RobotDescription& d) {
  std::ostringstream os;
  os.precision(17);
  auto list = [&](const std::vector<double>& values) {
    std::string s = "[";
    for (std::size_t i = 0; i < values.size(); ++i) {
      std::ostringstream v;
      v.precision(17);
      v << values[i];
      s += (i ? ", " : "") + v.str();
    }
    return s + "]";
  };
  os << "format: omnitune-robot/1\n";
  if (!d.name.empty()) {
    std::string quoted;
    for (char ch : d.name) {
      if (ch == '"' || ch == '\\') quoted += '\\';
      if (ch == '\n') {
        quoted += "\\n";
        continue;
      }
      quoted += ch;
    }
    os << "name: \"" << quoted << "\"\n";
  }
  os << "wheels:\n  count: " << d.wheels.size() << "\n";
  if (d.wheels.IsMecanum()) {
    os << "  kinematics: mecanum\n  half_length: " << d.wheels.half_length << "  # m\n  half_width: "
       << d.wheels.half_width << "  # m\n  roller_angles: " << list(d.wheels.roller_angles_deg) << "  # deg\n";
  } else {
    os << "  angles: " << list(d.wheels.wheel_angles_deg) << "  # deg\n"
       << "  distance: " << list(d.wheels.wheel_distance) << "  # m\n";
  }
  os << "  diameter: " << list(d.wheels.wheel_diameter) << "  # m\n"
     << "  signs: " << list(d.wheels.wheel_signs) << "\n"
     << "  mass: " << d.wheel_mass << "  # kg\n  inertia: " << d.wheel_inertia << "  # kg m^2\n"
     << "chassis:\n  mass: " << d.chassis_mass << "  # kg\n  yaw_inertia: " << d.chassis_yaw_inertia
     << "  # kg m^2\n  tilt_inertia: " << d.chassis_tilt_inertia << "  # kg m^2\n  com_height: "
     << d.com_height << "  # m\n"
     << "gearbox:\n  ratio: " << d.gear_ratio << "\n"
     << "motor:\n  resistance: " << d.motor.resistance << "  # ohm\n  torque_constant: "
     << d.motor.torque_constant << "  # N m/A\n  back_emf_constant: " << d.motor.back_emf_constant
     << "  # V s/rad\n  rotor_inertia: " << d.motor.rotor_inertia << "  # kg m^2\n  viscous_friction: "
     << d.motor.viscous_friction << "  # N m s/rad\n  coulomb_friction: " << d.motor.coulomb_friction
     << "  # N m\n  static_friction: " << d.motor.static_friction << "  # N m\n"
     << "supply:\n  voltage: " << d.supply_voltage << "  # V\n  pwm_max: " << d.pwm_max
     << "\n  vbatt_resolution: " << d.vbatt_resolution << "  # V\n  vbatt_noise: " << d.vbatt_noise
     << "  # V\n"
     << "encoder:\n  pulses_per_rev: " << d.encoder_pulses << "\n  sample_period: " << d.sample_period
     << "  # s\n  glitch_missed: " << d.glitch_missed << "\n  glitch_double: " << d.glitch_double << "\n"
     << "floor:\n  friction: " << d.floor_friction << "\n  roller_friction: " << d.roller_friction
     << "\n  roller_static_friction: " << d.roller_static_friction
     << "\n  friction_spread: " << d.friction_spread << "\n"
     << "physics:\n  step: " << d.physics_step << "  # s\n  solver_iterations: " << d.solver_iterations
     << "\n  rest_solver_iterations: " << d.rest_solver_iterations << "\n"
     << "loop:\n  command_latency: " << d.loop.command_latency << "  # s\n  pose_latency: "
     << d.loop.pose_latency << "  # s\n  reference_lag: " << d.loop.reference_lag
     << "  # s\n  pose_noise: " << d.loop.pose_noise << "  # m\n  heading_noise: "
     << d.loop.heading_noise << "  # rad\n";
  return os.str();
}

RobotDescription Default5dpoRobot() {
  RobotDescription d;
  d.name = "5dpo-msl";
  for (double a : control::kOmni3AnglesDeg) d.wheels.Add(a, 0.191367, 0.098566, -1.0);
  d.wheel_mass = 0.4;
  d.wheel_inertia = 6.0e-4;
  d.chassis_mass = 25.0;
  d.chassis_yaw_inertia = 0.815;
  d.chassis_tilt_inertia = 0.6;
  d.com_height = 0.1;
  d.gear_ratio = 12.0;
  d.motor = {0.6706, 0.027779, 0.027779, 1.4e-5, 1.0e-4, 0.03148, 0.06752};
  d.supply_voltage = 28.2;
  d.pwm_max = 1023;
  d.vbatt_resolution = 0.05;
  d.vbatt_noise = 0.0;
  d.encoder_pulses = 1024;
  d.sample_period = 0.01;
  d.glitch_missed = 0.005;
  d.glitch_double = 0.002;
  d.floor_friction = 0.8;
  d.roller_friction = 0.070;
  d.roller_static_friction = 0.19;
  d.friction_spread = 0.05;
  d.physics_step = 0.002;
  d.solver_iterations = 8;
  d.rest_solver_iterations = 40;
  return d;
}

}  // namespace omnitune::plant
