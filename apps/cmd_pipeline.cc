// omnitune pipeline DATASET.yaml -o OUTDIR: ident, deadzone, tune, validate and export in one
// run, each step exactly the command a user would script, into a fresh folder that replaces
// OUTDIR only when every step has run.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>

#include "common.h"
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
    fs::create_directories(work);
    const auto in = [&](const char* name) { return (work / name).string(); };
    const std::vector<std::string> quiet = g.quiet ? std::vector<std::string>{"-q"} : std::vector<std::string>{};

    nlohmann::json doc = {{"format", "omnitune-pipeline/1"}, {"dataset", o->manifest}, {"output", target.string()},
                          {"steps", nlohmann::json::array()}};
    auto step = [&](const std::string& name, std::vector<std::string> args) {
      args.insert(args.begin(), quiet.begin(), quiet.end());
      Note(g, "pipeline: " + name);
      if (!g.json) std::cout << "\n== " << name << " ==\n" << std::flush;
      const int code = RunStep(args);
      doc["steps"].push_back({{"step", name}, {"exit_code", code}});
      return code;
    };
    auto fail = [&](int code) {
      std::error_code ec;
      fs::remove_all(work, ec);
      return code;
    };

    // Redirect the steps' own stdout when the pipeline prints its JSON document.
    std::ofstream sink;
    std::streambuf* saved = nullptr;
    if (g.json) {
      sink.open(in("steps.log"));
      saved = std::cout.rdbuf(sink.rdbuf());
    }
    int code = step("ident", {"ident", o->manifest, "-o", in("models.json"), "--dead-time", o->dead_time});
    bool have_deadzone = false;
    if (code == kExitOk) {
      const bool any_dz = std::any_of(dataset.experiments.begin(), dataset.experiments.end(),
                                      [](const auto& x) { return x.kind == ident::ExperimentKind::kDeadzone; });
      if (any_dz) {
        const int dz = step("deadzone", {"deadzone", o->manifest, "-o", in("deadzone.json")});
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
      std::vector<std::string> args = {"tune", "--models", in("models.json"), "-o", in("controller.yaml")};
      if (have_deadzone) args.insert(args.end(), {"--deadzone", in("deadzone.json")});
      args.insert(args.end(), o->tune_args.begin(), o->tune_args.end());
      code = step("tune", args);
    }
    std::string robot = o->robot;
    bool calibrated = false;
    if (code == kExitOk && any_runs) {
      code = step("score", {"score", o->manifest, "--models", in("models.json"), "-o", in("score.json")});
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
                                       "--plant", o->plant};
      if (!robot.empty()) args.insert(args.end(), {"--robot", robot});
      args.insert(args.end(), o->validate_args.begin(), o->validate_args.end());
      validation = step("validate", args);
      if (validation != kExitOk && validation != kExitRejected) code = validation;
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
    if (code != kExitOk) {
      Warn("pipeline: a step failed (exit code " + std::to_string(code) + "); " + target.string() + " left as it was");
      return fail(code);
    }

    // The report: what each step chose, in one readable file.
    const nlohmann::json models = nlohmann::json::parse(Read(work / "models.json"));
    const nlohmann::json report = nlohmann::json::parse(Read(work / "validation.json"));
    std::ostringstream md;
    md << "# omnitune pipeline report\n\n"
       << "Dataset: `" << o->manifest << "`\n\n## Identified models\n\n| model | K | tau [s] | L [s] |\n|---|---|---|---|\n";
    const auto& mw = models["model"]["wheel"];
    md << fmt::format("| wheel | {:.4f} | {:.4f} | {:.4f} |\n", mw["K"].get<double>(), mw["tau"].get<double>(), mw["L"].get<double>());
    for (const char* axis : {"v", "vn", "w"}) {
      const auto& m = models["model"]["body"][axis];
      md << fmt::format("| body {} | {:.4f} | {:.4f} | {:.4f} |\n", axis, m["K"].get<double>(), m["tau"].get<double>(), m["L"].get<double>());
    }
    md << "\n## Controller\n\n```yaml\n" << Read(work / "controller.yaml") << "```\n\n## Validation ("
       << o->plant << " plant)\n\n| trajectory | speed | M | e_d,avg [m] | e_d,max [m] | e_t,avg [m] | e_theta,max [deg] | e_h |\n|---|---|---|---|---|---|---|---|\n";
    for (const auto& r : report["runs"]) {
      const auto& m = r["metrics"];
      md << fmt::format("| {} | {} | {} | {:.4f} | {:.4f} | {:.4f} | {:.2f} | {:.3f} |\n", r["trajectory"].get<std::string>(),
                        r["speed"].get<double>(), r["M"].get<int>(), m["e_d_avg"].get<double>(), m["e_d_max"].get<double>(),
                        m["e_t_avg"].get<double>(), m["e_theta_max_deg"].get<double>(), m["e_h"].get<double>());
    }
    if (report.contains("paper_comparison")) {
      md << "\n### Beside the authors' controller (paper feed-forward at its best M)\n\n| trajectory | speed | M | e_h | "
            "M (paper) | e_h (paper) | change |\n|---|---|---|---|---|---|---|\n";
      for (const auto& r : report["runs"]) {
        md << fmt::format("| {} | {} | {} | {:.3f} | {} | {:.3f} | {:+.1f} % |\n", r["trajectory"].get<std::string>(),
                          r["speed"].get<double>(), r["M"].get<int>(), r["metrics"]["e_h"].get<double>(),
                          r["paper"]["M"].get<int>(), r["paper"]["e_h"].get<double>(),
                          100.0 * r["e_h_change_vs_paper"].get<double>());
      }
      const auto& pc = report["paper_comparison"];
      md << fmt::format("\nMean e_h {:.3f} against {:.3f} ({:+.1f} %).\n", pc["mean_e_h"].get<double>(),
                        pc["paper_mean_e_h"].get<double>(), 100.0 * pc["change"].get<double>());
    }
    md << "\nAccepted: " << (report["accepted"].get<bool>() ? "yes" : "no") << "\n";
    if (any_runs) {
      const nlohmann::json score = nlohmann::json::parse(Read(work / "score.json"));
      md << "\n## Recorded trajectory runs (score.json)\n\n| trajectory | speed [m/s] | runs | optimal M (e_h_paper) | "
            "e_h_paper min | optimal M (e_h) | e_h min |\n|---|---|---|---|---|---|---|\n";
      for (const auto& c : score["curves"]) {
        md << fmt::format("| {} | {} | {} | {} | {:.3f} | {} | {:.3f} |\n", c["trajectory"].get<std::string>(),
                          c["speed"].get<double>(), c["points"].size(), c["optimal_M_paper"].get<int>(),
                          c["e_h_paper_min"].get<double>(), c["optimal_M"].get<int>(), c["e_h_min"].get<double>());
      }
      for (const auto& [axis, x] : score["closed_loop"].items()) {
        if (x.contains("difference")) md << "\nClosed loop, " << axis << ": " << x["difference"]["note"].get<std::string>() << "\n";
      }
      if (calibrated) {
        const nlohmann::json cal = nlohmann::json::parse(Read(work / "calibration.json"));
        md << fmt::format("\n## Calibrated loop (robot.yaml, used by the validation above)\n\n| parameter | before [s] | "
                          "after [s] |\n|---|---|---|\n");
        for (const char* k : {"command_latency", "pose_latency", "reference_lag"}) {
          md << fmt::format("| {} | {:.4f} | {:.4f} |\n", k, cal["before"][k].get<double>(), cal["after"][k].get<double>());
        }
        md << fmt::format("\nCost {:.4f} -> {:.4f} over {} evaluations.\n\n| trajectory | speed [m/s] | real optimal M | "
                          "simulated optimal M | median error of e_h_paper(M) |\n|---|---|---|---|---|\n",
                          cal["cost_before"].get<double>(), cal["cost_after"].get<double>(), cal["evaluations"].get<int>());
        for (const auto& c : cal["curves_after"]) {
          md << fmt::format("| {} | {} | {} | {} | {:.1f} % |\n", c["trajectory"].get<std::string>(), c["speed"].get<double>(),
                            c["real_optimal_M"].get<int>(), c["sim_optimal_M"].get<int>(),
                            100.0 * c["median_curve_relative_error"].get<double>());
        }
      }
    }
    WriteFileAtomic(in("report.md"), md.str());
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
      std::cout << "\nwrote " << target.string() << " (report.md, models.json, controller.yaml, exports)\n";
    }
    return validation;
  });
}

}  // namespace omnitune::app
