#include "omnitune/tuning/imc_pi.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "omnitune/tuning/first_order.h"

namespace omnitune::tuning {

void ImcPiOptions::Validate() const {
  if (!std::isfinite(tau_cl) || tau_cl < 0.0) {
    throw std::invalid_argument(fmt::format("--tau-cl: found {}, expected a closed-loop time constant > 0 s", tau_cl));
  }
  if (tau_cl == 0.0 && (!std::isfinite(speedup) || speedup <= 0.0)) {
    throw std::invalid_argument(fmt::format("--pi-speedup: found {}, expected a factor > 0 (tau_cl = tau / speed-up)", speedup));
  }
}

ImcPiResult TuneImcPi(const FirstOrderModel& plant, const ImcPiOptions& options) {
  plant.Validate("wheel model");
  options.Validate();
  ImcPiResult r;
  r.tau_cl = options.tau_cl > 0.0 ? options.tau_cl : plant.tau / options.speedup;
  r.Kc = plant.tau / (plant.K * (r.tau_cl + plant.L));  // eq. 5
  r.Ti = plant.tau;
  return r;
}

}  // namespace omnitune::tuning
