// omnitune pipeline DATASET.yaml -o OUTDIR: ident, deadzone, tune, validate and export in one
// run, into a fresh folder that replaces OUTDIR only when every step has run. Each step is the
// function its subcommand calls (steps.h); the typed result of one step is the input of the
// next, and the report is built from those results.
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <random>

#include "omnitune/workflow/context.h"
#include "report.h"
#include "score_document.h"
#include "json_io.h"
#include "omnitune/workflow/pipeline.h"
#include "omnitune/workflow/steps.h"
#include "omnitune/common/input_check.h"
#include "omnitune/ident/dataset.h"
#include "omnitune/tuning/export.h"
#include "omnitune/tuning/firmware.h"

namespace omnitune::workflow {

namespace {

namespace fs = std::filesystem;

// True when `inner` is `outer` or lies inside it (both made absolute, symbolic links resolved
// where they exist).
bool Inside(const fs::path& inner, const fs::path& outer) {
  std::error_code ec;
  const fs::path a = fs::weakly_canonical(fs::absolute(inner), ec);
  const fs::path b = fs::weakly_canonical(fs::absolute(outer), ec);
  auto ai = a.begin();
  for (auto bi = b.begin(); bi != b.end(); ++bi, ++ai) {
    if (bi->empty()) continue;  // a trailing separator
    if (ai == a.end() || *ai != *bi) return false;
  }
  return true;
}

// The output folder is replaced as a whole, so it must be new, empty, or an earlier pipeline
// output (it holds pipeline.json), and hold none of this run's inputs: `-o .` beside the
// dataset, or `-o` naming the dataset's folder, would otherwise delete the logs.
void CheckPipelineOutput(const fs::path& target, const std::vector<std::pair<std::string, std::string>>& inputs) {
  const std::string name = common::Excerpt(target.string(), 200);
  for (const auto& [what, input] : inputs) {
    if (!input.empty() && Inside(input, target)) {
      throw std::invalid_argument("-o: '" + name + "' holds the " + what + " '" + common::Excerpt(input, 200) +
                                  "'; the pipeline replaces its output folder as a whole, expected a folder "
                                  "outside the inputs");
    }
  }
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(target, ec);
  if (!fs::exists(status)) return;
  if (!fs::is_directory(status)) {
    throw std::invalid_argument("-o: '" + name + "' exists and is not a folder, expected a new folder or an "
                                "earlier pipeline output");
  }
  if (!fs::is_empty(target, ec) && !fs::is_regular_file(target / "pipeline.json", ec)) {
    throw std::invalid_argument("-o: '" + name + "' is a folder that the pipeline did not write (no "
                                "pipeline.json in it); not replacing it, expected a new or empty folder or an "
                                "earlier pipeline output");
  }
}

// What the steps of one pipeline run gave; empty optionals for steps that did not run.
struct PipelineResults {
  std::string manifest, plant;
  std::string validation_robot;  ///< which robot the validation ran on, in words
  std::string acceptance;        ///< the validation's criterion, in words
  std::string data;              ///< the dataset's experiments, counted by kind, in words
  std::optional<IdentStepResult> ident;
  tuning::ModelsInput models;                 ///< ident's models, as tune reads them
  std::optional<DeadzoneStepResult> deadzone;  ///< when the analysis was accepted
  std::optional<TuneStepResult> tune;
  std::optional<ScoreStepResult> score;
  std::optional<CalibrateStepResult> calibration;
  std::optional<ValidateStepResult> validation;
  std::optional<SweepStepResult> sweep;
};

// The gains of every loop with their units.
void GainsTable(const tuning::TuneResult& t, ReportDocument& doc) {
  const tuning::ControllerConfig& c = t.config;
  const auto g = [](double v) { return fmt::format("{:.4g}", v); };
  std::vector<std::vector<std::string>> rows;
  const auto& pi = c.wheel_pi;
  rows.push_back({"wheel PI (IMC, eq. 5)", "Kc = " + g(pi.Kc) + " V/(rad/s), Ti = " + g(pi.Ti) + " s",
                  "tau_cl = " + g(pi.tau_cl) + " s, period " + g(pi.period) + " s, |V| <= " + g(pi.v_max) + " V"});
  for (const tuning::MotorPi& m : c.motor_pi) {
    rows.push_back({"wheel PI of " + m.name, "Kc = " + g(m.Kc) + " V/(rad/s), Ti = " + g(m.Ti) + " s",
                    "its own model: K = " + g(m.K) + " rad/s/V, tau = " + g(m.tau) + " s, L = " + g(m.L) + " s"});
  }
  rows.push_back({"dead-zone compensation (Algorithm 1)", "V0 = " + g(c.dead_zone.V0) + " V, Vd = " + g(c.dead_zone.Vd) + " V",
                  c.dead_zone.V0 > 0.0 ? "from deadzone.json" : "none (no dead-zone trials)"});
  if (c.has_pose) {
    for (std::size_t a = 0; a < 3; ++a) {
      const auto& x = c.pose.axes[a];
      rows.push_back({std::string("pose PD ") + control::kAxisNames[a] + " (Bessel poles, eqs. 6-8)",
                      "Kc = " + g(x.Kc) + " 1/s, Td = " + g(x.Td) + " s",
                      "settling time " + g(x.settling_time > 0.0 ? x.settling_time : c.pose.settling_time) + " s, period " +
                          g(c.pose.period) + " s"});
    }
    std::string windows;
    for (const auto& w : c.feedforward.window_sizes) {
      windows += fmt::format("{}M = {} at {:.2f} m/s", windows.empty() ? "" : ", ", w.M, w.speed);
    }
    rows.push_back({"feed-forward (eq. 9)",
                    std::string("mode ") + control::ToString(c.feedforward.mode) + ", window " +
                        g(c.feedforward.time_window) + " s",
                    windows + " (points " + g(c.feedforward.point_spacing) + " m apart)"});
  }
  doc.Table({"loop", "gains", "design"}, rows);
}

// The margins the tune step checked, with the criterion.
void MarginsTable(const tuning::TuneResult& t, ReportDocument& doc) {
  const tuning::ControllerConfig& c = t.config;
  std::vector<std::vector<std::string>> margins;
  const auto row = [&](const tuning::LoopReport& r, const std::string& name) {
    const auto& m = r.nominal;
    margins.push_back({name, m.stable ? "yes" : "NO", fmt::format("{:.3g}", m.gain_margin_db),
                       fmt::format("{:.4g}", m.phase_margin_deg), fmt::format("{:.4g}", m.delay_margin),
                       fmt::format("{:.3f}", m.peak_sensitivity),
                       r.corners.empty() ? "-" : fmt::format("{:.3f}{}", r.worst_ms, r.spread_stable ? "" : " (unstable)")});
  };
  row(t.wheel, "wheel PI");
  for (const auto& m : t.motors) row(m, "wheel PI of " + m.name);
  if (c.has_pose) {
    for (std::size_t a = 0; a < 3; ++a) row(t.pose[a], std::string("pose ") + control::kAxisNames[a]);
  }
  doc.Table({"loop", "stable", "GM [dB]", "PM [deg]", "DM [s]", "Ms [-]", "worst Ms over the uncertainty region [-]"},
            margins);
  doc.Paragraph(fmt::format("Accepted when every loop is stable with Ms <= {:.3g}, nominally and over the region of "
                            "its identified models (Ms: the peak of the sensitivity; GM, PM, DM: gain, phase and delay "
                            "margins of the discrete loop with its dead time).",
                            c.margins ? c.margins->max_ms : 2.0));
}

// The dataset's experiments counted by kind: "4 wheel-step logs, 3 body-step logs, ...".
std::string ExperimentCounts(const ident::Dataset& d) {
  std::map<ident::ExperimentKind, std::size_t> n;
  for (const auto& x : d.experiments) ++n[x.kind];
  const std::pair<ident::ExperimentKind, const char*> kinds[] = {
      {ident::ExperimentKind::kWheelStep, "wheel-step"},
      {ident::ExperimentKind::kBodyStep, "body-step"},
      {ident::ExperimentKind::kDeadzone, "dead-zone staircase"},
      {ident::ExperimentKind::kTrajectoryRun, "trajectory-run"}};
  std::string out;
  for (const auto& [kind, name] : kinds) {
    if (n[kind] == 0) continue;
    out += fmt::format("{}{} {} log{}", out.empty() ? "" : ", ", n[kind], name, n[kind] == 1 ? "" : "s");
  }
  return out.empty() ? "no experiments" : out;
}

// The robot as the controller describes it, in words.
std::string RobotInWords(const control::WheelLayout& r) {
  const auto list = [](const std::vector<double>& v, const char* unit) {
    bool same = true;
    for (double x : v) same = same && x == v.front();
    if (v.empty()) return std::string("-");
    if (same) return fmt::format("{:.4g} {}", v.front(), unit);
    std::string s;
    for (double x : v) s += fmt::format("{}{:.4g}", s.empty() ? "" : ", ", x);
    return s + " " + unit;
  };
  if (r.kinematics == control::kMotorsOnly) {
    return fmt::format("{} motors, no geometry (kinematics: motors; the wheel loops only)", r.size());
  }
  std::string angles;
  for (double a : r.wheel_angles_deg) angles += fmt::format("{}{:g}", angles.empty() ? "" : ", ", a);
  return fmt::format("{} omni wheels at {} deg (kinematics: {}), wheel distance l = {}, wheel diameter D = {}",
                     r.size(), angles, r.kinematics, list(r.wheel_distance, "m"), list(r.wheel_diameter, "m"));
}

// The report's first screen: robot, data, the verdict with its criterion, the gains and margins,
// the tracking (beside the authors' controller when compared).
void Summary(const PipelineResults& res, ReportDocument& doc) {
  const tuning::TuneResult& t = res.tune->result;
  const bool margins_ok = t.status == tuning::TuneResult::Status::kOk;
  const bool tracking_ok = !res.validation || res.validation->accepted();
  doc.Heading(2, "Summary");
  std::size_t used = res.ident->report.valid_count();
  doc.Table({"item", "this run"},
            {{"robot", RobotInWords(t.config.robot)},
             {"data", "`" + res.manifest + "`: " + res.data + "; " + std::to_string(used) + " of " +
                          std::to_string(res.ident->report.segments.size()) + " step segments used"},
             {"verdict", std::string(margins_ok && tracking_ok ? "ACCEPTED" : "NOT ACCEPTED") + ": " +
                             (margins_ok ? "the margins pass" : "the margins fail") +
                             fmt::format(" (every loop stable with Ms <= {:.3g}, nominally and over the uncertainty "
                                         "region of its models)",
                                         t.config.margins ? t.config.margins->max_ms : 2.0) +
                             (res.validation ? std::string(tracking_ok ? "; the tracking passes (" : "; the tracking fails (") +
                                                   res.acceptance + ", on " + res.validation_robot.substr(0, res.validation_robot.find(" (")) + ")"
                                             : std::string("; no trajectory validation (wheel loops only)"))}});
  doc.Heading(3, "Gains");
  GainsTable(t, doc);
  doc.Heading(3, "Margins");
  MarginsTable(t, doc);
  if (!res.validation) return;
  const ValidateStepResult& v = *res.validation;
  doc.Heading(3, "Tracking");
  const bool paper = !v.paper.empty() && v.paper_sum > 0.0;
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < v.runs.size(); ++i) {
    const auto& r = v.runs[i];
    std::vector<std::string> row = {trajectory::ToString(r.run.shape), fmt::format("{:.2f}", r.run.speed),
                                    std::to_string(r.window), fmt::format("{:.1f}", 1000.0 * r.metrics.e_d_max),
                                    fmt::format("{:.2f}", r.metrics.e_theta_max_deg), fmt::format("{:.3f}", r.metrics.e_h)};
    if (paper) {
      row.push_back(fmt::format("{:.3f}", v.paper[i].metrics.e_h));
      row.push_back(fmt::format("{:+.1f} %", 100.0 * (r.metrics.e_h / v.paper[i].metrics.e_h - 1.0)));
    }
    rows.push_back(row);
  }
  std::vector<std::string> header = {"trajectory", "speed [m/s]", "M [points]", "e_d,max [mm]", "e_theta,max [deg]",
                                     "e_h [-]"};
  if (paper) {
    header.push_back("e_h, authors' controller [-]");
    header.push_back("change");
  }
  doc.Table(header, rows);
  doc.Paragraph("Simulated on " + res.validation_robot + "; the metrics are defined below, the runs' figures are in "
                "the Validation section.");
}

// What every metric and name of the report means.
void Definitions(const PipelineResults& res, ReportDocument& doc) {
  doc.Heading(2, "Definitions");
  std::vector<std::vector<std::string>> rows = {
      {"K, tau, L", "gain, time constant [s] and dead time [s] of the first-order model K e^(-Ls) / (tau s + 1)"},
      {"Kc, Ti", "the wheel PI's gain [V/(rad/s)] and integral time [s] (IMC rule, paper eq. 5)"},
      {"Kc, Td", "a pose PD's gain [1/s] and derivative time [s] (Bessel poles, paper eqs. 6-8)"},
      {"V0, Vd", "dead-zone compensation (paper Algorithm 1) [V]: a command above Vd in size is raised by V0 - Vd; "
                 "inside [-Vd, Vd] the output is a line through 0 that meets +/-V0 at the band's edges"},
      {"GM, PM, DM", "gain margin [dB], phase margin [deg] and delay margin [s] of the discrete loop with its dead time"},
      {"Ms", "the peak of the sensitivity |1 / (1 + loop)|: 2 means the loop tolerates a gain change of 2 or "
             "a phase change of 29 deg; the worst Ms is taken over the uncertainty region of the identified models"}};
  if (res.validation) {
    const std::vector<std::vector<std::string>> tracking = {
        {"e_d", "distance from the robot to the reference point of the same instant [m]"},
        {"e_t", "distance from the robot to the reference path [m]"},
        {"e_theta", "heading error [deg]"},
        {"e_h", "tracking index: (e_d,avg + e_t,avg + e_d,max + e_t,max) / 0.025 m + (e_theta,avg + e_theta,max) / "
                "2.5 deg, the paper's eq. 16 as intended (smaller is better; the authors' variant, e_h_paper, is in "
                "validation.json)"},
        {"M", "the feed-forward window in trajectory points (paper eq. 9); time window = M x point spacing / speed"},
        {"square, square-th, eight", "the paper's trajectories: the square, the square with heading changes at its "
                                     "corners, the figure eight"}};
    rows.insert(rows.end(), tracking.begin(), tracking.end());
  }
  doc.Table({"name", "meaning"}, rows);
}

// The report: what each step chose and the figures they drew, from the steps' results.
ReportDocument BuildReport(const PipelineResults& res, const fs::path& work, const std::string& controller_yaml) {
  ReportDocument doc_r;
  // The figures a step drew, relative to the report's folder.
  const auto add_figures = [&](const std::vector<evaluation::FigureFile>& figures) {
    for (const auto& f : figures) doc_r.Figure(fs::relative(fs::path(f.path), work).generic_string(), f.caption, f.panels);
  };
  const auto f4 = [](double v) { return fmt::format("{:.4f}", v); };
  doc_r.Heading(1, "omnitune pipeline report");
  Summary(res, doc_r);
  Definitions(res, doc_r);
  doc_r.Paragraph("Every figure is a PNG file in `figures/` beside this report; report.html holds the same content "
                  "with the figures embedded.");
  doc_r.Heading(2, "Identified models");
  {
    std::vector<std::vector<std::string>> rows;
    const auto& mw = res.models.wheel;
    rows.push_back({"wheel", "voltage [V] -> wheel speed [rad/s]", f4(mw.K) + " rad/s/V", f4(mw.tau), f4(mw.L)});
    if (!res.models.has_body) {
      // The motors' own models: the wheel-only chain's gains may be per motor.
      for (const auto& m : res.models.motors) {
        rows.push_back({"motor " + m.name, "voltage [V] -> wheel speed [rad/s]", f4(m.model.K) + " rad/s/V",
                        f4(m.model.tau), f4(m.model.L)});
      }
    }
    for (std::size_t a = 0; a < 3 && res.models.has_body; ++a) {
      const auto& m = res.models.body[a];
      rows.push_back({std::string("body ") + control::kAxisNames[a], "reference -> body speed", f4(m.K) + " (-)",
                      f4(m.tau), f4(m.L)});
    }
    doc_r.Table({"model", "input -> output", "K", "tau [s]", "L [s]"}, rows);
  }
  {
    // The wheel model pools motions whose wheels may respond differently: say how far apart.
    const auto wheel = res.ident->report.statistics.find("wheel");
    std::vector<std::pair<std::string, ident::ParameterStatistics>> motions;
    if (wheel != res.ident->report.statistics.end()) {
      for (const auto& [motion, st] : wheel->second) {
        if (motion != "all" && st.tau.n > 0) motions.emplace_back(motion, st);
      }
    }
    if (motions.size() > 1) {
      std::string list;
      double lo = motions.front().second.tau.mean, hi = lo;
      for (const auto& [motion, st] : motions) {
        list += fmt::format("{}{} {:.3f} s (K {:.3f})", list.empty() ? "" : ", ", motion, st.tau.mean, st.K.mean);
        lo = std::min(lo, st.tau.mean);
        hi = std::max(hi, st.tau.mean);
      }
      doc_r.Paragraph(fmt::format(
          "The wheel model pools the wheel steps of every motion (rule {}). Per motion the mean wheel tau is {}: "
          "a spread of {:.0f} % about the pooled {:.3f} s. The wheel PI is designed on the pooled model; its margins "
          "are also checked on every motor's and motion's uncertainty region (the worst Ms of the margins table), "
          "so the spread is inside the acceptance; a motion with a smaller tau than the design closes faster and "
          "with less phase margin than the nominal row shows.",
          ident::ToString(res.ident->report.options.wheel_rule), list, 100.0 * (hi - lo) / res.models.wheel.tau,
          res.models.wheel.tau));
    }
  }
  doc_r.Paragraph("The fitted steps (the first-order model K e^(-Ls) / (tau s + 1) against the logged output):");
  add_figures(res.ident->figures);
  if (res.deadzone) {
    const ident::DeadzoneDocument& dz = res.deadzone->document;
    doc_r.Heading(2, "Dead zone");
    // By motion name, as the document lists them.
    std::vector<std::vector<std::string>> rows;
    for (const auto& [motion, st] : dz.statistics) {
      rows.push_back({motion, std::to_string(st.n), f4(st.median), f4(st.min), f4(st.max)});
    }
    doc_r.Table({"motion", "trials", "median [V]", "min [V]", "max [V]"}, rows);
    if (dz.compensation.status != ident::CompensationStatus::kNoTrials) {
      doc_r.Paragraph(fmt::format("Compensation: V0 = {:.4f} V, Vd = {:.4f} V.", dz.compensation.V0,
                                  dz.compensation.Vd));
    }
    add_figures(res.deadzone->figures);
  }
  doc_r.Heading(2, "Controller");
  doc_r.Paragraph("The gains and margins are in the summary above. The margins of every loop on its design model:");
  add_figures(res.tune->figures);
  doc_r.Paragraph("The controller file (controller.yaml), which the exports are written from:");
  doc_r.Code("yaml", controller_yaml);
  if (res.score) {
    doc_r.Heading(2, "Recorded trajectory runs (score.json)");
    std::vector<std::vector<std::string>> rows;
    for (const auto& c : res.score->curves) {
      rows.push_back({c.trajectory, fmt::format("{:.2f}", c.speed), std::to_string(c.points.size()),
                      std::to_string(c.optimal_M_paper), fmt::format("{:.3f}", c.e_h_paper_min),
                      std::to_string(c.optimal_M), fmt::format("{:.3f}", c.e_h_min)});
    }
    doc_r.Table({"trajectory", "speed [m/s]", "runs", "optimal M (e_h_paper)", "e_h_paper min [-]",
                 "optimal M (e_h)", "e_h min [-]"},
                rows);
    for (const auto& [axis, note] : res.score->closed_loop_notes) doc_r.Paragraph("Closed loop, " + axis + ": " + note);
    add_figures(res.score->figures);
    if (res.calibration) {
      const evaluation::CalibrationResult& cal = res.calibration->result;
      doc_r.Heading(2, "Calibrated loop (robot.yaml, used by the validation below)");
      std::vector<std::vector<std::string>> prow;
      const std::pair<const char*, double plant::LoopParams::*> fields[] = {
          {"command_latency", &plant::LoopParams::command_latency},
          {"pose_latency", &plant::LoopParams::pose_latency},
          {"reference_lag", &plant::LoopParams::reference_lag}};
      for (const auto& [name, field] : fields) prow.push_back({name, f4(cal.before.*field), f4(cal.after.*field)});
      doc_r.Table({"parameter", "before [s]", "after [s]"}, prow);
      doc_r.Paragraph(fmt::format("Cost {:.4f} -> {:.4f} over {} evaluations.", cal.cost_before, cal.cost_after,
                                  cal.evaluations));
      std::vector<std::vector<std::string>> crow;
      for (const auto& c : res.calibration->after) {
        crow.push_back({c.trajectory, fmt::format("{:.2f}", c.speed), std::to_string(c.real_optimal_M),
                        std::to_string(c.sim_optimal_M), fmt::format("{:.1f} %", 100.0 * c.median_curve_error)});
      }
      doc_r.Table({"trajectory", "speed [m/s]", "real optimal M", "simulated optimal M",
                   "median error of e_h_paper(M)"},
                  crow);
    }
  }
  if (!res.validation) {
    // The wheel loops alone (no body models): no pose loop to validate on trajectories.
    const tuning::ControllerConfig& c = res.tune->result.config;
    doc_r.Heading(2, "Wheel loops for the firmware (firmware/)");
    std::vector<std::vector<std::string>> rows;
    for (const tuning::FirmwareMotor& m : tuning::FirmwareMotors(c)) {
      rows.push_back({m.name, fmt::format("{:.6g}", m.Kc), fmt::format("{:.6g}", m.Ti)});
    }
    doc_r.Table({"motor", "Kc [V/(rad/s)]", "Ti [s]"}, rows);
    doc_r.Paragraph(fmt::format("Period {} s, saturation {} V, dead zone V0 = {:.4f} V, Vd = {:.4f} V. "
                                "firmware/omnitune_wheel_loop.h and .c hold these loops in C99 (32-bit float).",
                                c.wheel_pi.period, c.wheel_pi.v_max, c.dead_zone.V0, c.dead_zone.Vd));
    doc_r.Paragraph(std::string("Accepted (the margins of every wheel loop): ") +
                    (res.tune->result.status == tuning::TuneResult::Status::kOk ? "yes" : "no"));
    return doc_r;
  }
  const ValidateStepResult& v = *res.validation;
  doc_r.Heading(2, "Validation (" + res.plant + " plant)");
  doc_r.Paragraph("The tuned controller on simulated runs of " + res.validation_robot +
                  ". The metrics are defined in the Definitions section.");
  {
    std::vector<std::vector<std::string>> rows;
    for (std::size_t i = 0; i < v.runs.size(); ++i) {
      const auto& r = v.runs[i];
      const auto& m = r.metrics;
      rows.push_back({std::to_string(i), trajectory::ToString(r.run.shape), fmt::format("{:.2f}", r.run.speed),
                      std::to_string(r.window), f4(m.e_d_avg), f4(m.e_d_max), f4(m.e_t_avg),
                      fmt::format("{:.2f}", m.e_theta_max_deg), fmt::format("{:.3f}", m.e_h)});
    }
    doc_r.Table({"run", "trajectory", "speed [m/s]", "M [points]", "e_d,avg [m]", "e_d,max [m]", "e_t,avg [m]",
                 "e_theta,max [deg]", "e_h [-]"},
                rows);
  }
  if (!v.paper.empty() && v.paper_sum > 0.0) {
    doc_r.Heading(3, "Beside the authors' controller (paper feed-forward at its best M)");
    std::vector<std::vector<std::string>> rows;
    for (std::size_t i = 0; i < v.runs.size(); ++i) {
      const auto& r = v.runs[i];
      const auto& p = v.paper[i];
      rows.push_back({trajectory::ToString(r.run.shape), fmt::format("{:.2f}", r.run.speed), std::to_string(r.window),
                      fmt::format("{:.3f}", r.metrics.e_h), std::to_string(p.window),
                      fmt::format("{:.3f}", p.metrics.e_h),
                      fmt::format("{:+.1f} %", 100.0 * (r.metrics.e_h / p.metrics.e_h - 1.0))});
    }
    doc_r.Table({"trajectory", "speed [m/s]", "M", "e_h [-]", "M (paper)", "e_h (paper) [-]", "change"}, rows);
    const auto n = static_cast<double>(v.runs.size());
    doc_r.Paragraph(fmt::format("Mean e_h {:.3f} against {:.3f} ({:+.1f} %).", v.ours_sum / n, v.paper_sum / n,
                                100.0 * (v.ours_sum / v.paper_sum - 1.0)));
  }
  doc_r.Paragraph(std::string("Accepted: ") + (v.accepted() ? "yes" : "no") + " (" + res.acceptance + ")");
  add_figures(v.figures);
  if (res.sweep) {
    doc_r.Heading(2, "Sweep of the window size M (sweep.json)");
    std::vector<std::vector<std::string>> rows;
    for (const SweepBest& b : res.sweep->best_windows) {
      rows.push_back({b.trajectory, fmt::format("{:.2f}", b.speed), std::to_string(b.M), fmt::format("{:.3f}", b.time_window),
                      fmt::format("{:.3f}", b.e_h)});
    }
    doc_r.Table({"trajectory", "speed [m/s]", "best M [points]", "time window [s]", "e_h [-]"}, rows);
    add_figures(res.sweep->figures);
  }
  return doc_r;
}

// One run of the pipeline: the steps in order, each the function its subcommand calls, each
// result handed to the next; files go to a work folder that replaces the output folder at the end.
class PipelineRun {
 public:
  PipelineRun(const PipelineOptions& o, const GlobalOptions& g) : o_(o), g_(g) {}

