#include "omnitune/ident/models.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace omnitune::ident {

namespace {

// A hold longer than this is fitted on its first kFitHorizon seconds: the transient and a long
// settled stretch, which fixes K as well as the rest would, at a cost that no longer grows with
// the hold (a 1 kHz log of four 30-minute holds fits in a few milliseconds per step instead of
// seconds). Far beyond any first-order wheel or body transient (tau well under 1 s).
constexpr double kFitHorizon = 20.0;  // [s]

StepSegment FitPart(const std::vector<double>& t, const StepSegment& s) {
  StepSegment part = s;
  if (s.end > s.begin && t[s.end - 1] - t[s.begin] > kFitHorizon) {
    const auto first = t.begin() + static_cast<std::ptrdiff_t>(s.begin);
    const auto last = t.begin() + static_cast<std::ptrdiff_t>(s.end);
    part.end = static_cast<std::size_t>(std::upper_bound(first, last, t[s.begin] + kFitHorizon) - t.begin());
  }
  return part;
}

const char* KindKey(ExperimentKind kind) { return kind == ExperimentKind::kWheelStep ? "wheel" : "body"; }

double Percentile95Abs(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  std::vector<double> a(v.size());
  std::transform(v.begin(), v.end(), a.begin(), [](double x) { return std::abs(x); });
  const auto k = static_cast<std::size_t>(0.95 * static_cast<double>(a.size() - 1));
  std::nth_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(k), a.end());
  return a[k];
}

ParameterStatistics Stats(const std::vector<const SegmentReport*>& segs) {
  std::vector<double> K, tau, L;
  for (const auto* s : segs) {
    K.push_back(s->fit.model.K);
    tau.push_back(s->fit.model.tau);
    L.push_back(s->fit.model.L);
  }
  return {Summarise(K), Summarise(tau), Summarise(L)};
}

FirstOrderModel Pick(const ParameterStatistics& s, bool median) {
  if (median) return {s.K.median, s.tau.median, s.L.median};
  return {s.K.mean, s.tau.mean, s.L.mean};
}

nlohmann::json Json(const SummaryStatistics& s) {
  return {{"n", s.n}, {"mean", s.mean}, {"std", s.std}, {"median", s.median}, {"min", s.min}, {"max", s.max}};
}

nlohmann::json Json(const FirstOrderModel& m) { return {{"K", m.K}, {"tau", m.tau}, {"L", m.L}}; }

// A finite number, or null.
nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json PerWheel(const std::vector<double>& v) {
  if (!v.empty() && std::all_of(v.begin(), v.end(), [&](double x) { return x == v.front(); })) return v.front();
  return v;
}

}  // namespace

const char* ToString(ModelRule rule) noexcept {
  switch (rule) {
    case ModelRule::kPaper: return "paper";
    case ModelRule::kMean: return "mean";
    case ModelRule::kMedian: return "median";
  }
  return "?";
}

std::optional<ModelRule> ParseModelRule(const std::string& text) noexcept {
  if (text == "paper") return ModelRule::kPaper;
  if (text == "mean") return ModelRule::kMean;
  if (text == "median") return ModelRule::kMedian;
  return std::nullopt;
}

void IdentOptions::Validate() const {
  segment.Validate();
  fit.Validate();
}

std::size_t IdentReport::valid_count() const {
  return static_cast<std::size_t>(
      std::count_if(segments.begin(), segments.end(), [](const SegmentReport& s) { return s.valid; }));
}

