// Tracking metrics (eq. 16) and the generated reference trajectories, checked against the
// authors' real square runs (Table 5) and their reference files.
#include "omnitune/evaluation/tracking_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "omnitune/trajectory/reference.h"
#include "testing/test_util.h"
#include "testing/constants.h"

namespace omnitune::tuning {

using namespace ::omnitune::evaluation;  // the evaluation of the controllers designed here
namespace {

using omnitune::testing::kPi;

TEST(TrackingMetrics, ConstantOffsetAndHeadingError) {
  std::vector<control::Pose> path, robot;
  for (int i = 0; i <= 100; ++i) path.push_back({0.02 * i, 0.0, 0.0});
  for (const auto& p : path) robot.push_back({p.x, 0.01, 1.0 * kPi / 180.0});
  const TrackingMetrics m = ComputeTrackingMetrics(robot, path, path);
  EXPECT_NEAR(m.e_d_avg, 0.01, 1e-12);
  EXPECT_NEAR(m.e_d_max, 0.01, 1e-12);
  EXPECT_NEAR(m.e_t_avg, 0.01, 1e-12);
  EXPECT_NEAR(m.e_theta_avg_deg, 1.0, 1e-9);
  EXPECT_NEAR(m.e_theta_max_deg, 1.0, 1e-9);
  // (4 x 0.01) / 0.025 + (1 + 1) / 2.5
  EXPECT_NEAR(m.e_h, 1.6 + 0.8, 1e-9);
  // The authors' variant: radians over 2.5.
  EXPECT_NEAR(m.e_h_paper, 1.6 + 2.0 * kPi / 180.0 / 2.5, 1e-9);
}

TEST(TrackingMetrics, PathDistanceIsBetweenPoints) {
  // A robot half-way between two points 0.04 m apart, on the path: e_t = 0, point distance 0.02.
  const std::vector<control::Pose> path = {{0.0, 0.0, 0.0}, {0.04, 0.0, 0.0}};
  const std::vector<control::Pose> robot = {{0.02, 0.0, 0.0}};
  const std::vector<control::Pose> ref = {{0.02, 0.0, 0.0}};
  const TrackingMetrics m = ComputeTrackingMetrics(robot, ref, path);
  EXPECT_NEAR(m.e_t_avg, 0.0, 1e-12);
  EXPECT_NEAR(m.e_t_point_avg, 0.02, 1e-12);
}

TEST(TrackingMetrics, HeadingErrorWrapsAroundPi) {
  const std::vector<control::Pose> path = {{0.0, 0.0, kPi - 0.01}};
  const std::vector<control::Pose> robot = {{0.0, 0.0, -kPi + 0.01}};
  const TrackingMetrics m = ComputeTrackingMetrics(robot, path, path);
  EXPECT_NEAR(m.e_theta_max_deg, 0.02 * 180.0 / kPi, 1e-9);
}

TEST(TrackingMetrics, RejectsMismatchedRuns) {
  const std::vector<control::Pose> a(3), b(2);
  EXPECT_THROW((void)ComputeTrackingMetrics(a, b, a), std::invalid_argument);
  EXPECT_THROW((void)ComputeTrackingMetrics({}, {}, a), std::invalid_argument);
}

TEST(ReferenceTrajectories, ProfileAndShapes) {
  for (auto shape : {trajectory::ReferenceShape::kSquare, trajectory::ReferenceShape::kSquareVaryingHeading, trajectory::ReferenceShape::kEight}) {
    const auto traj = trajectory::GenerateReferenceTrajectory(shape);
    ASSERT_GT(traj.size(), 100u);
    EXPECT_NEAR(traj.front().x, 0.0, 1e-12);
    EXPECT_NEAR(traj.back().x, 0.0, 1e-9);
    EXPECT_NEAR(traj.back().y, 0.0, 1e-9);
    double vmax = 0.0;
    for (std::size_t k = 1; k < traj.size(); ++k) {
      const double v = std::hypot(traj[k].x - traj[k - 1].x, traj[k].y - traj[k - 1].y) / 0.04;
      vmax = std::max(vmax, v);
      EXPECT_LE(v, 1.0 + 1e-9);
    }
    EXPECT_NEAR(vmax, 1.0, 1e-4);  // chords of the 8's arcs are a little shorter
  }
  // Heading -30 degrees at the first corner of the varying-heading square.
  const auto sq = trajectory::GenerateReferenceTrajectory(trajectory::ReferenceShape::kSquareVaryingHeading);
  double min_heading = 0.0;
  for (const auto& p : sq) min_heading = std::min(min_heading, p.theta);
  EXPECT_NEAR(min_heading * 180.0 / kPi, -30.0, 0.5);
  EXPECT_THROW((void)trajectory::ParseReferenceShape("circle"), std::invalid_argument);
}

// ---- against the authors' files (skipped when absent) -------------------------------------

std::vector<control::Pose> ReadReference(const std::filesystem::path& file) {
  std::vector<control::Pose> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    control::Pose p;
    char c1 = 0, c2 = 0;
    std::istringstream ls(line);
    ls >> p.x >> c1 >> p.y >> c2 >> p.theta;
    out.push_back(p);
  }
  return out;
}

TEST(ReferenceTrajectories, MatchTheAuthorsFiles) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  const std::pair<trajectory::ReferenceShape, const char*> cases[] = {
      {trajectory::ReferenceShape::kSquare, "square_vn-1.0.txt"},
      {trajectory::ReferenceShape::kSquareVaryingHeading, "square-th_vn-1.0.txt"},
      {trajectory::ReferenceShape::kEight, "8_vn-1.0_r-1.0.txt"}};
  for (const auto& [shape, file] : cases) {
    const auto theirs = ReadReference(real / "trajectories" / "reference" / file);
    const auto ours = trajectory::GenerateReferenceTrajectory(shape);
    ASSERT_FALSE(theirs.empty()) << file;
    // Same duration within a few points (their braking point is chosen slightly differently).
    EXPECT_NEAR(static_cast<double>(ours.size()), static_cast<double>(theirs.size()), 4.0) << file;
    // Spatially the same path: every point of ours lies on their polyline.
    const TrackingMetrics spatial = ComputeTrackingMetrics(ours, ours, theirs);
    EXPECT_LT(spatial.e_t_max, 0.001) << file;
    if (shape == trajectory::ReferenceShape::kEight) continue;
    // Their 8 snaps a point onto each junction of the two circles (a 1.54 m/s jump) and so runs
    // about 0.02 m ahead afterwards; ours keeps the speed. The squares match pose by pose.
    double worst = 0.0, worst_heading = 0.0;
    for (std::size_t k = 0; k + 3 < std::min(ours.size(), theirs.size()); ++k) {
      worst = std::max(worst, std::hypot(ours[k].x - theirs[k].x, ours[k].y - theirs[k].y));
      worst_heading = std::max(worst_heading, std::abs(ours[k].theta - theirs[k].theta));
    }
    EXPECT_LT(worst, 0.001) << file;
    EXPECT_LT(worst_heading, 0.001) << file;
  }
}

