#include "score_document.h"

#include <fmt/format.h>

#include <cmath>
#include <sstream>

#include "omnitune/common/statistics.h"

namespace omnitune::workflow {

namespace {


nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

std::vector<evaluation::RecordedRun> LoadRecordedRuns(const std::string& manifest, const GlobalOptions& g,
                                                 std::size_t drop_first) {
  const ident::Dataset ds = ident::LoadManifest(manifest);
  std::vector<evaluation::RecordedRun> runs;
  std::size_t samples = 0;
  for (const auto& x : ds.experiments) {
    if (x.kind != ident::ExperimentKind::kTrajectoryRun) continue;
    runs.push_back(evaluation::ExtractRecordedRun(x, ident::LoadExperiment(ds, x), drop_first));
    samples += runs.back().t.size();
  }
  // One line for the lot (a dataset of 58 runs printed 58 lines); the runs are tabled after.
  if (runs.size() == 1) {
    const auto& x = runs.front();
    Note(g, fmt::format("loaded 1 trajectory run ({} active samples, {} at {} m/s, M = {})", x.t.size(), x.trajectory,
                        x.speed, x.window));
  } else if (!runs.empty()) {
    Note(g, fmt::format("loaded {} trajectory runs ({} active samples) from {}", runs.size(), samples, manifest));
  }
  if (runs.empty()) {
    throw std::invalid_argument(manifest + ": experiments: no experiment of kind trajectory_run, expected at least one "
                                "recorded trajectory run");
  }
  return runs;
}

nlohmann::json MetricsJson(const evaluation::TrackingMetrics& m) {
  return {{"e_d_avg", m.e_d_avg},
          {"e_d_max", m.e_d_max},
          {"e_t_avg", m.e_t_avg},
          {"e_t_max", m.e_t_max},
          {"e_t_point_avg", m.e_t_point_avg},
          {"e_t_point_max", m.e_t_point_max},
          {"e_theta_avg_deg", m.e_theta_avg_deg},
          {"e_theta_max_deg", m.e_theta_max_deg},
          {"e_h", m.e_h},
          {"e_h_paper", m.e_h_paper},
          {"samples", m.samples}};
}

nlohmann::json CurvesJson(const std::vector<evaluation::ScoreCurve>& curves) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& c : curves) {
    nlohmann::json points = nlohmann::json::array();
    for (const auto& p : c.points) {
      points.push_back({{"M", p.M}, {"e_h", p.e_h}, {"e_h_paper", p.e_h_paper}, {"runs", p.runs}});
    }
    out.push_back({{"trajectory", c.trajectory},
                   {"speed", c.speed},
                   {"optimal_M", c.optimal_M},
                   {"optimal_M_paper", c.optimal_M_paper},
                   {"e_h_min", c.e_h_min},
                   {"e_h_paper_min", c.e_h_paper_min},
                   {"points", points}});
  }
  return out;
}

nlohmann::json ScoreJson(const std::string& dataset, const std::vector<evaluation::RecordedRun>& runs,
                         const std::vector<evaluation::ScoredRun>& scored, const tuning::ModelsInput* models) {
  nlohmann::json doc = {{"format", "omnitune-score/1"}, {"dataset", dataset}, {"runs", nlohmann::json::array()}};
  std::vector<evaluation::CurveSample> samples;
  std::array<std::vector<double>, 3> K, tau, L;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& r = runs[i];
    const auto& s = scored[i];
    nlohmann::json run = {{"experiment", r.experiment},
                          {"file", r.file},
                          {"trajectory", r.trajectory},
                          {"speed", r.speed},
                          {"window", r.window},
                          {"period", r.period},
                          {"duration", r.t.back() - r.t.front() + r.period},
                          {"metrics", MetricsJson(s.metrics)}};
    if (s.closed_loop) {
      nlohmann::json cl;
      for (int a = 0; a < 3; ++a) {
        const auto& f = s.closed_loop->axes[static_cast<std::size_t>(a)];
        cl[control::kAxisNames[a]] = {{"status", ident::ToString(f.status)},
                        {"K", Finite(f.model.K)},
                        {"tau", Finite(f.model.tau)},
                        {"L", Finite(f.model.L)},
                        {"K_ci95", {Finite(f.K_ci95[0]), Finite(f.K_ci95[1])}},
                        {"tau_ci95", {Finite(f.tau_ci95[0]), Finite(f.tau_ci95[1])}},
                        {"L_ci95", {Finite(f.L_ci95[0]), Finite(f.L_ci95[1])}},
                        {"fit_percent", f.fit_percent}};
        if (evaluation::UsableClosedLoopFit(f)) {
          K[static_cast<std::size_t>(a)].push_back(f.model.K);
          tau[static_cast<std::size_t>(a)].push_back(f.model.tau);
          L[static_cast<std::size_t>(a)].push_back(f.model.L);
        }
      }
      run["closed_loop"] = cl;
    }
    doc["runs"].push_back(run);
    samples.push_back({r.trajectory, r.speed, r.window, s.metrics.e_h, s.metrics.e_h_paper});
  }
  doc["curves"] = CurvesJson(evaluation::BuildCurves(samples));
  nlohmann::json pooled = nlohmann::json::object();
  for (std::size_t a = 0; a < 3; ++a) {
    if (K[a].empty()) continue;
    const common::SummaryStatistics st = common::Summarise(tau[a]), sl = common::Summarise(L[a]);
    nlohmann::json axis = {{"n", K[a].size()},
                           {"K", common::Median(K[a])},
                           {"tau", st.median},
                           {"L", sl.median},
                           {"tau_range", {st.min, st.max}},
                           {"L_range", {sl.min, sl.max}}};
    if (models != nullptr) {
      const auto& m = models->body[a];
      axis["step_model"] = {{"K", m.K}, {"tau", m.tau}, {"L", m.L}, {"source", models->path}};
      const double t_cl = axis["tau"].get<double>() + axis["L"].get<double>();
      const double t_step = m.tau + m.L;
      axis["difference"] = {
          {"tau_ratio", axis["tau"].get<double>() / m.tau},
          {"L_minus_step", axis["L"].get<double>() - m.L},
          {"lag_ratio", t_cl / t_step},
          {"note", fmt::format("closed loop {:.3f} s + {:.3f} s dead time against {:.3f} s + {:.3f} s from the "
                               "steps: the trajectory loop responds {:.2f} times slower (tau + L)",
                               axis["tau"].get<double>(), axis["L"].get<double>(), m.tau, m.L, t_cl / t_step)}};
    }
    pooled[control::kAxisNames[a]] = axis;
  }
  doc["closed_loop"] = pooled;
  doc["closed_loop_note"] =
      "median over the runs of a first-order model from the commanded body velocity to the measured one (robot "
      "frame); axes whose command barely moves, or whose fit explains less than half of the output's variation, are "
      "left out";
  return doc;
}

