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

#include "common.h"
#include "report.h"
#include "score_json.h"
#include "steps.h"
#include "omnitune/common/input_check.h"
#include "omnitune/ident/dataset.h"
#include "omnitune/tuning/export.h"

namespace omnitune::app {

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
  std::optional<IdentStepResult> ident;
  tuning::ModelsInput models;                 ///< ident's models, as tune reads them
  std::optional<DeadzoneStepResult> deadzone;  ///< when the analysis was accepted
  std::optional<TuneStepResult> tune;
  std::optional<ScoreStepResult> score;
  std::optional<CalibrateStepResult> calibration;
  std::optional<ValidateStepResult> validation;
  std::optional<SweepStepResult> sweep;
};

// Parses the extra options of a step (--tune-args, --validate-args) with the step's own option
// definitions; an unknown or malformed one is bad input naming `option`. `parsed` runs after
// the parse, while the options `define` added still exist.
void ParseStepArgs(const std::string& option, const std::string& step, const std::vector<std::string>& args,
                   const std::function<void(CLI::App*)>& define, const std::function<void()>& parsed = {}) {
  CLI::App parser{"", step};
  parser.allow_extras();
  define(&parser);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    parser.parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw std::invalid_argument(option + ": " + e.what() + " (the options of 'omnitune " + step + " --help')");
  }
  const std::vector<std::string> extra = parser.remaining();
  if (!extra.empty()) {
    throw std::invalid_argument(option + ": '" + extra.front() + "' is not an option of " + step +
                                " here (the options of 'omnitune " + step + " --help', except the files the "
                                "pipeline passes itself)");
  }
  if (parsed) parsed();
}

