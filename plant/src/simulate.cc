#include "omnitune/plant/simulate.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "random.h"

namespace omnitune::plant {

namespace {

using control::kPi;

control::BodyVelocity UnitMotion(control::Axis motion, double value) {
  control::BodyVelocity b;
  switch (motion) {
    case control::Axis::kV:
      b.v = value;
      break;
    case control::Axis::kVn:
      b.vn = value;
      break;
    case control::Axis::kW:
      b.w = value;
      break;
  }
  return b;
}

// The robot's encoder reads, with the glitches of the real robot.
class EncoderReader {
 public:
  EncoderReader(const RobotDescription& robot, std::uint64_t seed)
      : rng_(seed),
        missed_(robot.glitch_missed),
        doubled_(robot.glitch_double),
        last_(robot.wheels.size(), 0) {}

  std::vector<std::int64_t> Read(const PlantState& s) {
    std::vector<std::int64_t> out(last_.size());
    for (std::size_t i = 0; i < last_.size(); ++i) {
      const std::int64_t delta = s.encoder_ticks[i] - last_[i];
      const double u = rng_.Uniform();
      if (u < missed_) {
        out[i] = 0;  // the ticks stay in the counter and come with the next read
      } else if (u < missed_ + doubled_) {
        out[i] = 2 * delta;
        last_[i] = s.encoder_ticks[i];
      } else {
        out[i] = delta;
        last_[i] = s.encoder_ticks[i];
      }
    }
    return out;
  }

