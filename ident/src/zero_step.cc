#include "omnitune/ident/zero_step.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "omnitune/common/statistics.h"

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using common::kZ95;

DeadZoneSummary Summary(const std::vector<const ZeroStepDeadZone*>& steps, std::size_t min_steps) {
  DeadZoneSummary d;
  std::vector<double> v;
  for (const auto* s : steps) {
    v.push_back(s->V_dz);
    (s->step.from_zero ? d.from_zero : d.to_zero) += 1;
  }
  const SummaryStatistics st = Summarise(v);
  d.n = st.n;
  d.mean = st.mean;
  d.median = st.median;
  d.std = st.std;
  d.min = st.min;
  d.max = st.max;
  d.mean_ci95 = {kNaN, kNaN};
  if (st.n >= min_steps && st.n >= 2) {
    // The spread of the steps (Student t), and the gain's uncertainty, which every step of a
    // motor shares and their spread therefore does not show: dV/dK = (|A| - V) / K.
    double common = 0.0;
    for (const auto* s : steps) common += (std::abs(s->step.level) - s->V_dz) / s->step.gain.K * s->step.gain.u;
    common /= static_cast<double>(steps.size());
    const double h = std::hypot(StudentT95(st.n - 1) * st.std / std::sqrt(static_cast<double>(st.n)), kZ95 * common);
    d.mean_ci95 = {st.mean - h, st.mean + h};
  }
  return d;
}

}  // namespace

double StudentT95(std::size_t dof) {
  // t_{0.975} for 1..30 degrees of freedom; beyond, the Cornish-Fisher expansion to 1/dof^2.
  static constexpr double kTable[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                      2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                      2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof == 0) throw std::invalid_argument("StudentT95: dof = 0: expected >= 1");
  if (dof <= 30) return kTable[dof - 1];
  const double z = kZ95;
  const double n = static_cast<double>(dof);
  return z + (z * z * z + z) / (4.0 * n) + (5.0 * std::pow(z, 5) + 16.0 * z * z * z + 3.0 * z) / (96.0 * n * n);
}

void StepDeadZoneOptions::Validate() const {
  if (min_steps < 2) {
    throw std::invalid_argument("StepDeadZoneOptions.min_steps = " + std::to_string(min_steps) + ": expected >= 2");
  }
}

StepDeadZoneReport EstimateStepDeadZone(const std::vector<ZeroStep>& steps, const StepDeadZoneOptions& options) {
  options.Validate();
  StepDeadZoneReport r;
  for (const ZeroStep& s : steps) {
    const MotorGain& g = s.gain;
    if (!(g.K > 0.0) || !std::isfinite(g.K) || !(g.u >= 0.0) || !std::isfinite(g.u)) {
      throw std::invalid_argument("EstimateStepDeadZone: segment " + std::to_string(s.segment) + " (" + s.motor +
                                  "): gain " + std::to_string(g.K) + " +/- " + std::to_string(g.u) +
                                  ": expected K finite and > 0, u finite and >= 0");
    }
    if (!std::isfinite(s.K_apparent) || !std::isfinite(s.level)) continue;
    ZeroStepDeadZone z;
    z.step = s;
    const double A = std::abs(s.level);
    const double ratio = s.K_apparent / g.K;
    z.V_dz = A * (1.0 - ratio);
    // dV = -A/K dKa + A Ka/K^2 dK.
    const double se = A / g.K * std::hypot(std::isfinite(s.K_apparent_se) ? s.K_apparent_se : 0.0, ratio * g.u);
    z.V_dz_ci95 = {z.V_dz - kZ95 * se, z.V_dz + kZ95 * se};
    r.steps.push_back(z);
  }
  std::map<std::string, std::vector<const ZeroStepDeadZone*>> by_motor, by_motion;
  std::vector<const ZeroStepDeadZone*> all;
  for (const auto& z : r.steps) {
    by_motor[z.step.motor].push_back(&z);
    if (!z.step.motion.empty()) by_motion[z.step.motion].push_back(&z);
    all.push_back(&z);
  }
  for (const auto& [motor, v] : by_motor) r.motors[motor] = Summary(v, options.min_steps);
  for (const auto& [motion, v] : by_motion) r.motions[motion] = Summary(v, options.min_steps);
  r.all = Summary(all, options.min_steps);
  return r;
}

}  // namespace omnitune::ident
