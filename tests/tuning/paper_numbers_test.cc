// The paper's printed tuning (eq. 5, eqs. 6-8, section 4.2) reproduced from its inputs
// (NOTES.md gives the unrounded inputs).
#include <gtest/gtest.h>

#include <cmath>

#include "omnitune/tuning/bessel_pd.h"
#include "omnitune/tuning/feedforward.h"
#include "omnitune/tuning/imc_pi.h"
#include "testing/constants.h"

namespace omnitune::tuning {
namespace {

// The paper prints 4 decimals; our inputs are the unrounded medians, so the match is to half
// a unit of the printed last digit.
using omnitune::testing::kPrinted4;
// NOTES.md prints the fitted-K gains to 6 significant digits, from the authors' unrounded
// medians; ours are the 6-digit medians (relative rounding up to 5e-6 each in K and tau), so
// the comparison is relative at 1e-5.
constexpr double kFittedRelative = 1e-5;

constexpr double kTauMedian[3] = {0.121203, 0.105652, 0.090826};  // Table 3, v / vn / w
constexpr double kKMedian[3] = {1.019650, 1.031418, 0.978735};

TEST(PaperNumbers, ImcPiWheel) {
  const FirstOrderModel wheel{2.737442, 0.208736, 0.0};
  const ImcPiResult r = TuneImcPi(wheel, {});
  EXPECT_NEAR(r.Kc, 0.547957, 1e-6);
  EXPECT_NEAR(r.Kc, 1.5 / wheel.K, 1e-12);  // L = 0: Kc = speed-up / K
  EXPECT_NEAR(r.Ti, 0.208736, 1e-12);
  EXPECT_NEAR(r.tau_cl, 0.1392, kPrinted4);  // printed in section 3
  // The rounded printed inputs give the printed gain too.
  EXPECT_NEAR(TuneImcPi({2.7374, 0.2087, 0.0}).Kc, 0.5480, kPrinted4);
}

TEST(PaperNumbers, ImcPiDirectTauClAndDeadTime) {
  const ImcPiResult r = TuneImcPi({2.0, 0.3, 0.05}, {0.1, 1.5});
  EXPECT_DOUBLE_EQ(r.tau_cl, 0.1);
  EXPECT_NEAR(r.Kc, 0.3 / (2.0 * 0.15), 1e-12);
}

TEST(PaperNumbers, BesselPdUnitGain) {
  const double kc[3] = {5.4176, 4.7225, 4.0598};
  const double td[3] = {0.0745, 0.0473, 0.0128};
  for (int a = 0; a < 3; ++a) {
    const BesselPdResult r = TuneBesselPd({1.0, kTauMedian[a], 0.0}, {});
    EXPECT_EQ(r.status, BesselPdResult::Status::kOk) << r.message;
    EXPECT_NEAR(r.Kc, kc[a], kPrinted4) << "axis " << a;
    EXPECT_NEAR(r.Td, td[a], kPrinted4) << "axis " << a;
  }
}

TEST(PaperNumbers, BesselPdFittedGain) {
  const double kc[3] = {5.31322, 4.57866, 4.14804};
  const double td[3] = {0.0745, 0.0473, 0.0128};
  for (int a = 0; a < 3; ++a) {
    const BesselPdResult r = TuneBesselPd({kKMedian[a], kTauMedian[a], 0.0}, {});
    EXPECT_NEAR(r.Kc, kc[a], kFittedRelative * kc[a]) << "axis " << a;
    // Kc K is independent of K, so Td is the same as with K = 1.
    EXPECT_NEAR(r.Td, td[a], kPrinted4) << "axis " << a;
  }
}

TEST(PaperNumbers, WindowSizes) {
  EXPECT_EQ(FutureWindowSize(0.40, 0.5), 5);
  EXPECT_EQ(FutureWindowSize(0.40, 0.75), 8);
  EXPECT_EQ(FutureWindowSize(0.40, 1.0), 10);
  EXPECT_EQ(FutureWindowSize(0.64, 0.5), 8);
  EXPECT_EQ(FutureWindowSize(0.64, 0.75), 12);
  EXPECT_EQ(FutureWindowSize(0.64, 1.0), 16);
  EXPECT_EQ(FutureWindowSize(0.01, 1.0), kMinWindowSize);
  EXPECT_THROW((void)FutureWindowSize(0.0, 1.0), std::invalid_argument);
}

TEST(PaperNumbers, FeedforwardEq9) {
  const FeedforwardGains g = FeedforwardFor({1.019650, 0.121203, 0.0});
  EXPECT_NEAR(g.velocity, 1.0 / 1.019650, 1e-12);
  EXPECT_NEAR(g.acceleration, 0.121203 / 1.019650, 1e-12);
}

}  // namespace
}  // namespace omnitune::tuning