struct RealRun {
  std::vector<control::Pose> robot, reference;
};

// The authors' real-robot logs: 11 metadata lines, a 47-column header with the first data row
// glued to its end, then data rows. Columns px (m), py (m), pth (rad), px_r (m), py_r (m),
// pth_r (rad); rows with traj (bool) = 1.
RealRun ReadRealRun(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto pos = text.find("time (s),");
  std::istringstream ls(text.substr(pos));
  std::string header;
  std::getline(ls, header);
  std::vector<std::string> cells;
  std::stringstream hs(header);
  for (std::string c; std::getline(hs, c, ',');) cells.push_back(c);
  const std::vector<std::string> names(cells.begin(), cells.begin() + 47);
  auto col = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
  };
  std::vector<std::vector<double>> rows;
  std::vector<double> first;
  for (std::size_t i = 47; i < cells.size(); ++i) first.push_back(std::stod(cells[i]));
  rows.push_back(first);
  for (std::string line; std::getline(ls, line);) {
    if (line.empty()) continue;
    std::vector<double> r;
    std::stringstream rs(line);
    for (std::string c; std::getline(rs, c, ',');) {
      if (!c.empty()) r.push_back(std::stod(c));
    }
    rows.push_back(r);
  }
  RealRun run;
  for (const auto& r : rows) {
    if (r.size() < 47 || r[col("traj (bool)")] != 1.0) continue;
    run.robot.push_back({r[col("px (m)")], r[col("py (m)")], r[col("pth (rad)")]});
    run.reference.push_back({r[col("px_r (m)")], r[col("py_r (m)")], r[col("pth_r (rad)")]});
  }
  return run;
}

struct Table5Row {
  const char* file;
  double e_d_avg, e_theta_avg, e_t_avg, e_d_max, e_theta_max, e_t_max, e_h;
};

TEST(TrackingMetrics, ReproduceTable5FromTheAuthorsRealRuns) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  // Paper Table 5, square with constant heading (values printed to 2-3 digits).
  const Table5Row rows[] = {
      {"sq_0.5_5.csv", 0.015, 0.27, 0.008, 0.104, 1.55, 0.064, 7.637},
      {"sq_0.5_8.csv", 0.012, 0.32, 0.006, 0.064, 1.64, 0.038, 4.799},
      {"sq_0.75_12.csv", 0.020, 0.41, 0.011, 0.082, 1.85, 0.052, 6.616},
      {"sq_1.0_16.csv", 0.032, 0.56, 0.020, 0.121, 1.84, 0.080, 10.13},
  };
  for (const auto& row : rows) {
    const RealRun run = ReadRealRun(real / "trajectories" / "real-logs" / row.file);
    ASSERT_GT(run.robot.size(), 100u) << row.file;
    // The authors measured e_t against the reference poses their controller visited (the file's
    // points re-timed to the run's speed), so those are the path here.
    const TrackingMetrics m = ComputeTrackingMetrics(run.robot, run.reference, run.reference);
    // Printed rounding: half a unit of the last digit, plus a little.
    EXPECT_NEAR(m.e_d_avg, row.e_d_avg, 0.0006) << row.file;
    EXPECT_NEAR(m.e_d_max, row.e_d_max, 0.0006) << row.file;
    EXPECT_NEAR(m.e_t_point_avg, row.e_t_avg, 0.0006) << row.file;
    EXPECT_NEAR(m.e_t_point_max, row.e_t_max, 0.0006) << row.file;
    EXPECT_NEAR(m.e_theta_avg_deg, row.e_theta_avg, 0.006) << row.file;
    EXPECT_NEAR(m.e_theta_max_deg, row.e_theta_max, 0.006) << row.file;
    EXPECT_NEAR(m.e_h_paper, row.e_h, 0.01 * row.e_h) << row.file;
    // The intended heuristic weighs heading in degrees: larger, and e_t to the path is smaller.
    EXPECT_GT(m.e_h, m.e_h_paper) << row.file;
    EXPECT_LE(m.e_t_avg, m.e_t_point_avg) << row.file;
  }
}

}  // namespace
}  // namespace omnitune::tuning