  int Run() {
    Prepare();
    return Execute();
  }

 private:
  // What the pipeline checks before any step: the dataset, the input files, the steps' options,
  // the validation cases and the output folder; then it creates the work folder.
  void Prepare() {
    dataset_ = ident::LoadManifest(o_.manifest);  // bad input fails here, before any output
    if (!o_.robot.empty()) RequireFile(o_.robot, "--robot");
    if (o_.robot.empty() && !dataset_.simulated_robot.empty() && !fs::is_regular_file(dataset_.simulated_robot)) {
      throw std::invalid_argument(o_.manifest + ": simulated_robot: file '" + common::Excerpt(dataset_.simulated_robot, 200) +
                                  "' not found (the robot description the logs were simulated from, relative to the "
                                  "manifest; a copied dataset no longer reaches it): give --robot ROBOT.yaml, or fix "
                                  "the path");
    }
    if (!o_.runs_controller.empty()) RequireFile(o_.runs_controller, "--runs-controller");
    any_runs_ = std::any_of(dataset_.experiments.begin(), dataset_.experiments.end(),
                            [](const auto& x) { return x.kind == ident::ExperimentKind::kTrajectoryRun; });
    if (!o_.runs_controller.empty() && !any_runs_) {
      throw std::invalid_argument(o_.manifest + ": --runs-controller given but the dataset has no trajectory_run "
                                  "experiment to calibrate on");
    }
    // Motor logs alone (no body_step experiment): the wheel loops only, for the firmware.
    wheel_only_ = std::none_of(dataset_.experiments.begin(), dataset_.experiments.end(),
                               [](const auto& x) { return x.kind == ident::ExperimentKind::kBodyStep; });
    if (wheel_only_ && any_runs_) {
      throw std::invalid_argument(o_.manifest + ": trajectory_run experiments but no body_step experiment: the runs "
                                  "need the pose loop, whose body models come from body_step experiments");
    }
    validate_options_.plant = o_.plant;
    if (o_.step_options) o_.step_options(tune_options_, validate_options_, horizon_);
    // validate runs last: its cases are checked now, before ident, deadzone and tune have run.
    try {
      CheckValidatePlan(validate_options_, horizon_);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--validate-args: ") + e.what());
    }

    if (o_.output.empty()) throw std::invalid_argument("-o: found an empty path, expected the output folder");
    target_ = fs::absolute(o_.output).lexically_normal();
    if (target_.filename().empty() && target_.has_parent_path()) target_ = target_.parent_path();  // "dir/", "."
    std::vector<std::pair<std::string, std::string>> inputs = {
        {"dataset manifest", o_.manifest},
        {"--robot", o_.robot},
        {"--runs-controller", o_.runs_controller},
        {"--tune-args --dataset", tune_options_.dataset},
        {"--validate-args --paper-controller", validate_options_.paper_controller},
        {"--validate-args --record folder", validate_options_.record}};
    for (const auto& x : dataset_.experiments) {
      inputs.emplace_back("log", x.path);
      if (!x.run.reference_path.empty()) inputs.emplace_back("reference trajectory", x.run.reference_path);
    }
    CheckPipelineOutput(target_, inputs);
    if (!fs::is_directory(target_.parent_path())) {
      throw std::invalid_argument("-o: folder '" + target_.parent_path().string() + "' does not exist");
    }
    work_ = target_.parent_path() / ("." + target_.filename().string() + ".tmp" + std::to_string(random_()));
    fs::create_directories(work_ / "figures");
  }

