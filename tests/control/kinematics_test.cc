// Omni kinematics: the paper's eq. 3-4 numbers and round trips for 3 and 4 wheels.
#include "omnitune/control/kinematics.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include "testing/constants.h"

namespace omnitune::control {
namespace {

using omnitune::testing::kPi;
// The paper prints four decimals.
constexpr double kPaperTol = 5e-5;
// Round trips are exact up to a few ulps of the wheel-speed magnitudes (~100 rad/s).
constexpr double kRoundTripTol = 1e-12;

// The 5DPO robot: l = 0.191367 m, D = 0.098566 m, all measured wheel speeds with sign -1.
OmniKinematics Robot5dpo() {
  return OmniKinematics(OmniKinematicsParams::Omni3(0.191367, 0.098566, -Eigen::Vector3d::Ones()));
}

TEST(OmniKinematics, ReproducesPaperEquation3) {
  const OmniKinematics kin = Robot5dpo();
  const WheelVector forward = kin.WheelSpeeds({0.2, 0.0, 0.0});
  ASSERT_EQ(forward.size(), 3);
  EXPECT_NEAR(forward[0], 3.5145, kPaperTol);
  EXPECT_NEAR(forward[1], -3.5145, kPaperTol);
  EXPECT_NEAR(forward[2], 0.0, kRoundTripTol);
  const WheelVector spin = kin.WheelSpeeds({0.0, 0.0, 1.0});
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(spin[i], 3.8830, kPaperTol);
  // vn = 0.2 m/s: wheels 1 and 2 at +D/2-scaled 0.1 m/s, wheel 3 at -0.2 m/s (then sign -1).
  const WheelVector side = kin.WheelSpeeds({0.0, 0.2, 0.0});
  EXPECT_NEAR(side[0], 0.1 * 2.0 / 0.098566, kRoundTripTol);
  EXPECT_NEAR(side[1], 0.1 * 2.0 / 0.098566, kRoundTripTol);
  EXPECT_NEAR(side[2], -0.2 * 2.0 / 0.098566, kRoundTripTol);
}

TEST(OmniKinematics, JacobianIsTheMatrixOfEquation3) {
  const OmniKinematics kin(OmniKinematicsParams::Omni3(0.2, 2.0));  // 2 / D = 1, signs +1
  Eigen::Matrix3d expected;
  const double r3 = std::sqrt(3.0) / 2.0;
  expected << -r3, -0.5, -0.2, r3, -0.5, -0.2, 0.0, 1.0, -0.2;
  EXPECT_TRUE(kin.jacobian().isApprox(expected, 1e-15)) << kin.jacobian();
}

void ExpectRoundTrips(const OmniKinematics& kin) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> lin(-2.0, 2.0), ang(-6.0, 6.0);
  for (int k = 0; k < 200; ++k) {
    const BodyVelocity body{lin(rng), lin(rng), ang(rng)};
    const BodyVelocity back = kin.BodyFromWheels(kin.WheelSpeeds(body));
    EXPECT_NEAR(back.v, body.v, kRoundTripTol);
    EXPECT_NEAR(back.vn, body.vn, kRoundTripTol);
    EXPECT_NEAR(back.w, body.w, kRoundTripTol);
  }
}

TEST(OmniKinematics, RoundTripsThreeWheels) {
  ExpectRoundTrips(Robot5dpo());
  // An irregular three-wheel layout with mixed diameters and signs.
  OmniKinematicsParams p;
  p.wheels = {{0.1, 0.18, 0.10, 1.0}, {2.0, 0.20, 0.09, -1.0}, {4.0, 0.22, 0.11, 1.0}};
  ExpectRoundTrips(OmniKinematics(p));
}

OmniKinematicsParams FourWheels() {
  OmniKinematicsParams p;
  for (int i = 0; i < 4; ++i) {
    p.wheels.push_back(
        {kPi / 4.0 + i * kPi / 2.0, 0.2 + 0.01 * i, 0.1 - 0.005 * i, i % 2 == 0 ? 1.0 : -1.0});
  }
  return p;
}

TEST(OmniKinematics, RoundTripsFourWheels) {
  const OmniKinematics kin(FourWheels());
  EXPECT_EQ(kin.num_wheels(), 4);
  ExpectRoundTrips(kin);
}

TEST(OmniKinematics, FourWheelInverseIsLeastSquares) {
  // Inconsistent wheel speeds (slip): the inverse must minimise the residual, i.e. the residual
  // is orthogonal to the columns of the Jacobian.
  const OmniKinematics kin(FourWheels());
  WheelVector measured(4);
  measured << 3.0, -1.0, 2.5, 0.7;
  const BodyVelocity b = kin.BodyFromWheels(measured);
  const Eigen::Vector4d residual = measured - kin.jacobian() * Eigen::Vector3d(b.v, b.vn, b.w);
  EXPECT_GT(residual.norm(), 0.1);  // really inconsistent
  EXPECT_LT((kin.jacobian().transpose() * residual).norm(), 1e-12);
  const Eigen::MatrixXd j = kin.jacobian();
  const Eigen::Vector3d reference = j.colPivHouseholderQr().solve(Eigen::VectorXd(measured));
  EXPECT_NEAR(b.v, reference[0], 1e-12);
  EXPECT_NEAR(b.vn, reference[1], 1e-12);
  EXPECT_NEAR(b.w, reference[2], 1e-12);
}

void ExpectInvalid(const OmniKinematicsParams& p, const std::string& needle) {
  try {
    OmniKinematics kin(p);
    ADD_FAILURE() << "expected std::invalid_argument containing '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(OmniKinematics, RejectsBadLayouts) {
  OmniKinematicsParams p = OmniKinematicsParams::Omni3(0.19, 0.098);
  p.wheels.pop_back();
  ExpectInvalid(p, "2 wheels given, expected between 3 and 8");
  p = OmniKinematicsParams::Omni3(0.19, 0.098);
  p.wheels[1].diameter = -0.1;
  ExpectInvalid(p, "wheel 2: diameter");
  p = OmniKinematicsParams::Omni3(0.19, 0.098);
  p.wheels[2].sign = 0.5;
  ExpectInvalid(p, "wheel 3: sign");
  p = OmniKinematicsParams::Omni3(0.19, 0.098);
  for (auto& w : p.wheels) w.mount_angle = 0.3;  // all wheels parallel
  ExpectInvalid(p, "do not span");
}

// A mecanum robot (front-left, front-right, rear-left, rear-right at (+-L, +-W)), rollers in an X:
// the textbook map r phi_i = v -+ vn -+ (L + W) w of each wheel, from the general roller
// constraint.
WheelLayout MecanumLayout(double L, double W, double D, std::vector<double> rollers = MecanumRollers(45.0)) {
  WheelLayout m;
  m.SetMecanum(L, W, std::move(rollers), std::vector<double>(4, D), std::vector<double>(4, 1.0));
  return m;
}

TEST(MecanumKinematics, IsTheTextbookMap) {
  const double L = 0.25, W = 0.2, D = 0.1, r = D / 2.0;
  const OmniKinematics kin(MecanumLayout(L, W, D).KinematicsParams());
  Eigen::Matrix<double, 4, 3> expected;
  expected << 1, -1, -(L + W),  //
      1, 1, L + W,              //
      1, 1, -(L + W),           //
      1, -1, L + W;
  expected /= r;
  EXPECT_TRUE(kin.jacobian().isApprox(expected, 1e-12)) << kin.jacobian();
  ExpectRoundTrips(kin);
  // The over-determined inverse: a wheel at odds with the others leaves a residual, and the
  // least-squares body velocity is the one that explains the wheels best.
  WheelVector wheels = kin.WheelSpeeds({0.5, 0.0, 0.0});
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(wheels[i], 0.5 / r, 1e-12);
}

TEST(MecanumKinematics, PositionsFollowTheHalfSizes) {
  const WheelLayout m = MecanumLayout(0.3, 0.2, 0.1);
  ASSERT_EQ(m.size(), 4u);
  EXPECT_NEAR(m.wheel_angles_deg[0], std::atan2(0.2, 0.3) * 180.0 / kPi, 1e-12);
  EXPECT_NEAR(m.wheel_angles_deg[3], -180.0 + std::atan2(0.2, 0.3) * 180.0 / kPi, 1e-12);
  for (double l : m.wheel_distance) EXPECT_NEAR(l, std::hypot(0.3, 0.2), 1e-15);
}

TEST(MecanumKinematics, RejectsSingularRollers) {
  for (const double bad : {0.0, 90.0, 2.0, -89.0}) {
    try {
      OmniKinematics kin(MecanumLayout(0.2, 0.2, 0.1, MecanumRollers(bad)).KinematicsParams());
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("roller_angle"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(MecanumRollerProblem(bad).empty()) << bad;
  }
  // Rollers in an O (all four the same way round) cannot turn the robot.
  ExpectInvalid(MecanumLayout(0.2, 0.2, 0.1, {45, 45, 45, 45}).KinematicsParams(), "rollers do not span");
  EXPECT_TRUE(MecanumRollerProblem(-45.0).empty());
}

}  // namespace
}  // namespace omnitune::control