IdentReport Identify(const Dataset& dataset, const std::vector<TimeSeries>& logs, const IdentOptions& options) {
  options.Validate();
  if (logs.size() != dataset.experiments.size()) {
    throw std::invalid_argument("Identify: " + std::to_string(logs.size()) + " logs for " +
                                std::to_string(dataset.experiments.size()) + " experiments");
  }
  IdentReport report;
  report.options = options;
  for (std::size_t e = 0; e < logs.size(); ++e) {
    const ExperimentSpec& x = dataset.experiments[e];
    if (x.kind == ExperimentKind::kDeadzone) {
      report.notes.push_back("experiment " + std::to_string(e) + " (" + x.file +
                             "): a dead-zone staircase, not a step experiment; skipped");
      continue;
    }
    if (x.kind == ExperimentKind::kTrajectoryRun) {
      report.notes.push_back("experiment " + std::to_string(e) + " (" + x.file +
                             "): a trajectory run (for score and calibrate), not a step experiment; skipped");
      continue;
    }
    const TimeSeries& log = logs[e];
    for (std::size_t c = 0; c < x.output.size(); ++c) {
      const std::string& in = x.input.size() == 1 ? x.input[0] : x.input[c];
      const std::string& out = x.output[c];
      const std::vector<double>& u = log.Channel(in);
      const std::vector<double>& y = log.Channel(out);
      const SegmentationResult seg = FindSteps(log.time(), u, options.segment);
      const double scale = Percentile95Abs(y);
      for (const StepSegment& s : seg.segments) {
        SegmentReport r;
        r.experiment = e;
        r.file = x.file;
        r.kind = x.kind;
        r.motion = x.motion;
        r.input = in;
        r.output = out;
        r.segment = s;
        r.data = MakeStepFitData(log.time(), u, y, FitPart(log.time(), s), options.fit.pre_window);
        r.data.output_scale = scale;
        if (s.end - s.begin >= 5) r.fit = FitStep(r.data, options.fit);
        if (!s.valid) {
          r.reason = s.reason;
        } else if (!r.fit.valid) {
          r.reason = r.fit.reason.empty() ? std::string("not fitted") : r.fit.reason;
        }
        r.valid = r.reason.empty();
        report.segments.push_back(std::move(r));
      }
    }
  }

  // Statistics over the valid segments, per kind and motion.
  for (ExperimentKind kind : {ExperimentKind::kWheelStep, ExperimentKind::kBodyStep}) {
    std::vector<const SegmentReport*> pooled;
    std::map<std::string, std::vector<const SegmentReport*>> by_motion;
    for (const auto& s : report.segments) {
      if (!s.valid || s.kind != kind) continue;
      pooled.push_back(&s);
      by_motion[ToString(s.motion)].push_back(&s);
    }
    if (pooled.empty()) continue;
    auto& table = report.statistics[KindKey(kind)];
    for (const auto& [motion, segs] : by_motion) table[motion] = Stats(segs);
    table["all"] = Stats(pooled);
  }

  if (auto it = report.statistics.find("wheel"); it != report.statistics.end()) {
    const auto& t = it->second;
    if (options.wheel_rule == ModelRule::kPaper) {
      FirstOrderModel m{0.0, 0.0, 0.0};
      double count = 0.0;
      for (const char* motion : {"v", "vn", "w"}) {
        auto mt = t.find(motion);
        if (mt == t.end()) continue;
        m.K += mt->second.K.mean;
        m.tau += mt->second.tau.mean;
        m.L += mt->second.L.mean;
        count += 1.0;
      }
      report.wheel_model = FirstOrderModel{m.K / count, m.tau / count, m.L / count};
    } else {
      report.wheel_model = Pick(t.at("all"), options.wheel_rule == ModelRule::kMedian);
    }
  }
  if (auto it = report.statistics.find("body"); it != report.statistics.end()) {
    for (const char* motion : {"v", "vn", "w"}) {
      auto mt = it->second.find(motion);
      if (mt == it->second.end()) continue;
      report.body_model[motion] = Pick(mt->second, options.body_rule != ModelRule::kMean);
    }
  }
  return report;
}

std::string ModelsJson(const IdentReport& report, const Dataset& dataset) {
  nlohmann::json doc;
  doc["format"] = "omnitune-models/1";
  if (dataset.robot) {
    const RobotSpec& r = *dataset.robot;
    nlohmann::json robot = {{"kinematics", r.kinematics},
                            {"wheel_distance", PerWheel(r.wheel_distance)},
                            {"wheel_diameter", PerWheel(r.wheel_diameter)},
                            {"wheel_signs", r.wheel_signs}};
    if (r.kinematics != "omni3") robot["wheel_angles"] = r.wheel_angles_deg;
    doc["robot"] = robot;
  }
  doc["segments"] = nlohmann::json::array();
  for (const auto& s : report.segments) {
    const auto& f = s.fit;
    doc["segments"].push_back({{"experiment", s.experiment},
                               {"file", s.file},
                               {"kind", ToString(s.kind)},
                               {"motion", ToString(s.motion)},
                               {"input", s.input},
                               {"output", s.output},
                               {"t_step", s.segment.t_step},
                               {"t_end", s.segment.t_end},
                               {"u_before", s.segment.u_before},
                               {"u_after", s.segment.u_after},
                               {"y_before", Num(std::isfinite(f.model.K) ? f.y0 : std::nan(""))},
                               {"K", Num(f.model.K)},
                               {"tau", Num(f.model.tau)},
                               {"L", Num(f.model.L)},
                               {"K_ci95", {Num(f.K_ci95[0]), Num(f.K_ci95[1])}},
                               {"tau_ci95", {Num(f.tau_ci95[0]), Num(f.tau_ci95[1])}},
                               {"L_ci95", {Num(f.L_ci95[0]), Num(f.L_ci95[1])}},
                               {"fit_percent", Num(std::isfinite(f.model.K) ? f.fit_percent : std::nan(""))},
                               {"mae_percent", Num(std::isfinite(f.model.K) ? f.mae_percent : std::nan(""))},
                               {"mae_ss_percent", Num(std::isfinite(f.model.K) ? f.mae_ss_percent : std::nan(""))},
                               {"samples", f.samples},
                               {"outliers", f.outliers},
                               {"merged_pairs", f.merged},
                               {"glitches", ToString(f.glitches)},
                               {"excess", Num(f.excess)},
                               {"valid", s.valid},
                               {"reason", s.reason}});
  }
  nlohmann::json stats = nlohmann::json::object();
  for (const auto& [kind, table] : report.statistics) {
    for (const auto& [motion, p] : table) {
      stats[kind][motion] = {{"K", Json(p.K)}, {"tau", Json(p.tau)}, {"L", Json(p.L)}};
    }
  }
  doc["statistics"] = stats;
  nlohmann::json model = nlohmann::json::object();
  if (report.wheel_model) model["wheel"] = Json(*report.wheel_model);
  if (!report.body_model.empty()) {
    model["body"] = nlohmann::json::object();
    for (const auto& [motion, m] : report.body_model) model["body"][motion] = Json(m);
  }
  doc["model"] = model;
  doc["options"] = {{"dead_time", report.options.fit.fit_dead_time ? "fit" : "zero"},
                    {"glitches", ToString(report.options.fit.glitches)},
                    {"wheel_rule", ToString(report.options.wheel_rule)},
                    {"body_rule", ToString(report.options.body_rule)}};
  return doc.dump(2) + "\n";
}

