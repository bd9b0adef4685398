#include "omnitune/ident/first_order.h"

namespace omnitune::ident {

std::vector<double> Simulate(const FirstOrderModel& model, double y0, double T,
                             const std::vector<double>& u, double u_before) {
  std::vector<double> y(u.size());
  SimulateFirstOrder(model.K, model.tau, model.L, y0, T, u, u_before, u.size(),
                     [&y](std::size_t k, double v) { y[k] = v; });
  return y;
}

}  // namespace omnitune::ident