  // Files are written to the work folder; documents and messages name the output folder.
  std::string In(const char* name) const { return (work_ / name).string(); }
  std::string Shown(const char* name) const { return (target_ / name).string(); }

  // Runs one step; a step that throws gives the message and exit code its subcommand gives.
  int Step(const std::string& name, const std::function<int()>& body) {
    Note(g_, "pipeline: " + name);
    // Steps that print tables get a heading; exports print only their "wrote" line.
    if (!g_.json && name.rfind("export", 0) != 0) std::cout << "\n== " << name << " ==\n" << std::flush;
    int code = kExitInternal;
    try {
      code = body();
    } catch (...) {
      code = ReportCommandError(name.substr(0, name.find(' ')));
    }
    doc_["steps"].push_back({{"step", name}, {"exit_code", code}});
    return code;
  }

  int Ident() {
    const int code = Step("ident", [&] {
      IdentStepOptions io;
      io.manifest = o_.manifest;
      io.dead_time = o_.dead_time;
      io.plots = figures_ + "/ident";
      res_.ident = RunIdentStep(io, sg_);
      PrintIdent(*res_.ident, sg_);
      return FinishIdent(*res_.ident, o_.manifest, In("models.json"), sg_);
    });
    if (code != kExitOk) return code;
    if (wheel_only_) {
      res_.models = tuning::ParseModels(res_.ident->document, Shown("models.json"));
      return kExitOk;
    }
    // tune needs a body model per pose axis: say which body steps the dataset lacks, naming the
    // manifest (not the models file of a folder that will not exist).
    std::string missing;
    for (const char* axis : control::kAxisNames) {
      if (res_.ident->report.body_model.count(axis) == 0) missing += std::string(missing.empty() ? "" : ", ") + axis;
    }
    if (!missing.empty()) {
      throw std::invalid_argument(o_.manifest + ": no valid body_step experiment for motion " + missing +
                                  ": the pose loops need a body model for each of v, vn and w (add body_step "
                                  "experiments for them); nothing written");
    }
    // The models as tune reads them from models.json.
    res_.models = tuning::ParseModels(res_.ident->document, Shown("models.json"));
    return kExitOk;
  }