// The report: what each step chose and the figures they drew, from the steps' results.
ReportDocument BuildReport(const PipelineResults& res, const fs::path& work, const std::string& controller_yaml) {
  ReportDocument doc_r;
  // The figures a step drew, relative to the report's folder.
  const auto add_figures = [&](const std::vector<evaluation::FigureFile>& figures) {
    for (const auto& f : figures) doc_r.Figure(fs::relative(fs::path(f.path), work).generic_string(), f.caption);
  };
  const auto f4 = [](double v) { return fmt::format("{:.4f}", v); };
  doc_r.Heading(1, "omnitune pipeline report");
  doc_r.Paragraph("Dataset: `" + res.manifest + "`. Every figure is a PNG file in `figures/` beside this report; "
                  "report.html holds the same content with the figures embedded.");
  doc_r.Heading(2, "Identified models");
  {
    std::vector<std::vector<std::string>> rows;
    const auto& mw = res.models.wheel;
    rows.push_back({"wheel", "voltage [V] -> wheel speed [rad/s]", f4(mw.K) + " rad/s/V", f4(mw.tau), f4(mw.L)});
    for (std::size_t a = 0; a < 3; ++a) {
      const auto& m = res.models.body[a];
      rows.push_back({std::string("body ") + control::kAxisNames[a], "reference -> body speed", f4(m.K) + " (-)",
                      f4(m.tau), f4(m.L)});
    }
    doc_r.Table({"model", "input -> output", "K", "tau [s]", "L [s]"}, rows);
  }
  doc_r.Paragraph("The fitted steps (the first-order model K e^(-Ls) / (tau s + 1) against the logged output):");
  add_figures(res.ident->figures);
  if (res.deadzone) {
    const ident::DeadzoneDocument& dz = res.deadzone->document;
    doc_r.Heading(2, "Dead zone");
    // By motion name, as the document lists them.
    std::map<std::string, const common::SummaryStatistics*> by_name;
    for (const auto& [motion, st] : dz.statistics) by_name[control::AxisName(motion)] = &st;
    std::vector<std::vector<std::string>> rows;
    for (const auto& [motion, st] : by_name) {
      rows.push_back({motion, std::to_string(st->n), f4(st->median), f4(st->min), f4(st->max)});
    }
    doc_r.Table({"motion", "trials", "median [V]", "min [V]", "max [V]"}, rows);
    if (dz.compensation.status != ident::CompensationStatus::kNoTrials) {
      doc_r.Paragraph(fmt::format("Compensation: V0 = {:.4f} V, Vd = {:.4f} V.", dz.compensation.V0,
                                  dz.compensation.Vd));
    }
    add_figures(res.deadzone->figures);
  }
  doc_r.Heading(2, "Controller");
  doc_r.Code("yaml", controller_yaml);
  doc_r.Paragraph("The margins of every loop on its design model:");
  add_figures(res.tune->figures);
  if (res.score) {
    const nlohmann::json& score = res.score->document;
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
        crow.push_back({c.trajectory, fmt::format("{}", c.speed), std::to_string(c.real_optimal_M),
                        std::to_string(c.sim_optimal_M), fmt::format("{:.1f} %", 100.0 * c.median_curve_error)});
      }
      doc_r.Table({"trajectory", "speed [m/s]", "real optimal M", "simulated optimal M",
                   "median error of e_h_paper(M)"},
                  crow);
    }
  }
  const ValidateStepResult& v = *res.validation;
  doc_r.Heading(2, "Validation (" + res.plant + " plant)");
  {
    std::vector<std::vector<std::string>> rows;
    for (std::size_t i = 0; i < v.runs.size(); ++i) {
      const auto& r = v.runs[i];
      const auto& m = r.metrics;
      rows.push_back({std::to_string(i), trajectory::ToString(r.run.shape), fmt::format("{}", r.run.speed),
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
      rows.push_back({trajectory::ToString(r.run.shape), fmt::format("{}", r.run.speed), std::to_string(r.window),
                      fmt::format("{:.3f}", r.metrics.e_h), std::to_string(p.window),
                      fmt::format("{:.3f}", p.metrics.e_h),
                      fmt::format("{:+.1f} %", 100.0 * (r.metrics.e_h / p.metrics.e_h - 1.0))});
    }
    doc_r.Table({"trajectory", "speed [m/s]", "M", "e_h [-]", "M (paper)", "e_h (paper) [-]", "change"}, rows);
    const auto n = static_cast<double>(v.runs.size());
    doc_r.Paragraph(fmt::format("Mean e_h {:.3f} against {:.3f} ({:+.1f} %).", v.ours_sum / n, v.paper_sum / n,
                                100.0 * (v.ours_sum / v.paper_sum - 1.0)));
  }
  doc_r.Paragraph(std::string("Accepted: ") + (v.accepted() ? "yes" : "no"));
  add_figures(v.figures);
  if (res.sweep) {
    doc_r.Heading(2, "Sweep of the window size M (sweep.json)");
    std::vector<std::vector<std::string>> rows;
    for (const auto& b : res.sweep->document["best"]) {
      rows.push_back({b["trajectory"].get<std::string>(), fmt::format("{}", b["speed"].get<double>()),
                      std::to_string(b["M"].get<int>()), fmt::format("{:.3f}", b["time_window"].get<double>()),
                      fmt::format("{:.3f}", b["e_h"].get<double>())});
    }
    doc_r.Table({"trajectory", "speed [m/s]", "best M [points]", "time window [s]", "e_h [-]"}, rows);
    add_figures(res.sweep->figures);
  }
  return doc_r;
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
  sub->add_option("--plant", o->plant, "Plant for validation")->check(CLI::IsMember(plant::PlantKindNames()))->capture_default_str();
  sub->add_option("--dead-time", o->dead_time, "ident --dead-time")->check(CLI::IsMember({"fit", "zero"}))->capture_default_str();
  sub->add_option("--tune-args", o->tune_args, "Extra options for tune, e.g. --tune-args=--settling-time,0.6")->delimiter(',');
  sub->add_option("--validate-args", o->validate_args,
                  "Extra options for validate (those of trajectories, speeds, seed, jobs and feed-forward apply to "
                  "the sweep too)")
      ->delimiter(',');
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
    // The steps' extra options, parsed by the steps' own definitions before any work.
    TuneStepOptions tune_options;
    CLI::Option* wheel_period = nullptr;
    ParseStepArgs(
        "--tune-args", "tune", o->tune_args, [&](CLI::App* p) { wheel_period = AddTuneOptions(p, tune_options); },
        [&]() { tune_options.wheel_period_given = wheel_period->count() > 0; });
    ValidateStepOptions validate_options;
    validate_options.plant = o->plant;
    double horizon = 0.0;
    ParseStepArgs("--validate-args", "validate", o->validate_args, [&](CLI::App* p) {
      AddRunOptions(p, validate_options, false);
      AddValidateOptions(p, validate_options);
      p->add_option("--horizon", horizon, "Play only the first S seconds of each trajectory [s] (0: all)");
    });
    // validate runs last: its cases are checked now, before ident, deadzone and tune have run.
    try {
      CheckValidatePlan(validate_options, horizon);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--validate-args: ") + e.what());
    }

    if (o->output.empty()) throw std::invalid_argument("-o: found an empty path, expected the output folder");
    fs::path target = fs::absolute(o->output).lexically_normal();
    if (target.filename().empty() && target.has_parent_path()) target = target.parent_path();  // "dir/", "."
    {
      std::vector<std::pair<std::string, std::string>> inputs = {
          {"dataset manifest", o->manifest},
          {"--robot", o->robot},
          {"--runs-controller", o->runs_controller},
          {"--tune-args --dataset", tune_options.dataset},
          {"--validate-args --paper-controller", validate_options.paper_controller},
          {"--validate-args --record folder", validate_options.record}};
      for (const auto& x : dataset.experiments) {
        inputs.emplace_back("log", x.path);
        if (!x.run.reference_path.empty()) inputs.emplace_back("reference trajectory", x.run.reference_path);
      }
      CheckPipelineOutput(target, inputs);
    }
    if (!fs::is_directory(target.parent_path())) {
      throw std::invalid_argument("-o: folder '" + target.parent_path().string() + "' does not exist");
    }
    std::random_device rd;
    const fs::path work = target.parent_path() / ("." + target.filename().string() + ".tmp" + std::to_string(rd()));
    fs::create_directories(work / "figures");
    // Files are written to the work folder; documents and messages name the output folder.
    const auto in = [&](const char* name) { return (work / name).string(); };
    const auto shown = [&](const char* name) { return (target / name).string(); };
    const std::string figures = in("figures");
    SetDisplayedFolder(work.string(), target.string());
    // The steps print their tables (into steps.log when the pipeline prints its JSON document).
    GlobalOptions sg = g;
    sg.json = false;

    nlohmann::json doc = {{"format", "omnitune-pipeline/1"}, {"dataset", o->manifest}, {"output", target.string()},
                          {"steps", nlohmann::json::array()}};
    // Runs one step; a step that throws gives the message and exit code its subcommand gives.
    auto step = [&](const std::string& name, const std::function<int()>& body) {
      Note(g, "pipeline: " + name);
      // Steps that print tables get a heading; exports print only their "wrote" line.
      if (!g.json && name.rfind("export", 0) != 0) std::cout << "\n== " << name << " ==\n" << std::flush;
      int code = kExitInternal;
      try {
        code = body();
      } catch (...) {
        code = ReportCommandError(name.substr(0, name.find(' ')));
      }
      doc["steps"].push_back({{"step", name}, {"exit_code", code}});
      return code;
    };
    std::ofstream sink;
    std::streambuf* saved = nullptr;
    const auto restore = [&]() {
      if (saved != nullptr) std::cout.rdbuf(saved);
      saved = nullptr;
    };
    auto fail = [&](int code) {
      restore();
      std::error_code ec;
      fs::remove_all(work, ec);
      SetDisplayedFolder("", "");
      return code;
    };

    int validation = kExitOk;
    std::size_t figure_count = 0;
    try {
      if (g.json) {
        sink.open(in("steps.log"));
        saved = std::cout.rdbuf(sink.rdbuf());
      }
      PipelineResults res;
      res.manifest = o->manifest;
      res.plant = o->plant;
      int code = step("ident", [&] {
        IdentStepOptions io;
        io.manifest = o->manifest;
        io.dead_time = o->dead_time;
        io.plots = figures + "/ident";
        res.ident = RunIdentStep(io, sg);
        PrintIdent(*res.ident, sg);
        return FinishIdent(*res.ident, o->manifest, in("models.json"), sg);
      });
      if (code == kExitOk) {
        // tune needs a body model per pose axis: say which body steps the dataset lacks, naming the
        // manifest (not the models file of a folder that will not exist).
        std::string missing;
        for (const char* axis : control::kAxisNames) {
          if (res.ident->report.body_model.count(axis) == 0) missing += std::string(missing.empty() ? "" : ", ") + axis;
        }
        if (!missing.empty()) {
          throw std::invalid_argument(o->manifest + ": no valid body_step experiment for motion " + missing +
                                      ": the pose loops need a body model for each of v, vn and w (add body_step "
                                      "experiments for them); nothing written");
        }
        // The models as tune reads them from models.json.
        res.models = tuning::ParseModels(res.ident->document, shown("models.json"));
      }
      if (code == kExitOk) {
        const bool any_dz = std::any_of(dataset.experiments.begin(), dataset.experiments.end(),
                                        [](const auto& x) { return x.kind == ident::ExperimentKind::kDeadzone; });
        if (any_dz) {
          std::optional<DeadzoneStepResult> dz;
          const int c = step("deadzone", [&] {
            DeadzoneStepOptions d;
            d.manifest = o->manifest;
            d.plots = figures + "/deadzone";
            dz = RunDeadzoneStep(d, sg);
            return FinishDeadzone(*dz, false, in("deadzone.json"), sg);
          });
          if (c == kExitOk) {
            res.deadzone = std::move(dz);
          } else if (c == kExitRejected) {
            Warn("pipeline: dead-zone analysis rejected; tuning without compensation");
          } else {
            code = c;
          }
        } else {
          Note(g, "pipeline: no deadzone experiments; tuning without dead-zone compensation");
        }
      }
      if (code == kExitOk) {
        code = step("tune", [&] {
          tune_options.plots = figures;
          std::optional<tuning::DeadzoneInput> dz;
          if (res.deadzone) dz = DeadzoneInputOf(*res.deadzone, shown("deadzone.json"));
          res.tune = RunTuneStep(tune_options, res.models, dz, sg);
          PrintTune(*res.tune, tune_options, sg);
          return FinishTune(*res.tune, tune_options, in("controller.yaml"), sg);
        });
      }
      std::optional<plant::RobotDescription> calibrated;
      if (code == kExitOk && any_runs) {
        code = step("score", [&] {
          res.score = RunScoreStep(o->manifest, &res.models, false, figures, sg);
          EmitDocument(sg, res.score->document, in("score.json"), [&]() { PrintScoreTables(res.score->document); });
          return kExitOk;
        });
        if (code == kExitOk && !o->runs_controller.empty()) {
          code = step("calibrate", [&] {
            CalibrateStepOptions c;
            c.dataset = o->manifest;
            c.controller = o->runs_controller;
            c.robot = o->robot;
            c.plant = o->plant;
            c.max_evaluations = o->calibrate_evaluations;
            c.output = shown("robot.yaml");
            res.calibration = RunCalibrateStep(c, sg);
            FinishCalibrate(*res.calibration, in("robot.yaml"), in("calibration.json"), sg);
            calibrated = res.calibration->result.robot;
            return kExitOk;
          });
        } else if (code == kExitOk) {
          Note(g, "pipeline: trajectory runs scored; give --runs-controller (the controller they were recorded with) "
                  "to calibrate the simulated loop on them before validating");
        }
      }
      // The robot of the validation: the calibrated one, else --robot, else the built-in one.
      const auto robot = [&]() {
        if (calibrated) return *calibrated;
        return o->robot.empty() ? plant::Default5dpoRobot() : plant::LoadRobot(o->robot);
      };
      if (code == kExitOk) {
        validation = step("validate", [&] {
          ValidateStepOptions& v = validate_options;
          v.controller = shown("controller.yaml");
          v.output = in("validation.json");
          v.plots = figures;
          res.validation = RunValidateStep(v, PrepareRuns(v, res.tune->result.config, robot()), horizon, sg);
          return FinishValidate(*res.validation, v, sg);
        });
        if (validation != kExitOk && validation != kExitRejected) code = validation;
      }
      if (code == kExitOk && o->sweep) {
        code = step("sweep", [&] {
          SweepStepOptions s;
          static_cast<RunOptions&>(s) = validate_options;  // trajectories, speeds, seed, jobs, feed-forward, plant
          s.output = in("sweep.json");
          const Loaded l = PrepareRuns(s, res.tune->result.config, robot());
          res.sweep = RunSweepStep(s, l, sg);
          return FinishSweep(*res.sweep, s, sg);
        });
      }
      if (code == kExitOk) {
        for (const tuning::ExportFormat& f : tuning::ExportFormats()) {
          const char* format = f.name;
          const char* file = f.pipeline_file;
          if (code != kExitOk) break;
          code = step("export " + std::string(format), [&, format = format, file = file] {
            ExportStepOptions e;
            e.format = format;
            e.source = shown("controller.yaml");
            const ExportStepResult r = RunExportStep(res.tune->result.config, e, sg);
            if (!r.written) return kExitRejected;
            WriteFileAtomic(in(file), r.text);
            Note(sg, "wrote " + in(file) + " (" + format + ")");
            return kExitOk;
          });
        }
      }
      restore();
      if (code != kExitOk) {
        Warn("pipeline: a step failed (exit code " + std::to_string(code) + "); " + target.string() + " left as it was");
        return fail(code);
      }

      const ReportDocument report = BuildReport(res, work, tuning::WriteControllerYaml(res.tune->result.config));
      WriteFileAtomic(in("report.md"), report.Markdown());
      WriteFileAtomic(in("report.html"), report.Html(work.string()));
      figure_count = report.Figures().size();
      doc["accepted"] = res.validation->accepted();
      WriteFileAtomic(in("pipeline.json"), doc.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
    } catch (...) {
      // Bad input the pipeline finds itself, or an error while writing the report: the message
      // is printed while it still names the output folder, then nothing is left behind.
      const int code = ReportCommandError("pipeline");
      return fail(code);
    }
    SetDisplayedFolder("", "");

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
      std::cout << "\nwrote " << target.string() << " (report.md and report.html with " << figure_count
                << " figures, models.json, controller.yaml, exports)\n";
    }
    return validation;
  });
}

}  // namespace omnitune::app
