#include "omnitune/evaluation/physics_calibration.h"

#include <ceres/tiny_solver.h>
#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "omnitune/common/parallel.h"
#include "omnitune/control/kinematics.h"
#include "omnitune/plant/plan.h"
#include "omnitune/plant/simulate.h"
#include "fit_support.h"
#include "omnitune/common/statistics.h"
#include "short_number.h"

namespace omnitune::evaluation {

const char* ToString(PlantParameter p) noexcept {
  switch (p) {
    case PlantParameter::kChassisMass: return "chassis_mass";
    case PlantParameter::kYawInertia: return "yaw_inertia";
    case PlantParameter::kMotorResistance: return "motor_resistance";
    case PlantParameter::kRotorInertia: return "rotor_inertia";
    case PlantParameter::kViscousFriction: return "viscous_friction";
    case PlantParameter::kMotorFriction: return "motor_friction";
    case PlantParameter::kRollerFriction: return "roller_friction";
    case PlantParameter::kFloorFriction: return "floor_friction";
  }
  return "?";
}

const char* UnitOf(PlantParameter p) noexcept {
  switch (p) {
    case PlantParameter::kChassisMass: return "kg";
    case PlantParameter::kYawInertia: return "kg m^2";
    case PlantParameter::kMotorResistance: return "ohm";
    case PlantParameter::kRotorInertia: return "kg m^2";
    case PlantParameter::kViscousFriction: return "N m s/rad";
    case PlantParameter::kMotorFriction: return "N m";
    case PlantParameter::kRollerFriction:
    case PlantParameter::kFloorFriction: return "-";
  }
  return "?";
}

std::optional<PlantParameter> ParsePlantParameter(const std::string& name) noexcept {
  for (PlantParameter p : kAllPlantParameters) {
    if (name == ToString(p)) return p;
  }
  return std::nullopt;
}

double PlantValue(const plant::RobotDescription& robot, PlantParameter p) {
  switch (p) {
    case PlantParameter::kChassisMass: return robot.chassis_mass;
    case PlantParameter::kYawInertia: return robot.chassis_yaw_inertia;
    case PlantParameter::kMotorResistance: return robot.motor.resistance;
    case PlantParameter::kRotorInertia: return robot.motor.rotor_inertia;
    case PlantParameter::kViscousFriction: return robot.motor.viscous_friction;
    case PlantParameter::kMotorFriction: return robot.motor.coulomb_friction;
    case PlantParameter::kRollerFriction: return robot.roller_friction;
    case PlantParameter::kFloorFriction: return robot.floor_friction;
  }
  return 0.0;
}

void SetPlantValue(plant::RobotDescription& robot, PlantParameter p, double value) {
  switch (p) {
    case PlantParameter::kChassisMass: robot.chassis_mass = value; return;
    case PlantParameter::kYawInertia: robot.chassis_yaw_inertia = value; return;
    case PlantParameter::kMotorResistance: robot.motor.resistance = value; return;
    case PlantParameter::kRotorInertia: robot.motor.rotor_inertia = value; return;
    case PlantParameter::kViscousFriction: robot.motor.viscous_friction = value; return;
    case PlantParameter::kMotorFriction: {
      const double c = robot.motor.coulomb_friction;
      const double ratio = c > 0.0 ? robot.motor.static_friction / c : 1.0;
      robot.motor.coulomb_friction = value;
      robot.motor.static_friction = value * ratio;
      return;
    }
    case PlantParameter::kRollerFriction: {
      // The breakaway keeps its ratio to the sliding friction, as kMotorFriction.
      const double c = robot.roller_friction;
      const double ratio = c > 0.0 ? robot.roller_static_friction / c : 1.0;
      robot.roller_friction = value;
      robot.roller_static_friction = value * ratio;
      return;
    }
    case PlantParameter::kFloorFriction: robot.floor_friction = value; return;
  }
}

void PhysicsCalibrationOptions::Validate() const {
  fit_support::RequireDistinct(parameters, "calibrate: no plant parameter to fit");
  if (max_iterations < 1 || max_iterations > 1000) {
    throw std::invalid_argument("calibrate: max_iterations = " + std::to_string(max_iterations) +
                                ", expected in [1, 1000]");
  }
  if (!(relative_step > 0.0 && relative_step <= 0.5)) {
    throw std::invalid_argument("calibrate: relative_step = " + ShortNumber(relative_step) + ", expected in (0, 0.5]");
  }
  pi.Validate();
  ident.Validate();
}

namespace {

[[noreturn]] void Unreplayable(const ident::ExperimentSpec& x, const std::string& why) {
  throw std::invalid_argument(x.where + ": " + x.path + ": cannot replay this step log: " + why);
}

// What a replay runs: the experiment with the log's inputs over the span that moves
// [begin, end), and the wheel of every input (wheel step) or body_velocity channel (body step).
struct ReplayPlan {
  plant::PlannedExperiment experiment;
  std::vector<int> wheel_of;
  std::size_t begin = 0, end = 0;
};

// Every check of ReplayStepLog, before any simulation (throws std::invalid_argument naming the file).
ReplayPlan PlanReplay(const ident::Dataset& dataset, const ident::ExperimentSpec& x, const ident::TimeSeries& real,
                      const plant::RobotDescription& robot, const control::WheelPiParams& pi) {
  if (x.kind != ident::ExperimentKind::kWheelStep && x.kind != ident::ExperimentKind::kBodyStep) {
    Unreplayable(x, "only wheel_step and body_step experiments are replayed");
  }
  if (!x.has_motion) Unreplayable(x, "a wheel step without `motion` has no voltage pattern to replay");
  const double T = robot.sample_period;
  const double period = real.MedianPeriod();
  if (!(std::abs(period - T) <= 0.05 * T)) {
    Unreplayable(x, "the log is sampled every " + ShortNumber(period) + " s, the robot's wheel loop every " +
                        ShortNumber(T) + " s (encoder.sample_period)");
  }
  const std::size_t rows = real.size();
  const int n = static_cast<int>(robot.wheels.size());
  const control::WheelVector pattern = plant::MotionPattern(robot, x.motion);

  ReplayPlan plan;
  plant::PlannedExperiment& e = plan.experiment;
  e.kind = x.kind == ident::ExperimentKind::kBodyStep ? plant::PlanKind::kBodyStep : plant::PlanKind::kWheelStep;
  e.motion = x.motion;
  e.file = x.file;
  e.levels = {0.0};
  e.hold = T;
  e.lead = 0.0;
  e.pi = pi;
  e.pi.period = T;
  e.schedule.resize(rows);

  std::vector<int>& wheel_of = plan.wheel_of;
  if (e.kind == plant::PlanKind::kWheelStep) {
    if (x.input.size() != x.output.size()) {
      Unreplayable(x, fmt::format("{} inputs for {} outputs, expected one voltage per wheel speed", x.input.size(),
                                  x.output.size()));
    }
    if (static_cast<int>(x.input.size()) == n) {
      for (int i = 0; i < n; ++i) wheel_of.push_back(i);
    } else {
      for (int i = 0; i < n; ++i) {
        if (pattern[i] != 0.0) wheel_of.push_back(i);
      }
      if (wheel_of.size() != x.input.size()) {
        Unreplayable(x, fmt::format("{} voltage channels, expected one per wheel ({}) or one per wheel the motion "
                                    "drives ({})",
                                    x.input.size(), n, wheel_of.size()));
      }
    }
    std::vector<const std::vector<double>*> volts;
    for (const auto& name : x.input) volts.push_back(&real.Channel(name));
    double den = 0.0;
    for (int w : wheel_of) den += pattern[w] * pattern[w];
    double misfit = 0.0, total = 0.0;
    for (std::size_t k = 0; k < rows; ++k) {
      double num = 0.0;
      for (std::size_t j = 0; j < wheel_of.size(); ++j) num += pattern[wheel_of[j]] * (*volts[j])[k];
      const double level = num / den;
      if (!std::isfinite(level)) Unreplayable(x, fmt::format("a voltage is not a number at t = {} s", real.time()[k]));
      e.schedule[k] = level;
      for (std::size_t j = 0; j < wheel_of.size(); ++j) {
        const double r = (*volts[j])[k] - pattern[wheel_of[j]] * level;
        misfit += r * r;
        total += (*volts[j])[k] * (*volts[j])[k];
      }
    }
    if (misfit > 0.01 * total) {
      Unreplayable(x, fmt::format("its voltages do not follow the wheel pattern of motion {} (the pattern leaves {:.0f} "
                                  "% of them unexplained)",
                                  control::AxisName(x.motion), 100.0 * std::sqrt(misfit / total)));
    }
  } else {
    if (x.input.size() != 1) Unreplayable(x, "a body step has one reference channel as its input");
    if (static_cast<int>(x.body_velocity.size()) != n) {
      Unreplayable(x, fmt::format("{} body_velocity channels for a robot with {} wheels", x.body_velocity.size(), n));
    }
    if (!dataset.robot) Unreplayable(x, "the dataset has no robot section to compute the body velocity");
    const std::vector<double>& ref = real.Channel(x.input[0]);
    for (std::size_t k = 0; k < rows; ++k) {
      if (!std::isfinite(ref[k])) Unreplayable(x, fmt::format("the reference is not a number at t = {} s", real.time()[k]));
      e.schedule[k] = ref[k];
    }
    for (int i = 0; i < n; ++i) wheel_of.push_back(i);
  }

  // Only the span that moves is simulated: from 1 s before the first non-zero input to 3 s after
  // the last (the robot rests outside it, and logs hold long idle stretches: 20 minutes in one of
  // the 5DPO body-step logs).
  std::size_t first = rows, last = 0;
  for (std::size_t k = 0; k < rows; ++k) {
    if (e.schedule[k] != 0.0) {
      first = std::min(first, k);
      last = k;
    }
  }
  if (first == rows) Unreplayable(x, "its input is zero throughout");
  const auto pad = [T](double seconds) { return static_cast<std::size_t>(std::lround(seconds / T)); };
  plan.begin = first > pad(1.0) ? first - pad(1.0) : 0;
  plan.end = std::min(rows, last + pad(3.0) + 1);
  e.schedule = std::vector<double>(e.schedule.begin() + static_cast<std::ptrdiff_t>(plan.begin),
                                   e.schedule.begin() + static_cast<std::ptrdiff_t>(plan.end));
  return plan;
}

}  // namespace

ident::TimeSeries ReplayStepLog(const ident::Dataset& dataset, const ident::ExperimentSpec& x,
                                const ident::TimeSeries& real, const plant::RobotDescription& robot,
                                const control::WheelPiParams& pi, plant::PlantKind kind, std::uint64_t seed) {
  const ReplayPlan plan = PlanReplay(dataset, x, real, robot, pi);
  const plant::PlannedExperiment& e = plan.experiment;
  const std::vector<int>& wheel_of = plan.wheel_of;
  const std::size_t rows = real.size(), begin = plan.begin, end = plan.end;
  const int n = static_cast<int>(robot.wheels.size());
  const double T = robot.sample_period;
  const plant::ExperimentLog log = plant::RunExperiment(robot, e, 1, seed, kind);
  ident::TimeSeries out(real.source() + " (replayed)");
  out.set_time(real.time());
  for (const auto& name : x.input) out.SetChannel(name, real.Channel(name));
  const double to_speed = 2.0 * control::kPi / robot.TicksPerWheelRev() / T;  // rad/s per tick
  const std::vector<std::string>& speed_channels =
      e.kind == plant::PlanKind::kWheelStep ? x.output : x.body_velocity;
  std::vector<std::vector<double>> speeds(speed_channels.size(), std::vector<double>(rows, 0.0));
  for (std::size_t j = 0; j < speed_channels.size(); ++j) {
    for (std::size_t k = begin; k < end; ++k) {
      speeds[j][k] = static_cast<double>(log.counts[k - begin][static_cast<std::size_t>(wheel_of[j])]) * to_speed;
    }
  }
  if (e.kind == plant::PlanKind::kBodyStep) {
    const control::OmniKinematics kin(dataset.robot->KinematicsParams());
    std::vector<std::vector<double>> body(3, std::vector<double>(rows));
    control::WheelVector w(n);
    for (std::size_t k = 0; k < rows; ++k) {
      for (int i = 0; i < n; ++i) w[i] = speeds[static_cast<std::size_t>(i)][k];
      const control::BodyVelocity b = kin.BodyFromWheels(w);
      body[0][k] = b.v;
      body[1][k] = b.vn;
      body[2][k] = b.w;
    }
    for (int a = 0; a < 3; ++a) out.SetChannel(control::kAxisNames[a], std::move(body[static_cast<std::size_t>(a)]));
  }
  for (std::size_t j = 0; j < speed_channels.size(); ++j) out.SetChannel(speed_channels[j], std::move(speeds[j]));
  return out;
}

namespace {

struct Target {
  std::size_t experiment = 0;  // index in the sub-dataset
  std::string output;
  double t_step = 0.0, lag = 0.0, K = 0.0, s_lag = 0.0, s_K = 0.0;
  double y_before = 0.0, y_after = 0.0;  // the fitted output levels around the step
};

// A replayed step: its response time, gain and output levels (NaN: no step fitted there).
struct ReplayFit {
  double lag = std::nan(""), K = std::nan(""), y_before = std::nan(""), y_after = std::nan("");
};

double LevelAfter(const ident::SegmentReport& s) {
  return s.fit.y0 + s.fit.model.K * (s.segment.u_after - s.segment.u_before);
}

double Lag(const ident::StepFitResult& f) { return f.model.tau + f.model.L; }

double RelativeSigma(double value, const std::array<double, 2>& ci) {
  const double half = 0.5 * std::abs(ci[1] - ci[0]);
  const double s = std::isfinite(half) && value > 0.0 ? half / 1.96 / value : 1.0;
  return std::max(s, kMinRelativeSigma);
}

// The sub-dataset's replayable step experiments, their real logs and the real targets.
struct Problem {
  ident::Dataset dataset;
  std::vector<ident::TimeSeries> real;
  std::vector<std::size_t> index;  // in the original dataset
  std::vector<Target> targets;
  const PhysicsCalibrationOptions* options = nullptr;
  plant::RobotDescription base;

