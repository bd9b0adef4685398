// Window derivatives (eqs. 10-15): exactness, the paper's bias, padding and unwrapping.
#include "omnitune/control/window_derivatives.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>
#include "testing/constants.h"

namespace omnitune::control {
namespace {

using omnitune::testing::kPi;
// Least-squares solutions of exact polynomial data: rounding only, relative to values ~1-100.
constexpr double kExactTol = 1e-9;

// P(u) = p0 + v u + a u^2 / 2 on each coordinate, sampled at u = 0..n-1.
std::vector<Pose> Polynomial(int n, const Pose& p0, const Pose& v, const Pose& a) {
  std::vector<Pose> poses;
  for (int k = 0; k < n; ++k) {
    const double u = k;
    poses.push_back({p0.x + v.x * u + 0.5 * a.x * u * u, p0.y + v.y * u + 0.5 * a.y * u * u,
                     p0.theta + v.theta * u + 0.5 * a.theta * u * u});
  }
  return poses;
}

TEST(WindowDifferentiator, ExactForConstantVelocityInBothEstimators) {
  const Pose v{0.04, -0.02, 0.01};
  const auto poses = Polynomial(60, {1.0, 2.0, 0.3}, v, {});
  for (WindowEstimator est : {WindowEstimator::kQuadratic, WindowEstimator::kPaper}) {
    for (int m : {3, 8, 16, 24}) {
      const WindowDifferentiator diff(m, est);
      for (int index : {0, 7, 30}) {
        for (double frac : {0.0, 0.25, 0.9}) {
          const WindowDerivatives d = diff.Compute(poses.data(), 60, index, frac);
          EXPECT_NEAR(d.velocity[0], v.x, kExactTol);
          EXPECT_NEAR(d.velocity[1], v.y, kExactTol);
          EXPECT_NEAR(d.velocity[2], v.theta, kExactTol);
          EXPECT_NEAR(d.acceleration.norm(), 0.0, kExactTol) << "M = " << m;
        }
      }
    }
  }
}

TEST(WindowDifferentiator, QuadraticIsExactForAParabolaAtTheCurrentPoint) {
  const Pose v{0.04, 0.0, -0.02};
  const Pose a{0.003, -0.002, 0.001};
  const auto poses = Polynomial(80, {0.0, 0.0, 0.0}, v, a);
  for (int m : {3, 5, 8, 16, 24}) {
    const WindowDifferentiator diff(m);
    for (int index : {0, 10, 40}) {
      for (double frac : {0.0, 0.5, 0.75}) {
        const double u = index + frac;
        const WindowDerivatives d = diff.Compute(poses.data(), 80, index, frac);
        EXPECT_NEAR(d.velocity[0], v.x + a.x * u, kExactTol);
        EXPECT_NEAR(d.velocity[1], v.y + a.y * u, kExactTol);
        EXPECT_NEAR(d.velocity[2], v.theta + a.theta * u, kExactTol);
        EXPECT_NEAR(d.acceleration[0], a.x, kExactTol) << "M = " << m;
        EXPECT_NEAR(d.acceleration[1], a.y, kExactTol);
        EXPECT_NEAR(d.acceleration[2], a.theta, kExactTol);
      }
    }
  }
}

TEST(WindowDifferentiator, PaperEstimatesAreTheWindowCentreVelocityAndABiasedAcceleration) {
  // For P_j = v0 j + a j^2 / 2 (window starting at the current point):
  // - the line slope of eq. 15 is the velocity at the window centre, v0 + a (M - 1) / 2;
  // - the forward difference of eq. 12 is v0 + a / 2, which leaves residuals a (j^2 - j) / 2,
  //   so eq. 13 gives a2 = a (1 - S3 / S4), S3 = sum j^3, S4 = sum j^4: biased low.
  const double v0 = 0.04;
  const double a = 0.002;
  const auto poses = Polynomial(100, {}, {v0, 0.0, 0.0}, {a, 0.0, 0.0});
  for (int m : {3, 8, 12, 16, 24}) {
    const WindowDifferentiator diff(m, WindowEstimator::kPaper);
    const int index = 20;
    const WindowDerivatives d = diff.Compute(poses.data(), 100, index, 0.0);
    const double v_here = v0 + a * index;
    EXPECT_NEAR(d.velocity[0], v_here + a * (m - 1) / 2.0, kExactTol) << "M = " << m;
    double s3 = 0.0, s4 = 0.0;
    for (int j = 0; j < m; ++j) {
      s3 += std::pow(j, 3);
      s4 += std::pow(j, 4);
    }
    EXPECT_NEAR(d.acceleration[0], a * (1.0 - s3 / s4), 1e-12) << "M = " << m;
  }
  // The documented figures: 16.8 % low at M = 8, 10.9 % at M = 12, 5.3 % at M = 24.
  const auto bias = [](int m) {
    double s3 = 0.0, s4 = 0.0;
    for (int j = 0; j < m; ++j) {
      s3 += std::pow(j, 3);
      s4 += std::pow(j, 4);
    }
    return s3 / s4;
  };
  EXPECT_NEAR(bias(8), 0.168, 0.0005);
  EXPECT_NEAR(bias(12), 0.109, 0.0005);
  EXPECT_NEAR(bias(24), 0.053, 0.0005);
}

TEST(WindowDifferentiator, PadsWithTheFinalPose) {
  // Constant velocity ending at index 9; a window of 8 starting at 6 sees 6..9 then 9, 9, 9, 9.
  const auto poses = Polynomial(10, {}, {0.04, 0.0, 0.0}, {});
  const WindowDifferentiator diff(8);
  WindowDifferentiator::WindowMatrix w;
  diff.Gather(poses.data(), 10, 6, &w);
  ASSERT_EQ(w.rows(), 8);
  for (int j = 0; j < 8; ++j) EXPECT_DOUBLE_EQ(w(j, 0), 0.04 * std::min(6 + j, 9));
  // The padded window decelerates: negative acceleration, and the line slope (window-centre
  // velocity, kPaper) below the nominal 0.04 per point. (The quadratic's velocity at j = 0 is above
  // it: a parabola bending down to the plateau starts steeper.)
  const WindowDerivatives d = diff.Compute(poses.data(), 10, 6, 0.0);
  EXPECT_LT(d.acceleration[0], 0.0);
  const WindowDerivatives dp =
      WindowDifferentiator(8, WindowEstimator::kPaper).Compute(poses.data(), 10, 6, 0.0);
  EXPECT_LT(dp.velocity[0], 0.04);
  EXPECT_LT(dp.acceleration[0], 0.0);
  // Past the end every point is the final pose: zero derivatives.
  for (int index : {9, 12, 1000}) {
    const WindowDerivatives end = diff.Compute(poses.data(), 10, index, 0.0);
    EXPECT_NEAR(end.velocity.norm(), 0.0, 1e-15);
    EXPECT_NEAR(end.acceleration.norm(), 0.0, 1e-15);
  }
  // A single-pose trajectory is a window of identical poses.
  const Pose one{1.0, 2.0, 3.0};
  const WindowDerivatives single = diff.Compute(&one, 1, 0, 0.0);
  EXPECT_NEAR(single.velocity.norm(), 0.0, 1e-15);
}

TEST(WindowDifferentiator, UnwrapsOrientationsAcrossPi) {
  // Heading turning at +0.1 rad per point through +pi, stored wrapped to (-pi, pi].
  const double rate = 0.1;
  std::vector<Pose> poses;
  for (int k = 0; k < 40; ++k) poses.push_back({0.0, 0.0, WrapAngle(2.8 + rate * k)});
  // The stored headings jump by -2 pi between k = 3 and k = 4.
  ASSERT_LT(poses[4].theta - poses[3].theta, -6.0);
  for (WindowEstimator est : {WindowEstimator::kQuadratic, WindowEstimator::kPaper}) {
    const WindowDifferentiator diff(10, est);
    for (int index = 0; index < 8; ++index) {
      const WindowDerivatives d = diff.Compute(poses.data(), 40, index, 0.3);
      EXPECT_NEAR(d.velocity[2], rate, kExactTol) << "index " << index;
      EXPECT_NEAR(d.acceleration[2], 0.0, kExactTol);
    }
    WindowDifferentiator::WindowMatrix w;
    diff.Gather(poses.data(), 40, 0, &w);
    for (int j = 1; j < 10; ++j) EXPECT_NEAR(w(j, 2) - w(j - 1, 2), rate, 1e-12);
  }
  // Turning the other way through -pi.
  std::vector<Pose> back;
  for (int k = 0; k < 40; ++k) back.push_back({0.0, 0.0, WrapAngle(-2.9 - rate * k)});
  const WindowDifferentiator diff(12);
  EXPECT_NEAR(diff.Compute(back.data(), 40, 0, 0.0).velocity[2], -rate, kExactTol);
}

TEST(WindowDifferentiator, RejectsWindowsOutOfRange) {
  EXPECT_THROW(WindowDifferentiator(2), std::invalid_argument);
  EXPECT_THROW(WindowDifferentiator(kMaxWindow + 1), std::invalid_argument);
  try {
    WindowDifferentiator bad(1);
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "feedforward: window = 1, expected an integer in [3, 64]");
  }
}

TEST(WrapAngle, WrapsToTheHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(WrapAngle(0.5), 0.5);
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), kPi);
  EXPECT_NEAR(WrapAngle(3.0 * kPi / 2.0), -kPi / 2.0, 1e-15);
  EXPECT_NEAR(WrapAngle(-7.0 * kPi / 2.0), kPi / 2.0, 1e-14);
  EXPECT_NEAR(WrapAngle(100.0), 100.0 - 32.0 * kPi, 1e-12);
}

}  // namespace
}  // namespace omnitune::control
