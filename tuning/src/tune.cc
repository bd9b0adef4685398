#include "omnitune/tuning/tune.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "omnitune/tuning/feedforward.h"

namespace omnitune::tuning {

namespace {

std::vector<FirstOrderModel> Corners(const ParameterSpread& s) {
  std::vector<FirstOrderModel> out;
  for (double K : {s.K_min, s.K_max}) {
    for (double tau : {s.tau_min, s.tau_max}) {
      for (double L : {s.L_min, s.L_max}) out.push_back({K, tau, L});
    }
  }
  return out;
}

template <typename LoopFn>
LoopReport Report(const std::string& name, const FirstOrderModel& model, const std::optional<ParameterSpread>& spread,
                  LoopFn loop) {
  LoopReport r;
  r.name = name;
  r.model = model;
  r.nominal = ComputeMargins(loop(model));
  if (spread) {
    r.corner_models = Corners(*spread);
    for (const auto& m : r.corner_models) {
      r.corners.push_back(ComputeMargins(loop(m)));
      r.spread_stable = r.spread_stable && r.corners.back().stable;
      r.worst_ms = std::max(r.worst_ms, r.corners.back().peak_sensitivity);
    }
  }
  return r;
}

MarginFigures Figures(const LoopReport& r) {
  MarginFigures f;
  f.stable = r.nominal.stable;
  f.gain_margin = r.nominal.gain_margin;
  f.phase_margin_deg = r.nominal.phase_margin_deg;
  f.delay_margin = r.nominal.delay_margin;
  f.Ms = r.nominal.peak_sensitivity;
  f.bandwidth = r.nominal.bandwidth;
  f.worst_Ms = r.worst_ms;
  f.stable_over_spread = r.spread_stable;
  return f;
}

}  // namespace

void TuneOptions::Validate() const {
  pi.Validate();
  pd.Validate();
  if (!(pd.period > 0.0)) throw std::invalid_argument(fmt::format("--pose-period: found {}, expected > 0 s", pd.period));
  if (!std::isfinite(wheel_period) || wheel_period <= 0.0) {
    throw std::invalid_argument(fmt::format("--wheel-period: found {}, expected > 0 s", wheel_period));
  }
  if (!std::isfinite(v_max) || v_max <= 0.0) throw std::invalid_argument(fmt::format("--v-max: found {}, expected > 0 V", v_max));
  if (!IsFeedforwardMode(feedforward_mode)) {
    throw std::invalid_argument("--feedforward: found '" + feedforward_mode + "', expected full, velocity, none or paper");
  }
  for (double s : speeds) (void)FutureWindowSize(time_window, s, point_spacing);
  (void)FutureWindowSize(time_window, 1.0, point_spacing);
  if (!std::isfinite(max_ms) || max_ms <= 1.0) {
    throw std::invalid_argument(fmt::format("--max-ms: found {}, expected a bound > 1 (Ms >= 1 always)", max_ms));
  }
}

TuneResult Tune(const ModelsInput& models, const std::optional<DeadzoneInput>& deadzone, const ident::RobotSpec& robot,
                const TuneOptions& options) {
  options.Validate();
  models.wheel.Validate("model.wheel");
  TuneResult res;
  ControllerConfig& c = res.config;
  c.robot = robot;

  // Wheel PI (eq. 5).
  res.pi = TuneImcPi(models.wheel, options.pi);
  c.wheel_pi = {models.wheel.K, models.wheel.tau, models.wheel.L, res.pi.tau_cl, res.pi.Kc, res.pi.Ti,
                options.wheel_period, options.v_max};

  // Dead zone: carried from deadzone.json.
  if (deadzone) {
    if (!(deadzone->V0 < options.v_max)) {
      throw std::invalid_argument(fmt::format("--deadzone: compensation.V0 = {} V, expected below --v-max = {} V",
                                              deadzone->V0, options.v_max));
    }
    c.dead_zone = {deadzone->V0, deadzone->Vd};
  } else {
    res.notes.push_back("no --deadzone: dead_zone {V0: 0, Vd: 0}, i.e. no dead-zone compensation");
  }

  // Pose PD (eqs. 6-8) per axis.
  c.pose.period = options.pd.period;
  c.pose.settling_time = options.pd.settling_time;
  std::array<FirstOrderModel, 3> design;
  for (std::size_t a = 0; a < 3; ++a) {
    design[a] = models.body[a];
    design[a].Validate(std::string("model.body.") + kAxisNames[a]);
    if (options.body_gain == BodyGain::kUnit) design[a].K = 1.0;
    res.pd[a] = TuneBesselPd(design[a], options.pd);
    c.pose.axes[a] = {design[a].K, design[a].tau, res.pd[a].Kc, res.pd[a].Td, design[a].L};
    if (res.pd[a].status != BesselPdResult::Status::kOk) {
      res.status = TuneResult::Status::kInfeasible;
      res.messages.push_back(fmt::format("--settling-time: axis {}: {}", kAxisNames[a], res.pd[a].message));
    }
  }

  // Feed-forward and window sizes.
  c.feedforward.mode = options.feedforward_mode;
  c.feedforward.time_window = options.time_window;
  c.feedforward.point_spacing = options.point_spacing;
  for (double s : options.speeds) {
    c.feedforward.window_sizes.push_back({s, FutureWindowSize(options.time_window, s, options.point_spacing)});
  }
  if (res.status == TuneResult::Status::kInfeasible) return res;
  ValidateControllerConfig(c);  // what is written must load in the runtime

  // Margins at the loops' real rates.
  const double h_w = options.wheel_period;
  res.wheel = Report("wheel_pi", models.wheel, models.wheel_spread,
                     [&](const FirstOrderModel& m) { return WheelPiLoop(m, res.pi.Kc, res.pi.Ti, h_w); });
  for (std::size_t a = 0; a < 3; ++a) {
    const double Kc = res.pd[a].Kc, Td = res.pd[a].Td, h_p = options.pd.period;
    res.pose[a] = Report(kAxisNames[a], design[a], models.body_spread[a],
                         [&](const FirstOrderModel& m) { return PosePdLoop(m, Kc, Td, h_p); });
  }
  MarginsConfig mc;
  mc.max_ms = options.max_ms;
  mc.wheel_pi = Figures(res.wheel);
  for (std::size_t a = 0; a < 3; ++a) mc.pose[a] = Figures(res.pose[a]);
  c.margins = mc;

  for (const LoopReport* r : {&res.wheel, &res.pose[0], &res.pose[1], &res.pose[2]}) {
    const std::string what = r->name == "wheel_pi" ? "wheel PI loop" : "pose loop " + r->name;
    if (!r->nominal.stable) {
      res.status = TuneResult::Status::kMarginsFailed;
      res.messages.push_back(fmt::format("{} is unstable (largest closed-loop pole |z| = {:.4f})", what,
                                         r->nominal.spectral_radius));
    } else if (r->nominal.peak_sensitivity > options.max_ms) {
      res.status = TuneResult::Status::kMarginsFailed;
      res.messages.push_back(fmt::format("{}: peak sensitivity Ms = {:.3f} exceeds --max-ms {:.3g}", what,
                                         r->nominal.peak_sensitivity, options.max_ms));
    }
    if (!r->corners.empty() && (!r->spread_stable || r->worst_ms > options.max_ms)) {
      if (options.check_spread) res.status = TuneResult::Status::kMarginsFailed;
      res.messages.push_back(fmt::format("{} over the fitted spread: {}, worst Ms = {:.3f} (bound {:.3g}){}", what,
                                         r->spread_stable ? "stable" : "UNSTABLE at a corner", r->worst_ms,
                                         options.max_ms, options.check_spread ? "" : " (not checked: --nominal-only)"));
    }
  }
  return res;
}

}  // namespace omnitune::tuning
