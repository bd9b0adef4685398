// omnitune pipeline DATASET.yaml -o OUTDIR: ident, deadzone, tune, validate and export in one
// run, each step exactly the command a user would script, into a fresh folder that replaces
// OUTDIR only when every step has run.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>

#include "common.h"
#include "report.h"
#include "omnitune/ident/dataset.h"

namespace omnitune::app {

namespace {

namespace fs = std::filesystem;

// Runs `omnitune <args>` in this process; returns its exit code.
int RunStep(const std::vector<std::string>& args) {
  std::vector<std::string> storage = {"omnitune"};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : storage) argv.push_back(s.data());
  return Main(static_cast<int>(argv.size()), argv.data());
}

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

void RegisterPipeline(CLI::App& app, Registry& reg) {
  auto* sub = app.add_subcommand("pipeline", "Run ident, deadzone, tune, validate and export in one go, with a report");
  struct Opts {
    std::string manifest, output, robot, plant = "bullet", dead_time = "fit", runs_controller;
    int calibrate_evaluations = 30;
    bool sweep = false;
    std::vector<std::string> tune_args, validate_args;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("dataset", o->manifest, "Dataset manifest (omnitune-dataset/1 YAML)")->required();
  sub->add_option("-o,--output", o->output, "Output folder (replaced as a whole when the run succeeds)")->required();
  sub->add_option("--robot", o->robot, "Robot description for validation (default: the built-in 5DPO robot)");
  sub->add_option("--plant", o->plant, "Plant for validation")->check(CLI::IsMember({"bullet", "ideal"}))->capture_default_str();
  sub->add_option("--dead-time", o->dead_time, "ident --dead-time")->check(CLI::IsMember({"fit", "zero"}))->capture_default_str();
  sub->add_option("--tune-args", o->tune_args, "Extra options for tune, e.g. --tune-args=--settling-time,0.6")->delimiter(',');
  sub->add_option("--validate-args", o->validate_args, "Extra options for validate")->delimiter(',');
  sub->add_option("--runs-controller", o->runs_controller,
                  "The controller the dataset's trajectory runs were recorded with: calibrate the plant on them "
                  "before validating (without it the runs are only scored)");
  sub->add_option("--calibrate-evaluations", o->calibrate_evaluations, "calibrate --max-evaluations")
      ->capture_default_str();
  sub->add_flag("--sweep", o->sweep,
                "Also sweep the window size M (sweep, M = 3..22 per trajectory and speed) and show the e_h(M) curves "
                "in the report");
  reg.Add(sub, [o, &reg]() -> int {
    const GlobalOptions& g = reg.global;
    const ident::Dataset dataset = ident::LoadManifest(o->manifest);  // bad input fails here, before any output
    if (!o->robot.empty()) RequireFile(o->robot, "--robot");
    if (!o->runs_controller.empty()) RequireFile(o->runs_controller, "--runs-controller");
    const bool any_runs = std::any_of(dataset.experiments.begin(), dataset.experiments.end(),
                                      [](const auto& x) { return x.kind == ident::ExperimentKind::kTrajectoryRun; });
    if (!o->runs_controller.empty() && !any_runs) {
      throw std::invalid_argument(o->manifest + ": --runs-controller given but the dataset has no trajectory_run "
                                  "experiment to calibrate on");
    }
    const fs::path target = fs::absolute(o->output);
    if (!fs::is_directory(target.parent_path())) {
      throw std::invalid_argument("-o: folder '" + target.parent_path().string() + "' does not exist");
    }
    std::random_device rd;
    const fs::path work = target.parent_path() / ("." + target.filename().string() + ".tmp" + std::to_string(rd()));
    fs::create_directories(work / "figures");
    const auto in = [&](const char* name) { return (work / name).string(); };
    const std::string figures = in("figures");
    // Messages of the steps name the output folder, not the temporary one.
    SetDisplayedFolder(work.string(), target.string());
    FigureLog().clear();
    const std::vector<std::string> quiet = g.quiet ? std::vector<std::string>{"-q"} : std::vector<std::string>{};

    nlohmann::json doc = {{"format", "omnitune-pipeline/1"}, {"dataset", o->manifest}, {"output", target.string()},
                          {"steps", nlohmann::json::array()}};
    auto step = [&](const std::string& name, std::vector<std::string> args) {
      args.insert(args.begin(), quiet.begin(), quiet.end());
      Note(g, "pipeline: " + name);
      // Steps that print tables get a heading; exports print only their "wrote" line.
      if (!g.json && name.rfind("export", 0) != 0) std::cout << "\n== " << name << " ==\n" << std::flush;
      const int code = RunStep(args);
      doc["steps"].push_back({{"step", name}, {"exit_code", code}});
      return code;
    };
    auto fail = [&](int code) {
      std::error_code ec;
      fs::remove_all(work, ec);
      SetDisplayedFolder("", "");
      return code;
    };

    // Redirect the steps' own stdout when the pipeline prints its JSON document.
    std::ofstream sink;
    std::streambuf* saved = nullptr;
    if (g.json) {
      sink.open(in("steps.log"));
      saved = std::cout.rdbuf(sink.rdbuf());
    }
    int code = step("ident", {"ident", o->manifest, "-o", in("models.json"), "--dead-time", o->dead_time, "--plots",
                              figures + "/ident"});
    if (code == kExitOk) {
      // tune needs a body model per pose axis: say which body steps the dataset lacks, naming the
      // manifest (not the models file of a folder that will not exist).
      const nlohmann::json fitted = nlohmann::json::parse(Read(work / "models.json"));
      std::string missing;
      for (const char* axis : {"v", "vn", "w"}) {
        if (!fitted.contains("model") || !fitted["model"].contains("body") || !fitted["model"]["body"].contains(axis)) {
          missing += std::string(missing.empty() ? "" : ", ") + axis;
        }
      }
      if (!missing.empty()) {
        if (saved != nullptr) std::cout.rdbuf(saved);
        fail(kExitBadInput);
        throw std::invalid_argument(o->manifest + ": no valid body_step experiment for motion " + missing +
                                    ": the pose loops need a body model for each of v, vn and w (add body_step "
                                    "experiments for them); nothing written");
      }
    }
    bool have_deadzone = false;
    if (code == kExitOk) {
      const bool any_dz = std::any_of(dataset.experiments.begin(), dataset.experiments.end(),
                                      [](const auto& x) { return x.kind == ident::ExperimentKind::kDeadzone; });
      if (any_dz) {
        const int dz =
            step("deadzone", {"deadzone", o->manifest, "-o", in("deadzone.json"), "--plots", figures + "/deadzone"});
        if (dz == kExitOk) {
          have_deadzone = true;
        } else if (dz == kExitRejected) {
          Warn("pipeline: dead-zone analysis rejected; tuning without compensation");
        } else {
          code = dz;
        }
      } else {
        Note(g, "pipeline: no deadzone experiments; tuning without dead-zone compensation");
      }
    }
    if (code == kExitOk) {
      std::vector<std::string> args = {"tune", "--models", in("models.json"), "-o", in("controller.yaml"), "--plots",
                                       figures};
      if (have_deadzone) args.insert(args.end(), {"--deadzone", in("deadzone.json")});
      args.insert(args.end(), o->tune_args.begin(), o->tune_args.end());
      code = step("tune", args);
    }
    std::string robot = o->robot;
    bool calibrated = false;
    if (code == kExitOk && any_runs) {
      code = step("score",
                  {"score", o->manifest, "--models", in("models.json"), "-o", in("score.json"), "--plots", figures});
      if (code == kExitOk && !o->runs_controller.empty()) {
        std::vector<std::string> args = {"calibrate", o->manifest, "--controller", o->runs_controller, "--plant",
                                         o->plant, "--max-evaluations", std::to_string(o->calibrate_evaluations),
                                         "-o", in("robot.yaml"), "--report", in("calibration.json")};
        if (!o->robot.empty()) args.insert(args.end(), {"--robot", o->robot});
        code = step("calibrate", args);
        if (code == kExitOk) {
          robot = in("robot.yaml");
          calibrated = true;
        }
      } else if (code == kExitOk) {
        Note(g, "pipeline: trajectory runs scored; give --runs-controller (the controller they were recorded with) "
                "to calibrate the simulated loop on them before validating");
      }
    }
    int validation = kExitOk;
    if (code == kExitOk) {
      std::vector<std::string> args = {"validate", "--controller", in("controller.yaml"), "-o", in("validation.json"),
                                       "--plant", o->plant, "--plots", figures};
      if (!robot.empty()) args.insert(args.end(), {"--robot", robot});
      args.insert(args.end(), o->validate_args.begin(), o->validate_args.end());
      validation = step("validate", args);
      if (validation != kExitOk && validation != kExitRejected) code = validation;
    }
    if (code == kExitOk && o->sweep) {
      std::vector<std::string> args = {"sweep", "--controller", in("controller.yaml"), "-o", in("sweep.json"),
                                       "--plant", o->plant, "--plots", figures};
      if (!robot.empty()) args.insert(args.end(), {"--robot", robot});
      // The cases of --validate-args (trajectories, speeds, seed, jobs, feed-forward) apply to the sweep too.
      for (std::size_t i = 0; i < o->validate_args.size(); ++i) {
        const std::string& a = o->validate_args[i];
        const std::string name = a.substr(0, a.find('='));
        if (name != "--trajectory" && name != "--speeds" && name != "--seed" && name != "-j" && name != "--jobs" &&
            name != "--feedforward") {
          continue;
        }
        args.push_back(a);
        while (a.find('=') == std::string::npos && i + 1 < o->validate_args.size() &&
               o->validate_args[i + 1].rfind("-", 0) != 0) {
          args.push_back(o->validate_args[++i]);
        }
      }
      code = step("sweep", args);
    }
    if (code == kExitOk) {
      const std::pair<const char*, const char*> exports[] = {{"ros2", "omni_controller.ros2.yaml"},
                                                             {"ros1", "omni_controller.ros1.yaml"},
                                                             {"header", "omni_controller.h"},
                                                             {"json", "omni_controller.json"}};
      for (const auto& [format, file] : exports) {
        if (code == kExitOk) code = step("export " + std::string(format), {"export", "--controller", in("controller.yaml"), "--format", format, "-o", in(file)});
      }
    }
    if (saved != nullptr) std::cout.rdbuf(saved);
    SetDisplayedFolder("", "");
    if (code != kExitOk) {
      Warn("pipeline: a step failed (exit code " + std::to_string(code) + "); " + target.string() + " left as it was");
      return fail(code);
    }

    // The report: what each step chose and the figures they drew, in report.md and report.html.
    const nlohmann::json models = nlohmann::json::parse(Read(work / "models.json"));
    const nlohmann::json report = nlohmann::json::parse(Read(work / "validation.json"));
    ReportDocument doc_r;
    // The figures a step drew, relative to the report's folder.
    const auto add_figures = [&](const std::string& command) {
      for (const auto& f : FigureLog()) {
        if (f.command != command) continue;
        doc_r.Figure(fs::relative(fs::path(f.figure.path), work).generic_string(), f.figure.caption);
      }
    };
    const auto f4 = [](const nlohmann::json& v) { return fmt::format("{:.4f}", v.get<double>()); };
    doc_r.Heading(1, "omnitune pipeline report");
    doc_r.Paragraph("Dataset: `" + o->manifest + "`. Every figure is a PNG file in `figures/` beside this report; "
                    "report.html holds the same content with the figures embedded.");
    doc_r.Heading(2, "Identified models");
    {
      std::vector<std::vector<std::string>> rows;
      const auto& mw = models["model"]["wheel"];
      rows.push_back({"wheel", "voltage [V] -> wheel speed [rad/s]", f4(mw["K"]) + " rad/s/V", f4(mw["tau"]), f4(mw["L"])});
      for (const char* axis : {"v", "vn", "w"}) {
        const auto& m = models["model"]["body"][axis];
        rows.push_back({std::string("body ") + axis, "reference -> body speed", f4(m["K"]) + " (-)", f4(m["tau"]),
                        f4(m["L"])});
      }
      doc_r.Table({"model", "input -> output", "K", "tau [s]", "L [s]"}, rows);
    }
    doc_r.Paragraph("The fitted steps (the first-order model K e^(-Ls) / (tau s + 1) against the logged output):");
    add_figures("ident");
    if (have_deadzone) {
      const nlohmann::json dz = nlohmann::json::parse(Read(work / "deadzone.json"));
      doc_r.Heading(2, "Dead zone");
      std::vector<std::vector<std::string>> rows;
      for (const auto& [motion, st] : dz["statistics"].items()) {
        rows.push_back({motion, std::to_string(st["n"].get<int>()), f4(st["median"]), f4(st["min"]), f4(st["max"])});
      }
      doc_r.Table({"motion", "trials", "median [V]", "min [V]", "max [V]"}, rows);
      if (dz.contains("compensation")) {
        doc_r.Paragraph(fmt::format("Compensation: V0 = {:.4f} V, Vd = {:.4f} V.", dz["compensation"]["V0"].get<double>(),
                                    dz["compensation"]["Vd"].get<double>()));
      }
      add_figures("deadzone");
    }
    doc_r.Heading(2, "Controller");
    doc_r.Code("yaml", Read(work / "controller.yaml"));
    doc_r.Paragraph("The margins of every loop on its design model:");
    add_figures("tune");
    if (any_runs) {
      const nlohmann::json score = nlohmann::json::parse(Read(work / "score.json"));
      doc_r.Heading(2, "Recorded trajectory runs (score.json)");
      std::vector<std::vector<std::string>> rows;
      for (const auto& c : score["curves"]) {
        rows.push_back({c["trajectory"].get<std::string>(), fmt::format("{}", c["speed"].get<double>()),
                        std::to_string(c["points"].size()), std::to_string(c["optimal_M_paper"].get<int>()),
                        fmt::format("{:.3f}", c["e_h_paper_min"].get<double>()),
                        std::to_string(c["optimal_M"].get<int>()), fmt::format("{:.3f}", c["e_h_min"].get<double>())});
      }
      doc_r.Table({"trajectory", "speed [m/s]", "runs", "optimal M (e_h_paper)", "e_h_paper min [-]",
                   "optimal M (e_h)", "e_h min [-]"},
                  rows);
      for (const auto& [axis, x] : score["closed_loop"].items()) {
        if (x.contains("difference")) doc_r.Paragraph("Closed loop, " + axis + ": " + x["difference"]["note"].get<std::string>());
      }
      add_figures("score");
      if (calibrated) {
        const nlohmann::json cal = nlohmann::json::parse(Read(work / "calibration.json"));
        doc_r.Heading(2, "Calibrated loop (robot.yaml, used by the validation below)");
        std::vector<std::vector<std::string>> prow;
        for (const char* k : {"command_latency", "pose_latency", "reference_lag"}) {
          prow.push_back({k, f4(cal["before"][k]), f4(cal["after"][k])});
        }
        doc_r.Table({"parameter", "before [s]", "after [s]"}, prow);
        doc_r.Paragraph(fmt::format("Cost {:.4f} -> {:.4f} over {} evaluations.", cal["cost_before"].get<double>(),
                                    cal["cost_after"].get<double>(), cal["evaluations"].get<int>()));
        std::vector<std::vector<std::string>> crow;
        for (const auto& c : cal["curves_after"]) {
          crow.push_back({c["trajectory"].get<std::string>(), fmt::format("{}", c["speed"].get<double>()),
                          std::to_string(c["real_optimal_M"].get<int>()), std::to_string(c["sim_optimal_M"].get<int>()),
                          fmt::format("{:.1f} %", 100.0 * c["median_curve_relative_error"].get<double>())});
        }
        doc_r.Table({"trajectory", "speed [m/s]", "real optimal M", "simulated optimal M",
                     "median error of e_h_paper(M)"},
                    crow);
      }
    }
    doc_r.Heading(2, "Validation (" + o->plant + " plant)");
    {
      std::vector<std::vector<std::string>> rows;
      std::size_t i = 0;
      for (const auto& r : report["runs"]) {
        const auto& m = r["metrics"];
        rows.push_back({std::to_string(i++), r["trajectory"].get<std::string>(), fmt::format("{}", r["speed"].get<double>()),
                        std::to_string(r["M"].get<int>()), f4(m["e_d_avg"]), f4(m["e_d_max"]), f4(m["e_t_avg"]),
                        fmt::format("{:.2f}", m["e_theta_max_deg"].get<double>()),
                        fmt::format("{:.3f}", m["e_h"].get<double>())});
      }
      doc_r.Table({"run", "trajectory", "speed [m/s]", "M [points]", "e_d,avg [m]", "e_d,max [m]", "e_t,avg [m]",
                   "e_theta,max [deg]", "e_h [-]"},
                  rows);
    }
    if (report.contains("paper_comparison")) {
      doc_r.Heading(3, "Beside the authors' controller (paper feed-forward at its best M)");
      std::vector<std::vector<std::string>> rows;
      for (const auto& r : report["runs"]) {
        rows.push_back({r["trajectory"].get<std::string>(), fmt::format("{}", r["speed"].get<double>()),
                        std::to_string(r["M"].get<int>()), fmt::format("{:.3f}", r["metrics"]["e_h"].get<double>()),
                        std::to_string(r["paper"]["M"].get<int>()), fmt::format("{:.3f}", r["paper"]["e_h"].get<double>()),
                        fmt::format("{:+.1f} %", 100.0 * r["e_h_change_vs_paper"].get<double>())});
      }
      doc_r.Table({"trajectory", "speed [m/s]", "M", "e_h [-]", "M (paper)", "e_h (paper) [-]", "change"}, rows);
      const auto& pc = report["paper_comparison"];
      doc_r.Paragraph(fmt::format("Mean e_h {:.3f} against {:.3f} ({:+.1f} %).", pc["mean_e_h"].get<double>(),
                                  pc["paper_mean_e_h"].get<double>(), 100.0 * pc["change"].get<double>()));
    }
    doc_r.Paragraph(std::string("Accepted: ") + (report["accepted"].get<bool>() ? "yes" : "no"));
    add_figures("validate");
    if (o->sweep) {
      const nlohmann::json sweep = nlohmann::json::parse(Read(work / "sweep.json"));
      doc_r.Heading(2, "Sweep of the window size M (sweep.json)");
      std::vector<std::vector<std::string>> rows;
      for (const auto& b : sweep["best"]) {
        rows.push_back({b["trajectory"].get<std::string>(), fmt::format("{}", b["speed"].get<double>()),
                        std::to_string(b["M"].get<int>()), fmt::format("{:.3f}", b["time_window"].get<double>()),
                        fmt::format("{:.3f}", b["e_h"].get<double>())});
      }
      doc_r.Table({"trajectory", "speed [m/s]", "best M [points]", "time window [s]", "e_h [-]"}, rows);
      add_figures("sweep");
    }
    WriteFileAtomic(in("report.md"), doc_r.Markdown());
    WriteFileAtomic(in("report.html"), doc_r.Html(work.string()));
    FigureLog().clear();
    doc["accepted"] = report["accepted"];
    WriteFileAtomic(in("pipeline.json"), doc.dump(2) + "\n");

    // Replace the output folder as a whole.
    std::error_code ec;
    const fs::path old = target.parent_path() / ("." + target.filename().string() + ".old" + std::to_string(rd()));
    if (fs::exists(target)) fs::rename(target, old, ec);
    fs::rename(work, target, ec);
    if (ec) throw std::runtime_error("cannot move the results to " + target.string() + ": " + ec.message());
    fs::remove_all(old, ec);
    if (g.json) {
      PrintJson(doc);
    } else {
      std::cout << "\nwrote " << target.string() << " (report.md and report.html with " << doc_r.Figures().size()
                << " figures, models.json, controller.yaml, exports)\n";
    }
    return validation;
  });
}

}  // namespace omnitune::app
