#pragma once
/// Wheel angular-speed PI with dead-zone compensation, anti-windup and saturation.
///
/// One update at period T [s], error e_k = r_k - y_k [rad/s]:
///
///   I_k   = I_{k-1} + Kc * T / Ti * e_k                 integral term [V] (backward Euler)
///   V_mot = Kc * e_k + I_k                              PI output [V]      (paper eq. 5 gains)
///   V     = DZ(V_mot)                                   dead-zone compensation (Algorithm 1)
///   V_out = clamp(V, -v_max, +v_max)                    saturation [V]
///
/// Kc [V/(rad/s)] and Ti [s] are the IMC gains of the paper's eq. 5 (Kc = tau / (K (tau_cl + L)),
/// Ti = tau); the authors used Kc = 0.5480, Ti = 0.2087 s, T = 0.01 s, v_max = 24 V.
///
/// Dead-zone compensation, paper Algorithm 1 (a Hammerstein block), with V0 [V] the voltage at
/// which the motor starts turning and Vd [V] the reduced dead zone the PI sees (Vd <= V0):
///
///   V_mot >  Vd:          V = V_mot - Vd + V0
///   -Vd <= V_mot <= Vd:   V = V_mot * V0 / Vd      (V = 0 when Vd = 0)
///   V_mot < -Vd:          V = V_mot + Vd - V0
///
/// The map is continuous and odd. (Algorithm 1 tests V_mot > -Vd for the band; at V_mot = -Vd both
/// branches give -V0, so the only difference is Vd = 0, where Algorithm 1 maps 0 V to -V0 and this
/// implementation maps it to 0 V.)
///
/// Anti-windup:
/// - kConditional (the authors' choice): the step's integral increment is discarded when the
///   compensated output exceeds v_max and the error pushes it further out (sign(e) = sign(V)).
/// - kBackCalculation: I_k += Kb * T * (V_out - V), Kb = back_calculation_gain [1/s] (1/Ti if 0),
///   which bleeds the integrator while saturated.
/// With reset_on_zero_reference (the authors' code) the integrator is cleared whenever r_k == 0.
///
/// Sousa, Costa, Sobreira, Moreira, "A Feed Forward Trajectory Control Algorithm for
/// Omnidirectional Robots", eq. 5 and Algorithm 1; Rivera, Morari and Skogestad 1986 (IMC).

namespace omnitune::control {

/// Dead-zone compensation parameters (paper Algorithm 1) [V]. V0 = Vd = 0 disables it.
struct DeadZoneCompensation {
  /// V0 [V]: voltage at which the motor starts rotating, >= 0 (the paper: 1.3030 V).
  double V0 = 0.0;
  /// Vd [V]: the reduced dead zone seen by the PI, 0 <= Vd <= V0 (the paper: 0.5212 V).
  double Vd = 0.0;

  /// Throws std::invalid_argument naming the field, its value and the constraint.
  void Validate() const;
};

/// Algorithm 1: the compensated voltage V for the PI output V_mot [V]. Never throws.
[[nodiscard]] double CompensateDeadZone(double v_mot, const DeadZoneCompensation& dz) noexcept;

enum class AntiWindup {
  /// Conditional integration: freeze the integrator while saturated in the error's direction.
  kConditional,
  /// Back-calculation: feed the saturation excess back into the integrator with gain Kb.
  kBackCalculation,
};

struct WheelPiParams {
  /// Kc [V/(rad/s)]: proportional gain, finite and > 0.
  double Kc = 0.0;  // V/(rad/s)
  /// Ti [s]: integral time, > 0; +infinity disables the integral action.
  double Ti = 0.0;  // s
  /// T [s]: control period, finite and > 0 (the authors: 0.01 s).
  double period = 0.01;  // s
  /// v_max [V]: saturation, finite and > 0 (the authors: 24 V).
  double v_max = 24.0;  // V, saturation
  /// Dead-zone compensation applied to the PI output before saturation; V0 < v_max.
  DeadZoneCompensation dead_zone;  // paper Algorithm 1 [V]
  /// Anti-windup scheme.
  AntiWindup anti_windup = AntiWindup::kConditional;
  /// Kb [1/s] for kBackCalculation, finite and >= 0; 0 selects 1/Ti.
  double back_calculation_gain = 0.0;  // 1/s, 0 -> 1/Ti
  /// Clear the integrator whenever the reference is exactly 0 (the authors' code does).
  bool reset_on_zero_reference = true;  // the authors reset the integrator when ref == 0

  /// Throws std::invalid_argument naming the field, its value and the constraint.
  void Validate() const;
};

/// The result of one PI update.
struct WheelPiCommand {
  /// Motor voltage [V] after compensation and saturation, in [-v_max, v_max].
  double voltage = 0.0;
  /// True when the compensated voltage was clipped to +/- v_max.
  bool saturated = false;
  /// True when the PI output fell in the compensated band [-Vd, Vd] (compensation enabled).
  bool in_dead_band = false;
};

/// Discrete PI for one wheel. Construction validates (and may throw); Update never throws or
/// allocates.
class WheelPi {
 public:
  explicit WheelPi(const WheelPiParams& params);

  /// Clears the integrator.
  void Reset() noexcept;

  /// One control period: reference and measured wheel speed [rad/s] -> motor voltage.
  [[nodiscard]] WheelPiCommand Update(double reference, double measured) noexcept;

  [[nodiscard]] const WheelPiParams& params() const noexcept { return params_; }

  /// Integral term I [V] (state after the last update).
  [[nodiscard]] double integral() const noexcept { return integral_; }

  /// Sets the integral term I [V], e.g. for bumpless transfer; non-finite values clear it.
  void set_integral(double integral) noexcept;

 private:
  const WheelPiParams params_;
  double ki_ = 0.0;  // Kc * T / Ti [V/(rad/s)]
  double kb_ = 0.0;  // Kb * T [-]
  double integral_ = 0.0;
};

/// PWM count for a voltage [V] at the battery voltage [V]: round(voltage * pwm_max / battery),
/// clamped to [-pwm_max, pwm_max] (the authors: pwm_max = 1023). Returns 0 for a battery voltage
/// that is not finite and > 0, or a non-finite voltage.
[[nodiscard]] int VoltageToPwm(double voltage, double battery_voltage, int pwm_max = 1023) noexcept;

}  // namespace omnitune::control
