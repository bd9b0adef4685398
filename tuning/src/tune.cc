#include "omnitune/tuning/tune.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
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

// Points on the ellipsoid mean + sigmas * C d / |d| (C C^T the covariance, Cholesky with a
// tiny ridge for a singular one) for the 26 directions d in {-1, 0, 1}^3 without 0: the axes,
// the edges' and the corners' directions of the whitened cube. K and tau stay positive, L >= 0.
std::vector<FirstOrderModel> EllipsoidPoints(const RegionBox& box) {
  const auto& S = *box.covariance;
  double a[3][3];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) a[i][j] = S[static_cast<std::size_t>(3 * i + j)];
  }
  double C[3][3] = {};
  for (int i = 0; i < 3; ++i) a[i][i] += 1e-18 + 1e-12 * std::abs(a[i][i]);
  for (int j = 0; j < 3; ++j) {
    double d = a[j][j];
    for (int k = 0; k < j; ++k) d -= C[j][k] * C[j][k];
    C[j][j] = std::sqrt(std::max(d, 0.0));
    for (int i = j + 1; i < 3; ++i) {
      double v = a[i][j];
      for (int k = 0; k < j; ++k) v -= C[i][k] * C[j][k];
      C[i][j] = C[j][j] > 0.0 ? v / C[j][j] : 0.0;
    }
  }
  std::vector<FirstOrderModel> out;
  for (int x = -1; x <= 1; ++x) {
    for (int y = -1; y <= 1; ++y) {
      for (int z = -1; z <= 1; ++z) {
        if (x == 0 && y == 0 && z == 0) continue;
        const double norm = std::sqrt(static_cast<double>(x * x + y * y + z * z));
        const double d[3] = {x / norm, y / norm, z / norm};
        double p[3];
        for (int i = 0; i < 3; ++i) {
          p[i] = box.mean[static_cast<std::size_t>(i)];
          for (int k = 0; k <= i; ++k) p[i] += box.sigmas * C[i][k] * d[k];
        }
        out.push_back({std::max(p[0], 1e-6 * box.mean[0]), std::max(p[1], 1e-6 * box.mean[1]), std::max(p[2], 0.0)});
      }
    }
  }
  return out;
}

bool Passes(const LoopMargins& m, double max_ms) { return m.stable && m.peak_sensitivity <= max_ms; }

// For a failing corner: moves each parameter alone from its corner value towards the design
// model's and finds (bisection) the value at which the loop passes; names the parameter whose
// move alone passes with the smallest relative change, or says none does alone.
template <typename LoopFn>
std::string Diagnose(const FirstOrderModel& design, const FirstOrderModel& corner, const std::string& group,
                     const LoopMargins& at, double max_ms, LoopFn loop) {
  struct Param {
    const char* name;
    const char* unit;
    double FirstOrderModel::*field;
  };
  const Param params[] = {{"K", "", &FirstOrderModel::K}, {"tau", " s", &FirstOrderModel::tau},
                          {"L", " s", &FirstOrderModel::L}};
  std::string best;
  double best_change = std::numeric_limits<double>::infinity();
  for (const Param& p : params) {
    const double from = corner.*(p.field);
    const double to = design.*(p.field);
    if (from == to) continue;
    FirstOrderModel m = corner;
    m.*(p.field) = to;
    if (!Passes(ComputeMargins(loop(m)), max_ms)) continue;
    double lo = 0.0, hi = 1.0;  // fraction of the way from `from` to `to`; hi passes
    for (int i = 0; i < 30; ++i) {
      const double mid = 0.5 * (lo + hi);
      m.*(p.field) = from + mid * (to - from);
      (Passes(ComputeMargins(loop(m)), max_ms) ? hi : lo) = mid;
    }
    const double value = from + hi * (to - from);
    const double change = std::abs(value - from) / std::max(std::abs(from), 1e-12);
    if (change < best_change) {
      best_change = change;
      best = fmt::format("driven by {}: {} = {:.4g}{} at the corner, passes with {} {} {:.4g}{} (design {:.4g}{})",
                         p.name, p.name, from, p.unit, p.name, to < from ? "<=" : ">=", value, p.unit, to, p.unit);
    }
  }
  const std::string where = fmt::format("corner of {} (K {:.4g}, tau {:.4g} s, L {:.4g} s): {}", group, corner.K,
                                        corner.tau, corner.L,
                                        at.stable ? fmt::format("Ms = {:.3f}", at.peak_sensitivity) : "unstable");
  if (best.empty()) return where + "; no single parameter moved back to the design value passes";
  return where + "; " + best;
}

