#include "omnitune/control/wheel_pi.h"

#include <algorithm>
#include <cmath>

#include "check.h"

namespace omnitune::control {

using internal::RequireNonNegative;
using internal::RequirePositive;
using internal::ThrowInvalid;

void DeadZoneCompensation::Validate() const {
  RequireNonNegative("dead_zone", "V0", V0);
  RequireNonNegative("dead_zone", "Vd", Vd);
  if (Vd > V0) ThrowInvalid("dead_zone", "Vd", Vd, "Vd <= V0 = " + internal::FormatValue(V0));
}

double CompensateDeadZone(double v_mot, const DeadZoneCompensation& dz) noexcept {
  if (v_mot > dz.Vd) return v_mot - dz.Vd + dz.V0;
  if (v_mot < -dz.Vd) return v_mot + dz.Vd - dz.V0;
  // Inside the band [-Vd, Vd]: a line through 0 that meets the outer branches at +/-V0.
  return dz.Vd > 0.0 ? v_mot * (dz.V0 / dz.Vd) : 0.0;
}

void WheelPiParams::Validate() const {
  RequirePositive("wheel_pi", "Kc", Kc);
  if (!(Ti > 0.0)) ThrowInvalid("wheel_pi", "Ti", Ti, "a value > 0 (+inf disables integration)");
  RequirePositive("wheel_pi", "period", period);
  RequirePositive("wheel_pi", "v_max", v_max);
  dead_zone.Validate();
  if (!(dead_zone.V0 < v_max)) {
    ThrowInvalid("dead_zone", "V0", dead_zone.V0, "V0 < v_max = " + internal::FormatValue(v_max));
  }
  if (anti_windup != AntiWindup::kConditional && anti_windup != AntiWindup::kBackCalculation) {
    ThrowInvalid("wheel_pi", "anti_windup", static_cast<double>(anti_windup),
                 "kConditional or kBackCalculation");
  }
  RequireNonNegative("wheel_pi", "back_calculation_gain", back_calculation_gain);
}

namespace {
const WheelPiParams& Validated(const WheelPiParams& params) {
  params.Validate();
  return params;
}
}  // namespace

WheelPi::WheelPi(const WheelPiParams& params) : params_(Validated(params)) {
  ki_ = std::isfinite(params_.Ti) ? params_.Kc * params_.period / params_.Ti : 0.0;
  const double kb = params_.back_calculation_gain > 0.0
                        ? params_.back_calculation_gain
                        : (std::isfinite(params_.Ti) ? 1.0 / params_.Ti : 0.0);
  kb_ = kb * params_.period;
}

void WheelPi::Reset() noexcept { integral_ = 0.0; }

void WheelPi::set_integral(double integral) noexcept {
  integral_ = std::isfinite(integral) ? integral : 0.0;
}

WheelPiCommand WheelPi::Update(double reference, double measured) noexcept {
  const double error = reference - measured;
  if (!std::isfinite(error)) {
    // A bad sample must not poison the integrator; command zero until the inputs are sane.
    return {0.0, false, false};
  }
  if (params_.reset_on_zero_reference && reference == 0.0) integral_ = 0.0;

  const double increment = ki_ * error;
  const double v_mot = params_.Kc * error + integral_ + increment;
  const double v_comp = CompensateDeadZone(v_mot, params_.dead_zone);
  const double v_max = params_.v_max;
  const double v_out = std::clamp(v_comp, -v_max, v_max);

  WheelPiCommand command;
  command.voltage = v_out;
  command.saturated = v_comp != v_out;
  const DeadZoneCompensation& dz = params_.dead_zone;
  command.in_dead_band = (dz.V0 > 0.0 || dz.Vd > 0.0) && std::abs(v_mot) <= dz.Vd;

  switch (params_.anti_windup) {
    case AntiWindup::kConditional:
      // Integrate unless saturated with the error pushing further into the limit.
      if (!(command.saturated && error * v_comp > 0.0)) integral_ += increment;
      break;
    case AntiWindup::kBackCalculation:
      integral_ += increment + kb_ * (v_out - v_comp);
      break;
  }
  return command;
}

int VoltageToPwm(double voltage, double battery_voltage, int pwm_max) noexcept {
  if (!(battery_voltage > 0.0) || !std::isfinite(battery_voltage) || !std::isfinite(voltage) ||
      pwm_max <= 0) {
    return 0;
  }
  const double limit = static_cast<double>(pwm_max);
  const double pwm = std::clamp(std::round(voltage * limit / battery_voltage), -limit, limit);
  return static_cast<int>(pwm);
}

}  // namespace omnitune::control
