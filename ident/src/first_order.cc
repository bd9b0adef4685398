#include "omnitune/ident/first_order.h"

#include <fmt/format.h>
#include <stdexcept>

namespace omnitune::ident {

std::vector<double> Simulate(const FirstOrderModel& model, double y0, double T,
                             const std::vector<double>& u, double u_before) {
  std::vector<double> y(u.size());
  SimulateFirstOrder(model.K, model.tau, model.L, y0, T, u, u_before, u.size(),
                     [&y](std::size_t k, double v) { y[k] = v; });
  return y;
}

void FirstOrderModel::Validate(const std::string& what) const {
  if (!std::isfinite(K) || K <= 0.0) {
    throw std::invalid_argument(fmt::format("{}.K: found {}, expected a finite gain > 0", what, K));
  }
  if (!std::isfinite(tau) || tau <= 0.0) {
    throw std::invalid_argument(fmt::format("{}.tau: found {}, expected a finite time constant > 0 s", what, tau));
  }
  if (!std::isfinite(L) || L < 0.0) {
    throw std::invalid_argument(fmt::format("{}.L: found {}, expected a finite dead time >= 0 s", what, L));
  }
}

}  // namespace omnitune::ident
