#pragma once
// The steps of the chain as functions: options in, typed results out. Each subcommand of the
// command line binds its arguments to the options, calls its step, then prints and writes files
// through the Print/Finish functions below; the pipeline (pipeline.h) calls the same functions
// and passes each step's result to the next.
//
// A step throws std::invalid_argument on bad input (the caller maps it to exit code 2) and
// returns what it computed; the Finish functions decide the exit code (0 done, 1 rejected)
// and write the step's documents. Documents are held as their JSON text.

#include <optional>
#include <string>
#include <vector>

#include "omnitune/workflow/context.h"
#include "omnitune/ident/deadzone_json.h"
#include "omnitune/ident/models.h"
#include "omnitune/plant/robot.h"
#include "omnitune/evaluation/calibrate.h"
#include "omnitune/evaluation/physics_calibration.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/export.h"
#include "omnitune/evaluation/figures.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/evaluation/score.h"
#include "omnitune/tuning/tune.h"
#include "omnitune/evaluation/validation.h"

namespace omnitune::workflow {

// ---- ident ------------------------------------------------------------------------------

struct IdentStepOptions {
  std::string manifest;             ///< omnitune-dataset/1 manifest
  std::string dead_time = "fit";    ///< fit | zero
  std::string wheel_rule = "paper"; ///< paper | mean | median
  std::string body_rule = "paper";  ///< paper | mean | median
  std::string glitches = "auto";    ///< auto | conserve | reject
  double input_limit = 0.0;         ///< saturation check of the step input (0: none)
  std::string plots;                ///< folder for the overview pages of the segments ("" for none)
  bool plot_segments = false;       ///< also one page per segment (--plots-segments)
};

struct IdentStepResult {
  LoadedDataset data;
  ident::IdentReport report;
  std::string document;  ///< the omnitune-models/1 text (ident::ModelsJson)
  std::vector<evaluation::FigureFile> figures;  ///< the overview pages drawn (with plots)
};

/// Loads the dataset, fits every step, draws the plots when asked.
[[nodiscard]] IdentStepResult RunIdentStep(const IdentStepOptions& o, const GlobalOptions& g);
/// The models document with --json, else the segment table, on stdout.
void PrintIdent(const IdentStepResult& r, const GlobalOptions& g);
/// Exit 1 (nothing written) without a valid segment, else writes `output` and returns 0.
[[nodiscard]] int FinishIdent(const IdentStepResult& r, const std::string& manifest, const std::string& output,
                              const GlobalOptions& g);

// ---- deadzone ---------------------------------------------------------------------------

struct DeadzoneStepOptions {
  std::string manifest;  ///< dataset with kind: deadzone experiments ("" with a table only)
  std::string table;     ///< CSV of hand-read trials ("" for none)
  std::string plots;     ///< folder for one plot per trial ("" for none)
  ident::CompensationOptions compensation;
  ident::DeadzoneOptions analysis;
};

struct DeadzoneStepResult {
  ident::DeadzoneDocument document;
  std::string text;                   ///< the omnitune-deadzone/1 text (ident::DeadzoneJson)
  std::vector<std::string> failures;  ///< trials that gave no dead zone, with why
  std::size_t used = 0;               ///< dead zones in the statistics
  std::vector<evaluation::FigureFile> figures;
};

[[nodiscard]] DeadzoneStepResult RunDeadzoneStep(const DeadzoneStepOptions& o, const GlobalOptions& g);
/// Prints the tables (or the document with --json), then the verdict: exit 1 (nothing
/// written) with `strict` and a failed trial or without any trial, else writes `output`.
[[nodiscard]] int FinishDeadzone(const DeadzoneStepResult& r, bool strict, const std::string& output,
                                 const GlobalOptions& g);
/// The compensation as tune reads it from deadzone.json (`name`: the file it stands for).
[[nodiscard]] tuning::DeadzoneInput DeadzoneInputOf(const DeadzoneStepResult& r, const std::string& name);

// ---- tune -------------------------------------------------------------------------------

struct TuneStepOptions {
  std::string dataset;  ///< manifest to take the robot geometry from ("" for none)
  std::string plots;    ///< folder for margins.png ("" for none)
  std::string body_gain = "unit", poles = "table";
  std::string robot_kinematics = "omni3";
  std::vector<double> robot_distance, robot_diameter, robot_signs, robot_angles;
  bool force = false;          ///< write the configuration although the margins fail
  bool nominal_only = false;   ///< margins of the nominal models only
  bool wheel_period_given = false;  ///< --wheel-period given (else the models' sample period)
  bool v_max_given = false;  ///< --v-max given (else, for the wheel loops alone, the logs' supply voltage)
  tuning::TuneOptions opts;
};

struct TuneStepResult {
  tuning::TuneResult result;
  std::vector<evaluation::FigureFile> figures;
};
/// Throws std::invalid_argument for an infeasible request (nothing written).
[[nodiscard]] TuneStepResult RunTuneStep(const TuneStepOptions& o, const tuning::ModelsInput& models,
                                         const std::optional<tuning::DeadzoneInput>& deadzone,
                                         const GlobalOptions& g);
void PrintTune(const TuneStepResult& r, const TuneStepOptions& o, const GlobalOptions& g);
/// Writes the controller YAML to `output` when the margins pass (or with force); 0 or 1.
[[nodiscard]] int FinishTune(const TuneStepResult& r, const TuneStepOptions& o, const std::string& output,
                             const GlobalOptions& g);

// ---- validate, sweep --------------------------------------------------------------------

/// Options shared by validate, sweep and autotune.
struct RunOptions {
  std::string controller;  ///< the controller file (named in the documents)
  std::string robot, output, plant = "bullet", feedforward, plots;
  std::vector<std::string> trajectories = {"square", "square-th", "eight"};
  std::vector<double> speeds = {0.5, 0.75, 1.0};
  std::uint64_t seed = 1;
  int jobs = 0;
};

/// A controller, a robot and the cases to run.
struct Loaded {
  tuning::ControllerConfig config;
  plant::RobotDescription robot;
  std::vector<evaluation::ValidationCase> cases;
  evaluation::ValidationOptions options;
};
/// Reads o.controller and o.robot (the built-in robot when empty) and prepares the cases.
[[nodiscard]] Loaded LoadRuns(const RunOptions& o);
/// The cases of `o` for `config` on `robot`.
[[nodiscard]] Loaded PrepareRuns(const RunOptions& o, tuning::ControllerConfig config, plant::RobotDescription robot);

struct ValidateStepOptions : RunOptions {
  double max_distance = 0.25;
  double max_e_h = 0.0;
  std::string record;
  std::vector<int> windows;
  bool compare_paper = false;
  std::string paper_controller;
};
/// What validate checks of its cases before it reads a controller: the trajectory names, the
/// speeds, the horizon, the windows and each run's simulated time. `pipeline` calls it before its
/// first step, so that a bad --validate-args stops it before ident runs.
void CheckValidatePlan(const ValidateStepOptions& o, double horizon);

struct ValidateStepResult {
  std::vector<evaluation::ValidationResult> runs;
  std::vector<evaluation::ValidationResult> paper;  ///< with compare_paper: the authors' best per run
  std::vector<std::string> failures;            ///< failed acceptance checks
  double ours_sum = 0.0, paper_sum = 0.0;
  std::string document;  ///< omnitune-validation/1
  std::vector<evaluation::FigureFile> figures;
  [[nodiscard]] bool accepted() const { return failures.empty(); }
};
/// `horizon` as validate --horizon (0: the trajectories' own length).
[[nodiscard]] ValidateStepResult RunValidateStep(const ValidateStepOptions& o, Loaded l, double horizon,
                                                 const GlobalOptions& g);
/// Writes the document to o.output (when given), prints the tables, warnings and the verdict;
/// returns 0 when accepted, else 1.
[[nodiscard]] int FinishValidate(const ValidateStepResult& r, const ValidateStepOptions& o, const GlobalOptions& g);

struct SweepStepOptions : RunOptions {
  int m_min = 3, m_max = 22;
};
/// The best window of one case of a sweep (a row of the sweep document's `best`).
struct SweepBest {
  std::string trajectory;
  double speed = 0.0;        ///< [m/s]
  int M = 0;                 ///< [points]
  double time_window = 0.0;  ///< M x point spacing / speed [s]
  double e_h = 0.0;
};
struct SweepStepResult {
  std::vector<evaluation::ValidationResult> all;   ///< every case at every M
  std::vector<evaluation::ValidationResult> best;  ///< per case, the M of least e_h
  std::vector<SweepBest> best_windows;             ///< per case, its row of the document
  std::string document;  ///< omnitune-sweep/1
  std::vector<evaluation::FigureFile> figures;
};
[[nodiscard]] SweepStepResult RunSweepStep(const SweepStepOptions& o, const Loaded& l, const GlobalOptions& g);
/// Writes the document to o.output (when given) and prints the best windows; returns 0.
[[nodiscard]] int FinishSweep(const SweepStepResult& r, const SweepStepOptions& o, const GlobalOptions& g);

// ---- score, calibrate -------------------------------------------------------------------

struct ScoreStepResult {
  std::vector<evaluation::RecordedRun> runs;
  std::vector<evaluation::ScoredRun> scored;
  std::vector<evaluation::ScoreCurve> curves;  ///< e_h(M) per trajectory and speed
  /// Per pose axis with a closed-loop model and step models to compare: the comparison's note.
  std::vector<std::pair<std::string, std::string>> closed_loop_notes;
  std::string document;  ///< omnitune-score/1
  std::string tables;    ///< what score prints without --json
  std::vector<evaluation::FigureFile> figures;
};
/// The controller the dataset's trajectory runs were recorded with, from their logs' headers (the
/// 5DPO logger writes the pose loop's rate, body models and PD gains and the window M;
/// ident::ReadLoggedController), as an omnitune-controller/1 document for calibrate and predict:
/// the robot from the manifest, feed-forward `paper`, the window per speed from the runs; the
/// wheel PI (the paper's) and the dead-zone compensation (the authors' firmware's, V0 = 1.5 V,
/// Vd = 1.0 V) are not logged (a comment in the document says so).
/// Throws std::invalid_argument naming the run when a log has no header, the runs disagree, or
/// the manifest has no robot section.
[[nodiscard]] std::string RecordedControllerYaml(const std::string& dataset);

/// Scores the dataset's trajectory runs (`models` may be null); plots into `plots` when set.
[[nodiscard]] ScoreStepResult RunScoreStep(const std::string& dataset, const tuning::ModelsInput* models,
                                           bool drop_first_row, const std::string& plots, const GlobalOptions& g);
/// Writes the document to `output` (when given) and prints the tables (or the document with --json).
void FinishScore(const ScoreStepResult& r, const std::string& output, const GlobalOptions& g);

struct ReplayCli {
  std::string dataset, controller, robot, output, plant = "bullet", feedforward;
  std::uint64_t seed = 1;
  int jobs = 0;
};
struct CalibrateStepOptions : ReplayCli {
  std::string report;
  std::vector<std::string> fit = {"command_latency", "reference_lag"};
  int max_evaluations = 30;
  int max_iterations = 12;  ///< Levenberg-Marquardt iterations of the physics fit
  double max_latency = 0.3, max_lag = 0.5;
  /// Held-out folds of the loop fit: "none", "speed" (leave one speed out), "trajectory" (leave
  /// one trajectory out), "auto" (each of the two where the runs have more than one).
  std::string folds = "none";
};
/// One held-out fold: the loop fitted without the runs of one speed (or trajectory), and the
/// prediction of those runs by it.
struct CalibrationFold {
  std::string kind;      ///< "speed" or "trajectory"
  std::string held_out;  ///< "0.75 m/s", or the trajectory
  std::size_t train_runs = 0, test_runs = 0;
  plant::LoopParams loop;
  int evaluations = 0;
  std::string message;
  std::vector<evaluation::CurvePrediction> curves;  ///< of the held-out runs
};
struct CalibrateStepResult {
  /// The physics fitted on the step logs (when --fit names plant parameters), first.
  std::optional<evaluation::PhysicsCalibrationResult> physics;
  /// False when --fit names no loop parameter: `result` then holds the robot only.
  bool loop_fitted = true;
  evaluation::CalibrationResult result;
  std::vector<CalibrationFold> folds;
  std::vector<evaluation::CurvePrediction> before, after;
  std::string document;  ///< omnitune-calibration/1 (names o.output as the robot file)
  std::string robot_yaml;   ///< the calibrated omnitune-robot/1 text
};
[[nodiscard]] CalibrateStepResult RunCalibrateStep(const CalibrateStepOptions& o, const GlobalOptions& g);
/// Writes robot_yaml to `output` and the document to `report` (when given), prints the tables.
void FinishCalibrate(const CalibrateStepResult& r, const std::string& output, const std::string& report,
                     const GlobalOptions& g);

// ---- export -----------------------------------------------------------------------------

struct ExportStepOptions {
  std::string format;  ///< ros2 | ros1 | header | json
  std::string node = "omni_controller", prefix = "omnitune";
  std::optional<std::string> ros1_namespace;  ///< default: the node name (unless a wildcard)
  bool force = false;
  bool fixed_point = false;  ///< firmware: Q16.16 instead of float
  std::string source;  ///< the controller file named in the output
};
struct ExportStepResult {
  bool written = false;  ///< false: the margins fail and no force (exit 1)
  std::string text;      ///< a one-file format's text
  /// A folder format's files (name, text), e.g. the firmware sources.
  std::vector<std::pair<std::string, std::string>> files;
};
[[nodiscard]] ExportStepResult RunExportStep(const tuning::ControllerConfig& c, const ExportStepOptions& o,
                                             const GlobalOptions& g);

}  // namespace omnitune::workflow