std::string ScoreTables(const nlohmann::json& doc) {
  std::ostringstream out;
  out << fmt::format("{:<22} {:<10} {:>7} {:>3} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7} {:>9}\n", "file",
                           "trajectory", "speed", "M", "e_d_avg", "e_d_max", "e_t_avg", "e_t_max", "th_avg", "th_max",
                           "e_h", "e_h_paper");
  out << fmt::format("{:<22} {:<10} {:>7} {:>3} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7} {:>9}\n", "", "",
                           "[m/s]", "", "[m]", "[m]", "[m]", "[m]", "[deg]", "[deg]", "[-]", "[-]");
  for (const auto& r : doc["runs"]) {
    const auto& m = r["metrics"];
    std::string file = r["file"].get<std::string>();
    if (file.size() > 22) file = "..." + file.substr(file.size() - 19);
    out << fmt::format("{:<22} {:<10} {:>7.2f} {:>3} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.2f} {:>9.2f} "
                             "{:>7.2f} {:>9.3f}\n",
                             file, r["trajectory"].get<std::string>(), r["speed"].get<double>(),
                             r["window"].get<int>(), m["e_d_avg"].get<double>(), m["e_d_max"].get<double>(),
                             m["e_t_avg"].get<double>(), m["e_t_max"].get<double>(),
                             m["e_theta_avg_deg"].get<double>(), m["e_theta_max_deg"].get<double>(),
                             m["e_h"].get<double>(), m["e_h_paper"].get<double>());
  }
  out << "\nbest window per trajectory and speed (e_h: eq. 16 as intended; e_h_paper: the authors' variant)\n";
  out << fmt::format("{:<12} {:>7} {:>6} {:>9} {:>10} {:>11} {:>11}\n", "trajectory", "speed", "runs",
                           "optimal M", "e_h min", "optimal M", "e_h_paper");
  out << fmt::format("{:<12} {:>7} {:>6} {:>9} {:>10} {:>11} {:>11}\n", "", "[m/s]", "", "(e_h)", "[-]",
                           "(e_h_paper)", "min [-]");
  for (const auto& c : doc["curves"]) {
    out << fmt::format("{:<12} {:>7.2f} {:>6} {:>9} {:>10.3f} {:>11} {:>11.3f}\n",
                             c["trajectory"].get<std::string>(), c["speed"].get<double>(), c["points"].size(),
                             c["optimal_M"].get<int>(), c["e_h_min"].get<double>(), c["optimal_M_paper"].get<int>(),
                             c["e_h_paper_min"].get<double>());
  }
  if (!doc["closed_loop"].empty()) {
    out << "\nclosed loop, commanded -> measured body velocity (median over runs)\n";
    out << fmt::format("{:<4} {:>4} {:>8} {:>9} {:>9} {:>10} {:>10}   {}\n", "axis", "n", "K [-]", "tau [s]",
                             "L [s]", "step tau", "step L", "difference");
    for (int a = 0; a < 3; ++a) {
      if (!doc["closed_loop"].contains(control::kAxisNames[a])) continue;
      const auto& x = doc["closed_loop"][control::kAxisNames[a]];
      const bool step = x.contains("step_model");
      out << fmt::format("{:<4} {:>4} {:>8.3f} {:>9.3f} {:>9.3f} {:>10} {:>10}   {}\n", control::kAxisNames[a],
                               x["n"].get<std::size_t>(), x["K"].get<double>(), x["tau"].get<double>(),
                               x["L"].get<double>(),
                               step ? fmt::format("{:.3f}", x["step_model"]["tau"].get<double>()) : "-",
                               step ? fmt::format("{:.3f}", x["step_model"]["L"].get<double>()) : "-",
                               step ? x["difference"]["note"].get<std::string>() : "(no --models to compare)");
    }
  }
  return out.str();
}

}  // namespace omnitune::workflow