  int Deadzone() {
    const bool any_dz = std::any_of(dataset_.experiments.begin(), dataset_.experiments.end(),
                                    [](const auto& x) { return x.kind == ident::ExperimentKind::kDeadzone; });
    if (!any_dz) {
      Note(g_, "pipeline: no deadzone experiments; tuning without dead-zone compensation");
      return kExitOk;
    }
    std::optional<DeadzoneStepResult> dz;
    const int c = Step("deadzone", [&] {
      DeadzoneStepOptions d;
      d.manifest = o_.manifest;
      d.plots = figures_ + "/deadzone";
      dz = RunDeadzoneStep(d, sg_);
      return FinishDeadzone(*dz, false, In("deadzone.json"), sg_);
    });
    if (c == kExitOk) {
      res_.deadzone = std::move(dz);
    } else if (c == kExitRejected) {
      Warn("pipeline: dead-zone analysis rejected; tuning without compensation");
    } else {
      return c;
    }
    return kExitOk;
  }

  int Tune() {
    return Step("tune", [&] {
      tune_options_.plots = figures_;
      std::optional<tuning::DeadzoneInput> dz;
      if (res_.deadzone) dz = DeadzoneInputOf(*res_.deadzone, Shown("deadzone.json"));
      res_.tune = RunTuneStep(tune_options_, res_.models, dz, sg_);
      PrintTune(*res_.tune, tune_options_, sg_);
      return FinishTune(*res_.tune, tune_options_, In("controller.yaml"), sg_);
    });
  }

