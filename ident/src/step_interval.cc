#include "step_interval.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "omnitune/common/golden_section.h"
#include "omnitune/ident/first_order.h"

namespace omnitune::ident::internal {

namespace {

constexpr double kChi2_95 = 3.841458820694124;  // chi-square quantile, 1 degree of freedom
constexpr int kGoldenSteps = 12;  // bracket shrunk to 3e-3 of its width
constexpr int kBisections = 8;    // interval end to 4e-3 of its bracket
constexpr double kNegativeL = 3.0;  // how far below L = 0 the profile of tau may move L [T]

class Profiler {
 public:
  explicit Profiler(const ProfileInput& in) : in_(in) {
    double s = 0.0, n = 0.0;
    for (std::size_t k = 0; k < in.y->size(); ++k) {
      if ((*in.keep)[k] == 0) continue;
      s += (*in.y)[k];
      n += 1.0;
    }
    y_mean_ = n > 0.0 ? s / n : 0.0;
  }

  // Sum of squared residuals of y = y0 + K x(tau, L) with (y0, K) at their least-squares values.
  double Ssr(double tau, double L) {
    ++simulations_;
    double n = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
    const std::vector<double>& y = *in_.y;
    const std::vector<std::uint8_t>& keep = *in_.keep;
    // A negative dead time (the profile of tau reaches past the bound L = 0, below) is the input
    // read m samples ahead, the last sample held, and a dead time of L + m T >= 0.
    const std::vector<double>* u = in_.u;
    if (L < 0.0) {
      const auto m = static_cast<std::size_t>(std::ceil(-L / in_.T - 1e-12));
      L = std::max(L + static_cast<double>(m) * in_.T, 0.0);
      if (ahead_.size() < m + 1) ahead_.resize(m + 1);
      std::vector<double>& v = ahead_[m];
      if (v.empty()) {
        const std::size_t len = in_.u->size();
        v.resize(len);
        for (std::size_t k = 0; k < len; ++k) v[k] = (*in_.u)[std::min(k + m, len - 1)];
      }
      u = &v;
    }
    SimulateFirstOrder(1.0, tau, L, 0.0, in_.T, *u, in_.u_before, y.size(), [&](std::size_t k, double x) {
      if (keep[k] == 0) return;
      const double v = y[k] - y_mean_;
      n += 1.0;
      sx += x;
      sy += v;
      sxx += x * x;
      sxy += x * v;
      syy += v * v;
    });
    if (n < 3.0) return std::numeric_limits<double>::infinity();
    const double cxx = sxx - sx * sx / n;
    const double cxy = sxy - sx * sy / n;
    const double cyy = syy - sy * sy / n;
    return cxx > 0.0 ? std::max(cyy - cxy * cxy / cxx, 0.0) : cyy;
  }

  // min over one time parameter in [lo, hi] (golden section; the other one fixed by `eval`).
  template <typename F>
  double Minimise(F&& eval, double lo, double hi, double& at) {
    if (!(hi > lo)) {
      at = lo;
      return eval(lo);
    }
    common::GoldenSectionOptions options;
    options.max_iterations = kGoldenSteps;
    const common::GoldenSectionResult g = common::GoldenSectionMinimise(eval, lo, hi, options);
    // The ends of the search range too: the optimum may sit on a bound (L = 0).
    double best = g.fc, arg = g.c;
    if (g.fd < best) best = g.fd, arg = g.d;
    const double flo = eval(lo);
    if (flo < best) best = flo, arg = lo;
    at = arg;
    return best;
  }

  // Profile of tau: L re-fitted (near the previous optimum `L_at`, updated). L may go below its
  // physical bound 0 here (by up to kNegativeL sample periods): with the estimate on that bound
  // the constrained profile rises too fast on the side where a smaller L would compensate a
  // larger tau (the likelihood-ratio statistic is then not chi-square), so the interval of tau is
  // that of the unconstrained model, measured from the constrained estimate (conservative).
  double ProfileTau(double tau, double& L_at) {
    if (!in_.fit_dead_time) return Ssr(tau, 0.0);
    const double w = std::max(2.0 * in_.T, 3.0 * in_.L_se);
    const double lo = std::max(-kNegativeL * in_.T, L_at - w);
    const double hi = std::min(in_.L_max, L_at + w);
    return Minimise([&](double L) { return Ssr(tau, L); }, lo, hi, L_at);
  }

