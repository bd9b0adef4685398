// omnitune tune --models models.json [--deadzone deadzone.json] [-o controller.yaml]
#include <fmt/format.h>

#include <filesystem>

#include <cmath>
#include <iostream>

#include "omnitune/workflow/context.h"
#include "omnitune/workflow/steps.h"
#include "omnitune/tuning/tune.h"

namespace omnitune::workflow {

namespace {


std::string G(double x) { return std::isinf(x) ? "inf" : fmt::format("{:.4g}", x); }

control::WheelLayout GeometryFrom(const TuneStepOptions& o, const tuning::ModelsInput& models, const GlobalOptions& g);
std::string MotorNames(const tuning::ModelsInput& models);

// The robot of the controller: the geometry given, else the models' (ident wrote it from the
// manifest); a wheel-only controller without either is the motors alone, counted from the models.
control::WheelLayout RobotFrom(const TuneStepOptions& o, const tuning::ModelsInput& models, const GlobalOptions& g) {
  control::WheelLayout r = GeometryFrom(o, models, g);
  if (!models.has_body && r.size() == 0) {
    r.kinematics = control::kMotorsOnly;
    r.wheel_signs.assign(std::max<std::size_t>(models.motors.size(), 1), 1.0);
    Note(g, fmt::format("wheel loops only: {} motor{} from {} (no robot geometry needed)", r.size(),
                        r.size() == 1 ? "" : "s", models.path));
  }
  if (!models.motors.empty() && r.size() != models.motors.size()) {
    const bool given = !o.robot_distance.empty() || !o.robot_diameter.empty() || !o.dataset.empty();
    const std::string what = fmt::format("the robot has {} wheels, but the models have {} motors ({})", r.size(),
                                         models.motors.size(), MotorNames(models));
    if (given) {
      throw std::invalid_argument((o.dataset.empty() ? std::string("--robot-*") : "--dataset") + ": " + what +
                                  "; expected one motor per wheel");
    }
    // The manifest's robot beside logs of some of its motors: one gain set serves every wheel.
    Warn(models.path + ": " + what + ": one gain set for every wheel, no per-motor gains");
  }
  return r;
}

std::string MotorNames(const tuning::ModelsInput& models) {
  std::string names;
  for (const auto& m : models.motors) names += (names.empty() ? "" : ", ") + m.name;
  return names;
}

control::WheelLayout GeometryFrom(const TuneStepOptions& o, const tuning::ModelsInput& models, const GlobalOptions& g) {
  if (!o.robot_distance.empty() || !o.robot_diameter.empty()) {
    if (o.robot_distance.empty() || o.robot_diameter.empty()) {
      throw std::invalid_argument("--robot-wheel-distance and --robot-wheel-diameter go together");
    }
    control::WheelLayout r;
    r.kinematics = o.robot_kinematics;
    std::size_t n = 3;
    if (r.kinematics == "omni3") {
      r.wheel_angles_deg = o.robot_angles.empty() ? std::vector<double>{-60.0, 60.0, 180.0} : o.robot_angles;
    } else if (r.kinematics == "omni") {
      if (o.robot_angles.empty()) throw std::invalid_argument("--robot-wheel-angles: required for --robot-kinematics omni");
      r.wheel_angles_deg = o.robot_angles;
      n = o.robot_angles.size();
    } else {
      throw std::invalid_argument("--robot-kinematics: found '" + r.kinematics + "', expected omni3 or omni" +
                                  (r.kinematics == control::kMecanum
                                       ? " (a mecanum robot's geometry comes from the dataset's robot: block)"
                                       : ""));
    }
    const auto per_wheel = [n](const std::vector<double>& v, const char* opt, double def) {
      if (v.empty()) return std::vector<double>(n, def);
      if (v.size() == 1) return std::vector<double>(n, v.front());
      if (v.size() != n) throw std::invalid_argument(fmt::format("{}: found {} values, expected 1 or {}", opt, v.size(), n));
      return v;
    };
    r.wheel_angles_deg = per_wheel(r.wheel_angles_deg, "--robot-wheel-angles", 0.0);
    r.wheel_distance = per_wheel(o.robot_distance, "--robot-wheel-distance", 0.0);
    r.wheel_diameter = per_wheel(o.robot_diameter, "--robot-wheel-diameter", 0.0);
    r.wheel_signs = per_wheel(o.robot_signs, "--robot-wheel-signs", 1.0);
    try {
      r.KinematicsParams().Validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--robot-*: ") + e.what());
    }
    return r;
  }
  if (!o.dataset.empty()) {
    const ident::Dataset ds = ident::LoadManifest(o.dataset);
    if (!ds.robot) throw std::invalid_argument(o.dataset + ": robot: missing, tuning needs the robot geometry");
    Note(g, "robot geometry from " + o.dataset);
    return *ds.robot;
  }
  if (models.robot) return *models.robot;
  if (!models.has_body) return {};  // the wheel loops need no geometry
  throw std::invalid_argument(models.path +
                              ": robot: missing (ident writes it from the manifest); give --dataset DATASET.yaml or "
                              "--robot-wheel-distance and --robot-wheel-diameter");
}

void PrintMargins(const tuning::LoopReport& r, double max_ms) {
  const auto& m = r.nominal;
  std::cout << fmt::format("  {:<9} {:>6} {:>9} {:>8} {:>9} {:>9} {:>7} {:>10}", r.name, m.stable ? "yes" : "NO",
                           G(m.gain_margin), G(m.gain_margin_db), G(m.phase_margin_deg), G(m.delay_margin), G(m.peak_sensitivity),
                           G(m.bandwidth));
  if (!r.corners.empty()) {
    std::cout << fmt::format("   {:>8} {:>7}{}  at {}", r.spread_stable ? "yes" : "NO", G(r.worst_ms),
                             r.worst_ms > max_ms ? " (> max)" : "", r.corner_groups[r.worst_corner]);
  }
  std::cout << '\n';
}

// The two heading lines of the margins table, one column per figure PrintMargins prints.
void PrintMarginsHeader() {
  std::cout << fmt::format("  {:<9} {:>6} {:>9} {:>8} {:>9} {:>9} {:>7} {:>10}   {:>8} {:>7}\n", "loop", "stable",
                           "GM", "GM", "PM", "DM", "Ms", "BW", "region", "worst Ms");
  std::cout << fmt::format("  {:<9} {:>6} {:>9} {:>8} {:>9} {:>9} {:>7} {:>10}   {:>8} {:>7}\n", "", "", "[ratio]",
                           "[dB]", "[deg]", "[s]", "[-]", "[rad/s]", "stable", "[-]");
}

void PrintTable(const tuning::TuneResult& res, const TuneStepOptions& o) {
  const auto& c = res.config;
  std::cout << fmt::format("wheel PI (IMC, eq. 5): K = {:.6g} rad/s/V, tau = {:.6g} s, L = {:.6g} s\n", c.wheel_pi.K,
                           c.wheel_pi.tau, c.wheel_pi.L);
  std::cout << fmt::format("  tau_cl = {:.6g} s  Kc = {:.6g} V/(rad/s)  Ti = {:.6g} s  (period {} s, |V| <= {} V)\n",
                           c.wheel_pi.tau_cl, c.wheel_pi.Kc, c.wheel_pi.Ti, c.wheel_pi.period, c.wheel_pi.v_max);
  std::cout << fmt::format("dead zone: V0 = {:.6g} V, Vd = {:.6g} V\n", c.dead_zone.V0, c.dead_zone.Vd);
  if (!c.has_pose) {
    if (!c.motor_pi.empty()) {
      std::cout << "per-motor wheel PI (each motor's own model):\n";
      std::cout << fmt::format("  {:<6} {:>10} {:>9} {:>9} {:>10} {:>13} {:>9}\n", "motor", "K [rad/s/V]", "tau [s]",
                               "L [s]", "tau_cl [s]", "Kc [V/(rad/s)]", "Ti [s]");
      for (const auto& m : c.motor_pi) {
        std::cout << fmt::format("  {:<6} {:>10.6g} {:>9.6g} {:>9.6g} {:>10.6g} {:>13.6g} {:>9.6g}\n", m.name, m.K, m.tau,
                                 m.L, m.tau_cl, m.Kc, m.Ti);
      }
    }
    std::cout << "pose loop: none (no body models; the wheel loop only)\n";
    std::cout << fmt::format("margins (discrete, wheel at {} s with ZOH and dead time):\n", c.wheel_pi.period);
    PrintMarginsHeader();
    PrintMargins(res.wheel, o.opts.max_ms);
    for (const auto& m : res.motors) PrintMargins(m, o.opts.max_ms);
    return;
  }
  std::cout << fmt::format("pose PD (Bessel poles, eqs. 6-8): T_sett = {} s, body gain {}, period {} s\n",
                           c.pose.settling_time, o.body_gain, c.pose.period);
  std::cout << fmt::format("  {:<4} {:>9} {:>10} {:>10} {:>10}   {}\n", "axis", "K", "tau [s]", "Kc [1/s]", "Td [s]",
                           "feasible T_sett [s]");
  for (std::size_t a = 0; a < 3; ++a) {
    const auto& x = c.pose.axes[a];
    std::cout << fmt::format("  {:<4} {:>9.6g} {:>10.6g} {:>10.6g} {:>10.6g}   {:.4g} .. {:.4g}\n",
                             control::kAxisNames[a], x.K, x.tau, x.Kc, x.Td, res.pd[a].min_settling_time,
                             res.pd[a].max_settling_time);
  }
  std::cout << fmt::format("feed-forward: mode {}, window {} s, points {} m apart;", control::ToString(c.feedforward.mode),
                           c.feedforward.time_window, c.feedforward.point_spacing);
  for (const auto& w : c.feedforward.window_sizes) std::cout << fmt::format(" M = {} at {} m/s;", w.M, w.speed);
  std::cout << '\n';
  if (res.status == tuning::TuneResult::Status::kInfeasible) return;
  std::cout << fmt::format("margins (discrete, wheel at {} s with ZOH and dead time, pose at {} s):\n",
                           c.wheel_pi.period, c.pose.period);
  PrintMarginsHeader();
  PrintMargins(res.wheel, o.opts.max_ms);
  for (const auto& p : res.pose) PrintMargins(p, o.opts.max_ms);
}

}  // namespace


TuneStepResult RunTuneStep(const TuneStepOptions& o, const tuning::ModelsInput& models,
                           const std::optional<tuning::DeadzoneInput>& deadzone, const GlobalOptions& g) {
  tuning::TuneOptions opts = o.opts;
  opts.check_spread = !o.nominal_only;
  opts.body_gain = o.body_gain == "fitted" ? tuning::BodyGain::kFitted : tuning::BodyGain::kUnit;
  opts.pd.poles = o.poles == "computed" ? tuning::BesselSource::kComputed : tuning::BesselSource::kTable;
  if (!o.wheel_period_given && models.wheel_sample_period > 0.0) {
    opts.wheel_period = models.wheel_sample_period;  // the rate the wheel data were logged at
    Note(g, fmt::format("wheel loop period {} s (the sample period of the wheel steps)", opts.wheel_period));
  }
  if (!o.v_max_given && models.supply_voltage > 0.0) {
    if (!models.has_body) {
      opts.v_max = models.supply_voltage;  // the motors' supply, as logged
      Note(g, fmt::format("saturation {:.4g} V (the median of {} in the wheel-step logs; --v-max to change it)",
                          opts.v_max, models.supply_channel));
    } else if (models.supply_voltage < opts.v_max) {
      // The default saturation (the paper's 24 V) above the supply would let the loops wind up
      // on voltages the motors never get.
      opts.v_max = models.supply_voltage;
      Note(g, fmt::format("saturation {:.4g} V: the supply the wheel-step logs give ({}), below the default; "
                          "--v-max to change it",
                          opts.v_max, models.supply_channel));
    } else {
      Note(g, fmt::format("the wheel-step logs give a supply of {:.4g} V ({}); the saturation stays {} V (--v-max)",
                          models.supply_voltage, models.supply_channel, opts.v_max));
    }
  } else if (!o.v_max_given && !models.has_body) {
    Note(g, fmt::format("no supply voltage in the logs (a channel named vbatt, supply_voltage, ...): saturation {} V "
                        "assumed; give --v-max the motors' supply voltage",
                        opts.v_max));
  }
  const control::WheelLayout robot = RobotFrom(o, models, g);
  if (!o.plots.empty()) MakePlotsFolder(o.plots);
  TuneStepResult out;
  out.result = tuning::Tune(models, deadzone, robot, opts);
  const tuning::TuneResult& res = out.result;
  for (const auto& n : res.notes) Note(g, "note: " + n);
  if (res.status == tuning::TuneResult::Status::kInfeasible) {
    std::string msg = "infeasible tuning request, no configuration written:";
    for (const auto& m : res.messages) msg += "\n  " + m;
    throw std::invalid_argument(msg);
  }
  for (const auto& m : res.messages) Warn(m);
  if (!o.plots.empty()) {
    const std::string file = (std::filesystem::path(o.plots) / "margins.png").string();
    out.figures = {evaluation::WriteMarginFigure(file, res.config)};
    RecordFigures(g, out.figures, o.plots);
  }
  return out;
}

void PrintTune(const TuneStepResult& r, const TuneStepOptions& o, const GlobalOptions& g) {
  if (g.json) {
    std::cout << tuning::WriteControllerJson(r.result.config);  // key order of the document
  } else {
    PrintTable(r.result, o);
  }
}

int FinishTune(const TuneStepResult& r, const TuneStepOptions& o, const std::string& output, const GlobalOptions& g) {
  const bool ok = r.result.status == tuning::TuneResult::Status::kOk;
  if (ok || o.force) {
    WriteFileAtomic(output, tuning::WriteControllerYaml(r.result.config));
    Note(g, "wrote " + output);
  } else {
    Warn("margins fail their acceptance: " + output + " not written (use --force to write it anyway)");
  }
  return ok ? kExitOk : kExitRejected;
}


}  // namespace omnitune::workflow
