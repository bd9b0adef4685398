#pragma once
/// The whole tuning step: wheel IMC PI (eq. 5), pose Bessel PD (eqs. 6-8), feed-forward and
/// window sizes (eq. 9, section 4.2), dead-zone compensation carried from deadzone.json, and
/// the discrete-time margins of every loop at its real rate, nominal and over the uncertainty
/// region of models.json: the 2^3 corners of every group's box (one motor in one motion, one
/// body motion; ident's `uncertainty`), never corners that mix groups. When the bound fails at
/// a corner, the parameter that drives it is named with the value at which the loop passes.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "omnitune/tuning/bessel_pd.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/imc_pi.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/tuning/margins.h"

namespace omnitune::tuning {

enum class BodyGain {
  kUnit,    ///< K = 1 for the pose design (the paper's choice)
  kFitted,  ///< the fitted median K (what the authors' code ran)
};

struct TuneOptions {
  ImcPiOptions pi;                     ///< --pi-speedup / --tau-cl
  BesselPdOptions pd;                  ///< --settling-time, pole source, pose period (--pose-period)
  /// pd.settling_time is the default (the paper's 0.7 s), not the user's: when it is infeasible
  /// for the models, the settling time inside every axis's feasible range nearest to it (a tenth
  /// of the range in from its ends) is used instead, with a note.
  bool settling_time_is_default = false;
  BodyGain body_gain = BodyGain::kUnit;  ///< --body-gain
  double wheel_period = 0.01;          ///< wheel loop period [s] (--wheel-period), in [1e-4, 10]
  double v_max = 24.0;                 ///< wheel voltage saturation [V] (--v-max), > 0
  std::string feedforward_mode = "full";  ///< --feedforward full|velocity|none|paper
  double time_window = 0.40;           ///< future window [s] (--time-window), > 0
  double point_spacing = 0.04;         ///< trajectory point spacing at nominal speed [m], > 0
  std::vector<double> speeds = {0.5, 0.75, 1.0};  ///< speeds for the table of M [m/s]
  double max_ms = 2.0;                 ///< acceptance bound on Ms (--max-ms), > 1
  /// Fail (not only warn) also when a corner of the fitted spread is unstable or exceeds max_ms.
  bool check_spread = true;

  /// Throws std::invalid_argument naming the option.
  void Validate() const;
};

/// Margins of one loop: nominal (the design model) and at the corners of the fitted spread.
struct LoopReport {
  std::string name;        ///< "wheel_pi", "v", "vn", "w"
  FirstOrderModel model;   ///< the design model
  LoopMargins nominal;
  std::vector<FirstOrderModel> corner_models;  ///< empty when no statistics
  std::vector<std::string> corner_groups;      ///< the box each corner belongs to
  std::vector<LoopMargins> corners;
  std::size_t worst_corner = 0;  ///< index of the largest Ms (an unstable corner first)
  /// When a corner fails: which parameter drives it and what value would pass ("" otherwise).
  std::string diagnosis;
  bool spread_stable = true;     ///< every corner stable
  double worst_ms = 0.0;         ///< largest Ms over the corners (0 if none)
};

struct TuneResult {
  enum class Status {
    kOk,             ///< gains written, every checked loop stable with Ms <= max_ms
    kInfeasible,     ///< a pose axis cannot meet the settling time: no gains (see messages)
    kMarginsFailed,  ///< gains computed but a loop is unstable or its Ms exceeds max_ms
  };
  Status status = Status::kOk;
  std::vector<std::string> messages;  ///< why the status is not kOk, and warnings
  std::vector<std::string> notes;     ///< informational (e.g. no dead-zone compensation)
  ControllerConfig config;            ///< complete unless kInfeasible
  ImcPiResult pi;
  std::array<BesselPdResult, 3> pd;
  LoopReport wheel;
  std::array<LoopReport, 3> pose;
  /// With per-motor gains (config.motor_pi): each motor's loop, on its own model and region.
  std::vector<LoopReport> motors;
};

/// Tunes every loop. Throws std::invalid_argument for invalid options or models; an infeasible
/// request or failed margins are reported in the result.
[[nodiscard]] TuneResult Tune(const ModelsInput& models, const std::optional<DeadzoneInput>& deadzone,
                              const control::WheelLayout& robot, const TuneOptions& options = {});

}  // namespace omnitune::tuning