  std::size_t residuals() const { return 2 * targets.size(); }

  // The step fits of every target on `robot`: (lag, K), NaN when no valid replay step matches.
  // The logs are replayed on `threads` workers (each replay has its own seed, so the result does
  // not depend on them).
  std::vector<ReplayFit> Replay(const plant::RobotDescription& robot, int threads) const {
    std::vector<ident::TimeSeries> sim(real.size());
    common::ParallelFor(real.size(), threads, [&](std::size_t i) {
      sim[i] = ReplayStepLog(dataset, dataset.experiments[i], real[i], robot, options->pi, options->plant,
                             options->seed + i);
    });
    ident::IdentOptions io = options->ident;
    io.threads = threads;
    const ident::IdentReport report = ident::Identify(dataset, sim, io);
    std::vector<ReplayFit> out(targets.size());
    for (std::size_t t = 0; t < targets.size(); ++t) {
      const Target& g = targets[t];
      double best = 2.5 * robot.sample_period;
      for (const auto& s : report.segments) {
        // The replay's own fit quality does not matter (a simulation is cleaner than the real log,
        // so its holds' noise floor is lower): a step of the same kind with a fitted model counts.
        if (s.experiment != g.experiment || s.output != g.output || !s.segment.valid) continue;
        if (!(std::isfinite(s.fit.model.tau) && std::isfinite(s.fit.model.K) && s.fit.model.tau > 0.0)) continue;
        const double d = std::abs(s.segment.t_step - g.t_step);
        if (d <= best) {
          best = d;
          out[t] = {Lag(s.fit), std::abs(s.fit.model.K), s.fit.y0, LevelAfter(s)};
        }
      }
    }
    return out;
  }