 private:
  Random rng_;
  double missed_, doubled_;
  std::vector<std::int64_t> last_;
};

// Level schedule in whole samples: lead at 0, the levels `cycles` times, lead at 0.
struct Schedule {
  std::vector<double> values;  // one per sample
};

Schedule MakeSchedule(const PlannedExperiment& e, double T) {
  Schedule s;
  if (!e.schedule.empty()) {
    s.values = e.schedule;
    return s;
  }
  auto samples = [T](double seconds) { return static_cast<int>(std::lround(seconds / T)); };
  const int lead = samples(e.lead);
  const int hold = std::max(1, samples(e.hold));
  s.values.assign(static_cast<std::size_t>(lead), 0.0);
  if (e.kind == PlanKind::kDeadzone) {
    const int rest = samples(e.rest);
    const int n = static_cast<int>(std::floor((e.stop - e.start) / e.step + 1e-9)) + 1;
    for (int j = 0; j < n; ++j) {
      s.values.insert(s.values.end(), static_cast<std::size_t>(hold), e.start + j * e.step);
      s.values.insert(s.values.end(), static_cast<std::size_t>(rest), 0.0);
    }
  } else {
    for (int c = 0; c < e.cycles; ++c) {
      for (double level : e.levels)
        s.values.insert(s.values.end(), static_cast<std::size_t>(hold), level);
    }
    s.values.insert(s.values.end(), static_cast<std::size_t>(lead), 0.0);
  }
  s.values.push_back(0.0);
  return s;
}

double Median5(const std::vector<double>& x, std::size_t k) {
  const std::size_t lo = k >= 2 ? k - 2 : 0;
  const std::size_t hi = std::min(x.size() - 1, k + 2);
  std::vector<double> w(x.begin() + static_cast<std::ptrdiff_t>(lo),
                        x.begin() + static_cast<std::ptrdiff_t>(hi) + 1);
  std::nth_element(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(w.size() / 2), w.end());
  return w[w.size() / 2];
}

std::string Num(double v) { return fmt::format("{}", v); }

// Fixed-point with `decimals`, trailing zeros trimmed ("0.5000" -> "0.5", "-0.0000" -> "0").
std::string Fixed(double v, int decimals) {
  std::string s = fmt::format("{:.{}f}", v, decimals);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

}  // namespace

control::WheelVector MotionPattern(const RobotDescription& robot, control::Axis motion) {
  const control::OmniKinematics kin(robot.KinematicsParams());
  control::WheelVector p = kin.WheelSpeeds(UnitMotion(motion, 1.0));
  const double m = p.cwiseAbs().maxCoeff();
  p /= m;
  for (int i = 0; i < p.size(); ++i) {
    if (std::fabs(p[i]) < 1e-12) p[i] = 0.0;
  }
  return p;
}

std::uint64_t TrialSeed(std::uint64_t plan_seed, std::size_t index, int trial) noexcept {
  const std::uint64_t k = static_cast<std::uint64_t>(index) * std::uint64_t{1000003} +
                          static_cast<std::uint64_t>(trial < 0 ? 0 : trial);
  return MixSeed(MixSeed(plan_seed) ^ k);
}

ExperimentFirmware::ExperimentFirmware(const RobotDescription& robot, const PlannedExperiment& e, int trial,
                                       std::uint64_t seed)
    : robot_(robot), experiment_(e), kin_((robot.Validate(), robot.KinematicsParams())) {
  const double T = robot.sample_period;
  const int n = static_cast<int>(robot.wheels.size());
  pattern_ = MotionPattern(robot, e.motion);
  log_.kind = e.kind;
  log_.motion = e.motion;
  log_.file = e.FileOf(trial);
  log_.trial = trial;
  log_.seed = seed;
  for (int i = 0; i < n; ++i) {
    if (pattern_[i] != 0.0) log_.driven.push_back(i);
  }
  control::WheelPiParams pi_params = e.pi;
  pi_params.period = T;
  if (e.kind == PlanKind::kBodyStep) {
    for (int i = 0; i < n; ++i) pis_.emplace_back(pi_params);
  }
  ticks_to_speed_ = 2.0 * kPi / robot.TicksPerWheelRev() / T;
  schedule_ = MakeSchedule(e, T).values;
}

control::WheelVector ExperimentFirmware::Step(const std::vector<std::int64_t>& counts, double vbatt) {
  const std::size_t k = done();
  if (k >= samples()) throw std::logic_error("ExperimentFirmware::Step after the last sample");
  const int n = static_cast<int>(robot_.wheels.size());
  if (counts.size() != static_cast<std::size_t>(n)) {
    throw std::invalid_argument(fmt::format("encoder counts: found {} values, expected one per wheel ({})",
                                            counts.size(), n));
  }
  const double level = schedule_[k];
  control::WheelVector cmd(n), wref = control::WheelVector::Zero(n);
  control::BodyVelocity bref;
  if (experiment_.kind == PlanKind::kBodyStep) {
    bref = UnitMotion(experiment_.motion, level);
    wref = kin_.WheelSpeeds(bref);
    for (int i = 0; i < n; ++i) {
      cmd[i] = pis_[static_cast<std::size_t>(i)]
                   .Update(wref[i], static_cast<double>(counts[static_cast<std::size_t>(i)]) * ticks_to_speed_)
                   .voltage;
    }
  } else {
    cmd = pattern_ * level;
  }
  control::WheelVector volts(n);
  std::vector<int> pwm(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    pwm[static_cast<std::size_t>(i)] = control::VoltageToPwm(cmd[i], vbatt, robot_.pwm_max);
    volts[i] = pwm[static_cast<std::size_t>(i)] * robot_.supply_voltage / robot_.pwm_max;
  }
  log_.t.push_back(static_cast<double>(k) * robot_.sample_period);
  log_.counts.push_back(counts);
  log_.pwm.push_back(pwm);
  log_.wheel_ref.push_back(wref);
  log_.body_ref.push_back(bref);
  log_.vbatt.push_back(vbatt);
  log_.voltage.push_back(volts);
  return volts;
}

ExperimentLog RunExperiment(const RobotDescription& robot, const PlannedExperiment& e, int trial,
                            std::uint64_t seed, PlantKind kind) {
  ExperimentFirmware firmware(robot, e, trial, seed);
  std::unique_ptr<Plant> plant = MakePlant(kind, robot, seed);
  EncoderReader encoders(robot, MixSeed(seed ^ 0xE5C0DE5ull));
  Random vbatt_rng(MixSeed(seed ^ 0xBA77ull));
  ExperimentLog& log = firmware.log();
  while (!firmware.finished()) {
    const PlantState& s = plant->state();
    const std::vector<std::int64_t> counts = encoders.Read(s);
    double vbatt = robot.supply_voltage + robot.vbatt_noise * vbatt_rng.Normal();
    if (robot.vbatt_resolution > 0)
      vbatt = std::round(vbatt / robot.vbatt_resolution) * robot.vbatt_resolution;
    log.true_wheel_speed.push_back(s.wheel_speed);
    log.true_velocity.push_back(s.velocity_R);
    log.true_pose.push_back(s.pose_W);
    const control::WheelVector volts = firmware.Step(counts, vbatt);
    plant->Step(volts, robot.sample_period);
  }
  return std::move(log);
}

std::string FormatLog(const RobotDescription& robot, const ExperimentLog& log) {
  const std::size_t n = robot.wheels.size();
  const double T = robot.sample_period;
  const std::size_t rows = log.t.size();
  std::string out;
  out.reserve(rows * 160);
  if (log.kind == PlanKind::kWheelStep) {
    const control::OmniKinematics kin(robot.KinematicsParams());
    std::vector<std::string> head = {"t (s)", "vbatt (V)"};
    auto add = [&](const std::string& name, const std::string& unit) {
      for (std::size_t i = 1; i <= n; ++i) head.push_back(fmt::format("{}{} ({})", name, i, unit));
    };
    add("pwm", fmt::format("max: {}", robot.pwm_max));
    add("filtO", "tk/cyc");
    add("o", "tk/cyc");
    add("filtWWh", "rad/s");
    add("wWh", "rad/s");
    add("filtVWh", "m/s");
    add("vWh", "m/s");
    for (const char* b :
         {"filtV (m/s)", "filtVn (m/s)", "filtW (rad/s)", "v (m/s)", "vn (m/s)", "w (rad/s)"})
      head.push_back(b);
    for (std::size_t c = 0; c < head.size(); ++c) out += (c ? "," : "") + head[c];
    out += '\n';
    const double to_speed = 2.0 * kPi / robot.TicksPerWheelRev() / T;
    std::vector<std::vector<double>> raw(n, std::vector<double>(rows));
    for (std::size_t k = 0; k < rows; ++k) {
      for (std::size_t i = 0; i < n; ++i) raw[i][k] = static_cast<double>(log.counts[k][i]);
    }
    for (std::size_t k = 0; k < rows; ++k) {
      control::WheelVector filt(static_cast<int>(n)), w(static_cast<int>(n));
      std::vector<double> filt_counts(n);
      for (std::size_t i = 0; i < n; ++i) {
        filt_counts[i] = Median5(raw[i], k);
        filt[static_cast<int>(i)] = filt_counts[i] * to_speed;
        w[static_cast<int>(i)] = raw[i][k] * to_speed;
      }
      const control::BodyVelocity bf = kin.BodyFromWheels(filt), b = kin.BodyFromWheels(w);
      out += Fixed(log.t[k], 2) + "," + Fixed(log.vbatt[k], 2);
      for (std::size_t i = 0; i < n; ++i) out += fmt::format(",{}", log.pwm[k][i]);
      for (std::size_t i = 0; i < n; ++i) out += "," + Fixed(filt_counts[i], 0);
      for (std::size_t i = 0; i < n; ++i) out += fmt::format(",{}", log.counts[k][i]);
      for (std::size_t i = 0; i < n; ++i) out += "," + Fixed(filt[static_cast<int>(i)], 4);
      for (std::size_t i = 0; i < n; ++i) out += "," + Fixed(w[static_cast<int>(i)], 4);
      for (std::size_t i = 0; i < n; ++i)
        out += "," + Fixed(filt[static_cast<int>(i)] * robot.wheels.wheel_diameter[i] / 2, 5);
      for (std::size_t i = 0; i < n; ++i)
        out += "," + Fixed(w[static_cast<int>(i)] * robot.wheels.wheel_diameter[i] / 2, 5);
      for (double x : {bf.v, bf.vn, bf.w, b.v, b.vn, b.w}) out += "," + Fixed(x, 5);
      out += '\n';
    }
    return out;
  }
  for (std::size_t k = 0; k < rows; ++k) {
    out += Fixed(log.t[k], 2);
    for (std::size_t i = 0; i < n; ++i) out += fmt::format(",{}", log.counts[k][i]);
    for (std::size_t i = 0; i < n; ++i) out += fmt::format(",{}", log.pwm[k][i]);
    for (std::size_t i = 0; i < n; ++i)
      out += "," + Fixed(log.wheel_ref[k][static_cast<int>(i)], 4);
    const auto& b = log.body_ref[k];
    for (double x : {b.v, b.vn, b.w}) out += "," + Fixed(x, 4);
    out += "," + Fixed(log.vbatt[k], 2) + "\n";
  }
  return out;
}

std::string PlanManifest(const RobotDescription& robot, const Plan& plan, const std::vector<ExperimentLog>& logs,
                         const std::string& robot_label, const std::string& plan_label, const std::string& recorded_by,
                         const std::string& robot_file) {
  const std::size_t n = robot.wheels.size();
  const std::string to_speed =
      fmt::format("2 * _pi / {} / {}", Num(robot.TicksPerWheelRev()), Num(robot.sample_period));
  std::string m;
  m += "# " + recorded_by;
  if (!robot_label.empty()) m += " --robot " + robot_label;
  if (!plan_label.empty()) m += " --plan " + plan_label;
  m += fmt::format("\n# (robot '{}', plan '{}', seed {}).\n", robot.name, plan.name, plan.seed);
  m += "format: omnitune-dataset/1\n";
  m += "name: " + (plan.name.empty() ? std::string("simulated") : plan.name) + "\n";
  if (!robot_file.empty()) {
    std::string quoted;
    for (char ch : robot_file) quoted += ch == '\'' ? std::string("''") : std::string(1, ch);
    m += "simulated_robot: '" + quoted + "'  # the robot the logs come from: pipeline validates on it\n";
  }
  m += "robot:\n";
  auto list = [&](const std::vector<double>& v) {
    bool same = true;
    for (std::size_t i = 1; i < n; ++i) same = same && v[i] == v[0];
    if (same && n > 0 && v[0] != robot.wheels.wheel_signs[0]) return Num(v[0]);
    std::string s = "[";
    for (std::size_t i = 0; i < n; ++i) s += (i ? ", " : "") + Num(v[i]);
    return s + "]";
  };
  if (robot.wheels.IsMecanum()) {
    m += "  kinematics: mecanum\n";
    m += "  half_length: " + Num(robot.wheels.half_length) + "\n";
    m += "  half_width: " + Num(robot.wheels.half_width) + "\n";
    m += "  roller_angles: " + list(robot.wheels.roller_angles_deg) + "\n";
  } else if (robot.IsOmni3()) {
    m += "  kinematics: omni3\n";
  } else {
    m += "  kinematics: omni\n";
    m += "  wheel_angles: " + list(robot.wheels.wheel_angles_deg) + "\n";
  }
  if (!robot.wheels.IsMecanum()) m += "  wheel_distance: " + list(robot.wheels.wheel_distance) + "\n";
  m += "  wheel_diameter: " + list(robot.wheels.wheel_diameter) + "\n";
  m += "  wheel_signs: " + list(robot.wheels.wheel_signs) + "\n";
  m += "channels:\n";
  for (std::size_t i = 1; i <= n; ++i)
    m += fmt::format("  V{0}: pwm{0} * vbatt / {1}\n", i, robot.pwm_max);
  for (std::size_t i = 1; i <= n; ++i) m += fmt::format("  w{0}: o{0} * {1}\n", i, to_speed);
  std::string columns = "[t";
  for (const char* c : {"enc", "pwm", "w_ref"}) {
    for (std::size_t i = 1; i <= n; ++i) columns += fmt::format(", {}{}", c, i);
  }
  columns += ", v_ref, vn_ref, w_ref, vbatt]";
  m += "experiments:\n";
  for (const ExperimentLog& log : logs) {
    m += fmt::format("  - kind: {}\n    motion: {}\n    file: {}\n", ToString(log.kind),
                     control::AxisName(log.motion), log.file);
    std::string in = "[", outc = "[";
    for (std::size_t j = 0; j < log.driven.size(); ++j) {
      in += fmt::format("{}V{}", j ? ", " : "", log.driven[j] + 1);
      outc += fmt::format("{}w{}", j ? ", " : "", log.driven[j] + 1);
    }
    in += "]";
    outc += "]";
    if (log.kind != PlanKind::kWheelStep) {
      m += "    read:\n      header: false\n      columns: " + columns + "\n";
      m += "    channels:\n";
      for (std::size_t i = 1; i <= n; ++i)
        m += fmt::format("      w{0}: enc{0} * {1}\n", i, to_speed);
    }
    if (log.kind == PlanKind::kBodyStep) {
      std::string body = "[";
      for (std::size_t i = 1; i <= n; ++i) body += fmt::format("{}w{}", i > 1 ? ", " : "", i);
      m += "    body_velocity: " + body + "]\n";
      m += fmt::format("    input: {0}_ref\n    output: {0}\n", control::AxisName(log.motion));
    } else {
      m += "    input: " + in + "\n    output: " + outc + "\n";
    }
  }
  return m;
}

void CheckPlanLimits(const RobotDescription& robot, const Plan& plan, const PlanLimits& limits) {
  const std::pair<const char*, double> named[] = {{"max_voltage", limits.max_voltage},
                                                  {"max_speed", limits.max_speed},
                                                  {"max_angular_speed", limits.max_angular_speed},
                                                  {"max_wheel_speed", limits.max_wheel_speed},
                                                  {"area", limits.area}};
  for (const auto& [name, value] : named) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      throw std::invalid_argument(fmt::format("~{}: found {}, expected a limit > 0 (a plan is not played without "
                                              "its limits)",
                                              name, value));
    }
  }
  const control::OmniKinematics kin(robot.KinematicsParams());
  for (std::size_t i = 0; i < plan.experiments.size(); ++i) {
    const PlannedExperiment& e = plan.experiments[i];
    const std::string at = fmt::format("{}experiments[{}] ({} {})", e.where.empty() ? "" : e.where + ": ", i,
                                       ToString(e.kind), control::AxisName(e.motion));
    const auto fail = [&](const std::string& what) { throw std::invalid_argument(at + ": " + what); };
    if (e.kind == PlanKind::kWheelStep || e.kind == PlanKind::kDeadzone) {
      const control::WheelVector pattern = MotionPattern(robot, e.motion);
      const double peak = e.kind == PlanKind::kDeadzone
                              ? e.stop
                              : *std::max_element(e.levels.begin(), e.levels.end(),
                                                  [](double a, double b) { return std::fabs(a) < std::fabs(b); });
      const double v = std::fabs(peak) * pattern.cwiseAbs().maxCoeff();
      if (v > limits.max_voltage) {
        fail(fmt::format("asks for {:.4g} V, more than ~max_voltage = {:.4g} V", v, limits.max_voltage));
      }
      continue;
    }
    // body_step: the references and where they take the robot.
    const bool turn = e.motion == control::Axis::kW;
    double travel = 0.0;
    for (int c = 0; c < e.cycles; ++c) {
      for (double level : e.levels) {
        const double limit = turn ? limits.max_angular_speed : limits.max_speed;
        if (std::fabs(level) > limit) {
          fail(fmt::format("a reference of {:.4g} {}, more than ~{} = {:.4g}", level, turn ? "rad/s" : "m/s",
                           turn ? "max_angular_speed" : "max_speed", limit));
        }
        control::BodyVelocity b;
        (turn ? b.w : e.motion == control::Axis::kV ? b.v : b.vn) = level;
        const double wheel = kin.WheelSpeeds(b).cwiseAbs().maxCoeff();
        if (wheel > limits.max_wheel_speed) {
          fail(fmt::format("a reference of {:.4g} {} asks a wheel for {:.4g} rad/s, more than ~max_wheel_speed = "
                           "{:.4g} rad/s",
                           level, turn ? "rad/s" : "m/s", wheel, limits.max_wheel_speed));
        }
        travel += level * e.hold;
      }
    }
    if (!turn && std::fabs(travel) > 0.5 * limits.area) {
      fail(fmt::format("travels {:.3g} m from the start, more than the area's half side of {:.3g} m (~area = {:.3g} "
                       "m)",
                       std::fabs(travel), 0.5 * limits.area, limits.area));
    }
  }
}

