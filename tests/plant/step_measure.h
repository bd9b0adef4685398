#pragma once
// Model-free step measurements for the plant tests: final gain and 63 % rise time of a simulated
// step, read from the ground truth of an ExperimentLog (no first-order fit: identification is
// the ident module's job).

#include <cmath>
#include <functional>

#include "omnitune/plant/simulate.h"

namespace omnitune::plant::testing {

struct StepFigures {
  double y0 = 0.0;    ///< mean before the step
  double y1 = 0.0;    ///< mean at the end of the hold
  double gain = 0.0;  ///< (y1 - y0) / (u1 - u0)
  double tau = 0.0;   ///< time to 63.2 % of the change [s], linearly interpolated
};

/// The step of `signal` at sample `k_step` (u0 -> u1), averaging `avg` samples before it and at
/// the end of a hold of `hold` samples.
inline StepFigures MeasureStep(const std::function<double(std::size_t)>& signal, std::size_t k_step,
                               std::size_t hold, double u0, double u1, std::size_t avg = 20) {
  StepFigures f;
  for (std::size_t k = k_step - avg; k < k_step; ++k) f.y0 += signal(k);
  for (std::size_t k = k_step + hold - avg; k < k_step + hold; ++k) f.y1 += signal(k);
  f.y0 /= static_cast<double>(avg);
  f.y1 /= static_cast<double>(avg);
  f.gain = (f.y1 - f.y0) / (u1 - u0);
  const double target = f.y0 + 0.632 * (f.y1 - f.y0);
  const double dir = f.y1 > f.y0 ? 1.0 : -1.0;
  for (std::size_t k = k_step + 1; k < k_step + hold; ++k) {
    if (dir * (signal(k) - target) >= 0) {
      const double a = signal(k - 1), b = signal(k);
      const double frac = (target - a) / (b - a);
      f.tau = (static_cast<double>(k - 1 - k_step) + frac) * 0.01;
      break;
    }
  }
  return f;
}

inline double Component(const control::BodyVelocity& b, control::Axis m) {
  return m == control::Axis::kV ? b.v : m == control::Axis::kVn ? b.vn : b.w;
}

/// A closed-loop body reference step lo -> hi from a moving robot (the paper's wheel PI), measured
/// on the ground-truth body velocity of motion `m`.
inline StepFigures BodyStep(const RobotDescription& robot, control::Axis m, double lo, double hi) {
  PlannedExperiment e;
  e.kind = PlanKind::kBodyStep;
  e.motion = m;
  e.file = "x.csv";
  e.levels = {lo, hi};
  e.hold = 2.0;
  e.lead = 0.2;
  e.pi = PaperWheelPi();
  const ExperimentLog log = RunExperiment(robot, e, 1, 12);
  const auto k_step = static_cast<std::size_t>(std::lround((e.lead + e.hold) / robot.sample_period));
  return MeasureStep([&](std::size_t k) { return Component(log.true_velocity[k], m); }, k_step, 200,
                     lo, hi);
}

}  // namespace omnitune::plant::testing