  void Residuals(const std::vector<ReplayFit>& fits, double* r) const {
    for (std::size_t t = 0; t < targets.size(); ++t) {
      const Target& g = targets[t];
      const double lag = fits[t].lag, K = fits[t].K;
      // A step the replay does not reproduce counts as a factor e off on both.
      r[2 * t] = Robust(std::isfinite(lag) && lag > 0.0 ? std::log(lag / g.lag) / g.s_lag : 1.0 / g.s_lag);
      r[2 * t + 1] = Robust(std::isfinite(K) && K > 0.0 ? std::log(K / g.K) / g.s_K : 1.0 / g.s_K);
    }
  }

  // The Cauchy loss through its residual: r' = sign(r) c sqrt(ln(1 + (r / c)^2)), so that
  // sum r'^2 = sum c^2 ln(1 + (r / c)^2): a real step that no plant reproduces (a 0.43 s response
  // among 0.1 s ones in the 5DPO logs) weighs like a few standard errors, not like a hundred.
  static double Robust(double r) {
    const double c = kCauchyScale;
    return std::copysign(c * std::sqrt(std::log1p((r / c) * (r / c))), r);
  }
};

// Residuals and forward-difference Jacobian of the free parameters (log scale), all replays in
// parallel.
struct Evaluator {
  const Problem& problem;
  std::vector<PlantParameter> free;
  std::vector<double> free_base;  // base values of the free parameters
  int threads = 0;
  double step = 0.05;
  std::function<void(int, double)> progress;
  mutable int replays = 0;