SimulatedDataset SimulatePlan(const RobotDescription& robot, const Plan& plan, PlantKind plant,
                              const std::string& robot_label, const std::string& plan_label,
                              const std::string& robot_file) {
  robot.Validate();
  plan.Validate();
  // A voltage step above the supply only saturates the PWM: the log would not hold the step the
  // plan asks for.
  for (std::size_t i = 0; i < plan.experiments.size(); ++i) {
    const PlannedExperiment& e = plan.experiments[i];
    const std::string at = (e.where.empty() ? "" : e.where + ": ") + "experiments[" + std::to_string(i) + "].";
    const auto above = [&](double v, const std::string& key) {
      if (std::fabs(v) > robot.supply_voltage) {
        throw std::invalid_argument(fmt::format(
            "{}{}: found {} V, expected at most the supply voltage of {} ({} V, supply.voltage); the PWM would "
            "saturate", at, key, v, robot_label.empty() ? "robot '" + robot.name + "'" : robot_label,
            robot.supply_voltage));
      }
    };
    // A level held for 1e-9 s ran to exit 0: the log holds no sample of it.
    if (e.hold < robot.sample_period) {
      throw std::invalid_argument(fmt::format(
          "{}hold: found {} s, expected at least one sample period of {} ({} s, encoder.sample_period)", at, e.hold,
          robot_label.empty() ? "robot '" + robot.name + "'" : robot_label, robot.sample_period));
    }
    if (e.kind == PlanKind::kWheelStep) {
      for (std::size_t j = 0; j < e.levels.size(); ++j) above(e.levels[j], "levels[" + std::to_string(j) + "]");
    } else if (e.kind == PlanKind::kDeadzone) {
      above(e.stop, "stop");
    }
  }
  if (plant == PlantKind::kBullet) {
    double total = 0.0;
    for (const PlannedExperiment& e : plan.experiments) total += e.Duration() * static_cast<double>(e.repeat);
    CheckPhysicsWork(robot, total, 3600.0,
                     (plan_label.empty() ? "the plan" : plan_label) + " on " +
                         (robot_label.empty() ? "robot '" + robot.name + "'" : robot_label));
  }
  SimulatedDataset out;
  for (std::size_t i = 0; i < plan.experiments.size(); ++i) {
    const PlannedExperiment& e = plan.experiments[i];
    for (int trial = 1; trial <= e.repeat; ++trial) {
      ExperimentLog log = RunExperiment(robot, e, trial, TrialSeed(plan.seed, i, trial), plant);
      out.files.emplace_back(log.file, FormatLog(robot, log));
      out.logs.push_back(std::move(log));
    }
  }
  out.files.emplace_back("dataset.yaml", PlanManifest(robot, plan, out.logs, robot_label, plan_label,
                                                      "Recorded in the Bullet simulation by omnitune simulate",
                                                      robot_file));
  return out;
}

}  // namespace omnitune::plant
