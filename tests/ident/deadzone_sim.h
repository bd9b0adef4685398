#pragma once
// A small simulated dead-zone experiment for the tests: voltage staircases applied to wheels
// with Coulomb friction (static = kinetic = V0), first-order motor dynamics, elastic wind-up
// at rest, and an encoder (quantised, flicker, late-read glitches) or an analogue sensor
// (Gaussian noise).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "omnitune/ident/timeseries.h"

namespace omnitune::testing {

struct SimWheel {
  double v0 = 1.6;            ///< dead zone [V]
  double v0_negative = -1.0;  ///< dead zone for negative voltages [V] (< 0: same as v0)
  double gain = 1.0;          ///< this wheel's voltage = gain * staircase level
};

struct SimStaircase {
  std::vector<double> levels;  ///< staircase levels [V], in the order applied
  double lead = 2.0;           ///< zero input before the first level [s]
  double hold = 2.0;           ///< each level [s]
  double rest = 1.5;           ///< zero input after each level [s] (0: straight to the next)
  double dt = 0.01;            ///< sample period [s]
  double K = 2.7;              ///< rad/s per volt above the dead zone
  double tau = 0.15;           ///< motor time constant [s]
  double windup = 60.0;        ///< elastic deflection at |V| = V0 [encoder ticks]
  bool encoder = true;         ///< encoder (ticks per period) or analogue sensor
  double sigma = 0.05;         ///< analogue noise [rad/s]
  double flicker = 0.05;       ///< encoder: probability of a +-1 tick edge flicker per sample
  double glitch = 0.0;         ///< encoder: probability of a late read (0 now, double next)
  unsigned seed = 1;
};

struct SimLog {
  std::vector<double> t;
  std::vector<std::vector<double>> V;  ///< [wheel][sample] volts
  std::vector<std::vector<double>> y;  ///< [wheel][sample] rad/s
};

inline constexpr double kTicksPerRev = 12288.0;

inline SimLog Simulate(const SimStaircase& s, const std::vector<SimWheel>& wheels) {
  std::vector<double> u;  // staircase value per sample
  auto push = [&](double level, double seconds) {
    const auto n = static_cast<std::size_t>(std::lround(seconds / s.dt));
    for (std::size_t k = 0; k < n; ++k) u.push_back(level);
  };
  push(0.0, s.lead);
  for (double level : s.levels) {
    push(level, s.hold);
    if (s.rest > 0.0) push(0.0, s.rest);
  }
  std::mt19937 rng(s.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double tick = 2.0 * M_PI / kTicksPerRev;  // rad per tick
  SimLog log;
  for (std::size_t k = 0; k < u.size(); ++k) log.t.push_back(100.0 + static_cast<double>(k) * s.dt);
  for (const auto& wheel : wheels) {
    std::vector<double> V(u.size()), y(u.size());
    double w = 0.0, theta = 0.0, deflection = 0.0;
    bool moving = false;
    long last_count = 0;
    int flick = 0;
    double carry = 0.0;
    for (std::size_t k = 0; k < u.size(); ++k) {
      const double v = wheel.gain * u[k];
      V[k] = v;
      const double v0 = (v < 0.0 && wheel.v0_negative > 0.0) ? wheel.v0_negative : wheel.v0;
      const double excess = std::abs(v) - v0;
      if (!moving && excess > 0.0) moving = true;
      const double sign = v > 0 ? 1.0 : -1.0;
      const double target = (moving && excess > 0.0) ? s.K * excess * sign : 0.0;
      w += s.dt / s.tau * (target - w);
      if (moving && excess <= 0.0 && std::abs(w) < 0.05) {
        moving = false;
        w = 0.0;
      }
      // Elastic wind-up at rest, relaxing with a 50 ms time constant.
      const double wind_target = moving ? 0.0 : s.windup * tick * std::clamp(v / v0, -1.0, 1.0);
      const double d_def = s.dt / 0.05 * (wind_target - deflection);
      deflection += d_def;
      theta += w * s.dt + d_def;
      if (s.encoder) {
        const long count = static_cast<long>(std::floor(theta / tick));
        double reading = static_cast<double>(count - last_count);
        last_count = count;
        const int new_flick = uni(rng) < s.flicker ? 1 : 0;
        reading += new_flick - flick;
        flick = new_flick;
        reading += carry;
        carry = 0.0;
        if (s.glitch > 0.0 && uni(rng) < s.glitch) {
          carry = reading;
          reading = 0.0;
        }
        y[k] = reading * tick / s.dt;
      } else {
        y[k] = w + (d_def / s.dt) + s.sigma * gauss(rng);
      }
    }
    log.V.push_back(std::move(V));
    log.y.push_back(std::move(y));
  }
  return log;
}

inline ident::TimeSeries ToTimeSeries(const SimLog& log, const std::string& source = "sim.csv") {
  ident::TimeSeries ts(source);
  ts.set_time(log.t);
  for (std::size_t i = 0; i < log.V.size(); ++i)
    ts.SetChannel("V" + std::to_string(i + 1), log.V[i]);
  for (std::size_t i = 0; i < log.y.size(); ++i)
    ts.SetChannel("w" + std::to_string(i + 1), log.y[i]);
  return ts;
}

/// CSV with a header `t,V1..,w1..`.
inline std::string ToCsv(const SimLog& log) {
  std::ostringstream out;
  out.precision(10);
  out << "t";
  for (std::size_t i = 0; i < log.V.size(); ++i) out << ",V" << i + 1;
  for (std::size_t i = 0; i < log.y.size(); ++i) out << ",w" << i + 1;
  out << "\n";
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    out << log.t[k];
    for (const auto& v : log.V) out << ',' << v[k];
    for (const auto& y : log.y) out << ',' << y[k];
    out << '\n';
  }
  return out.str();
}

inline std::vector<std::string> Names(const std::string& prefix, std::size_t n) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(prefix + std::to_string(i + 1));
  return out;
}

/// Levels start, start + step, ... (count of them).
inline std::vector<double> Ladder(double start, double step, std::size_t count) {
  std::vector<double> out;
  for (std::size_t i = 0; i < count; ++i) out.push_back(start + step * static_cast<double>(i));
  return out;
}

}  // namespace omnitune::testing