  // Profile of L: tau re-fitted (near the previous optimum `tau_at`, updated).
  double ProfileL(double L, double& tau_at) {
    const double w = std::max({0.3 * tau_at, 3.0 * in_.tau_se, in_.T});
    const double lo = std::max(in_.tau_min, tau_at - w);
    const double hi = std::min(in_.tau_max, tau_at + w);
    return Minimise([&](double tau) { return Ssr(tau, L); }, lo, hi, tau_at);
  }

  // The end of the interval on one side (dir = -1 or +1) of `hat`: the first point where the
  // profile crosses `limit`, or the bound when it never does. `other` is the estimate of the
  // re-fitted parameter at `hat`.
  template <typename P>
  double End(P&& profile, double hat, double se, double bound, int dir, double other, double limit) {
    double h = se > 0.0 && std::isfinite(se) ? 1.96 * se : std::max(0.1 * std::abs(hat), in_.T);
    double inside = hat;
    double other_inside = other;
    double outside = hat;
    for (int i = 0; i < 12; ++i) {
      double probe = hat + dir * h;
      const bool at_bound = dir > 0 ? probe >= bound : probe <= bound;
      if (at_bound) probe = bound;
      double o = other_inside;
      if (profile(probe, o) > limit) {
        outside = probe;
        break;
      }
      inside = probe;
      other_inside = o;
      if (at_bound) return bound;
      h *= 2.0;
    }
    if (outside == hat) return inside;  // never crossed within the expansion
    for (int i = 0; i < kBisections; ++i) {
      const double mid = 0.5 * (inside + outside);
      double o = other_inside;
      if (profile(mid, o) > limit) {
        outside = mid;
      } else {
        inside = mid;
        other_inside = o;
      }
    }
    return 0.5 * (inside + outside);
  }

  int simulations() const { return simulations_; }

 private:
  const ProfileInput& in_;
  double y_mean_ = 0.0;
  int simulations_ = 0;
  std::vector<std::vector<double>> ahead_;  // the input read m samples ahead, by m
};

}  // namespace

ProfileResult ProfileTauL(const ProfileInput& in) {
  ProfileResult out;
  if (in.u == nullptr || in.y == nullptr || in.keep == nullptr || in.u->size() != in.y->size() ||
      in.keep->size() != in.y->size() || !(in.T > 0.0) || !(in.tau > 0.0) || !(in.variance > 0.0) ||
      !std::isfinite(in.variance)) {
    return out;
  }
  Profiler p(in);
  const double ref = p.Ssr(in.tau, in.L);
  if (!std::isfinite(ref)) return out;
  const double limit = ref + kChi2_95 * in.variance;
  const auto tau_profile = [&](double tau, double& L_at) { return p.ProfileTau(tau, L_at); };
  out.tau = {p.End(tau_profile, in.tau, in.tau_se, in.tau_min, -1, in.L, limit),
             p.End(tau_profile, in.tau, in.tau_se, in.tau_max, +1, in.L, limit)};
  if (in.fit_dead_time) {
    const auto L_profile = [&](double L, double& tau_at) { return p.ProfileL(L, tau_at); };
    out.L = {p.End(L_profile, in.L, in.L_se, 0.0, -1, in.tau, limit),
             p.End(L_profile, in.L, in.L_se, in.L_max, +1, in.tau, limit)};
  } else {
    out.L = {0.0, 0.0};
  }
  out.simulations = p.simulations();
  out.ok = std::isfinite(out.tau[0]) && std::isfinite(out.tau[1]) && std::isfinite(out.L[0]) &&
           std::isfinite(out.L[1]);
  return out;
}

}  // namespace omnitune::ident::internal