  // Scores the recorded runs and, with --runs-controller, calibrates the plant on them.
  int ScoreAndCalibrate() {
    int code = Step("score", [&] {
      res_.score = RunScoreStep(o_.manifest, &res_.models, false, figures_, sg_);
      FinishScore(*res_.score, In("score.json"), sg_);
      return kExitOk;
    });
    if (code == kExitOk && !o_.runs_controller.empty()) {
      code = Step("calibrate", [&] {
        CalibrateStepOptions c;
        c.dataset = o_.manifest;
        c.controller = o_.runs_controller;
        c.robot = o_.robot;
        c.plant = o_.plant;
        c.max_evaluations = o_.calibrate_evaluations;
        c.output = Shown("robot.yaml");
        res_.calibration = RunCalibrateStep(c, sg_);
        FinishCalibrate(*res_.calibration, In("robot.yaml"), In("calibration.json"), sg_);
        calibrated_ = res_.calibration->result.robot;
        return kExitOk;
      });
    } else if (code == kExitOk) {
      Note(g_, "pipeline: trajectory runs scored; give --runs-controller (the controller they were recorded with) "
               "to calibrate the simulated loop on them before validating");
    }
    return code;
  }

  // The robot of the validation: the calibrated one, else --robot, else the built-in one.
  plant::RobotDescription Robot() const {
    if (calibrated_) return *calibrated_;
    if (!o_.robot.empty()) return plant::LoadRobot(o_.robot);
    return dataset_.simulated_robot.empty() ? plant::Default5dpoRobot() : plant::LoadRobot(dataset_.simulated_robot);
  }

