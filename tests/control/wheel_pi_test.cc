// Wheel PI: dead-zone compensation (Algorithm 1), hand-computed sequences, anti-windup, PWM.
#include "omnitune/control/wheel_pi.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace omnitune::control {
namespace {

// Hand-computed values below are exact in a few ulps; 1e-12 V is far below anything physical.
constexpr double kWheelTol = 1e-12;

WheelPiParams HandParams() {
  WheelPiParams p;
  p.Kc = 0.5;
  p.Ti = 0.1;
  p.period = 0.01;  // Kc * T / Ti = 0.05 V/(rad/s) per step
  p.v_max = 3.0;
  p.dead_zone = {1.0, 0.4};
  return p;
}

TEST(DeadZoneCompensation, FollowsAlgorithm1) {
  const DeadZoneCompensation dz{1.3030, 0.5212};
  EXPECT_NEAR(CompensateDeadZone(2.0, dz), 2.0 - 0.5212 + 1.3030, kWheelTol);
  EXPECT_NEAR(CompensateDeadZone(-2.0, dz), -2.0 + 0.5212 - 1.3030, kWheelTol);
  EXPECT_NEAR(CompensateDeadZone(0.25, dz), 0.25 * 1.3030 / 0.5212, kWheelTol);
  EXPECT_NEAR(CompensateDeadZone(-0.25, dz), -0.25 * 1.3030 / 0.5212, kWheelTol);
  EXPECT_EQ(CompensateDeadZone(0.0, dz), 0.0);
  // Continuous at the band edges, where both branches give +/- V0.
  EXPECT_NEAR(CompensateDeadZone(0.5212, dz), 1.3030, kWheelTol);
  EXPECT_NEAR(CompensateDeadZone(-0.5212, dz), -1.3030, kWheelTol);
  EXPECT_NEAR(CompensateDeadZone(0.5212 + 1e-9, dz), 1.3030 + 1e-9, 1e-12);
  // Vd = 0: a pure offset of V0 outside 0, and 0 V at 0 (Algorithm 1 would give -V0 here).
  const DeadZoneCompensation step{1.5, 0.0};
  EXPECT_EQ(CompensateDeadZone(0.0, step), 0.0);
  EXPECT_NEAR(CompensateDeadZone(0.1, step), 1.6, kWheelTol);
  EXPECT_NEAR(CompensateDeadZone(-0.1, step), -1.6, kWheelTol);
  // Disabled: the identity.
  EXPECT_EQ(CompensateDeadZone(0.7, DeadZoneCompensation{}), 0.7);
}

TEST(DeadZoneCompensation, ComposedWithTheDeadZoneIsIdentityOutsideTheBand) {
  // A motor with dead zone V0 passes V - V0 sign(V) for |V| > V0; compensation then gives
  // V_mot - Vd sign(V_mot): the identity shifted by the reduced dead zone Vd only.
  const DeadZoneCompensation dz{1.3030, 0.5212};
  for (double v_mot = 0.6; v_mot < 20.0; v_mot += 0.37) {
    const double v = CompensateDeadZone(v_mot, dz);
    EXPECT_NEAR(v - dz.V0, v_mot - dz.Vd, kWheelTol);
    const double vn = CompensateDeadZone(-v_mot, dz);
    EXPECT_NEAR(vn + dz.V0, -v_mot + dz.Vd, kWheelTol);
  }
}

TEST(WheelPi, MatchesHandComputedSequence) {
  WheelPi pi(HandParams());
  struct Step {
    double ref, meas, voltage, integral;
    bool saturated, in_band;
  };
  // Worked by hand: e = r - y; I += 0.05 e; V_mot = 0.5 e + I; V = DZ(V_mot); clamp to 3 V.
  const Step steps[] = {
      {2.0, 0.0, 1.7, 0.1, false, false},      // V_mot = 1.1 -> 1.1 - 0.4 + 1.0
      {2.0, 1.5, 0.9375, 0.125, false, true},  // V_mot = 0.375 -> x 2.5 in the band
      {2.0, 2.5, -0.375, 0.1, false, true},    // V_mot = -0.15 -> x 2.5
      {2.0, 4.0, -1.6, 0.0, false, false},     // V_mot = -1.0 -> -1.0 + 0.4 - 1.0
      {10.0, 0.0, 3.0, 0.0, true, false},      // V = 6.1 saturates: increment discarded
      {0.0, 1.0, -1.15, -0.05, false, false},  // ref 0 clears I first; V_mot = -0.55
  };
  int k = 0;
  for (const Step& s : steps) {
    SCOPED_TRACE("step " + std::to_string(++k));
    const WheelPiCommand c = pi.Update(s.ref, s.meas);
    EXPECT_NEAR(c.voltage, s.voltage, kWheelTol);
    EXPECT_NEAR(pi.integral(), s.integral, kWheelTol);
    EXPECT_EQ(c.saturated, s.saturated);
    EXPECT_EQ(c.in_dead_band, s.in_band);
  }
  pi.Reset();
  EXPECT_EQ(pi.integral(), 0.0);
}

TEST(WheelPi, ZeroReferenceResetIsOptional) {
  WheelPiParams p = HandParams();
  p.reset_on_zero_reference = false;
  WheelPi pi(p);
  (void)pi.Update(2.0, 0.0);  // I = 0.1
  const WheelPiCommand c = pi.Update(0.0, 0.0);
  EXPECT_NEAR(pi.integral(), 0.1, kWheelTol);
  EXPECT_NEAR(c.voltage, 0.1 * 2.5, kWheelTol);  // V_mot = I = 0.1, in the band
}

// A wheel that cannot reach the reference (stalled): the integrator must stay bounded.
double RunStalled(AntiWindup scheme, int steps) {
  WheelPiParams p = HandParams();
  p.anti_windup = scheme;
  WheelPi pi(p);
  double max_abs = 0.0;
  for (int k = 0; k < steps; ++k) {
    const WheelPiCommand c = pi.Update(50.0, 0.0);
    EXPECT_TRUE(c.saturated);
    EXPECT_DOUBLE_EQ(c.voltage, 3.0);
    max_abs = std::max(max_abs, std::abs(pi.integral()));
  }
  return max_abs;
}

TEST(WheelPi, ConditionalIntegrationFreezesTheIntegratorUnderSaturation) {
  // From zero, the first output is already saturated: nothing is ever integrated.
  EXPECT_EQ(RunStalled(AntiWindup::kConditional, 10000), 0.0);
}

TEST(WheelPi, BackCalculationKeepsTheIntegratorBounded) {
  // I += ki e + kb (v_max - V) with V = Kc e + I + ki e - Vd + V0 has the fixed point
  // I* = ki e / kb - (Kc e + ki e + V0 - Vd - v_max) = 25 - 25.1 = -0.1 V for e = 50 rad/s,
  // ki = 0.05, kb = T / Ti = 0.1, reached geometrically (factor 1 - kb = 0.9 per step).
  EXPECT_LT(RunStalled(AntiWindup::kBackCalculation, 10000), 0.2);
  WheelPiParams p = HandParams();
  p.anti_windup = AntiWindup::kBackCalculation;
  WheelPi pi(p);
  for (int k = 0; k < 1000; ++k) (void)pi.Update(50.0, 0.0);
  EXPECT_NEAR(pi.integral(), -0.1, 1e-9);
}

TEST(WheelPi, WithoutAntiWindupTheIntegratorWouldGrow) {
  // Sanity check of the test above: the unconstrained increments add up to 0.05 * 50 per step.
  WheelPiParams p = HandParams();
  p.v_max = 1e9;
  WheelPi pi(p);
  for (int k = 0; k < 1000; ++k) (void)pi.Update(50.0, 0.0);
  EXPECT_NEAR(pi.integral(), 2500.0, 1e-6);
}

TEST(WheelPi, RecoversQuicklyAfterSaturation) {
  // After a long saturated stretch the output leaves saturation as soon as the error reverses.
  WheelPi pi(HandParams());
  for (int k = 0; k < 1000; ++k) (void)pi.Update(50.0, 0.0);
  const WheelPiCommand c = pi.Update(1.0, 2.0);
  EXPECT_FALSE(c.saturated);
  EXPECT_LT(c.voltage, 0.0);
}

TEST(WheelPi, NonFiniteInputsCommandZeroAndKeepState) {
  WheelPi pi(HandParams());
  (void)pi.Update(2.0, 0.0);
  const WheelPiCommand c = pi.Update(std::numeric_limits<double>::quiet_NaN(), 0.0);
  EXPECT_EQ(c.voltage, 0.0);
  EXPECT_NEAR(pi.integral(), 0.1, kWheelTol);
}

TEST(WheelPi, InfiniteTiIsProportionalOnly) {
  WheelPiParams p = HandParams();
  p.Ti = std::numeric_limits<double>::infinity();
  p.dead_zone = {};
  WheelPi pi(p);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(pi.Update(2.0, 0.0).voltage, 1.0, kWheelTol);
  EXPECT_EQ(pi.integral(), 0.0);
}

void ExpectInvalid(const WheelPiParams& p, const std::string& needle) {
  try {
    WheelPi pi(p);
    ADD_FAILURE() << "expected std::invalid_argument containing '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(WheelPiParams, ValidateNamesFieldValueAndConstraint) {
  WheelPiParams p = HandParams();
  p.Kc = -1.0;
  ExpectInvalid(p, "wheel_pi: Kc = -1, expected a finite value > 0");
  p = HandParams();
  p.Ti = 0.0;
  ExpectInvalid(p, "wheel_pi: Ti = 0, expected a value > 0");
  p = HandParams();
  p.period = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalid(p, "wheel_pi: period = nan");
  p = HandParams();
  p.v_max = 0.0;
  ExpectInvalid(p, "wheel_pi: v_max = 0");
  p = HandParams();
  p.dead_zone = {0.5, 0.6};
  ExpectInvalid(p, "dead_zone: Vd = 0.6, expected Vd <= V0 = 0.5");
  p = HandParams();
  p.dead_zone = {-0.5, 0.0};
  ExpectInvalid(p, "dead_zone: V0 = -0.5, expected a finite value >= 0");
  p = HandParams();
  p.dead_zone = {5.0, 1.0};
  ExpectInvalid(p, "dead_zone: V0 = 5, expected V0 < v_max = 3");
  p = HandParams();
  p.back_calculation_gain = -2.0;
  ExpectInvalid(p, "wheel_pi: back_calculation_gain = -2");
  // The defaults leave the gains unset, which is an error, not a silent zero controller.
  ExpectInvalid(WheelPiParams{}, "wheel_pi: Kc = 0");
}

TEST(VoltageToPwm, ScalesRoundsAndClamps) {
  EXPECT_EQ(VoltageToPwm(12.0, 24.0), 512);  // 511.5 rounds away from zero
  EXPECT_EQ(VoltageToPwm(-12.0, 24.0), -512);
  EXPECT_EQ(VoltageToPwm(0.0, 24.0), 0);
  EXPECT_EQ(VoltageToPwm(24.0, 24.0), 1023);
  EXPECT_EQ(VoltageToPwm(30.0, 24.0), 1023);
  EXPECT_EQ(VoltageToPwm(-30.0, 24.0), -1023);
  EXPECT_EQ(VoltageToPwm(6.0, 12.0, 255), 128);
  EXPECT_EQ(VoltageToPwm(6.0, 0.0), 0);
  EXPECT_EQ(VoltageToPwm(6.0, std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_EQ(VoltageToPwm(std::numeric_limits<double>::infinity(), 24.0), 0);
}

}  // namespace
}  // namespace omnitune::control