template <typename LoopFn>
LoopReport Report(const std::string& name, const FirstOrderModel& model, const std::vector<RegionBox>& region,
                  double max_ms, LoopFn loop) {
  LoopReport r;
  r.name = name;
  r.model = model;
  r.nominal = ComputeMargins(loop(model));
  double worst = -1.0;
  for (const RegionBox& box : region) {
    for (const auto& m : box.covariance ? EllipsoidPoints(box) : Corners(box.range)) {
      r.corner_models.push_back(m);
      r.corner_groups.push_back(box.name);
      r.corners.push_back(ComputeMargins(loop(m)));
      const LoopMargins& c = r.corners.back();
      r.spread_stable = r.spread_stable && c.stable;
      r.worst_ms = std::max(r.worst_ms, c.peak_sensitivity);
      const double score = c.stable ? c.peak_sensitivity : std::numeric_limits<double>::infinity();
      if (score > worst) {
        worst = score;
        r.worst_corner = r.corners.size() - 1;
      }
    }
  }
  if (!r.corners.empty() && !Passes(r.corners[r.worst_corner], max_ms) && Passes(r.nominal, max_ms)) {
    r.diagnosis = Diagnose(model, r.corner_models[r.worst_corner], r.corner_groups[r.worst_corner],
                           r.corners[r.worst_corner], max_ms, loop);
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

// The acceptance of one loop: nominal stability and Ms, then over the uncertainty region.
void CheckLoop(const LoopReport& r, const TuneOptions& options, TuneResult& res) {
  const std::string what = r.name == "wheel_pi"           ? std::string("wheel PI loop")
                           : control::ParseAxis(r.name)     ? "pose loop " + r.name
                                                            : "wheel PI loop of " + r.name;
  if (!r.nominal.stable) {
    res.status = TuneResult::Status::kMarginsFailed;
    res.messages.push_back(fmt::format("{} is unstable (largest closed-loop pole |z| = {:.4f})", what,
                                       r.nominal.spectral_radius));
  } else if (r.nominal.peak_sensitivity > options.max_ms) {
    res.status = TuneResult::Status::kMarginsFailed;
    res.messages.push_back(fmt::format("{}: peak sensitivity Ms = {:.3f} exceeds --max-ms {:.3g}", what,
                                       r.nominal.peak_sensitivity, options.max_ms));
  }
  if (!r.corners.empty() && (!r.spread_stable || r.worst_ms > options.max_ms)) {
    if (options.check_spread) res.status = TuneResult::Status::kMarginsFailed;
    res.messages.push_back(fmt::format("{} over the uncertainty region: {}, worst Ms = {:.3f} (bound {:.3g}){}{}",
                                       what, r.spread_stable ? "stable" : "UNSTABLE at a corner", r.worst_ms,
                                       options.max_ms, r.diagnosis.empty() ? "" : "; " + r.diagnosis,
                                       options.check_spread ? "" : " (not checked: --nominal-only)"));
  }
}

// The boxes of the wheel region that belong to motor `name`.
std::vector<RegionBox> MotorRegion(const ModelsInput& models, const std::string& name) {
  std::vector<RegionBox> region;
  for (const RegionBox& b : models.wheel_region) {
    if (b.motor == name) region.push_back(b);
  }
  return region;
}

// Why each motor needs its own gains: the pooled model outside a motor's uncertainty region
// (its K or tau range), or "" when every motor's region holds it (or there is one motor).
std::string PerMotorReason(const ModelsInput& models) {
  if (models.motors.size() < 2) return "";
  std::string why;
  for (const MotorModelInput& m : models.motors) {
    const std::vector<RegionBox> region = MotorRegion(models, m.name);
    if (region.empty()) continue;
    ParameterSpread box = region.front().range;
    for (const RegionBox& b : region) {
      box.K_min = std::min(box.K_min, b.range.K_min);
      box.K_max = std::max(box.K_max, b.range.K_max);
      box.tau_min = std::min(box.tau_min, b.range.tau_min);
      box.tau_max = std::max(box.tau_max, b.range.tau_max);
    }
    const double K = models.wheel.K, tau = models.wheel.tau;
    if (K < box.K_min || K > box.K_max) {
      why += fmt::format("{}{}: K {:.4g}..{:.4g} rad/s/V excludes the pooled {:.4g}", why.empty() ? "" : "; ", m.name,
                         box.K_min, box.K_max, K);
    } else if (tau < box.tau_min || tau > box.tau_max) {
      why += fmt::format("{}{}: tau {:.4g}..{:.4g} s excludes the pooled {:.4g} s", why.empty() ? "" : "; ", m.name,
                         box.tau_min, box.tau_max, tau);
    }
  }
  return why.empty() ? "" : "the motors' models differ by more than their uncertainty (" + why + ")";
}

// When the wheel loops fail their margins: the closed-loop speed that would pass, as the option
// to give (--pi-speedup, or --tau-cl when that was given), found by bisection on the slow-down
// factor s in (0, 1] (speed-up x s, or tau_cl / s).
void SuggestWheelSpeed(const ModelsInput& models, const TuneOptions& options, const std::vector<MotorPi>& motor_pi,
                       TuneResult& res) {
  const bool by_tau_cl = options.pi.tau_cl > 0.0;
  const auto pi_for = [&](double value) {
    ImcPiOptions pi;
    if (by_tau_cl) {
      pi.tau_cl = value;
    } else {
      pi.speedup = value;
    }
    return pi;
  };
  // With `regions`, the loops are checked over their uncertainty regions as tune checks them;
  // without, on the nominal models only (a cheap first bisection).
  const auto passes = [&](double value, double* worst, bool regions = true) {
    const ImcPiOptions pi = pi_for(value);
    *worst = 0.0;
    bool ok = true;
    const std::vector<RegionBox> none;
    const auto check = [&](const FirstOrderModel& model, const std::vector<RegionBox>& all, const std::string& name) {
      const std::vector<RegionBox>& region = regions ? all : none;
      const ImcPiResult g = TuneImcPi(model, pi);
      const LoopReport r = Report(name, model, region, options.max_ms, [&](const FirstOrderModel& x) {
        return WheelPiLoop(x, g.Kc, g.Ti, options.wheel_period);
      });
      const bool spread = options.check_spread && !r.corners.empty();
      const double ms = spread ? std::max(r.worst_ms, r.nominal.peak_sensitivity) : r.nominal.peak_sensitivity;
      *worst = std::max(*worst, ms);
      ok = ok && r.nominal.stable && (!spread || r.spread_stable) && ms <= options.max_ms;
    };
    check(models.wheel, models.wheel_region, "wheel_pi");
    for (const MotorPi& m : motor_pi) check({m.K, m.tau, m.L}, MotorRegion(models, m.name), m.name);
    return ok;
  };
  const auto value_at = [&](double slow) { return by_tau_cl ? options.pi.tau_cl / slow : options.pi.speedup * slow; };
  double worst = 0.0;
  double lo = 1e-2, hi = 1.0;  // lo passes, hi fails
  if (!passes(value_at(lo), &worst)) {
    res.messages.push_back("no slower wheel loop passes either (a closed loop 100 times slower fails too): check the "
                           "models and --wheel-period");
    return;
  }
  // Bisection on the nominal margins (14 halvings of the factor's logarithm: 0.03 % apart), then
  // slower by 5 % steps until the loops pass over their regions too.
  for (int i = 0; i < 14; ++i) {
    const double mid = std::sqrt(lo * hi);
    (passes(value_at(mid), &worst, false) ? lo : hi) = mid;
  }
  for (int i = 0; i < 60 && lo > 1e-2 && !passes(value_at(lo), &worst); ++i) lo *= 0.95;
  // Three significant digits, rounded towards the slower side so that the value still passes.
  const double exact = value_at(lo);
  const double scale = std::pow(10.0, 2 - std::floor(std::log10(exact)));
  double value = by_tau_cl ? std::ceil(exact * scale) / scale : std::floor(exact * scale) / scale;
  if (!passes(value, &worst)) {
    value = exact;
    (void)passes(value, &worst);
  }
  res.messages.push_back(fmt::format("the wheel loops pass with {} {} (a slower closed loop: worst Ms {:.3f} <= {:.3g})",
                                     by_tau_cl ? "--tau-cl" : "--pi-speedup", value, worst, options.max_ms));
}

}  // namespace

void TuneOptions::Validate() const {
  pi.Validate();
  pd.Validate();
  // The limits the controller configuration is read with (controller_config.cc).
  if (!(pd.period >= 1e-4 && pd.period <= 10.0)) {
    throw std::invalid_argument(fmt::format("--pose-period: found {}, expected a period in [0.0001, 10] s", pd.period));
  }
  if (!(wheel_period >= 1e-4 && wheel_period <= 10.0)) {
    throw std::invalid_argument(fmt::format("--wheel-period: found {}, expected a period in [0.0001, 10] s", wheel_period));
  }
  if (!(v_max > 0.0 && v_max <= 1000.0)) {
    throw std::invalid_argument(fmt::format("--v-max: found {}, expected a voltage in (0, 1000] V", v_max));
  }
  if (speeds.size() > kMaxWindowSizes) {
    throw std::invalid_argument(
        fmt::format("--speeds: {} speeds, expected at most {} (the window table's bound)", speeds.size(), kMaxWindowSizes));
  }
  for (double s : speeds) {
    if (!(s >= 1e-3 && s <= 100.0)) {
      throw std::invalid_argument(fmt::format("--speeds: found {}, expected speeds in [0.001, 100] m/s", s));
    }
  }
  control::FeedForwardMode mode = control::FeedForwardMode::kFull;
  if (!control::ParseFeedForwardMode(feedforward_mode.c_str(), &mode)) {
    throw std::invalid_argument("--feedforward: found '" + feedforward_mode + "', expected full, velocity, none or paper");
  }
  for (double s : speeds) (void)FutureWindowSize(time_window, s, point_spacing);
  (void)FutureWindowSize(time_window, 1.0, point_spacing);
  if (!(max_ms > 1.0 && max_ms <= 100.0)) {
    throw std::invalid_argument(fmt::format("--max-ms: found {}, expected a bound in (1, 100] (Ms >= 1 always)", max_ms));
  }
}

TuneResult Tune(const ModelsInput& models, const std::optional<DeadzoneInput>& deadzone, const control::WheelLayout& robot,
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

  MarginsConfig mc;
  mc.max_ms = options.max_ms;
  if (!models.has_body) {
    // Wheel-only: the PI (and compensation) with its margins; no pose loop without body models.
    c.has_pose = false;
    res.notes.push_back(models.path + ": no model.body (no body_step experiments): the wheel loop only, no pose loop "
                        "or feed-forward");
    const std::string per_motor = PerMotorReason(models);
    if (!per_motor.empty() && models.motors.size() == robot.size()) {
      res.notes.push_back("per-motor wheel gains (motor_pi): " + per_motor);
      for (const MotorModelInput& m : models.motors) {
        const ImcPiResult pi = TuneImcPi(m.model, options.pi);
        c.motor_pi.push_back({m.name, m.model.K, m.model.tau, m.model.L, pi.tau_cl, pi.Kc, pi.Ti});
      }
    } else if (models.motors.size() > 1) {
      res.notes.push_back("one wheel gain set for every motor: the pooled model lies within every motor's uncertainty region");
    }
    ValidateControllerConfig(c);
    res.wheel = Report("wheel_pi", models.wheel, models.wheel_region, options.max_ms, [&](const FirstOrderModel& m) {
      return WheelPiLoop(m, res.pi.Kc, res.pi.Ti, options.wheel_period);
    });
    mc.wheel_pi = Figures(res.wheel);
    c.margins = mc;
    CheckLoop(res.wheel, options, res);
    for (const MotorPi& m : c.motor_pi) {
      res.motors.push_back(Report(m.name, {m.K, m.tau, m.L}, MotorRegion(models, m.name), options.max_ms,
                                  [&](const FirstOrderModel& x) {
        return WheelPiLoop(x, m.Kc, m.Ti, options.wheel_period);
      }));
      CheckLoop(res.motors.back(), options, res);
    }
    if (res.status == TuneResult::Status::kMarginsFailed) SuggestWheelSpeed(models, options, c.motor_pi, res);
    return res;
  }

  // Pose PD (eqs. 6-8) per axis.
  c.pose.period = options.pd.period;
  std::array<FirstOrderModel, 3> design;
  for (std::size_t a = 0; a < 3; ++a) {
    design[a] = models.body[a];
    design[a].Validate(std::string("model.body.") + control::kAxisNames[a]);
    if (options.body_gain == BodyGain::kUnit) design[a].K = 1.0;
  }
  BesselPdOptions pd = options.pd;
  std::array<BesselPdOptions, 3> axis_pd = {pd, pd, pd};
  if (options.settling_time_is_default) {
    // The default is the paper's, for the paper's robot: a faster or slower robot may need
    // another. Inside the range every axis allows, the value nearest to the default.
    double lo = 0.0, hi = std::numeric_limits<double>::infinity();
    bool infeasible = false;
    std::array<BesselPdResult, 3> at_default;
    for (std::size_t a = 0; a < 3; ++a) {
      at_default[a] = TuneBesselPd(design[a], pd);
      infeasible = infeasible || at_default[a].status != BesselPdResult::Status::kOk;
      lo = std::max(lo, std::isfinite(at_default[a].min_settling_time) ? at_default[a].min_settling_time : 0.0);
      hi = std::min(hi, at_default[a].max_settling_time);
    }
    const auto nominal_ms = [&](std::size_t a, const BesselPdOptions& o) {
      const BesselPdResult r = TuneBesselPd(design[a], o);
      if (r.status != BesselPdResult::Status::kOk) return std::numeric_limits<double>::infinity();
      const LoopMargins m = ComputeMargins(PosePdLoop(design[a], r.Kc, r.Td, o.period));
      return m.stable ? m.peak_sensitivity : std::numeric_limits<double>::infinity();
    };
    bool common = false;
    if (infeasible && hi > lo) {
      const double margin = 0.1 * (hi - lo);
      const double chosen = std::clamp(pd.settling_time, lo + margin, hi - margin);
      BesselPdOptions o = pd;
      o.settling_time = chosen;
      common = true;
      for (std::size_t a = 0; a < 3; ++a) common = common && nominal_ms(a, o) <= options.max_ms;
      if (common) {
        res.notes.push_back(fmt::format("the default settling time of {:.3g} s is infeasible for these body models; "
                                        "{:.3g} s chosen (every axis allows {:.3g} s to {:.3g} s); give "
                                        "--settling-time to choose",
                                        pd.settling_time, chosen, lo, hi));
        pd.settling_time = chosen;
        axis_pd = {pd, pd, pd};
      }
    }
    if (infeasible && !common) {
      // No settling time suits every axis (a robot whose yaw is much faster than its
      // translation, or whose margins fail at the common value): each axis takes, inside its own
      // feasible range, the value nearest to the default whose nominal margins pass.
      std::string chosen;
      for (std::size_t a = 0; a < 3; ++a) {
        const BesselPdResult& r = at_default[a];
        const double a_lo = std::isfinite(r.min_settling_time) ? r.min_settling_time : 0.0;
        const double a_hi = std::isfinite(r.max_settling_time) ? r.max_settling_time : std::max(pd.settling_time, 2.0 * a_lo);
        if (!(a_hi > a_lo)) continue;  // reported as infeasible below
        const double margin = 0.05 * (a_hi - a_lo);
        const double nearest = std::clamp(pd.settling_time, a_lo + margin, a_hi - margin);
        constexpr int kSteps = 40;
        double best = nearest, best_distance = std::numeric_limits<double>::infinity();
        for (int k = 0; k <= kSteps; ++k) {
          BesselPdOptions o = pd;
          o.settling_time = a_lo + margin + (a_hi - a_lo - 2.0 * margin) * k / kSteps;
          const double distance = std::fabs(o.settling_time - nearest);
          if (distance < best_distance && nominal_ms(a, o) <= options.max_ms) best = o.settling_time, best_distance = distance;
        }
        axis_pd[a].settling_time = best;
        chosen += fmt::format("{}{} {:.3g} s", a ? ", " : "", control::kAxisNames[a], best);
      }
      res.notes.push_back(fmt::format("the default settling time of {:.3g} s is infeasible for these body models and no "
                                      "one value suits every axis with its margins; per axis: {}; give "
                                      "--settling-time to choose one for all",
                                      pd.settling_time, chosen));
      pd.settling_time = axis_pd[0].settling_time;
    }
  }
  c.pose.settling_time = pd.settling_time;
  for (std::size_t a = 0; a < 3; ++a) {
    res.pd[a] = TuneBesselPd(design[a], axis_pd[a]);
    c.pose.axes[a] = {design[a].K, design[a].tau, res.pd[a].Kc, res.pd[a].Td, design[a].L,
                      axis_pd[a].settling_time != pd.settling_time ? axis_pd[a].settling_time : 0.0};
    if (res.pd[a].status != BesselPdResult::Status::kOk) {
      res.status = TuneResult::Status::kInfeasible;
      res.messages.push_back(fmt::format("--settling-time: axis {}: {}", control::kAxisNames[a], res.pd[a].message));
    }
  }

  // Feed-forward and window sizes.
  (void)control::ParseFeedForwardMode(options.feedforward_mode.c_str(), &c.feedforward.mode);  // checked by Validate
  c.feedforward.time_window = options.time_window;
  c.feedforward.point_spacing = options.point_spacing;
  for (double s : options.speeds) {
    c.feedforward.window_sizes.push_back({s, FutureWindowSize(options.time_window, s, options.point_spacing)});
  }
  if (res.status == TuneResult::Status::kInfeasible) return res;
  ValidateControllerConfig(c);  // what is written must load in the runtime

  // Margins at the loops' real rates.
  const double h_w = options.wheel_period;
  res.wheel = Report("wheel_pi", models.wheel, models.wheel_region, options.max_ms,
                     [&](const FirstOrderModel& m) { return WheelPiLoop(m, res.pi.Kc, res.pi.Ti, h_w); });
  for (std::size_t a = 0; a < 3; ++a) {
    const double Kc = res.pd[a].Kc, Td = res.pd[a].Td, h_p = options.pd.period;
    res.pose[a] = Report(control::kAxisNames[a], design[a], models.body_region[a], options.max_ms,
                         [&](const FirstOrderModel& m) { return PosePdLoop(m, Kc, Td, h_p); });
  }
  mc.wheel_pi = Figures(res.wheel);
  for (std::size_t a = 0; a < 3; ++a) mc.pose[a] = Figures(res.pose[a]);
  c.margins = mc;

  for (const LoopReport* r : {&res.wheel, &res.pose[0], &res.pose[1], &res.pose[2]}) CheckLoop(*r, options, res);
  return res;
}

}  // namespace omnitune::tuning