  int Validate() {
    return Step("validate", [&] {
      ValidateStepOptions& v = validate_options_;
      v.controller = Shown("controller.yaml");
      v.output = In("validation.json");
      v.plots = figures_;
      res_.validation_robot =
          calibrated_ ? "the robot calibrated on the recorded runs (robot.yaml)"
          : !o_.robot.empty() ? "the robot of " + o_.robot
          : !dataset_.simulated_robot.empty()
              ? "the robot the dataset was simulated from (" + dataset_.simulated_robot +
                    ", the manifest's simulated_robot; accepted here speaks of that simulation, not of a real robot)"
              : "the built-in 5DPO robot (the simulated robot the bundled dataset was recorded "
                "from; accepted here speaks of that simulation, not of a real robot: give "
                "--runs-controller with recorded runs to validate on a robot calibrated to them)";
      res_.acceptance = fmt::format("every run finished with e_d,max <= {:.3f} m", v.max_distance) +
                        (v.max_e_h > 0.0 ? fmt::format(" and e_h <= {:.2f}", v.max_e_h) : std::string());
      res_.validation = RunValidateStep(v, PrepareRuns(v, res_.tune->result.config, Robot()), horizon_, sg_);
      return FinishValidate(*res_.validation, v, sg_);
    });
  }

