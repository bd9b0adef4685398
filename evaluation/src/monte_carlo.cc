#include "omnitune/evaluation/monte_carlo.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "omnitune/common/parallel.h"

namespace omnitune::evaluation {

namespace {

std::uint64_t SplitMix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// A small generator of its own (SplitMix64 stream, Box-Muller), so that draws do not depend on
// the standard library's distribution implementations.
class Stream {
 public:
  explicit Stream(std::uint64_t seed) : state_(seed) {}
  double Uniform() noexcept {  // (0, 1)
    state_ = SplitMix64(state_);
    return (static_cast<double>(state_ >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double Normal() noexcept {
    constexpr double kTwoPi = 6.283185307179586476925;
    const double u1 = Uniform(), u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
  }

 private:
  std::uint64_t state_;
};

void CheckRange(double v, double hi, const char* field) {
  if (!std::isfinite(v) || v < 0.0 || v > hi) {
    throw std::invalid_argument(fmt::format("spread.{}: {}, expected 0 to {}", field, v, hi));
  }
}

}  // namespace

void PlantSpread::Validate() const {
  CheckRange(K, 1.0, "K");
  CheckRange(tau, 1.0, "tau");
  CheckRange(L, 0.5, "L");
  CheckRange(dead_zone, 1.0, "dead_zone");
  CheckRange(floor_friction, 1.0, "floor_friction");
  CheckRange(latency, 1.0, "latency");
}

double RelativeSpread(double mean, double std, double ci95_half_width) {
  if (!std::isfinite(mean) || mean == 0.0 || !std::isfinite(std) || std < 0.0 || !std::isfinite(ci95_half_width) ||
      ci95_half_width < 0.0) {
    throw std::invalid_argument(fmt::format("spread: mean {}, std {}, interval half-width {}: expected a non-zero "
                                            "mean and finite non-negative spreads",
                                            mean, std, ci95_half_width));
  }
  const double se = ci95_half_width / 1.96;
  return std::sqrt(std * std + se * se) / std::abs(mean);
}

std::uint64_t SampleSeed(std::uint64_t base, std::size_t index) noexcept {
  return SplitMix64(SplitMix64(base) ^ SplitMix64(0xA5A5A5A5ULL + static_cast<std::uint64_t>(index)));
}

PlantDraw DrawPlant(const PlantSpread& spread, std::uint64_t base_seed, std::size_t index) {
  spread.Validate();
  PlantDraw d;
  d.index = index;
  d.seed = SampleSeed(base_seed, index);
  // Every variate is drawn whether its spread is zero or not, so that one spread's value does
  // not shift the others' draws.
  Stream s(d.seed ^ 0xD1B54A32D192ED03ULL);
  d.K_factor = std::exp(spread.K * s.Normal());
  d.tau_factor = std::exp(spread.tau * s.Normal());
  d.L_offset = spread.L * s.Normal();
  d.dead_zone_factor = std::exp(spread.dead_zone * s.Normal());
  d.floor_friction_factor = std::exp(spread.floor_friction * s.Normal());
  for (double& f : d.loop_factors) f = std::exp(spread.latency * s.Normal());
  return d;
}

plant::RobotDescription ApplyDraw(const plant::RobotDescription& nominal, const PlantDraw& d) {
  plant::RobotDescription r = nominal;
  plant::MotorParams& m = r.motor;
  // K = Kt / (N (Kt Ke + R b)), tau ~ R / (Kt Ke + R b). With Kt, Ke scaled by k and R by
  // rho: A = Kt Ke, B = R b, S = A + B; K' / K = f_K and tau' / tau = f_tau give
  // rho = k f_tau / f_K and k = (S - f_tau B) / (f_K A).
  const double A = m.torque_constant * m.back_emf_constant;
  const double B = m.resistance * m.viscous_friction;
  const double S = A + B;
  const double k = (S - d.tau_factor * B) / (d.K_factor * A);
  if (!(k > 0.0) || !std::isfinite(k)) {
    throw std::invalid_argument(fmt::format("sample {}: tau factor {:.3f} cannot be realised by the motor model "
                                            "(at most (Kt Ke + R b) / (R b) = {:.2f})",
                                            d.index, d.tau_factor, S / B));
  }
  const double rho = k * d.tau_factor / d.K_factor;
  m.torque_constant *= k;
  m.back_emf_constant *= k;
  m.resistance *= rho;
  // Breakaway voltage tau_s R / Kt scaled by f_dz; the same factor keeps Coulomb <= static.
  const double friction_scale = d.dead_zone_factor * k / rho;
  m.static_friction *= friction_scale;
  m.coulomb_friction *= friction_scale;
  r.floor_friction *= d.floor_friction_factor;
  r.loop.command_latency = std::clamp(r.loop.command_latency * d.loop_factors[0] + d.L_offset, 0.0, 1.0);
  r.loop.pose_latency = std::clamp(r.loop.pose_latency * d.loop_factors[1], 0.0, 1.0);
  r.loop.reference_lag = r.loop.reference_lag * d.loop_factors[2];
  r.name = fmt::format("{} (sample {})", nominal.name, d.index);
  r.Validate();
  return r;
}

SampleRange ShardRange(std::size_t samples, std::size_t shard, std::size_t shards) {
  if (shards == 0 || shard >= shards || shards > samples) {
    throw std::invalid_argument(fmt::format("--shard {}/{}: expected 0 <= i < n <= samples ({})", shard, shards,
                                            samples));
  }
  // The first S mod n shards take one sample more than the others.
  const std::size_t q = samples / shards, r = samples % shards;
  const auto bound = [&](std::size_t i) { return i * q + std::min(i, r); };
  return {bound(shard), bound(shard + 1)};
}

void MonteCarloOptions::Validate() const {
  if (samples < 1) throw std::invalid_argument("--samples: 0, expected at least 1");
  if (cases.empty()) throw std::invalid_argument("monte carlo: no validation case");
  if (range.last != 0 && (range.first >= range.last || range.last > samples)) {
    throw std::invalid_argument(fmt::format("monte carlo: sample range [{}, {}) outside [0, {})", range.first,
                                            range.last, samples));
  }
  spread.Validate();
}

MonteCarloSample RunMonteCarloSample(const ControllerConfig& config, const plant::RobotDescription& nominal,
                                     const MonteCarloOptions& options, std::size_t index) {
  MonteCarloSample s;
  s.draw = DrawPlant(options.spread, options.seed, index);
  s.case_index = index % options.cases.size();
  ValidationOptions v = options.validation;
  v.seed = s.draw.seed;
  s.result = RunValidation(config, ApplyDraw(nominal, s.draw), options.cases[s.case_index], v);
  return s;
}

std::vector<MonteCarloSample> RunMonteCarlo(const ControllerConfig& config, const plant::RobotDescription& nominal,
                                            const MonteCarloOptions& options) {
  options.Validate();
  const SampleRange range = options.range.last == 0 ? SampleRange{0, options.samples} : options.range;
  const std::size_t n = range.last - range.first;
  std::vector<MonteCarloSample> out(n);
  std::mutex progress_mutex;
  std::size_t done = 0;
  common::ParallelFor(n, options.threads, [&](std::size_t i) {
    out[i] = RunMonteCarloSample(config, nominal, options, range.first + i);
    if (options.progress) {
      const std::lock_guard<std::mutex> lock(progress_mutex);
      options.progress(++done, n);
    }
  });
  return out;
}


PlantSpread SpreadFromInputs(const ModelsInput& models, const DeadzoneInput* deadzone, double floor_friction,
                             double latency) {
  const auto need = [](const std::optional<double>& v, const std::string& where, const char* key) {
    if (!v) throw std::invalid_argument(fmt::format("{}: key '{}': missing or not a number", where, key));
    return *v;
  };
  const auto member = [](const GroupStatistics& g, const std::string& key) -> const std::optional<GroupStatistic>& {
    return key == "K" ? g.K : key == "tau" ? g.tau : g.L;
  };
  const auto pooled = [&](const std::string& key, bool relative) {
    double sum = 0.0;
    int n = 0;
    for (std::size_t a = 0; a < 3; ++a) {
      if (!models.wheel_statistics[a]) continue;
      const std::optional<GroupStatistic>& s = member(*models.wheel_statistics[a], key);
      if (!s || s->n < 2) continue;
      const std::string where = fmt::format("{}: statistics.wheel.{}.{}", models.path, control::kAxisNames[a], key);
      const double mean = need(s->mean, where, "mean"), std = need(s->std, where, "std");
      if (relative && mean == 0.0) continue;
      const double x = relative ? std / std::abs(mean) : std;
      sum += x * x;
      ++n;
    }
    if (n > 0) return std::sqrt(sum / n);
    // No per-motion statistics: the pooled ones (which include the differences between motions).
    if (models.wheel_statistics_all) {
      const std::optional<GroupStatistic>& s = member(*models.wheel_statistics_all, key);
      if (s && s->n >= 2) {
        const std::string where = fmt::format("{}: statistics.wheel.all.{}", models.path, key);
        const double mean = need(s->mean, where, "mean"), std = need(s->std, where, "std");
        if (!relative) return std;
        if (mean != 0.0) return std / std::abs(mean);
      }
    }
    return 0.0;
  };
  const auto interval = [&](const std::string& key, bool relative) {
    if (!models.has_segments) throw std::invalid_argument(models.path + ": key 'segments': missing or not a list");
    std::vector<double> half;
    for (const WheelSegmentFit& f : models.wheel_segments) {
      const std::optional<double>& v = key == "K" ? f.K : key == "tau" ? f.tau : f.L;
      const std::optional<double>& h = key == "K" ? f.K_half_width : key == "tau" ? f.tau_half_width : f.L_half_width;
      if (!v || !h) continue;
      if (relative && *v == 0.0) continue;
      half.push_back(relative ? *h / std::abs(*v) : *h);
    }
    return half.empty() ? 0.0 : common::DistributionOf(half).median;
  };
  PlantSpread sp;
  sp.K = RelativeSpread(1.0, pooled("K", true), interval("K", true));
  sp.tau = RelativeSpread(1.0, pooled("tau", true), interval("tau", true));
  sp.L = RelativeSpread(1.0, pooled("L", false), interval("L", false));
  if (deadzone) {
    double sum = 0.0;
    int n = 0;
    for (std::size_t a = 0; a < 3; ++a) {
      const std::optional<GroupStatistic>& s = deadzone->statistics[a];
      if (!s || s->n < 2) continue;
      const std::string where = fmt::format("{}: statistics.{}", deadzone->path, control::kAxisNames[a]);
      const double mean = need(s->mean, where, "mean"), std = need(s->std, where, "std");
      if (mean <= 0.0) continue;
      sum += (std / mean) * (std / mean);
      ++n;
    }
    sp.dead_zone = n > 0 ? std::sqrt(sum / n) : 0.0;
  }
  sp.floor_friction = floor_friction;
  sp.latency = latency;
  // Keep the draws inside what the motor model realises and the validator accepts.
  sp.K = std::min(sp.K, 1.0);
  sp.tau = std::min(sp.tau, 1.0);
  sp.L = std::min(sp.L, 0.5);
  sp.dead_zone = std::min(sp.dead_zone, 1.0);
  sp.Validate();
  return sp;
}

}  // namespace omnitune::evaluation
