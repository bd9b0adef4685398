#pragma once
// Logs of a four-wheeled robot's ROS driver (50 Hz; secs, nsecs, then per motor sample_period,
// pwm, encoder_delta, ticks_per_rev, angular_speed; the battery voltage in the file name), from
// four motors of different gain and time constant behind a dead zone: the motor-only chain's
// test robot (docs/dataset.md gives the manifest a user writes for them).
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

namespace omnitune::testing {

constexpr double kVbatt = 12.3;       // [V], only in the file names
constexpr double kPwmMax = 255.0;
constexpr double kTicksPerRev = 1440.0;
constexpr double kPeriod = 0.02;      // [s] 50 Hz, what the firmware logs in sample_period
constexpr double kDeadZone = 1.2;     // [V] below it a motor does not turn
constexpr std::array<double, 4> kGain = {3.0, 3.2, 2.9, 3.1};  // [rad/s/V]
constexpr std::array<double, 4> kTau = {0.12, 0.10, 0.14, 0.11};  // [s]

// One log: `levels` [pwm] each held `hold` s, the same on the four motors. Time stamps are the
// driver's receive times: the true sample time plus up to +/- 4 ms of jitter (seeded), split
// into secs (from an epoch near 1.7e9 s) and nsecs; sample_period is the firmware's true period.
// With zero_first_period, the first row logs a sample period of 0 (a driver that has no previous
// sample yet) and an angular speed of 0.
inline std::string MotorLog(const std::vector<double>& levels, double hold, unsigned seed, bool zero_first_period = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.004, 0.004);
  std::string csv = "secs,nsecs";
  for (int m = 0; m < 4; ++m) csv += ",sample_period,pwm,encoder_delta,ticks_per_rev,angular_speed";
  csv += "\n";
  std::array<double, 4> w{}, angle{};
  std::array<long long, 4> ticks_before{};
  const int per_level = static_cast<int>(std::lround(hold / kPeriod));
  const long long epoch = 1700000000;
  const int sub = 10;  // integration steps per sample
  long long k = 0;
  char cell[64];
  for (double pwm : levels) {
    for (int s = 0; s < per_level; ++s, ++k) {
      const double volts = pwm / kPwmMax * kVbatt;
      const double drive = std::fabs(volts) > kDeadZone ? volts - std::copysign(kDeadZone, volts) : 0.0;
      std::array<double, 4> delta{};
      for (int m = 0; m < 4; ++m) {
        const auto i = static_cast<std::size_t>(m);
        for (int j = 0; j < sub; ++j) {
          w[i] += kPeriod / sub / kTau[i] * (kGain[i] * drive - w[i]);
          angle[i] += w[i] * kPeriod / sub;
        }
        const auto ticks = static_cast<long long>(std::floor(angle[i] / (2.0 * M_PI) * kTicksPerRev));
        delta[i] = static_cast<double>(ticks - ticks_before[i]);
        ticks_before[i] = ticks;
      }
      const double t = static_cast<double>(k) * kPeriod + 0.5 + jitter(rng);
      const auto whole = static_cast<long long>(std::floor(t));
      std::snprintf(cell, sizeof cell, "%lld,%lld", epoch + whole,
                    static_cast<long long>(std::llround((t - static_cast<double>(whole)) * 1e9)));
      csv += cell;
      for (int m = 0; m < 4; ++m) {
        const auto i = static_cast<std::size_t>(m);
        const double period = zero_first_period && k == 0 ? 0.0 : kPeriod;
        std::snprintf(cell, sizeof cell, ",%.4f,%.0f,%.0f,%.0f,%.4f", period, pwm, delta[i], kTicksPerRev,
                      period > 0.0 ? delta[i] * 2.0 * M_PI / kTicksPerRev / period : 0.0);
        csv += cell;
      }
      csv += "\n";
    }
  }
  return csv;
}

// The manifest a user writes for these logs (docs/dataset.md), no preprocessing.
inline std::string ForeignManifest(const std::string& speed_of_motor1 = "encoder_delta#1") {
  std::string m =
      "format: omnitune-dataset/1\n"
      "name: rover4\n"
      "read: {time: 'secs + nsecs * 1e-9', sample_period: 'sample_period#1'}\n"
      "channels:\n"
      "  vbatt: {from_filename: 'batt-([0-9.]+)'}\n";
  for (int i = 1; i <= 4; ++i) {
    const std::string n = std::to_string(i);
    m += "  V" + n + ": pwm#" + n + " * vbatt / 255\n";
    const std::string delta = i == 1 ? speed_of_motor1 : "encoder_delta#" + n;
    m += "  w" + n + ": " + delta + " * 2 * _pi / ticks_per_rev#" + n + " / sample_period#" + n + "\n";
  }
  m += "experiments:\n"
       "  - {kind: wheel_step, motion: v, file: steps_batt-12.3.csv, input: [V1, V2, V3, V4], output: [w1, w2, w3, w4]}\n"
       "  - {kind: deadzone, motion: v, file: stairs_batt-12.3.csv, input: [V1, V2, V3, V4], output: [w1, w2, w3, w4]}\n";
  return m;
}


}  // namespace omnitune::testing
