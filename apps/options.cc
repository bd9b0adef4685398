// The options of the steps, bound to CLI11 once: the subcommands and the pipeline's
// --tune-args and --validate-args parse the same definitions.
#include "options.h"

#include <cstdlib>
#include <string>

#include "omnitune/plant/plant.h"
#include "omnitune/trajectory/reference.h"

namespace omnitune::app {

CLI::Option* AddTuneOptions(CLI::App* sub, TuneStepOptions& o) {
  auto& t = o.opts;
  sub->add_option("--pi-speedup", t.pi.speedup, "Wheel PI: tau_cl = tau / speed-up")->capture_default_str();
  sub->add_option("--tau-cl", t.pi.tau_cl, "Wheel PI: closed-loop time constant [s] (overrides --pi-speedup)");
  t.settling_time_is_default = true;
  sub->add_option("--settling-time", t.pd.settling_time,
                  "Pose PD: settling time T_sett [s] (default 0.7, the paper's; a robot it does not suit gets the "
                  "feasible value nearest to it, with a note)")
      ->capture_default_str()
      ->each([&t](const std::string&) { t.settling_time_is_default = false; });
  sub->add_option("--body-gain", o.body_gain, "Pose PD body gain: unit (K = 1, the paper) or fitted (median K)")
      ->check(CLI::IsMember({"unit", "fitted"}))->capture_default_str();
  sub->add_option("--bessel-poles", o.poles, "Bessel poles: table (printed, 4 digits) or computed (polynomial)")
      ->check(CLI::IsMember({"table", "computed"}))->capture_default_str();
  sub->add_option("--time-window", t.time_window, "Feed-forward future window [s]")->capture_default_str();
  sub->add_option("--speeds", t.speeds, "Nominal speeds [m/s] for the table of window sizes M")->capture_default_str();
  sub->add_option("--point-spacing", t.point_spacing, "Trajectory point spacing at the nominal speed [m]")->capture_default_str();
  sub->add_option("--feedforward", t.feedforward_mode, "Feed-forward mode: full, velocity, none or paper")
      ->check(CLI::IsMember({"full", "velocity", "none", "paper"}))->capture_default_str();
  auto* wheel_period = sub->add_option("--wheel-period", t.wheel_period,
                                       "Wheel PI loop period [s] (default: the sample period of the wheel steps, "
                                       "else 0.01)");
  sub->add_option("--pose-period", t.pd.period, "Pose loop period [s]")->capture_default_str();
  sub->add_option("--v-max", t.v_max,
                  "Wheel voltage saturation [V] (default for the wheel loops alone: the supply voltage in the logs, "
                  "else 24)")
      ->capture_default_str()
      ->each([&o](const std::string&) { o.v_max_given = true; });
  sub->add_option("--max-ms", t.max_ms, "Largest acceptable peak sensitivity Ms")->capture_default_str();
  sub->add_flag("--nominal-only", o.nominal_only, "Check the margins of the nominal models only, not over the fitted spread");
  sub->add_flag("--force", o.force, "Write the configuration even when the margins fail (exit code stays 1)");
  sub->add_option("--plots", o.plots, "Folder for the Nyquist plots of the four loops with their margins (margins.png)");
  sub->add_option("--dataset", o.dataset, "Take the robot geometry from this manifest (omnitune-dataset/1)");
  sub->add_option("--robot-kinematics", o.robot_kinematics, "Robot kinematics: omni3 or omni")->capture_default_str();
  sub->add_option("--robot-wheel-distance", o.robot_distance, "Wheel distance l [m] (one value or one per wheel)");
  sub->add_option("--robot-wheel-diameter", o.robot_diameter, "Wheel diameter D [m] (one value or one per wheel)");
  sub->add_option("--robot-wheel-signs", o.robot_signs, "Measured wheel-speed signs (one value or one per wheel)");
  sub->add_option("--robot-wheel-angles", o.robot_angles, "Wheel mounting angles [deg] (kinematics omni)");
  return wheel_period;
}

void AddRunOptions(CLI::App* sub, RunOptions& o, bool with_files) {
  if (with_files) {
    sub->add_option("--controller", o.controller, "Controller configuration (omnitune-controller/1 YAML)")->required();
    sub->add_option("--robot", o.robot, "Robot description (omnitune-robot/1 YAML; default: the built-in 5DPO robot)");
  }
  sub->add_option("--trajectory", o.trajectories, "Reference trajectories: " + trajectory::ReferenceShapeChoices())
      ->delimiter(',')->capture_default_str();
  sub->add_option("--speeds", o.speeds, "Nominal speeds [m/s]")->delimiter(',')->capture_default_str();
  sub->add_option("--plant", o.plant, "Simulated plant")->check(CLI::IsMember(plant::PlantKindNames()))->capture_default_str();
  sub->add_option("--feedforward", o.feedforward, "Feed-forward mode (default: the configuration's)")
      ->check(CLI::IsMember({"full", "velocity", "none", "paper"}));
  sub->add_option("--seed", o.seed, "Seed of the plant's random draws")->capture_default_str();
  sub->add_option("-j,--jobs", o.jobs, "Parallel simulations (0: every core); results do not depend on it")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxJobs));
}

