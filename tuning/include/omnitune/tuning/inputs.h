#pragma once
/// Readers of the documents tuning consumes: ident's `omnitune-models/1` (models.json) and
/// deadzone's `omnitune-deadzone/1` (deadzone.json), formats in INTERFACES.md.
///
/// Only what tuning needs is read, strictly: a missing or ill-typed key, a wrong `format`, a
/// non-positive K or tau or a negative L throws std::invalid_argument "<file>: <key>: found ...,
/// expected ...". Keys tuning does not use are left alone (formats may grow).

#include <array>
#include <optional>
#include <string>

#include "omnitune/ident/dataset.h"
#include "omnitune/tuning/first_order.h"

namespace omnitune::tuning {

/// Fitted spread of a model's parameters (min and max over valid segments).
struct ParameterSpread {
  double K_min = 0.0, K_max = 0.0;
  double tau_min = 0.0, tau_max = 0.0;
  double L_min = 0.0, L_max = 0.0;
};

/// Body axes in the order v, vn, w.
enum class Axis { kV = 0, kVn = 1, kW = 2 };
inline constexpr std::array<const char*, 3> kAxisNames = {"v", "vn", "w"};

struct ModelsInput {
  std::string path;
  FirstOrderModel wheel;                      ///< model.wheel
  std::array<FirstOrderModel, 3> body;        ///< model.body.{v, vn, w}
  std::optional<ParameterSpread> wheel_spread;  ///< statistics.wheel.all (else the envelope of v, vn, w)
  std::array<std::optional<ParameterSpread>, 3> body_spread;  ///< statistics.body.{v, vn, w}
  std::optional<ident::RobotSpec> robot;      ///< top-level "robot" object, when present
};

/// Reads models.json.
[[nodiscard]] ModelsInput ReadModels(const std::string& path);

struct DeadzoneInput {
  std::string path;
  double V0 = 0.0;  ///< compensation.V0 [V], >= 0
  double Vd = 0.0;  ///< compensation.Vd [V], 0 <= Vd <= V0
};

/// Reads deadzone.json.
[[nodiscard]] DeadzoneInput ReadDeadzone(const std::string& path);

}  // namespace omnitune::tuning