  int Sweep() {
    return Step("sweep", [&] {
      SweepStepOptions s;
      static_cast<RunOptions&>(s) = validate_options_;  // trajectories, speeds, seed, jobs, feed-forward, plant
      s.output = In("sweep.json");
      const Loaded l = PrepareRuns(s, res_.tune->result.config, Robot());
      res_.sweep = RunSweepStep(s, l, sg_);
      return FinishSweep(*res_.sweep, s, sg_);
    });
  }

  int Exports() {
    int code = kExitOk;
    for (const tuning::ExportFormat& f : tuning::ExportFormats()) {
      const char* format = f.name;
      const char* file = f.pipeline_file;
      if (code != kExitOk) break;
      if (!res_.tune->result.config.has_pose && !f.wheel_only) continue;  // a format of the pose loop
      code = Step("export " + std::string(format), [&, format = format, file = file] {
        ExportStepOptions e;
        e.format = format;
        e.source = Shown("controller.yaml");
        const ExportStepResult r = RunExportStep(res_.tune->result.config, e, sg_);
        if (!r.written) return kExitRejected;
        if (!r.files.empty()) {
          WriteTree(In(file), r.files);
          Note(sg_, "wrote " + std::to_string(r.files.size()) + " files to " + In(file) + " (" + format + ")");
        } else {
          WriteFileAtomic(In(file), r.text);
          Note(sg_, "wrote " + In(file) + " (" + format + ")");
        }
        return kExitOk;
      });
    }
    return code;
  }

