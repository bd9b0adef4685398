#pragma once
/// Monte-Carlo validation: the closed loop of validation.h on plants drawn around the nominal
/// robot from the identified spread.
///
/// Sample i (0-based) of a run with base seed S has its own seed s_i = SampleSeed(S, i), from
/// which everything random in that sample follows: the drawn parameters below, the Bullet
/// plant's own per-run draws (friction_spread, encoder glitches) and the pose noise. A sample
/// therefore gives the same result whatever the number of workers, the shard it runs in, or
/// whether it is replayed on its own.
///
/// What is drawn (z a standard normal variate, independent per parameter and sample):
///   K factor  f_K = exp(spread.K z),   tau factor  f_tau = exp(spread.tau z)     (log-normal,
///       median 1) applied to the wheel motors' steady-state gain K [rad/s/V] and time
///       constant tau [s]: the motor's Kt = Ke and R are rescaled so that the first-order
///       model of plant/robot.h (K = Kt / (N (Kt Ke + R b)), tau proportional to
///       R / (Kt Ke + R b)) moves by exactly these factors (all wheels alike: the robot
///       description has one motor);
///   dead time  dL = spread.L z [s] (normal, mean 0): the plant has no dead time of its own, so
///       dL is added to the loop's command latency (clamped at 0);
///   dead-zone factor f_dz = exp(spread.dead_zone z): the static and Coulomb frictions are set so
///       that the breakaway voltage tau_s R / Kt moves by f_dz;
///   floor friction factor exp(spread.floor_friction z) on floor_friction;
///   loop factors exp(spread.latency z), one each for command_latency, pose_latency and
///       reference_lag (the values `calibrate` fitted; zero stays zero).

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "omnitune/common/statistics.h"
#include "omnitune/plant/robot.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/evaluation/validation.h"

#include "omnitune/evaluation/design.h"

namespace omnitune::evaluation {

/// Spread of the plant around the nominal robot. A richer (per-motor) spread can replace the
/// scalars later; the sampler is the only consumer.
struct PlantSpread {
  /// Relative standard deviation (log-normal sigma) of the wheel motors' gain K, [0, 1].
  double K = 0.0;
  /// Relative standard deviation of the wheel motors' time constant tau, [0, 1].
  double tau = 0.0;
  /// Standard deviation [s] of the dead time L, [0, 0.5].
  double L = 0.0;
  /// Relative standard deviation of the dead zone (breakaway voltage), [0, 1].
  double dead_zone = 0.0;
  /// Relative standard deviation of the floor friction, [0, 1].
  double floor_friction = 0.0;
  /// Relative standard deviation of each loop parameter (latencies and reference lag), [0, 1].
  double latency = 0.0;

  /// Throws std::invalid_argument naming the field, its value and the range.
  void Validate() const;
};

/// Relative spread of a quantity from run-to-run statistics and fit intervals:
/// sqrt(std^2 + se^2) / |mean|, with se = ci95_half_width / 1.96 (the fits' own standard error).
/// Throws std::invalid_argument when mean is 0 or a value is negative or not finite.
[[nodiscard]] double RelativeSpread(double mean, double std, double ci95_half_width);

/// The plant's spread from ident's and deadzone's documents as tune reads them (docs/montecarlo.md):
/// K, tau and L from the wheel groups' run-to-run spread (the RMS over the motions with at least
/// two valid segments, else the pooled `all` group) and the median 95 % half-width of the valid
/// wheel segments' fits; the dead zone from its per-motion spread; floor friction and loop
/// parameters as given. Each is capped at what the motor model realises. Throws
/// std::invalid_argument naming the file and key of a value it needs and cannot read.
[[nodiscard]] PlantSpread SpreadFromInputs(const ModelsInput& models, const DeadzoneInput* deadzone,
                                           double floor_friction, double latency);

/// The drawn deviations of one sample.
struct PlantDraw {
  std::size_t index = 0;   ///< sample index
  std::uint64_t seed = 0;  ///< SampleSeed(base, index): plant seed of the run
  double K_factor = 1.0, tau_factor = 1.0;
  double L_offset = 0.0;  ///< [s], added to the command latency
  double dead_zone_factor = 1.0, floor_friction_factor = 1.0;
  /// command_latency, pose_latency, reference_lag
  std::array<double, 3> loop_factors = {1.0, 1.0, 1.0};
};

/// The seed of sample `index` of a run with base seed `base` (SplitMix64 of both).
[[nodiscard]] std::uint64_t SampleSeed(std::uint64_t base, std::size_t index) noexcept;

/// Draws sample `index`'s deviations (see the header comment).
[[nodiscard]] PlantDraw DrawPlant(const PlantSpread& spread, std::uint64_t base_seed, std::size_t index);

/// The nominal robot with a draw applied. Throws std::invalid_argument when the draw cannot be
/// realised by the motor model (a tau factor beyond (Kt Ke + R b) / (R b)).
[[nodiscard]] plant::RobotDescription ApplyDraw(const plant::RobotDescription& nominal, const PlantDraw& draw);

/// The half-open sample range [first, last) of shard `shard` of `shards` over `samples`:
/// contiguous, sizes differing by at most one. Throws std::invalid_argument unless
/// 0 <= shard < shards <= samples.
struct SampleRange {
  std::size_t first = 0, last = 0;
};
[[nodiscard]] SampleRange ShardRange(std::size_t samples, std::size_t shard, std::size_t shards);

struct MonteCarloOptions {
  /// Total samples of the run (>= 1) and its base seed.
  std::size_t samples = 100;
  std::uint64_t seed = 1;
  /// The samples this call runs, within [0, samples); default: all.
  SampleRange range = {0, 0};
  PlantSpread spread;
  /// Sample i plays cases[i % cases.size()] (non-empty).
  std::vector<ValidationCase> cases;
  /// Plant kind and tolerances; its seed is replaced by each sample's seed.
  ValidationOptions validation;
  /// Worker threads (0: every core); the results do not depend on it.
  int threads = 0;
  /// Called (serialised) after each finished sample with the number done and the range's size.
  std::function<void(std::size_t, std::size_t)> progress;

  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

struct MonteCarloSample {
  PlantDraw draw;
  std::size_t case_index = 0;
  ValidationResult result;
};

/// Runs the samples of options.range (all samples when the range is empty), in index order.
[[nodiscard]] std::vector<MonteCarloSample> RunMonteCarlo(const ControllerConfig& config,
                                                          const plant::RobotDescription& nominal,
                                                          const MonteCarloOptions& options);

/// Runs one sample on its own (the replay of a sample of a larger run).
[[nodiscard]] MonteCarloSample RunMonteCarloSample(const ControllerConfig& config,
                                                   const plant::RobotDescription& nominal,
                                                   const MonteCarloOptions& options, std::size_t index);

/// The distribution of a metric over samples (common/statistics.h).
using common::Distribution;
using common::DistributionOf;

}  // namespace omnitune::evaluation
