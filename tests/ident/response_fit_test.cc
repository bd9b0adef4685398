// FitFirstOrderResponse: recovers K, tau and L from an arbitrary (non-step) input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "omnitune/ident/response_fit.h"

namespace omnitune::ident {
namespace {

// A trajectory-like command at 25 Hz: ramps, plateaus and sign changes.
std::vector<double> Command(std::size_t n) {
  std::vector<double> u(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = 0.04 * static_cast<double>(k);
    u[k] = 0.6 * std::sin(0.9 * t) + 0.3 * (std::fmod(t, 4.0) < 2.0 ? 1.0 : -1.0);
  }
  return u;
}

TEST(ResponseFit, RecoversTheModelOverASeededGrid) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (const double K : {0.9, 1.0, 1.1}) {
    for (const double tau : {0.08, 0.2, 0.4}) {
      for (const double L : {0.0, 0.04, 0.1}) {
        const std::vector<double> u = Command(500);
        std::vector<double> y = Simulate({K, tau, L}, 0.0, 0.04, u, 0.0);
        for (double& v : y) v += noise(rng);
        const ResponseFitResult r = FitFirstOrderResponse(0.04, u, y);
        ASSERT_NE(r.status, ResponseFitStatus::kNotExcited);
        // 1 % noise of a unit command: parameters within a few percent, L within 5 ms.
        EXPECT_NEAR(r.model.K, K, 0.02 * K) << K << " " << tau << " " << L;
        EXPECT_NEAR(r.model.tau, tau, 0.05 * tau + 0.004) << K << " " << tau << " " << L;
        EXPECT_NEAR(r.model.L, L, 0.005) << K << " " << tau << " " << L;
        EXPECT_LE(r.K_ci95[0], r.model.K);
        EXPECT_GE(r.K_ci95[1], r.model.K);
        EXPECT_GT(r.fit_percent, 90.0);
      }
    }
  }
}

TEST(ResponseFit, GlitchesDoNotPullTheFit) {
  const std::vector<double> u = Command(500);
  std::vector<double> y = Simulate({1.0, 0.2, 0.04}, 0.0, 0.04, u, 0.0);
  for (std::size_t k = 5; k < y.size(); k += 9) y[k] *= 2.0;  // doubled encoder reads
  const ResponseFitResult r = FitFirstOrderResponse(0.04, u, y);
  EXPECT_NEAR(r.model.tau, 0.2, 0.03);
  EXPECT_NEAR(r.model.K, 1.0, 0.08);
}

TEST(ResponseFit, AnInputThatDoesNotMoveIsNotFitted) {
  const std::vector<double> u(200, 0.5), y(200, 0.5);
  EXPECT_EQ(FitFirstOrderResponse(0.04, u, y).status, ResponseFitStatus::kNotExcited);
  EXPECT_EQ(FitFirstOrderResponse(0.04, {1.0, 2.0}, {1.0, 2.0}).status, ResponseFitStatus::kTooFew);
  EXPECT_THROW((void)FitFirstOrderResponse(0.04, {1.0}, {1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW((void)FitFirstOrderResponse(0.0, u, y), std::invalid_argument);
}

}  // namespace
}  // namespace omnitune::ident
