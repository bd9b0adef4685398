#pragma once
/// The experiment plan (`format: omnitune-plan/1`, YAML): which simulated experiments to record
/// and how (see docs/plant.md). Three kinds, named like the dataset manifest's experiments:
///
/// - wheel_step: open-loop wheel voltage steps. The voltages follow the wheel-speed pattern of
///   the motion (v, vn or w; control/kinematics.h), scaled so the most loaded wheel gets the
///   level [V]; the log holds 0 V for `lead` s, then each level for `hold` s (the list repeated
///   `cycles` times), then 0 V for `lead` s. Steps therefore go between non-zero levels.
/// - body_step: closed-loop body-velocity reference steps: the reference of the motion
///   [m/s or rad/s] takes each level in turn; the wheel PI with dead-zone compensation
///   (control/wheel_pi.h) runs at the encoder sample period on the wheel-speed references
///   of eq. 3-4.
/// - deadzone: open-loop voltage staircase: levels start, start + step, ... up to stop [V], each
///   held `hold` s and followed by `rest` s at 0 V.
/// `repeat: n` records n trials of an experiment (file names with "{n}" -> 1..n), each with its
/// own seed (friction spread, encoder glitches).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "omnitune/control/axis.h"
#include "omnitune/control/wheel_pi.h"

namespace omnitune::plant {

enum class PlanKind { kWheelStep, kBodyStep, kDeadzone };

[[nodiscard]] const char* ToString(PlanKind kind) noexcept;

struct PlannedExperiment {
  PlanKind kind = PlanKind::kWheelStep;
  control::Axis motion = control::Axis::kV;
  std::string file;            ///< log path relative to the output folder (with "{n}" if repeated)
  int repeat = 1;              ///< trials, >= 1
  std::vector<double> levels;  ///< wheel_step [V] / body_step [m/s or rad/s], non-empty
  double hold = 2.0;           ///< [s] per level, > 0
  int cycles = 1;              ///< repetitions of the level list, >= 1
  double lead = 1.0;           ///< [s] at rest before and after, >= 0
  double start = 0.5;          ///< deadzone first level [V], > 0
  double step = 0.1;           ///< deadzone increment [V], > 0
  double stop = 4.0;           ///< deadzone last level [V], >= start
  double rest = 1.0;           ///< deadzone [s] at 0 V after each level, >= 0
  control::WheelPiParams pi;   ///< body_step wheel PI (defaults: the paper's gains)
  /// Set in code only (the replay of a recorded step, evaluation/physics_calibration.h): the level
  /// of every sample, replacing levels, hold, cycles and lead (no closing 0 V sample either).
  std::vector<double> schedule;
  std::string where;           ///< "plan.yaml:12:5" for messages

  /// The file name of trial n (1-based).
  [[nodiscard]] std::string FileOf(int n) const;
  /// Simulated duration [s].
  [[nodiscard]] double Duration() const;
};

struct Plan {
  std::string path;
  std::string name;
  std::uint64_t seed = 1;
  std::vector<PlannedExperiment> experiments;

  /// Throws std::invalid_argument naming the experiment, key and constraint.
  void Validate() const;
};

/// The paper's wheel PI: Kc = 0.547957, Ti = 0.208736 s, T = 0.01 s, 24 V, V0 = 1.3030 V,
/// Vd = 0.5212 V, conditional anti-windup, integrator reset on a zero reference.
[[nodiscard]] control::WheelPiParams PaperWheelPi();

/// Reads and validates a plan. Throws std::invalid_argument "file:line:col: key: what,
/// expected ..." on unknown or missing keys, bad types or values.
[[nodiscard]] Plan LoadPlan(const std::string& path);

/// Parses a plan held in memory exactly as LoadPlan does after reading the file; `path` names
/// it in messages.
[[nodiscard]] Plan ParsePlan(std::string_view text, const std::string& path);

}  // namespace omnitune::plant
