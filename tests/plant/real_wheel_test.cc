// Steady wheel speeds of the simulated open-loop steps against the real robot's, at the voltages
// of the authors' motor-step experiments (their author_step_fits.csv: pre-step mean and fitted
// final speed, motor side). This checks the gain and the kinetic friction offsets together
// (rotation: motor Coulomb friction only; translation: plus the rollers). Skipped without the
// real logs (OMNITUNE_REAL_DATA).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "omnitune/plant/simulate.h"
#include "testing/test_util.h"

namespace omnitune::plant {
namespace {

struct RealStep {
  std::string file, sheet;
  double v_ini = 0, v_fin = 0, w_ini = 0, w_fin = 0;  // [V], wheel side [rad/s]
};

std::vector<RealStep> ReadFits(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<RealStep> out;
  while (std::getline(in, line)) {
    // raw_csv, motor_sheet, step_id, rows..., V_ini, V_fin, wmot_ini, wmot_fin, ...; the header
    // quotes a comma, data rows do not.
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    if (f.size() < 10) continue;
    out.push_back({f[0], f[1], std::stod(f[6]), std::stod(f[7]), std::stod(f[8]) / 12.0,
                   std::stod(f[9]) / 12.0});
  }
  return out;
}

TEST(RealWheelSteps, SteadySpeedsMatchTheRealRobot) {
  OMNITUNE_REQUIRE_REAL_DATA(dir);
  const std::vector<RealStep> steps = ReadFits((dir / "motors-step/author_step_fits.csv").string());
  ASSERT_GE(steps.size(), 10u);
  const RobotDescription robot = Default5dpoRobot();
  int checked = 0;
  for (const RealStep& s : steps) {
    const bool is_w = s.file.find("_w(") != std::string::npos;
    const bool is_v = s.file.find("_v(") != std::string::npos;
    if (!(is_w || is_v) || s.sheet != "wmot1") continue;  // vn turns the robot in open loop
    PlannedExperiment e;
    e.kind = PlanKind::kWheelStep;
    e.motion = is_w ? control::Axis::kW : control::Axis::kV;
    e.file = "x.csv";
    e.levels = {std::fabs(s.v_fin), std::fabs(s.v_ini), std::fabs(s.v_fin)};
    e.hold = 2.0;
    e.lead = 0.2;
    const ExperimentLog log = RunExperiment(robot, e, 1, 5);
    auto mean_speed = [&](double t_end) {
      const auto k1 = static_cast<std::size_t>(std::lround(t_end / 0.01));
      double sum = 0;
      for (std::size_t k = k1 - 30; k < k1; ++k) sum += std::fabs(log.true_wheel_speed[k][0]);
      return sum / 30;
    };
    const double sim_ini = mean_speed(e.lead + 2 * e.hold),
                 sim_fin = mean_speed(e.lead + 3 * e.hold);
    std::printf("%s %s: V %.2f -> %.2f: real %.2f -> %.2f rad/s, simulated %.2f -> %.2f rad/s\n",
                s.file.c_str(), s.sheet.c_str(), s.v_ini, s.v_fin, std::fabs(s.w_ini),
                std::fabs(s.w_fin), sim_ini, sim_fin);
    // 12 %: the real steps of the same file differ by up to 8 % between repetitions.
    EXPECT_NEAR(sim_ini / std::fabs(s.w_ini), 1.0, 0.12) << s.file;
    EXPECT_NEAR(sim_fin / std::fabs(s.w_fin), 1.0, 0.12) << s.file;
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

}  // namespace
}  // namespace omnitune::plant
