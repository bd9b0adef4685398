#pragma once
// Portable random numbers: std::mt19937_64 is fully specified by the standard, the distributions
// are not, so the ones the simulation needs are written out here (bit-identical everywhere).

#include <cmath>
#include <cstdint>
#include <random>

#include "omnitune/control/axis.h"

namespace omnitune::plant {

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1).
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Standard normal (Box-Muller).
  double Normal() {
    double u1 = Uniform();
    while (u1 <= 0.0) u1 = Uniform();
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * control::kPi * u2);
  }

 private:
  std::mt19937_64 engine_;
};

/// SplitMix64 finaliser: decorrelates nearby seeds.
inline std::uint64_t MixSeed(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace omnitune::plant
