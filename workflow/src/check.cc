// omnitune check DATASET.yaml: what the data can determine, before (or instead of) ident.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <set>

#include "check.h"
#include "json_io.h"
#include "omnitune/common/statistics.h"
#include "omnitune/ident/deadzone.h"
#include "omnitune/ident/models.h"
#include "omnitune/workflow/commands.h"

namespace omnitune::workflow {

namespace {

using Finding = CheckFinding;

const char* LevelName(Finding::Level l) {
  return l == Finding::Level::kOk ? "ok" : l == Finding::Level::kWarning ? "warning" : "FAIL";
}

bool IntendedZeroStep(const ident::SegmentReport& s) {
  return !s.valid && (s.reason == "step from zero" || s.reason == "step to zero");
}

}  // namespace

std::vector<CheckFinding> CheckIdentifiability(const LoadedDataset& data, const ident::IdentReport& report,
                                               const CheckOptions& o) {
  const ident::Dataset& ds = data.dataset;
  std::vector<Finding> findings;
  const auto add = [&](long e, const std::string& check, Finding::Level level, const std::string& detail,
                       const std::string& advice = "") {
    findings.push_back({e, e >= 0 ? ds.experiments[static_cast<std::size_t>(e)].file : std::string(), check, detail,
                        advice, level});
  };

  bool any_body = false;
  std::set<std::string> motors_seen, motors_valid;
  std::set<std::string> axes_valid;
  for (std::size_t e = 0; e < ds.experiments.size(); ++e) {
    const ident::ExperimentSpec& x = ds.experiments[e];
    const ident::TimeSeries& log = data.logs[e];
    const long ei = static_cast<long>(e);
    // Time stamps: a gap of more than five typical periods is a lost stretch of the log.
    {
      const std::vector<double>& t = log.time();
      const double period = log.MedianPeriod();
      double worst = 0.0;
      std::size_t at = 0;
      for (std::size_t k = 1; k < t.size(); ++k) {
        if (t[k] - t[k - 1] > worst) worst = t[k] - t[k - 1], at = k;
      }
      if (period > 0.0 && worst > 5.0 * period) {
        add(ei, "time stamps", Finding::Level::kWarning,
            fmt::format("a gap of {:.4g} s at t = {:.4g} s ({:.0f} sample periods)", worst, t[at], worst / period),
            "check the logger for dropped samples");
      } else {
        add(ei, "time stamps", Finding::Level::kOk, fmt::format("{} samples, {:.4g} s apart", t.size(), period));
      }
    }
    if (x.kind == ident::ExperimentKind::kDeadzone) {
      const ident::DeadzoneTrialResult r = ident::AnalyseDeadzone(log, x.input, x.output, {});
      if (r.ok()) {
        add(ei, "dead zone", Finding::Level::kOk, fmt::format("{:.4g} V from {}", r.dead_zone, r.channel));
      } else {
        add(ei, "dead zone", Finding::Level::kFail, std::string(ident::ToString(r.status)) + ": " + r.message,
            "record a staircase that starts below the dead zone and ends above it, each level held until the "
            "wheels settle");
      }
      continue;
    }
    if (x.kind == ident::ExperimentKind::kTrajectoryRun) continue;
    if (x.kind == ident::ExperimentKind::kBodyStep) any_body = true;
    // Frozen or unconnected encoders: an output that never changes while its input does.
    for (std::size_t c = 0; c < x.output.size() && c < x.input.size(); ++c) {
      const auto& y = log.Channel(x.output[c]);
      const auto& u = log.Channel(x.input[c]);
      const auto [ylo, yhi] = std::minmax_element(y.begin(), y.end());
      const auto [ulo, uhi] = std::minmax_element(u.begin(), u.end());
      if (x.kind == ident::ExperimentKind::kWheelStep) motors_seen.insert(x.output[c]);
      if (!y.empty() && *yhi == *ylo && *uhi > *ulo) {
        add(ei, "output " + x.output[c], Finding::Level::kFail,
            fmt::format("constant at {:.4g} while {} goes from {:.4g} to {:.4g}", *ylo, x.input[c], *ulo, *uhi),
            "a frozen or unconnected encoder: check its wiring and the channel expression");
      }
    }
    std::size_t steps = 0, usable = 0;
    const std::size_t first_finding = findings.size();
    for (const ident::SegmentReport& s : report.segments) {
      if (s.experiment != e || IntendedZeroStep(s)) continue;
      ++steps;
      const ident::StepFitResult& f = s.fit;
      const std::string what = fmt::format("{} step {:.4g} -> {:.4g} at t = {:.4g} s", s.output, s.segment.u_before,
                                           s.segment.u_after, s.segment.t_step);
      bool ok = s.valid, reported = false;
      if (f.step_snr > 0.0 && f.step_snr < o.min_snr) {
        ok = false;
        reported = true;
        add(ei, "step size", Finding::Level::kFail,
            fmt::format("{}: |K du| is {:.3g} times the noise of its holds (sigma {:.3g}), expected at least {:.3g}",
                        what, f.step_snr, f.hold_sigma, o.min_snr),
            "record larger steps (or average more samples per reading)");
      }
      const double tau = f.model.tau, period = f.sample_period;
      if (s.valid && period > 0.0 && tau / period < o.min_transient_samples) {
        add(ei, "transient", Finding::Level::kWarning,
            fmt::format("{}: tau = {:.4g} s spans {:.2g} samples of {:.4g} s, expected at least {:.3g}", what, tau,
                        tau / period, period, o.min_transient_samples),
            "log faster: tau is then poorly resolved and trades against L");
      }
      const double hold = s.segment.t_end - s.segment.t_step;
      if (s.valid && tau > 0.0 && hold < o.min_hold_taus * tau) {
        ok = false;
        reported = true;
        add(ei, "hold", Finding::Level::kFail,
            fmt::format("{}: held {:.3g} s, expected at least {:.3g} tau = {:.3g} s to settle", what, hold,
                        o.min_hold_taus, o.min_hold_taus * tau),
            "hold each level longer");
      }
      if (s.valid && f.model.K != 0.0) {
        const double kw = 0.5 * (f.K_ci95[1] - f.K_ci95[0]) / std::abs(f.model.K);
        const double tw = tau > 0.0 ? 0.5 * (f.tau_ci95[1] - f.tau_ci95[0]) / tau : 0.0;
        if (kw > o.max_K_width || tw > o.max_tau_width) {
          add(ei, "intervals", Finding::Level::kWarning,
              fmt::format("{}: 95 % half-widths K {:.1f} %, tau {:.1f} % (at most {:.0f} %, {:.0f} % expected)", what,
                          100 * kw, 100 * tw, 100 * o.max_K_width, 100 * o.max_tau_width),
              "more or larger steps narrow them");
        }
      }
      if (!s.valid && !reported) {
        const bool still = s.reason.find("does not move") != std::string::npos;
        add(ei, still ? "step size" : "fit", Finding::Level::kFail,
            what + ": " + (s.reason.empty() ? std::string("not usable") : s.reason),
            still ? "record larger steps: the output must move well beyond its noise and the dead zone"
                  : "record the step again");
      }
      if (ok) {
        ++usable;
        if (x.kind == ident::ExperimentKind::kWheelStep) motors_valid.insert(s.output);
        if (x.kind == ident::ExperimentKind::kBodyStep) axes_valid.insert(control::AxisName(s.motion));
      }
    }
    // A step that cannot determine the model only fails the experiment when no other step can:
    // ident leaves such steps out.
    for (std::size_t i = first_finding; i < findings.size(); ++i) {
      if (usable > 0 && findings[i].level == Finding::Level::kFail) findings[i].level = Finding::Level::kWarning;
    }
    if (steps == 0) {
      add(ei, "steps", Finding::Level::kFail, "no step between two non-zero levels in its input",
          "record steps between two non-zero levels (from or to zero the dead zone bends them)");
    } else {
      add(ei, "steps", usable > 0 ? Finding::Level::kOk : Finding::Level::kFail,
          fmt::format("{} of {} steps can determine K, tau and L", usable, steps),
          usable > 0 ? "" : "record the steps again, larger and held longer");
    }
  }
  // Excitation: every motor, and every pose axis when the dataset has body steps.
  for (const std::string& m : motors_seen) {
    if (motors_valid.count(m) == 0) {
      add(-1, "motor " + m, Finding::Level::kFail, "no usable wheel step", "record wheel steps that move " + m);
    }
  }
  if (motors_seen.empty()) {
    add(-1, "wheel steps", Finding::Level::kFail, "none: the wheel PI needs the motors' model",
        "record wheel_step experiments");
  }
  if (any_body) {
    for (const char* axis : control::kAxisNames) {
      if (axes_valid.count(axis) == 0) {
        add(-1, std::string("axis ") + axis, Finding::Level::kFail, "no usable body step: its pose loop cannot be tuned",
            std::string("record body_step experiments of motion ") + axis);
      }
    }
  } else {
    add(-1, "body steps", Finding::Level::kOk, "none: the wheel loops alone (no pose loop)");
  }
  return findings;
}

int RunCheck(const CheckOptions& o, const GlobalOptions& g) {
  RequireFile(o.manifest, "dataset");
  const LoadedDataset data = LoadDataset(o.manifest, g, ident::LoadOptions{true});
  ident::IdentOptions options;
  const ident::IdentReport report = ident::Identify(data.dataset, data.logs, options);
  const std::vector<Finding> findings = CheckIdentifiability(data, report, o);
  const bool failed = std::any_of(findings.begin(), findings.end(), [](const Finding& f) {
    return f.level == Finding::Level::kFail;
  });
  nlohmann::json doc = {{"format", "omnitune-check/1"}, {"dataset", o.manifest}, {"identifiable", !failed},
                        {"findings", nlohmann::json::array()}};
  for (const Finding& f : findings) {
    nlohmann::json j = {{"check", f.check}, {"result", LevelName(f.level)}, {"detail", f.detail}};
    if (f.experiment >= 0) j["experiment"] = f.experiment, j["file"] = f.file;
    if (!f.advice.empty() && f.level != Finding::Level::kOk) j["record"] = f.advice;
    doc["findings"].push_back(j);
  }
  EmitDocument(g, DocumentText(doc), o.output, [&]() {
    std::cout << fmt::format("{:>3} {:<28} {:<16} {:<8} {}\n", "#", "file", "check", "result", "detail");
    for (const Finding& f : findings) {
      std::string file = f.experiment >= 0 ? f.file : "(dataset)";
      if (file.size() > 28) file = "..." + file.substr(file.size() - 25);
      std::cout << fmt::format("{:>3} {:<28} {:<16} {:<8} {}\n", f.experiment >= 0 ? std::to_string(f.experiment) : "-",
                               file, f.check, LevelName(f.level), f.detail);
      if (f.level != Finding::Level::kOk && !f.advice.empty()) std::cout << fmt::format("{:>58}-> {}\n", "", f.advice);
    }
    std::cout << (failed ? "verdict: not identifiable: the FAIL lines say what to record instead\n"
                         : "verdict: identifiable: every model the chain needs can be determined from these data\n");
  });
  return failed ? kExitRejected : kExitOk;
}

}  // namespace omnitune::workflow
