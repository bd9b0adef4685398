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
    std::string manifest, output, robot, plant = "bullet", dead_time = "fit";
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
  reg.Add(sub, [o, &reg]() -> int {
    const GlobalOptions& g = reg.global;
    const ident::Dataset dataset = ident::LoadManifest(o->manifest);  // bad input fails here, before any output
    if (!o->robot.empty()) RequireFile(o->robot, "--robot");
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
    int validation = kExitOk;
    if (code == kExitOk) {
      std::vector<std::string> args = {"validate", "--controller", in("controller.yaml"), "-o", in("validation.json"),
                                       "--plant", o->plant};
      if (!o->robot.empty()) args.insert(args.end(), {"--robot", o->robot});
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
    md << "\nAccepted: " << (report["accepted"].get<bool>() ? "yes" : "no") << "\n";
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
