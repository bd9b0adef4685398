#pragma once
/// C99 sources of the wheel loops for a microcontroller (`omnitune export --format firmware`).
///
/// `omnitune_wheel_loop.h` / `omnitune_wheel_loop.c`: per motor the discrete IMC PI that
/// control::WheelPi runs (the same update, term for term), the dead-zone compensation (paper
/// Algorithm 1), the anti-windup and the saturation, with the gains of the controller (its
/// `motor_pi` list when it has one, else `wheel_pi` for every motor). No heap, no `double`, no
/// libm; state in one struct the caller owns. Two arithmetics:
/// - float (default): 32-bit float throughout (AVR: software float; Cortex-M4F: the FPU);
/// - Q16.16 (`fixed_point`): int32_t values with 16 fraction bits and 64-bit products; the
///   export refuses a controller whose values or products could leave the format, or whose
///   integral gain would keep fewer than 100 quanta, naming the gain and the bound.
///
/// API: omnitune_wheel_loop_init(&loop), omnitune_wheel_loop_step(&loop, motor, w_ref,
/// w_measured) -> voltage [V] (call once per motor and period), omnitune_voltage_to_pwm(voltage,
/// supply, pwm_max).

#include <string>
#include <utility>
#include <vector>

#include "omnitune/control/runtime_file.h"
#include "omnitune/tuning/controller_config.h"

namespace omnitune::tuning {

/// The two files, (name, text), for `config`; throws std::invalid_argument for a configuration
/// the chosen arithmetic cannot hold (naming the gain and the bound).
[[nodiscard]] std::vector<std::pair<std::string, std::string>> ExportFirmware(const ControllerConfig& config,
                                                                              const control::WriteOptions& options);

/// The per-motor gains the firmware runs: `motor_pi` when given, else `wheel_pi` for each motor.
struct FirmwareMotor {
  std::string name;
  double Kc = 0.0, Ti = 0.0;
};
[[nodiscard]] std::vector<FirmwareMotor> FirmwareMotors(const ControllerConfig& config);

/// The largest wheel speed the Q16.16 bounds are derived from [rad/s]: 1.5 x K v_max of the
/// fastest motor (a measured speed beyond the model's steady state by half).
[[nodiscard]] double FirmwareSpeedBound(const ControllerConfig& config);

}  // namespace omnitune::tuning