  plant::RobotDescription RobotAt(const Eigen::VectorXd& x) const {
    plant::RobotDescription r = problem.base;
    const double lim = std::log(kMaxPlantFactor);
    for (std::size_t k = 0; k < free.size(); ++k) {
      SetPlantValue(r, free[k], free_base[k] * std::exp(std::clamp(x[static_cast<Eigen::Index>(k)], -lim, lim)));
    }
    return r;
  }

  // Column 0: the residuals at x; column k + 1: at x + step e_k.
  Eigen::MatrixXd Evaluate(const Eigen::VectorXd& x, bool jacobian) const {
    const std::size_t p = free.size();
    const std::size_t points = jacobian ? p + 1 : 1;
    std::vector<Eigen::VectorXd> out(points, Eigen::VectorXd(static_cast<Eigen::Index>(problem.residuals())));
    common::ParallelFor(points, threads, [&](std::size_t j) {
      Eigen::VectorXd xj = x;
      if (j > 0) xj[static_cast<Eigen::Index>(j - 1)] += step;
      plant::RobotDescription robot = RobotAt(xj);
      std::vector<ReplayFit> fits;
      try {
        robot.Validate();
        // One point (a trial step) replays its logs in parallel; a Jacobian's points run side by side.
        fits = problem.Replay(robot, points == 1 ? threads : 1);
      } catch (const std::invalid_argument&) {
        // A robot the plant refuses (a physics step too long for the wheel's time constant):
        // every step unreproduced.
        fits.assign(problem.targets.size(), ReplayFit{});
      }
      problem.Residuals(fits, out[j].data());
    });
    replays += static_cast<int>(points);
    if (progress) progress(replays, out[0].squaredNorm() / static_cast<double>(out[0].size()));
    Eigen::MatrixXd m(static_cast<Eigen::Index>(problem.residuals()), static_cast<Eigen::Index>(points));
    for (std::size_t j = 0; j < points; ++j) m.col(static_cast<Eigen::Index>(j)) = out[j];
    return m;
  }

