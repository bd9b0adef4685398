// Replays the authors' real-robot square runs (trajectories/real-logs/sq_<speed>_<M>.csv) through
// PoseController in kPaper mode, tick by tick, and compares the reference pose, the feed-forward
// and the PD outputs with what their ROS node logged. Skipped without the real logs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "omnitune/control/pose_controller.h"
#include "testing/test_util.h"

namespace omnitune::control {
namespace {

// The logger's files are not regular CSV (metadata lines, the first data row glued to the end of
// the header line), so they are split by hand here; the values are plain decimal numbers.
std::vector<std::string> SplitComma(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

struct RealLog {
  int window = 0;
  std::string reference_file;  // base name
  double K[3], tau[3], kc[3], td[3];
  std::vector<std::map<std::string, double>> rows;
};

RealLog LoadRealLog(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  RealLog log;
  auto values = [&](int i, double* out) {
    const auto cells = SplitComma(lines[static_cast<std::size_t>(i)]);
    for (int k = 0; k < 3; ++k) out[k] = std::stod(cells[static_cast<std::size_t>(k) + 1]);
  };
  values(3, log.K);
  values(4, log.tau);
  values(5, log.kc);
  values(6, log.td);
  const auto file = SplitComma(lines[9]);
  log.reference_file = std::filesystem::path(file[0]).filename().string();
  log.window = std::stoi(file[1]);
  const auto header = SplitComma(lines[11]);
  constexpr std::size_t kColumns = 47;
  std::vector<std::vector<std::string>> raw;
  raw.emplace_back(header.begin() + kColumns, header.end());
  for (std::size_t i = 12; i < lines.size(); ++i) {
    if (!lines[i].empty()) raw.push_back(SplitComma(lines[i]));
  }
  for (const auto& cells : raw) {
    std::map<std::string, double> row;
    for (std::size_t c = 0; c < kColumns && c < cells.size(); ++c) {
      row[header[c]] = cells[c].empty() ? 0.0 : std::stod(cells[c]);
    }
    log.rows.push_back(row);
  }
  return log;
}

Trajectory LoadReference(const std::filesystem::path& path) {
  Trajectory t;
  t.dt = 0.04;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    const auto cells = SplitComma(line);
    if (cells.size() >= 3)
      t.poses.push_back({std::stod(cells[0]), std::stod(cells[1]), std::stod(cells[2])});
  }
  return t;
}

struct Errors {
  double reference = 0.0, feedforward = 0.0, pd = 0.0, total = 0.0;
  int ticks = 0;
};

Errors Replay(const RealLog& log, const Trajectory& reference,
              PaperAccelerationScale scale = PaperAccelerationScale::kTimeScale) {
  PoseControllerParams p;
  p.period = 0.04;
  PoseAxisParams* axes[3] = {&p.v, &p.vn, &p.w};
  for (int i = 0; i < 3; ++i) *axes[i] = {log.K[i], log.tau[i], log.kc[i], log.td[i]};
  p.feedforward = FeedForwardMode::kPaper;
  p.paper_acceleration_scale = scale;
  p.window = log.window;
  p.kinematics = OmniKinematicsParams::Omni3(0.191367, 0.098566, -Eigen::Vector3d::Ones());
  PoseController pc(p);
  const double speed = log.rows.front().at("xvel");
  pc.Start(reference, 0.0, speed);
  Errors e;
  bool first = true;
  for (const auto& r : log.rows) {
    if (r.at("traj (bool)") != 1.0) continue;
    // Their index: i_global + u_ref with u_ref in [0, 1] (1 stays on the same window start).
    const double u = r.at("i_global") + std::min(r.at("u_ref"), 1.0 - 1e-9);
    const Pose measured{r.at("px (m)"), r.at("py (m)"), r.at("pth (rad)")};
    const PoseControlCommand c = pc.Update(measured, u / pc.time_scale());
    e.reference = std::max({e.reference, std::abs(c.reference.x - r.at("px_r (m)")),
                            std::abs(c.reference.y - r.at("py_r (m)")),
                            std::abs(WrapAngle(c.reference.theta - r.at("pth_r (rad)")))});
    const double ff[3] = {c.feedforward.v, c.feedforward.vn, c.feedforward.w};
    const double body[3] = {c.body.v, c.body.vn, c.body.w};
    const char* names[3] = {"v", "vn", "w"};
    const char* units[3] = {"(m/s)", "(m/s)", "(rad/s)"};
    for (int i = 0; i < 3; ++i) {
      const std::string suffix = std::string("_r_rob ") + units[i];
      const double logged_ff = r.at(std::string(names[i]) + "_ff" + suffix);
      const double logged_pd = r.at(std::string(names[i]) + "_pd" + suffix);
      e.feedforward = std::max(e.feedforward, std::abs(ff[i] - logged_ff));
      // Their derivative carries the sample before the first logged row; ours starts at zero.
      if (!first) {
        e.pd = std::max(e.pd, std::abs(body[i] - ff[i] - logged_pd));
        e.total = std::max(e.total, std::abs(body[i] - r.at(std::string(names[i]) + suffix)));
      }
    }
    first = false;
    ++e.ticks;
  }
  return e;
}

// Tolerances: the logger prints 6 significant digits. The reference pose is recomputed from the
// trajectory file, so it must agree to rounding (1e-9 m). The feed-forward comes from the same
// trajectory points: 6 digits of values up to ~1 m/s, 1e-5. The PD uses the logged poses (6 digits
// on ~2 m: +/-5e-6 m), whose difference over 0.04 s gives the derivative to +/-2.5e-4 m/s, times
// Kc Td ~ 0.4: 5e-4.
constexpr double kReferenceTol = 1e-9;
constexpr double kFeedForwardTol = 1e-5;
constexpr double kPdTol = 5e-4;

std::vector<std::filesystem::path> LogFiles(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry :
       std::filesystem::directory_iterator(dir / "trajectories" / "real-logs")) {
    if (entry.path().extension() == ".csv") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(RealPoseLogs, PaperModeReproducesTheAuthorsControllerTickByTick) {
  OMNITUNE_REQUIRE_REAL_DATA(dir);
  const auto files = LogFiles(dir);
  ASSERT_GE(files.size(), 50u);
  Errors worst;
  for (const auto& file : files) {
    SCOPED_TRACE(file.filename().string());
    const RealLog log = LoadRealLog(file);
    const Trajectory reference =
        LoadReference(dir / "trajectories" / "reference" / log.reference_file);
    const Errors e = Replay(log, reference);
    EXPECT_GT(e.ticks, 200);
    EXPECT_LT(e.reference, kReferenceTol);
    EXPECT_LT(e.feedforward, kFeedForwardTol);
    EXPECT_LT(e.pd, kPdTol);
    EXPECT_LT(e.total, kPdTol);
    worst.reference = std::max(worst.reference, e.reference);
    worst.feedforward = std::max(worst.feedforward, e.feedforward);
    worst.pd = std::max(worst.pd, e.pd);
    worst.total = std::max(worst.total, e.total);
  }
  std::printf("%zu logs, worst |ours - logged|: reference %.2e m, ff %.2e, pd %.2e, total %.2e\n",
              files.size(), worst.reference, worst.feedforward, worst.pd, worst.total);
}

TEST(RealPoseLogs, TheLoggedAccelerationScaleIsKtNotKtSquaredOver25) {
  // At 0.5 m/s (K_T = 12.5) the two scales differ by a factor 2 (12.5 vs 6.25): the logs rule
  // out K_T^2 / 25 there, while at 1.0 m/s (K_T = 25) they coincide.
  OMNITUNE_REQUIRE_REAL_DATA(dir);
  const auto ref_dir = dir / "trajectories" / "reference";
  const RealLog slow = LoadRealLog(dir / "trajectories" / "real-logs" / "sq_0.5_10.csv");
  const Trajectory reference = LoadReference(ref_dir / slow.reference_file);
  EXPECT_LT(Replay(slow, reference, PaperAccelerationScale::kTimeScale).feedforward,
            kFeedForwardTol);
  EXPECT_GT(Replay(slow, reference, PaperAccelerationScale::kTimeScaleSquaredOver25).feedforward,
            100 * kFeedForwardTol);
  const RealLog nominal = LoadRealLog(dir / "trajectories" / "real-logs" / "sq_1.0_10.csv");
  EXPECT_LT(Replay(nominal, reference, PaperAccelerationScale::kTimeScaleSquaredOver25).feedforward,
            kFeedForwardTol);
}

}  // namespace
}  // namespace omnitune::control