  // The steps in order; then the report, and the work folder replaces the output folder.
  int Execute() {
    figures_ = In("figures");
    SetDisplayedFolder(work_.string(), target_.string());
    // The steps print their tables (into steps.log when the pipeline prints its JSON document).
    sg_ = g_;
    sg_.json = false;
    doc_ = {{"format", "omnitune-pipeline/1"}, {"dataset", o_.manifest}, {"output", target_.string()},
            {"steps", nlohmann::json::array()}};
    std::ofstream sink;
    std::streambuf* saved = nullptr;
    const auto restore = [&]() {
      if (saved != nullptr) std::cout.rdbuf(saved);
      saved = nullptr;
    };
    auto fail = [&](int code) {
      restore();
      std::error_code ec;
      fs::remove_all(work_, ec);
      SetDisplayedFolder("", "");
      return code;
    };

    int validation = kExitOk;
    std::size_t figure_count = 0;
    try {
      if (g_.json) {
        sink.open(In("steps.log"));
        saved = std::cout.rdbuf(sink.rdbuf());
      }
      res_.manifest = o_.manifest;
      res_.plant = o_.plant;
      res_.data = ExperimentCounts(dataset_);
      if (wheel_only_) {
        Note(g_, "pipeline: no body_step experiments: the wheel loops only (ident, deadzone, tune, the firmware "
                 "export; no validation on trajectories)");
      }
      int code = Ident();
      if (code == kExitOk) code = Deadzone();
      if (code == kExitOk) code = Tune();
      if (code == kExitOk && any_runs_) code = ScoreAndCalibrate();
      if (code == kExitOk && !wheel_only_) {
        validation = Validate();
        if (validation != kExitOk && validation != kExitRejected) code = validation;
      }
      if (code == kExitOk && o_.sweep && !wheel_only_) code = Sweep();
      if (code == kExitOk) code = Exports();
      restore();
      if (code != kExitOk) {
        Warn("pipeline: a step failed (exit code " + std::to_string(code) + "); " + target_.string() +
             " left as it was");
        return fail(code);
      }

      const ReportDocument report = BuildReport(res_, work_, tuning::WriteControllerYaml(res_.tune->result.config));
      WriteFileAtomic(In("report.md"), report.Markdown());
      WriteFileAtomic(In("report.html"), report.Html(work_.string()));
      figure_count = report.Figures().size();
      doc_["accepted"] = res_.validation ? res_.validation->accepted() : true;
      WriteFileAtomic(In("pipeline.json"), DocumentText(doc_) + "\n");
    } catch (...) {
      // Bad input the pipeline finds itself, or an error while writing the report: the message
      // is printed while it still names the output folder, then nothing is left behind.
      const int code = ReportCommandError("pipeline");
      return fail(code);
    }
    SetDisplayedFolder("", "");

    // Replace the output folder as a whole.
    std::error_code ec;
    const fs::path old = target_.parent_path() / ("." + target_.filename().string() + ".old" + std::to_string(random_()));
    if (fs::exists(target_)) fs::rename(target_, old, ec);
    fs::rename(work_, target_, ec);
    if (ec) throw std::runtime_error("cannot move the results to " + target_.string() + ": " + ec.message());
    fs::remove_all(old, ec);
    if (g_.json) {
      PrintJson(doc_);
    } else {
      std::cout << "\nwrote " << target_.string() << " (report.md and report.html with " << figure_count
                << " figures, models.json, controller.yaml, exports)\n";
    }
    return validation;
  }

  const PipelineOptions& o_;
  const GlobalOptions& g_;
  GlobalOptions sg_;  // the steps' options: tables, never the JSON document
  ident::Dataset dataset_;
  bool any_runs_ = false;
  bool wheel_only_ = false;  // no body_step experiment: the wheel loops alone
  TuneStepOptions tune_options_;
  ValidateStepOptions validate_options_;
  double horizon_ = 0.0;
  fs::path target_, work_;
  std::string figures_;
  std::random_device random_;
  nlohmann::json doc_;
  PipelineResults res_;
  std::optional<plant::RobotDescription> calibrated_;
};

}  // namespace

int RunPipeline(const PipelineOptions& o, const GlobalOptions& g) {
  PipelineRun run(o, g);
  return run.Run();
}

}  // namespace omnitune::workflow