void AddValidateOptions(CLI::App* sub, ValidateStepOptions& o) {
  // A limit of the acceptance that no run can meet is a typo, not a failed validation (exit 2).
  const auto limit = [](bool zero_allowed) {
    return CLI::Validator(
        [zero_allowed](std::string& value) -> std::string {
          const double v = std::strtod(value.c_str(), nullptr);
          if (zero_allowed ? v >= 0.0 : v > 0.0) return "";
          return "found " + value + ", expected a number " + (zero_allowed ? ">= 0" : "> 0");
        },
        zero_allowed ? "NUMBER >= 0" : "NUMBER > 0");
  };
  sub->add_option("--max-distance-error", o.max_distance, "Acceptance: largest e_d,max [m] of any run")
      ->capture_default_str()->check(limit(false));
  sub->add_option("--max-e-h", o.max_e_h, "Acceptance: largest e_h of any run (0: not checked)")
      ->check(limit(true));
  sub->add_option("--record", o.record,
                  "Also write every run as a trajectory_run log (CSV) with a dataset.yaml into this folder");
  sub->add_option("--plots", o.plots,
                  "Folder for one figure per run: path against the reference, distance and heading errors over time "
                  "(validation_NN.png, NN as the table's rows)");
  sub->add_option("--windows", o.windows, "Run every case with each of these M (default: the configuration's M)")
      ->delimiter(',');
  sub->add_flag("--compare-paper", o.compare_paper,
                "Set the authors' controller beside every run: the same gains with the paper feed-forward at its best "
                "M (a sweep of M = 3..22 per case, 20 more runs each)");
  sub->add_option("--paper-controller", o.paper_controller,
                  "With --compare-paper: the gains of the authors' controller (default: the same --controller), e.g. "
                  "the untuned configuration before autotune");
}

void AddShardOptions(CLI::App* sub, ShardOptions& o) {
  sub->add_option("--shard", o.shard, "Run shard i of n (i/n, 0-based) and write a shard document for 'omnitune merge'");
  sub->add_option("--slurm", o.slurm,
                  "Write a Slurm job array (one task per shard) and a dependent merge job into this folder");
  sub->add_option("--shards", o.shards, "Number of shards (array tasks) with --slurm or --local-shards");
  sub->add_flag("--submit", o.submit, "With --slurm: submit the jobs with sbatch (otherwise print the commands)");
  sub->add_flag("--local-shards", o.local,
                "With --slurm: run the shards on this machine (every core), one after the other, then merge");
  sub->add_option("--slurm-cpus", o.slurm_cpus, "With --slurm: CPUs per array task (the shard's -j)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  sub->add_option("--sbatch-option", o.sbatch_options,
                  "With --slurm: an extra '#SBATCH --OPTION' line, e.g. partition=short or time=00:10:00 (repeatable)");
  sub->add_option("--slurm-prologue", o.prologue,
                  "With --slurm: a shell line run before each job's command, e.g. 'module load bullet' (repeatable)");
}

void AddMonteCarloOptions(CLI::App* sub, MonteCarloFlags& o) {
  sub->add_option("--samples", o.samples,
                  "Monte-Carlo: run N plants drawn from the identified spread (needs --models); sample i plays case "
                  "i mod (trajectories x speeds)");
  sub->add_option("--models", o.models, "With --samples: ident's models.json (K, tau, L spread)");
  sub->add_option("--deadzone", o.deadzone, "With --samples: deadzone.json (dead-zone spread)");
  sub->add_option("--floor-friction-spread", o.floor_friction_spread,
                  "With --samples: relative std of the floor friction (log-normal)")
      ->capture_default_str();
  sub->add_option("--loop-spread", o.loop_spread,
                  "With --samples: relative std of each loop latency and of the reference lag (log-normal)")
      ->capture_default_str();
  sub->add_option("--horizon", o.horizon, "Play only the first S seconds of each trajectory [s] (0: all)")
      ->capture_default_str();
  sub->add_option("--min-pass-share", o.min_pass_share,
                  "With --samples: acceptance, the smallest share of runs that pass, in [0, 1]")
      ->capture_default_str();
  sub->add_option("--keep-worst", o.keep_worst, "With --samples: worst runs kept for replay")->capture_default_str();
  sub->add_option("--replay", o.replay, "With --samples: run sample I alone (a worst run's replay)");
  sub->add_option("--write-robot", o.write_robot, "With --replay: write the drawn robot description (YAML)");
  AddShardOptions(sub, o.shard);
}

void AddReplayOptions(CLI::App* sub, ReplayCli& o) {
  sub->add_option("dataset", o.dataset, "Dataset manifest with trajectory_run experiments")->required();
  sub->add_option("--controller", o.controller, "The controller the runs were recorded with (omnitune-controller/1)")
      ->required();
  sub->add_option("--robot", o.robot, "Robot description (omnitune-robot/1; default: the built-in 5DPO robot)");
  sub->add_option("--plant", o.plant, "Simulated plant")->check(CLI::IsMember(plant::PlantKindNames()))->capture_default_str();
  sub->add_option("--feedforward", o.feedforward, "Feed-forward the runs used (default: the configuration's mode)")
      ->check(CLI::IsMember({"full", "velocity", "none", "paper"}));
  sub->add_option("--seed", o.seed, "Seed of the plant's random draws")->capture_default_str();
  sub->add_option("-j,--jobs", o.jobs, "Parallel simulations (0: every core)")->capture_default_str()->check(CLI::Range(0, kMaxJobs));
}

}  // namespace omnitune::app
