#include "omnitune/tuning/feedforward.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace omnitune::tuning {

FeedforwardGains FeedforwardFor(const FirstOrderModel& body) {
  body.Validate("body model");
  return {1.0 / body.K, body.tau / body.K};
}

int FutureWindowSize(double time_window, double speed, double spacing) {
  if (!std::isfinite(time_window) || time_window <= 0.0) {
    throw std::invalid_argument(fmt::format("--time-window: found {}, expected a window > 0 s", time_window));
  }
  if (!std::isfinite(speed) || speed <= 0.0) {
    throw std::invalid_argument(fmt::format("--speeds: found {}, expected a speed > 0 m/s", speed));
  }
  if (!std::isfinite(spacing) || spacing <= 0.0) {
    throw std::invalid_argument(fmt::format("--point-spacing: found {}, expected a spacing > 0 m", spacing));
  }
  // Half-way cases (0.40 s at 0.75 m/s is 7.5 points) round up; the 1e-9 absorbs binary error.
  const double points = time_window * speed / spacing;
  const long m = std::lround(std::floor(points + 0.5 + 1e-9));
  return static_cast<int>(std::max<long>(m, kMinWindowSize));
}

}  // namespace omnitune::tuning