  static Eigen::MatrixXd Jacobian(const Eigen::MatrixXd& m, double step) {
    Eigen::MatrixXd J(m.rows(), m.cols() - 1);
    for (Eigen::Index k = 0; k + 1 < m.cols(); ++k) J.col(k) = (m.col(k + 1) - m.col(0)) / step;
    return J;
  }
};

// The functor TinySolver minimises.
struct LmFunction {
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = Eigen::Dynamic };
  const Evaluator* ev = nullptr;
  int NumResiduals() const { return static_cast<int>(ev->problem.residuals()); }
  int NumParameters() const { return static_cast<int>(ev->free.size()); }
  bool operator()(const double* x, double* residuals, double* jacobian) const {
    const Eigen::Map<const Eigen::VectorXd> xv(x, NumParameters());
    const Eigen::MatrixXd m = ev->Evaluate(xv, jacobian != nullptr);
    Eigen::Map<Eigen::VectorXd>(residuals, NumResiduals()) = m.col(0);
    if (jacobian) {
      Eigen::Map<Eigen::MatrixXd>(jacobian, NumResiduals(), NumParameters()) = Evaluator::Jacobian(m, ev->step);
    }
    return true;
  }
};

std::string StatusText(ceres::TinySolver<LmFunction>::Status status, int iterations, int max_iterations) {
  using S = ceres::TinySolver<LmFunction>;
  switch (status) {
    case S::GRADIENT_TOO_SMALL: return "converged: the gradient vanished";
    case S::RELATIVE_STEP_SIZE_TOO_SMALL: return "converged: the last step moved the parameters by less than 1 %";
    case S::COST_TOO_SMALL: return "converged: the cost reached zero";
    case S::COST_CHANGE_TOO_SMALL: return "converged: the last step changed the cost by less than 0.1 % of its starting value";
    case S::HIT_MAX_ITERATIONS:
      return fmt::format("not converged: stopped at the iteration limit ({} of {})", iterations, max_iterations);
  }
  return "stopped";
}

}  // namespace

