// omnitune calibrate / predict: the simulated closed loop against recorded trajectory runs.
#include <memory>

#include "common.h"
#include "options.h"
#include "omnitune/workflow/commands.h"

namespace omnitune::app {

void RegisterCalibrate(CLI::App& app, Registry& reg) {
  {
    auto* sub = app.add_subcommand(
        "calibrate", "Fit the simulated robot to recorded logs: its physics to step logs, its loop (latencies, reference lag) to trajectory runs");
    auto o = std::make_shared<CalibrateStepOptions>();
    AddReplayOptions(sub, *o);
    sub->add_option("-o,--output", o->output, "Calibrated robot description (omnitune-robot/1 YAML)")->required();
    sub->add_option("--report", o->report, "Calibration report (omnitune-calibration/1 JSON)");
    sub->add_option("--fit", o->fit,
                    "Parameters to fit: the loop's (command_latency, pose_latency, reference_lag; on the trajectory "
                    "runs) and the plant's (chassis_mass, yaw_inertia, motor_resistance, rotor_inertia, "
                    "viscous_friction, roller_friction, floor_friction; on the wheel and body step logs, first)")
        ->delimiter(',')
        ->capture_default_str();
    sub->add_option("--max-evaluations", o->max_evaluations, "Largest number of cost evaluations (each replays every run)")
        ->capture_default_str();
    sub->add_option("--max-iterations", o->max_iterations,
                    "Largest number of Levenberg-Marquardt iterations of the plant parameters")
        ->capture_default_str();
    sub->add_option("--folds", o->folds,
                    "Held-out folds of the loop fit: none, speed (leave one speed out), trajectory (leave one "
                    "trajectory out), auto (each where the runs have more than one)")
        ->capture_default_str();
    sub->add_option("--max-latency", o->max_latency, "Upper bound of the latencies [s]")->capture_default_str();
    sub->add_option("--max-reference-lag", o->max_lag, "Upper bound of the reference lag [s]")->capture_default_str();
    reg.Add(sub, [o, &reg]() -> int {
      const CalibrateStepResult r = RunCalibrateStep(*o, reg.global);
      FinishCalibrate(r, o->output, o->report, reg.global);
      return kExitOk;
    });
  }
  {
    auto* sub = app.add_subcommand(
        "predict", "Replay recorded trajectory runs in simulation and compare the e_h(M) curves with the real ones");
    auto o = std::make_shared<ReplayCli>();
    AddReplayOptions(sub, *o);
    sub->add_option("-o,--output", o->output, "Prediction report (omnitune-prediction/1 JSON)");
    reg.Add(sub, [o, &reg]() -> int { return RunPredict(*o, reg.global); });
  }
}

}  // namespace omnitune::app