std::string ModelsTable(const IdentReport& report) {
  std::string out;
  // "seg" numbers the rows as the plots of --plots are numbered (segment_<seg>.png).
  out += fmt::format("{:>3} {:>3} {:<5} {:<3} {:<10} {:>9} {:>8} {:>8} {:>8} {:>7} {:>7} {:>6} {:>5} {:>4}  {}\n", "seg",
                     "exp", "kind", "mot", "in->out", "t_step", "u_bef", "u_aft", "K", "tau", "L", "fit", "mae",
                     "out", "valid / reason");
  out += fmt::format("{:>3} {:>3} {:<5} {:<3} {:<10} {:>9} {:>8} {:>8} {:>8} {:>7} {:>7} {:>6} {:>5} {:>4}\n", "", "",
                     "", "", "", "[s]", "[in]", "[in]", "[out/in]", "[s]", "[s]", "[%]", "[%]", "[n]");
  for (std::size_t i = 0; i < report.segments.size(); ++i) {
    const auto& s = report.segments[i];
    const auto& f = s.fit;
    const bool fitted = std::isfinite(f.model.K);
    out += fmt::format("{:>3} {:>3} {:<5} {:<3} {:<10} {:>9.2f} {:>8.3f} {:>8.3f} {:>8} {:>7} {:>7} {:>6} {:>5} {:>4}  {}\n",
                       i, s.experiment, KindKey(s.kind), ToString(s.motion), s.input + "->" + s.output,
                       s.segment.t_step, s.segment.u_before, s.segment.u_after,
                       fitted ? fmt::format("{:.4f}", f.model.K) : "-",
                       fitted ? fmt::format("{:.4f}", f.model.tau) : "-",
                       fitted ? fmt::format("{:.4f}", f.model.L) : "-",
                       fitted ? fmt::format("{:.1f}", f.fit_percent) : "-",
                       fitted ? fmt::format("{:.2f}", f.mae_percent) : "-", f.outliers,
                       s.valid ? std::string("yes") : "no: " + s.reason);
  }
  for (const char* kind : {"wheel", "body"}) {
    const auto found = report.statistics.find(kind);
    if (found == report.statistics.end()) continue;
    const auto& table = found->second;
    out += fmt::format("\nstatistics ({}, valid segments)\n", kind);
    out += fmt::format("  {:<4} {:<4} {:>3} {:>9} {:>9} {:>9} {:>9} {:>9}   (K [out/in], tau and L [s])\n", "mot",
                       "par", "n", "mean", "std", "median", "min", "max");
    for (const auto& [motion, p] : table) {
      const std::pair<const char*, const SummaryStatistics*> rows[] = {{"K", &p.K}, {"tau", &p.tau}, {"L", &p.L}};
      for (const auto& [name, st] : rows) {
        out += fmt::format("  {:<4} {:<4} {:>3} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f}\n", motion, name, st->n,
                           st->mean, st->std, st->median, st->min, st->max);
      }
    }
  }
  out += "\nmodel\n";
  if (report.wheel_model) {
    out += fmt::format("  wheel ({}):  K = {:.4f}  tau = {:.4f} s  L = {:.4f} s\n", ToString(report.options.wheel_rule),
                       report.wheel_model->K, report.wheel_model->tau, report.wheel_model->L);
  }
  for (const auto& [motion, m] : report.body_model) {
    out += fmt::format("  body {:<3} ({}): K = {:.4f}  tau = {:.4f} s  L = {:.4f} s\n", motion,
                       ToString(report.options.body_rule), m.K, m.tau, m.L);
  }
  return out;
}

}  // namespace omnitune::ident