PhysicsCalibrationResult CalibratePhysics(const ident::Dataset& dataset, const std::vector<ident::TimeSeries>& logs,
                                          const plant::RobotDescription& base,
                                          const PhysicsCalibrationOptions& options) {
  options.Validate();
  base.Validate();
  if (logs.size() != dataset.experiments.size()) {
    throw std::invalid_argument("calibrate: " + std::to_string(logs.size()) + " logs for " +
                                std::to_string(dataset.experiments.size()) + " experiments");
  }
  PhysicsCalibrationResult result;
  Problem problem;
  problem.options = &options;
  problem.base = base;
  problem.dataset = dataset;
  problem.dataset.experiments.clear();
  for (std::size_t i = 0; i < dataset.experiments.size(); ++i) {
    const ident::ExperimentSpec& x = dataset.experiments[i];
    if (x.kind != ident::ExperimentKind::kWheelStep && x.kind != ident::ExperimentKind::kBodyStep) continue;
    try {
      (void)PlanReplay(dataset, x, logs[i], base, options.pi);
    } catch (const std::invalid_argument& e) {
      result.notes.push_back(std::string(e.what()) + "; left out of the physics fit");
      continue;
    }
    problem.dataset.experiments.push_back(x);
    problem.real.push_back(logs[i]);
    problem.index.push_back(i);
  }
  if (problem.real.empty()) {
    throw std::invalid_argument(
        "calibrate: the plant parameters are fitted on wheel_step and body_step experiments, and " + dataset.path +
        " has none that can be replayed" + (result.notes.empty() ? std::string() : " (" + result.notes.front() + ")"));
  }
  ident::IdentOptions io = options.ident;
  io.threads = options.threads;
  const ident::IdentReport real = ident::Identify(problem.dataset, problem.real, io);
  for (const auto& s : real.segments) {
    if (!s.valid) continue;
    const double lag = Lag(s.fit);
    const double K = std::abs(s.fit.model.K);
    if (!(lag > 0.0 && K > 0.0)) continue;
    Target g;
    g.experiment = s.experiment;
    g.output = s.output;
    g.t_step = s.segment.t_step;
    g.lag = lag;
    g.K = K;
    // The lag's interval: tau's and L's half-widths added (they trade against each other, so
    // this errs on the wide side).
    std::array<double, 2> lag_ci = {s.fit.tau_ci95[0] + s.fit.L_ci95[0], s.fit.tau_ci95[1] + s.fit.L_ci95[1]};
    g.s_lag = RelativeSigma(lag, lag_ci);
    g.s_K = RelativeSigma(K, s.fit.K_ci95);
    g.y_before = s.fit.y0;
    g.y_after = LevelAfter(s);
    problem.targets.push_back(g);
  }
  // Steps the base robot's replay stalls on (its wheels stand still at a level where the real ones
  // turn, or the reverse) tell the dead zone, not the dynamics: the dry friction there is a cliff
  // that a local fit cannot cross, and the gain of a step from a stalled level is meaningless.
  // The base replay's fits of the steps kept are the "before" of the result.
  std::vector<ReplayFit> before;
  {
    const std::vector<ReplayFit> at_base = problem.Replay(base, options.threads);
    result.replays += 1;
    std::vector<Target> kept;
    std::size_t stalled = 0;
    std::string example;
    for (std::size_t t = 0; t < problem.targets.size(); ++t) {
      const Target& g = problem.targets[t];
      const ReplayFit& f = at_base[t];
      auto stalls = [](double sim, double rec, double scale) {
        return std::abs(rec) > 0.2 * scale && !(std::abs(sim) > 0.5 * std::abs(rec));
      };
      const double scale = std::abs(g.y_after - g.y_before);
      const bool bad = !std::isfinite(f.y_before) || stalls(f.y_before, g.y_before, scale) ||
                       stalls(f.y_after, g.y_after, scale) || stalls(g.y_before, f.y_before, scale) ||
                       stalls(g.y_after, f.y_after, scale);
      if (!bad) {
        kept.push_back(g);
        before.push_back(f);
        continue;
      }
      ++stalled;
      if (example.empty()) {
        example = fmt::format("{} {} at {:.2f} s: real levels {:.3g} -> {:.3g}, replayed {:.3g} -> {:.3g}",
                              problem.dataset.experiments[g.experiment].file, g.output, g.t_step, g.y_before,
                              g.y_after, f.y_before, f.y_after);
      }
    }
    if (stalled > 0) {
      result.notes.push_back(fmt::format(
          "{} of {} steps left out: the replay on the base robot stands still on one side of them where the real "
          "one moves, or the reverse (its dry friction, the dead zone, differs from the real robot's on that floor; "
          "see omnitune deadzone), e.g. {}",
          stalled, problem.targets.size(), example));
    }
    problem.targets = std::move(kept);
  }
  if (problem.targets.size() < 2) {
    throw std::invalid_argument("calibrate: the step experiments of " + dataset.path + " give " +
                                std::to_string(problem.targets.size()) +
                                " valid step fit(s); the plant parameters need at least 2 (see omnitune ident)");
  }

  Evaluator ev{problem, options.parameters, {}, options.threads, options.relative_step, options.progress};
  for (PlantParameter p : options.parameters) {
    const double v = PlantValue(base, p);
    if (!(v > 0.0)) {
      throw std::invalid_argument(std::string("calibrate: ") + ToString(p) + " is " + ShortNumber(v) +
                                  " in the base robot; a fitted parameter must start above 0");
    }
    ev.free_base.push_back(v);
  }

  // Identifiability at the base robot.
  const std::size_t p_all = options.parameters.size();
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(p_all));
  const Eigen::MatrixXd m0 = ev.Evaluate(x0, true);
  const Eigen::VectorXd r0 = m0.col(0);
  const Eigen::MatrixXd J0 = Evaluator::Jacobian(m0, ev.step);
  result.cost_before = r0.squaredNorm() / static_cast<double>(r0.size());
  {
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J0);
    for (Eigen::Index k = 0; k < svd.singularValues().size(); ++k) result.singular_values.push_back(svd.singularValues()[k]);
  }
  const Eigen::MatrixXd cov0 = fit_support::Covariance(J0, 1.0);
  for (std::size_t a = 0; a < p_all; ++a) {
    for (std::size_t b = a + 1; b < p_all; ++b) {
      const auto ia = static_cast<Eigen::Index>(a), ib = static_cast<Eigen::Index>(b);
      const double c = cov0(ia, ib) / std::sqrt(cov0(ia, ia) * cov0(ib, ib));
      if (std::isfinite(c) && std::abs(c) > kConfoundedCorrelation && cov0(ia, ia) < fit_support::kUndetermined && cov0(ib, ib) < fit_support::kUndetermined) {
        result.confounded.push_back(fmt::format("{} and {} (correlation {:+.2f}: the logs determine a combination "
                                                "of the two better than either)",
                                                ToString(options.parameters[a]), ToString(options.parameters[b]), c));
      }
    }
  }
  std::vector<std::size_t> free_idx(p_all);
  for (std::size_t k = 0; k < p_all; ++k) free_idx[k] = k;
  std::vector<PlantParameterResult> params(p_all);
  for (std::size_t k = 0; k < p_all; ++k) {
    params[k].parameter = options.parameters[k];
    params[k].before = ev.free_base[k];
    params[k].log_uncertainty = std::sqrt(std::max(cov0(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)), 0.0));
  }
  while (!free_idx.empty()) {
    Eigen::MatrixXd J(J0.rows(), static_cast<Eigen::Index>(free_idx.size()));
    for (std::size_t k = 0; k < free_idx.size(); ++k) J.col(static_cast<Eigen::Index>(k)) = J0.col(static_cast<Eigen::Index>(free_idx[k]));
    const Eigen::MatrixXd cov = fit_support::Covariance(J, 1.0);
    std::size_t worst = 0;
    double worst_u = -1.0;
    for (std::size_t k = 0; k < free_idx.size(); ++k) {
      const double u = std::sqrt(std::max(cov(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)), 0.0));
      params[free_idx[k]].log_uncertainty = u;
      if (u > worst_u) {
        worst_u = u;
        worst = k;
      }
    }
    if (worst_u <= kMaxLogUncertainty) break;
    PlantParameterResult& q = params[free_idx[worst]];
    q.determined = false;
    q.note = worst_u * worst_u > fit_support::kUndetermined ? "not determined: the logs do not change with it; fixed at its base value"
                            : fmt::format("not determined: standard uncertainty x{:.2f} (ln {:.2f}, limit {:.2f}); fixed at "
                                          "its base value",
                                          std::exp(std::min(worst_u, 50.0)), worst_u, kMaxLogUncertainty);
    free_idx.erase(free_idx.begin() + static_cast<std::ptrdiff_t>(worst));
  }
  result.replays += ev.replays;
  for (auto& q : params) {
    if (!q.determined) q.after = q.lo = q.hi = q.before;
  }
  if (free_idx.empty()) {
    std::string names;
    for (PlantParameter p : options.parameters) names += (names.empty() ? "" : ", ") + std::string(ToString(p));
    throw std::invalid_argument("calibrate: the step logs of " + dataset.path + " determine none of " + names +
                                " (every one's standard uncertainty above x" +
                                fmt::format("{:.2f}", std::exp(kMaxLogUncertainty)) +
                                "): record steps that excite them, or fit fewer");
  }

  // Levenberg-Marquardt over the determined parameters.
  Evaluator fit{problem, {}, {}, options.threads, options.relative_step, {}};
  if (options.progress) {
    fit.progress = [&](int n, double cost) { options.progress(ev.replays + n, cost); };
  }
  for (std::size_t k : free_idx) {
    fit.free.push_back(options.parameters[k]);
    fit.free_base.push_back(ev.free_base[k]);
  }
  LmFunction fn{&fit};
  ceres::TinySolver<LmFunction> solver;
  solver.options.max_num_iterations = options.max_iterations;
  // The cost comes from simulations and step fits: steps below 1 % of the parameters (on the log
  // scale) or cost changes below 0.1 % are noise, and count as converged.
  solver.options.parameter_tolerance = 0.01;
  solver.options.gradient_tolerance = 1e-8;
  solver.options.function_tolerance = 1e-3 * std::max(0.5 * r0.squaredNorm(), 1e-12);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(free_idx.size()));
  const auto& summary = solver.Solve(fn, &x);
  result.iterations = summary.iterations;
  result.converged = summary.status != ceres::TinySolver<LmFunction>::HIT_MAX_ITERATIONS;
  result.message = StatusText(summary.status, summary.iterations, options.max_iterations);

  // The solution, its residuals and intervals.
  const double lim = std::log(kMaxPlantFactor);
  for (Eigen::Index k = 0; k < x.size(); ++k) x[k] = std::clamp(x[k], -lim, lim);
  const Eigen::MatrixXd m1 = fit.Evaluate(x, true);
  const Eigen::VectorXd r1 = m1.col(0);
  const Eigen::MatrixXd J1 = Evaluator::Jacobian(m1, fit.step);
  const double dof = std::max<double>(1.0, static_cast<double>(r1.size()) - static_cast<double>(x.size()));
  const double s2 = std::max(1.0, r1.squaredNorm() / dof);
  const Eigen::MatrixXd cov1 = fit_support::Covariance(J1, s2);
  result.robot = fit.RobotAt(x);
  result.cost_after = r1.squaredNorm() / static_cast<double>(r1.size());
  for (std::size_t k = 0; k < free_idx.size(); ++k) {
    PlantParameterResult& q = params[free_idx[k]];
    const auto ik = static_cast<Eigen::Index>(k);
    q.after = PlantValue(result.robot, q.parameter);
    const double u = std::sqrt(std::max(cov1(ik, ik), 0.0));
    q.lo = q.after * std::exp(-1.96 * std::min(u, 50.0));
    q.hi = q.after * std::exp(1.96 * std::min(u, 50.0));
    q.at_bound = std::abs(x[ik]) >= lim - 1e-9;
    if (q.at_bound) {
      q.note = fmt::format("at its bound (x{} from the base value): the logs ask for more; check the model", kMaxPlantFactor);
    }
  }
  result.parameters = params;
  result.replays += fit.replays;

  // The steps after (before: the base replay above).
  const auto after = problem.Replay(result.robot, options.threads);
  result.replays += 1;
  for (std::size_t t = 0; t < problem.targets.size(); ++t) {
    const Target& g = problem.targets[t];
    const ident::ExperimentSpec& spec = problem.dataset.experiments[g.experiment];
    StepMatch s;
    s.experiment = problem.index[g.experiment];
    s.file = spec.file;
    s.kind = ident::ToString(spec.kind);
    s.motion = control::AxisName(spec.motion);
    s.output = g.output;
    s.t_step = g.t_step;
    s.real_lag = g.lag;
    s.real_K = g.K;
    s.sigma_lag = g.s_lag;
    s.sigma_K = g.s_K;
    s.before_lag = before[t].lag;
    s.before_K = before[t].K;
    s.after_lag = after[t].lag;
    s.after_K = after[t].K;
    result.steps.push_back(s);
  }
  return result;
}

}  // namespace omnitune::evaluation
