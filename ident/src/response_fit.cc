#include "omnitune/ident/response_fit.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "omnitune/common/module.h"

namespace omnitune::ident {

void ResponseFitOptions::Validate() const {
  auto bad = [](const char* field, double v, const char* c) {
    throw std::invalid_argument(std::string("ResponseFitOptions.") + field + " = " + std::to_string(v) +
                                ": expected " + c);
  };
  if (!(tau_min > 0.0)) bad("tau_min", tau_min, "> 0 s");
  if (!(tau_max > tau_min)) bad("tau_max", tau_max, "> tau_min");
  if (!(dead_time_max >= 0.0)) bad("dead_time_max", dead_time_max, ">= 0 s");
  if (!(min_input_std >= 0.0)) bad("min_input_std", min_input_std, ">= 0");
  if (max_iterations < 1) bad("max_iterations", max_iterations, ">= 1");
}

const char* ToString(ResponseFitStatus status) noexcept {
  switch (status) {
    case ResponseFitStatus::kOk: return "ok";
    case ResponseFitStatus::kNotExcited: return "not_excited";
    case ResponseFitStatus::kTooFew: return "too_few";
    case ResponseFitStatus::kNotConverged: return "not_converged";
  }
  return "?";
}

ResponseFitResult FitFirstOrderResponse(double T, const std::vector<double>& u, const std::vector<double>& y,
                                        const ResponseFitOptions& options) {
  options.Validate();
  if (!(T > 0.0) || !std::isfinite(T)) {
    throw std::invalid_argument("response fit: sample period " + std::to_string(T) + " s, expected > 0");
  }
  if (u.size() != y.size()) {
    throw std::invalid_argument("response fit: " + std::to_string(u.size()) + " input and " +
                                std::to_string(y.size()) + " output samples, expected the same count");
  }
  // The fit itself is in the fitting module (response_fit_problem.cc, libomnitune_fit.so), with
  // Ceres' solver and its libraries.
  using Entry = void (*)(double, const std::vector<double>*, const std::vector<double>*, const ResponseFitOptions*,
                         ResponseFitResult*);
  static const auto fit = reinterpret_cast<Entry>(common::ModuleSymbol("omnitune_fit", "omnitune_fit_response"));
  ResponseFitResult result;
  fit(T, &u, &y, &options, &result);
  return result;
}

}  // namespace omnitune::ident
