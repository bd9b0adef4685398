// The simulated closed-loop body steps against the real robot's, measured the same model-free way
// (63 % rise time of the body velocity from median-filtered encoder speeds) on the authors'
// body-step logs. Skipped without the real logs (OMNITUNE_REAL_DATA).
//
// The paper's Table 3 (0.121 / 0.106 / 0.091 s) comes from the authors' first-order fits; the
// same rise-time measurement on their logs gives about 0.14 / 0.13 / 0.10 s, which is what the
// simulation should match.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "omnitune/control/kinematics.h"
#include "omnitune/ident/csv.h"
#include "omnitune/common/statistics.h"
#include "omnitune/plant/simulate.h"
#include "step_measure.h"
#include "testing/test_util.h"

namespace omnitune::plant {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;
namespace {

using testing::Component;
using testing::MeasureStep;

using common::Median;

// Median over the log's increasing same-sign steps (e.g. 0.25 -> 0.75) of the 63 % rise time.
double RealRiseTime(const std::string& path, control::Axis m) {
  const ident::CsvTable table = ident::ReadCsv(path, ident::CsvOptions{false, {}, ','});
  const std::size_t n = table.rows();
  const control::OmniKinematics kin(
      control::OmniKinematicsParams::Omni3(0.191367, 0.098566, -Eigen::Vector3d::Ones()));
  const double to_speed = 2.0 * 3.14159265358979323846 / 12288 / 0.01;
  std::vector<double> y(n), ref(n);
  const int col = m == control::Axis::kV ? 10 : m == control::Axis::kVn ? 11 : 12;
  for (std::size_t k = 0; k < n; ++k) {
    control::WheelVector w(3);
    for (int i = 0; i < 3; ++i) {
      std::vector<double> win;  // centred 7-sample median: rejects the 0 and doubled reads
      for (int d = -3; d <= 3; ++d) {
        const auto j = static_cast<std::size_t>(
            std::clamp<long>(static_cast<long>(k) + d, 0, static_cast<long>(n) - 1));
        win.push_back(table.columns[static_cast<std::size_t>(1 + i)][j] * to_speed);
      }
      w[i] = Median(win);
    }
    y[k] = Component(kin.BodyFromWheels(w), m);
    ref[k] = table.columns[static_cast<std::size_t>(col)][k];
  }
  std::vector<std::size_t> changes;
  for (std::size_t k = 1; k < n; ++k) {
    if (ref[k] != ref[k - 1]) changes.push_back(k);
  }
  std::vector<double> taus;
  for (std::size_t c = 0; c < changes.size(); ++c) {
    const std::size_t k = changes[c];
    const double r0 = ref[k - 1], r1 = ref[k];
    if (r0 == 0 || r1 == 0 || (r0 > 0) != (r1 > 0) || std::fabs(r1) < std::fabs(r0)) continue;
    const std::size_t end = c + 1 < changes.size() ? changes[c + 1] : n;
    if (end - k < 60 || k < 30) continue;
    taus.push_back(MeasureStep([&](std::size_t j) { return y[j]; }, k, end - k, r0, r1, 30).tau);
  }
  EXPECT_GE(taus.size(), 3u) << path;
  return Median(taus);
}

double SimRiseTime(control::Axis m, double lo, double hi) {
  return testing::BodyStep(Default5dpoRobot(), m, lo, hi).tau;
}

TEST(RealBodySteps, SimulatedRiseTimesMatchTheRealRobot) {
  OMNITUNE_REQUIRE_REAL_DATA(dir);
  const double real_v = RealRiseTime((dir / "body-step/v_1.csv").string(), control::Axis::kV);
  const double real_vn = RealRiseTime((dir / "body-step/vn.csv").string(), control::Axis::kVn);
  const double real_w = RealRiseTime((dir / "body-step/w_1.csv").string(), control::Axis::kW);
  const double sim_v = SimRiseTime(control::Axis::kV, 0.25, 0.75);
  const double sim_vn = SimRiseTime(control::Axis::kVn, 0.25, 0.75);
  const double sim_w = SimRiseTime(control::Axis::kW, 1.0, 3.0);
  std::printf(
      "body 63%% rise times [s]: real v %.3f vn %.3f w %.3f | simulated v %.3f vn %.3f w %.3f\n",
      real_v, real_vn, real_w, sim_v, sim_vn, sim_w);
  // 20 %: the spread of the real steps' rise times is larger than that (0.06 to 0.19 s).
  EXPECT_NEAR(sim_v / real_v, 1.0, 0.2);
  EXPECT_NEAR(sim_vn / real_vn, 1.0, 0.2);
  EXPECT_NEAR(sim_w / real_w, 1.0, 0.2);
}

}  // namespace
}  // namespace omnitune::plant
