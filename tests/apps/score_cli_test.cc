// score, predict and calibrate through the command line: the authors' real runs (Table 5, the
// cross-validated prediction of the e_h(M) curves), runs recorded from the simulated robot
// itself (a known latency recovered), and bad input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <map>
#include <sstream>

#include "testing/real_runs.h"
#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::app {
namespace {

using ::omnitune::testing::kAuthorsRealController;
using ::omnitune::testing::ReadFile;
using ::omnitune::testing::Replace;
using ::omnitune::testing::RealRunsManifest;
using ::omnitune::testing::RealSquareRun;
using ::omnitune::testing::RealSquareRuns;
using ::omnitune::testing::RunCli;
using ::omnitune::testing::TempDir;
using ::omnitune::testing::WriteFile;
using ::testing::HasSubstr;
using ::testing::Not;

struct Table5Row {
  double speed;
  int M;
  double e_d_avg, e_theta_avg, e_t_avg, e_d_max, e_theta_max, e_t_max, e_h;
};

// With --drop-first-row (the authors' analysis lost the data row glued to their header line),
// every cell of Table 5's square rows is reproduced to its printed digits but two, each one unit
// off in its last digit: e_d,max of 0.75 m/s, M = 8 is 0.1193 m in the log against 0.120 printed
// (a maximum, which the dropped row cannot change) and e_t,avg of 1.0 m/s, M = 13 is 0.01745 m
// against 0.018. Keeping every row (the default) moves e_h_paper by at most 0.1 %.
TEST(ScoreCli, ReproducesTable5FromTheAuthorsRealRuns) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  TempDir dir;
  WriteFile(dir / "runs.yaml", RealRunsManifest(RealSquareRuns(real), [](const RealSquareRun&) { return true; }));
  const auto all = RunCli("--json -q score '" + (dir / "runs.yaml") + "'");
  ASSERT_EQ(all.code, 0) << all.err;
  const auto r = RunCli("score --drop-first-row '" + (dir / "runs.yaml") + "' -o '" + (dir / "score.json") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(ReadFile(dir / "score.json"));
  const auto kept = nlohmann::json::parse(all.out);
  ASSERT_EQ(kept["runs"].size(), doc["runs"].size());
  for (std::size_t i = 0; i < doc["runs"].size(); ++i) {
    const double a = kept["runs"][i]["metrics"]["e_h_paper"].get<double>();
    const double b = doc["runs"][i]["metrics"]["e_h_paper"].get<double>();
    EXPECT_NEAR(a, b, 0.001 * b) << kept["runs"][i]["file"];
    EXPECT_EQ(kept["runs"][i]["metrics"]["samples"].get<int>(), doc["runs"][i]["metrics"]["samples"].get<int>() + 1);
  }
  EXPECT_EQ(doc["format"], "omnitune-score/1");
  // Paper Table 5, the square with constant heading: every row, to its printed digits (half a
  // unit of the last printed digit).
  const Table5Row rows[] = {
      {0.50, 5, 0.015, 0.27, 0.008, 0.104, 1.55, 0.064, 7.637},  {0.50, 8, 0.012, 0.32, 0.006, 0.064, 1.64, 0.038, 4.799},
      {0.75, 8, 0.023, 0.48, 0.012, 0.120, 1.61, 0.068, 8.917},  {0.75, 12, 0.020, 0.41, 0.011, 0.082, 1.85, 0.052, 6.616},
      {1.00, 10, 0.034, 0.59, 0.019, 0.145, 2.36, 0.092, 11.58}, {1.00, 13, 0.030, 0.56, 0.018, 0.107, 1.85, 0.067, 8.871},
      {1.00, 16, 0.032, 0.56, 0.020, 0.121, 1.84, 0.080, 10.13},
  };
  for (const auto& row : rows) {
    const nlohmann::json* run = nullptr;
    for (const auto& x : doc["runs"]) {
      if (std::abs(x["speed"].get<double>() - row.speed) < 1e-9 && x["window"] == row.M) run = &x;
    }
    ASSERT_NE(run, nullptr) << row.speed << " " << row.M;
    const auto& m = (*run)["metrics"];
    const std::string what = std::to_string(row.speed) + " m/s, M = " + std::to_string(row.M);
    EXPECT_NEAR(m["e_d_avg"].get<double>(), row.e_d_avg, 0.0005 + 1e-9) << what;
    const bool misprinted = row.speed == 0.75 && row.M == 8;  // 0.1193 m in the log, 0.120 printed
    EXPECT_NEAR(m["e_d_max"].get<double>(), row.e_d_max, (misprinted ? 0.0008 : 0.0005) + 1e-9) << what;
    const bool off_by_one = row.speed == 1.0 && row.M == 13;  // 0.01745 m in the log, 0.018 printed
    EXPECT_NEAR(m["e_t_point_avg"].get<double>(), row.e_t_avg, (off_by_one ? 0.0008 : 0.0005) + 1e-9) << what;
    EXPECT_NEAR(m["e_t_point_max"].get<double>(), row.e_t_max, 0.0005 + 1e-9) << what;
    EXPECT_NEAR(m["e_theta_avg_deg"].get<double>(), row.e_theta_avg, 0.005 + 1e-9) << what;
    EXPECT_NEAR(m["e_theta_max_deg"].get<double>(), row.e_theta_max, 0.005 + 1e-9) << what;
    // e_h is printed with 4 significant digits.
    const double unit = row.e_h >= 10.0 ? 0.01 : 0.001;
    EXPECT_NEAR(m["e_h_paper"].get<double>(), row.e_h, 0.5 * unit + 1e-9) << what;
  }
  // The curves: the real optimal windows the paper reports (8 / 12 / 13).
  std::map<double, int> optimal;
  for (const auto& c : doc["curves"]) optimal[c["speed"].get<double>()] = c["optimal_M_paper"].get<int>();
  EXPECT_EQ(optimal[0.5], 8);
  EXPECT_EQ(optimal[0.75], 12);
  EXPECT_EQ(optimal[1.0], 13);
  // Closed-loop identification: the trajectory loop is slower than the body steps (Table 3:
  // tau 0.12 s / 0.11 s): about 0.2 s plus a dead time of one to two pose periods.
  for (const char* axis : {"v", "vn"}) {
    const auto& cl = doc["closed_loop"][axis];
    EXPECT_GT(cl["tau"].get<double>(), 0.15) << axis;
    EXPECT_LT(cl["tau"].get<double>(), 0.30) << axis;
    EXPECT_GE(cl["L"].get<double>(), 0.02) << axis;
    EXPECT_LE(cl["L"].get<double>(), 0.12) << axis;
    EXPECT_NEAR(cl["K"].get<double>(), 1.0, 0.1) << axis;
  }
  EXPECT_FALSE(doc["closed_loop"].contains("w")) << "the square holds its heading: w is not excited";
}

// Calibrated on two speeds (every third M, to keep the test short), the simulation predicts the
// third: optimal M within 2, e_h_paper at the real optimum within 25 %, median relative error
// over the whole e_h(M) curve at most 25 % (issue 10's acceptance). One test per held-out speed,
// so that CTest can run the folds side by side where there are cores to spare (calibrate itself
// uses every core, so on two cores the suite takes as long as before).
class CalibratedOnTwoSpeedsPredictsTheThird : public ::testing::TestWithParam<double> {};

TEST_P(CalibratedOnTwoSpeedsPredictsTheThird, HeldOut) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  const auto runs = RealSquareRuns(real);
  const double held_out = GetParam();
  TempDir dir;
  WriteFile(dir / "c.yaml", kAuthorsRealController);
  WriteFile(dir / "train.yaml", RealRunsManifest(runs, [&](const RealSquareRun& r) {
              return std::abs(r.speed - held_out) > 1e-9 && r.M % 3 == 0;
            }));
  WriteFile(dir / "test.yaml",
            RealRunsManifest(runs, [&](const RealSquareRun& r) { return std::abs(r.speed - held_out) < 1e-9; }));
  const auto cal = RunCli("-q calibrate '" + (dir / "train.yaml") + "' --controller '" + (dir / "c.yaml") +
                          "' --max-evaluations 24 -o '" + (dir / "robot.yaml") + "' --report '" +
                          (dir / "cal.json") + "'");
  ASSERT_EQ(cal.code, 0) << cal.err;
  const auto report = nlohmann::json::parse(ReadFile(dir / "cal.json"));
  EXPECT_LT(report["cost_after"].get<double>(), 0.5 * report["cost_before"].get<double>());
  const auto before = RunCli("-q --json predict '" + (dir / "test.yaml") + "' --controller '" + (dir / "c.yaml") + "'");
  const auto after = RunCli("-q --json predict '" + (dir / "test.yaml") + "' --controller '" + (dir / "c.yaml") +
                            "' --robot '" + (dir / "robot.yaml") + "'");
  ASSERT_EQ(after.code, 0) << after.err;
  const auto b = nlohmann::json::parse(before.out)["curves"][0];
  const auto a = nlohmann::json::parse(after.out)["curves"][0];
  const std::string what = "held-out speed " + std::to_string(held_out) + " m/s, calibrated loop " +
                           report["after"].dump() + ", uncalibrated: optimal M " + b["sim_optimal_M"].dump() +
                           " against " + b["real_optimal_M"].dump() + ", median error " +
                           b["median_curve_relative_error"].dump();
  std::cout << "[ prediction ] " << what << "; calibrated: optimal M " << a["sim_optimal_M"] << " against "
            << a["real_optimal_M"] << ", error at the optimum " << a["optimum_relative_error"]
            << ", median error " << a["median_curve_relative_error"] << "\n";
  EXPECT_LE(std::abs(a["sim_optimal_M"].get<int>() - a["real_optimal_M"].get<int>()), 2) << what;
  EXPECT_LE(a["optimum_relative_error"].get<double>(), 0.25) << what;
  EXPECT_LE(a["median_curve_relative_error"].get<double>(), 0.25) << what;
  // And it is better than the uncalibrated robot.
  EXPECT_LT(a["median_curve_relative_error"].get<double>(), b["median_curve_relative_error"].get<double>()) << what;
}

INSTANTIATE_TEST_SUITE_P(CalibrateCli, CalibratedOnTwoSpeedsPredictsTheThird, ::testing::Values(0.5, 0.75, 1.0),
                         [](const ::testing::TestParamInfo<double>& fold) {
                           return fold.param == 0.5 ? std::string("at0_50") : fold.param == 0.75 ? "at0_75" : "at1_00";
                         });

// Runs recorded from the default simulated robot with a known command latency: calibrating that
// latency back recovers it within one pose-control tick (40 ms; in practice a few ms).
TEST(CalibrateCli, RecoversAKnownLatencyFromRunsOfTheSimulatedRobot) {
  TempDir dir;
  WriteFile(dir / "c.yaml", omnitune::testing::kPaperControllerYaml);
  const std::string base = ReadFile(omnitune::testing::SourceDir() + "/plant/robots/5dpo-msl.yaml");
  constexpr double kLatency = 0.08;  // [s], two pose periods
  WriteFile(dir / "delayed.yaml", base + "loop: {command_latency: 0.08}\n");
  const auto rec = RunCli("-q validate --controller '" + (dir / "c.yaml") + "' --robot '" + (dir / "delayed.yaml") +
                          "' --trajectory square --speeds 0.75 --windows 4,8,12 --max-distance-error 10 --record '" +
                          (dir / "runs") + "'");
  ASSERT_EQ(rec.code, 0) << rec.err;
  const auto cal = RunCli("-q calibrate '" + (dir / "runs" + std::string("/dataset.yaml")) + "' --controller '" +
                          (dir / "c.yaml") + "' --fit command_latency --max-evaluations 16 -o '" + (dir / "cal.yaml") +
                          "' --report '" + (dir / "cal.json") + "'");
  ASSERT_EQ(cal.code, 0) << cal.err;
  const auto report = nlohmann::json::parse(ReadFile(dir / "cal.json"));
  const double found = report["after"]["command_latency"].get<double>();
  std::cout << "[ latency ] recovered " << found << " s of " << kLatency << " s\n";
  EXPECT_NEAR(found, kLatency, 0.04);
  EXPECT_THAT(ReadFile(dir / "cal.yaml"), HasSubstr("command_latency: "));
  // Issue 37: the solution's interval (one more replay per parameter) holds the truth, and the
  // output says where the search ended.
  ASSERT_EQ(report["fits"].size(), 1u) << report.dump();
  const auto& fit = report["fits"][0];
  EXPECT_EQ(fit["name"], "command_latency");
  EXPECT_LE(fit["ci95"][0].get<double>(), kLatency + 0.005) << fit.dump();
  EXPECT_GE(fit["ci95"][1].get<double>(), kLatency - 0.005) << fit.dump();
  EXPECT_FALSE(fit["at_lower_bound"].get<bool>());
  EXPECT_TRUE(fit["determined"].get<bool>());
  // Issue 41: the search's end says whether it converged (or, at the limit, whether it settled).
  const std::string message = report["message"].get<std::string>();
  std::cout << "[ message ] " << message << "\n";
  EXPECT_TRUE(message.rfind("converged", 0) == 0 || message.find("settled") != std::string::npos ||
              message.find("still improving") != std::string::npos)
      << message;
}

// Issue 37: held-out folds inside calibrate. Runs of a delayed simulated robot at two speeds:
// --folds speed fits the loop once without each speed and predicts that speed's runs, labelled;
// a grouping with one value, or an unknown one, is exit 2 before any replay.
TEST(CalibrateCli, FoldsHoldOutEachSpeed) {
  TempDir dir;
  WriteFile(dir / "c.yaml", omnitune::testing::kPaperControllerYaml);
  const std::string base = ReadFile(omnitune::testing::SourceDir() + "/plant/robots/5dpo-msl.yaml");
  WriteFile(dir / "delayed.yaml", base + "loop: {command_latency: 0.06}\n");
  ASSERT_EQ(RunCli("-q validate --controller '" + (dir / "c.yaml") + "' --robot '" + (dir / "delayed.yaml") +
                   "' --trajectory square --speeds 0.75,1.0 --windows 4,8 --max-distance-error 10 --record '" +
                   (dir / "runs") + "'")
                .code,
            0);
  const std::string data = dir / "runs" + std::string("/dataset.yaml");
  const std::string common = "calibrate '" + data + "' --controller '" + (dir / "c.yaml") +
                             "' --fit command_latency --max-evaluations 6 -o '" + (dir / "cal.yaml") + "'";
  const auto r = RunCli(common + " --folds speed --report '" + (dir / "cal.json") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = nlohmann::json::parse(ReadFile(dir / "cal.json"));
  ASSERT_EQ(report["folds"].size(), 2u) << report["folds"].dump();
  for (const auto& f : report["folds"]) {
    EXPECT_EQ(f["kind"], "speed");
    EXPECT_EQ(f["train_runs"].get<int>() + f["test_runs"].get<int>(), 4);
    ASSERT_EQ(f["curves"].size(), 1u);
    const double speed = f["curves"][0]["speed"].get<double>();
    EXPECT_EQ(f["held_out"].get<std::string>(), speed == 0.75 ? "0.75 m/s" : "1.00 m/s");
    EXPECT_GT(f["loop"]["command_latency"].get<double>(), 0.0) << f.dump();
  }
  EXPECT_THAT(r.out, HasSubstr("held out: 0.75 m/s"));
  EXPECT_THAT(r.out, HasSubstr("held out: 1.00 m/s"));
  auto bad = RunCli(common + " --folds trajectory");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("every run has the same trajectory (square)"));
  bad = RunCli(common + " --folds speeds");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--folds: 'speeds', expected none, speed, trajectory or auto"));
  EXPECT_THAT(bad.err, Not(HasSubstr("evaluation")));
}

TEST(CalibrateCli, ResultsDoNotDependOnTheNumberOfWorkers) {
  TempDir dir;
  WriteFile(dir / "c.yaml", omnitune::testing::kPaperControllerYaml);
  ASSERT_EQ(RunCli("-q validate --controller '" + (dir / "c.yaml") +
                   "' --trajectory square --speeds 1.0 --windows 6,10 --record '" + (dir / "runs") + "'")
                .code,
            0);
  const std::string args = "-q --json predict '" + (dir / "runs") + "/dataset.yaml' --controller '" + (dir / "c.yaml") + "'";
  const auto one = RunCli(args + " -j 1");
  const auto two = RunCli(args + " -j 2");
  ASSERT_EQ(one.code, 0) << one.err;
  EXPECT_EQ(one.out, two.out);
  // A run replayed on the robot it was recorded on predicts itself.
  const auto c = nlohmann::json::parse(one.out)["curves"][0];
  EXPECT_LT(c["median_curve_relative_error"].get<double>(), 1e-9);
}

// The pipeline on a dataset with step experiments and trajectory runs: the runs are scored
// against the step models, the loop is calibrated on them, and validation uses the result.
TEST(PipelineCli, CalibratesOnTheDatasetsTrajectoryRunsBeforeValidating) {
  TempDir dir;
  const std::filesystem::path data = std::filesystem::path(dir.path()) / "data";
  std::filesystem::copy(omnitune::testing::SourceDir() + "/datasets/sim-5dpo", data,
                        std::filesystem::copy_options::recursive);
  WriteFile(dir / "c.yaml", omnitune::testing::kPaperControllerYaml);
  const std::string base = ReadFile(omnitune::testing::SourceDir() + "/plant/robots/5dpo-msl.yaml");
  WriteFile(dir / "delayed.yaml", base + "loop: {command_latency: 0.06}\n");
  ASSERT_EQ(RunCli("-q validate --controller '" + (dir / "c.yaml") + "' --robot '" + (dir / "delayed.yaml") +
                   "' --trajectory square --speeds 1.0 --windows 6,10 --max-distance-error 10 --record '" +
                   (data / "runs").string() + "'")
                .code,
            0);
  // Append the recorded runs (their manifest's experiment lines) to the dataset's manifest.
  std::string manifest = ReadFile((data / "dataset.yaml").string());
  const std::string runs = ReadFile((data / "runs" / "dataset.yaml").string());
  std::istringstream lines(runs);
  for (std::string line; std::getline(lines, line);) {
    if (line.find("kind: trajectory_run") == std::string::npos) continue;
    const std::string file = "file: ";
    line.replace(line.find(file), file.size(), "file: runs/");
    manifest += line + "\n";
  }
  WriteFile((data / "dataset.yaml").string(), manifest);
  // The copied manifest's simulated_robot no longer reaches the robot file: --robot names it.
  const auto r = RunCli("-q pipeline '" + (data / "dataset.yaml").string() + "' -o '" + (dir / "out") +
                        "' --robot '" + omnitune::testing::SourceDir() + "/plant/robots/5dpo-msl.yaml" +
                        "' --runs-controller '" + (dir / "c.yaml") +
                        "' --calibrate-evaluations 8 --validate-args=--trajectory,square,--speeds,1.0");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string report = ReadFile(dir / "out/report.md");
  EXPECT_THAT(report, HasSubstr("Recorded trajectory runs"));
  EXPECT_THAT(report, HasSubstr("Calibrated loop"));
  EXPECT_THAT(ReadFile(dir / "out/robot.yaml"), HasSubstr("command_latency: "));
  const auto cal = nlohmann::json::parse(ReadFile(dir / "out/calibration.json"));
  EXPECT_GT(cal["after"]["command_latency"].get<double>(), 0.02);
  const auto score = nlohmann::json::parse(ReadFile(dir / "out/score.json"));
  EXPECT_TRUE(score["closed_loop"]["v"].contains("step_model"));
}

std::string FiveDpoLog(int rows, double speed, bool with_pose = true, double time_scale = 1.0) {
  std::string s = "Tctrl:,25,\n\nROBOT:,(v),(vn),(w),\nkp:,1,1,1,\ntau:,0.1,0.1,0.1,\nkc:,5,5,5,\ntd:,0.07,0.05,0.01,\n\n"
                  "Filename:,Nfuture:,\n/x/square_vn-1.0.txt,8,\n\n";
  s += with_pose ? "time (s),traj (bool),px (m),py (m),pth (rad),px_r (m),py_r (m),pth_r (rad),"
                 : "time (s),traj (bool),qx (m),qy (m),qth (rad),px_r (m),py_r (m),pth_r (rad),";
  for (int k = 0; k < rows; ++k) {
    const double t = 0.04 * (k + 1);
    const double x = std::min(2.0, speed * t);
    s += std::to_string(t * time_scale) + ",1," + std::to_string(x) + ",0.001,0," + std::to_string(x) + ",0,0,\n";
  }
  return s;
}

const char* kRunManifest = R"(format: omnitune-dataset/1
read: {preset: 5dpo-trajectory-log}
experiments:
  - {kind: trajectory_run, file: run.csv, trajectory: square, speed: 1.0, window: 8, pose: [px, py, pth], reference: [px_r, py_r, pth_r]}
)";

TEST(ScoreCli, ReadsTheAuthorsLoggerFormat) {
  TempDir dir;
  WriteFile(dir / "run.csv", FiveDpoLog(260, 1.0));
  WriteFile(dir / "d.yaml", kRunManifest);
  const auto r = RunCli("-q --json score '" + (dir / "d.yaml") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  ASSERT_EQ(doc["runs"].size(), 1u);
  EXPECT_EQ(doc["runs"][0]["metrics"]["samples"], 260);  // the glued first row counts
  EXPECT_NEAR(doc["runs"][0]["metrics"]["e_d_avg"].get<double>(), 0.001, 1e-9);
}

// Issue 37: the controller the runs were recorded with, from the logger's header, so that
// calibrating on recorded runs needs no hand-made controller file.
TEST(ScoreCli, WritesTheControllerTheRunsWereRecordedWith) {
  TempDir dir;
  WriteFile(dir / "run.csv", FiveDpoLog(260, 1.0));
  const std::string robot =
      "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n";
  WriteFile(dir / "d.yaml", std::string(kRunManifest) + robot);
  auto r = RunCli("-q score '" + (dir / "d.yaml") + "' --write-controller '" + (dir / "c.yaml") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string c = ReadFile(dir / "c.yaml");
  EXPECT_THAT(c, HasSubstr("v: {K: 1.0, tau: 0.1, Kc: 5.0, Td: 0.07}"));
  EXPECT_THAT(c, HasSubstr("w: {K: 1.0, tau: 0.1, Kc: 5.0, Td: 0.01}"));
  EXPECT_THAT(c, HasSubstr("period: 0.04"));  // Tctrl 25 Hz
  EXPECT_THAT(c, HasSubstr("mode: paper"));
  EXPECT_THAT(c, HasSubstr("window_sizes: [{speed: 1.0, M: 8}]"));  // Nfuture
  EXPECT_THAT(c, HasSubstr("not in the logs"));
  // It loads as the controller of predict and calibrate.
  r = RunCli("-q predict '" + (dir / "d.yaml") + "' --controller '" + (dir / "c.yaml") + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  // A manifest without the robot section, a log without the header, runs of two controllers:
  // exit 2 naming what is wrong, nothing written.
  WriteFile(dir / "norobot.yaml", kRunManifest);
  r = RunCli("score '" + (dir / "norobot.yaml") + "' --write-controller '" + (dir / "c2.yaml") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("robot: missing"));
  std::string plain = FiveDpoLog(260, 1.0);
  plain = plain.substr(plain.find("time (s)"));
  WriteFile(dir / "plain.csv", plain);
  std::string m = std::string(kRunManifest) + robot;
  m.replace(m.find("file: run.csv"), std::string("file: run.csv").size(), "file: plain.csv");
  WriteFile(dir / "plain.yaml", Replace(m, "read: {preset: 5dpo-trajectory-log}\n", ""));
  r = RunCli("score '" + (dir / "plain.yaml") + "' --write-controller '" + (dir / "c2.yaml") + "'");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("plain.csv: no controller in the log's header"));
  std::string other = FiveDpoLog(260, 1.0);
  other.replace(other.find("kc:,5,5,5,"), std::string("kc:,5,5,5,").size(), "kc:,6,5,5,");
  WriteFile(dir / "other.csv", other);
  WriteFile(dir / "two.yaml",
            std::string(kRunManifest) +
                "  - {kind: trajectory_run, file: other.csv, trajectory: square, speed: 1.0, window: 8, pose: [px, py, "
                "pth], reference: [px_r, py_r, pth_r]}\n" + robot);
  r = RunCli("score '" + (dir / "two.yaml") + "' --write-controller '" + (dir / "c2.yaml") + "'");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("kc v = 6 differs from 5 in run.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "c2.yaml"));
}

// On the authors' real runs the written controller is the one the calibrate tests write by hand:
// predictions with either are the same.
TEST(ScoreCli, TheRealRunsControllerPredictsAsTheHandWrittenOne) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  TempDir dir;
  const auto runs = RealSquareRuns(real);
  std::string manifest = RealRunsManifest(runs, [](const RealSquareRun& r) { return r.speed == 0.75 && r.M % 4 == 0; });
  manifest += "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n";
  WriteFile(dir / "runs.yaml", manifest);
  auto r = RunCli("-q score '" + (dir / "runs.yaml") + "' --write-controller '" + (dir / "logged.yaml") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  WriteFile(dir / "hand.yaml", kAuthorsRealController);
  const auto a = RunCli("-q --json predict '" + (dir / "runs.yaml") + "' --controller '" + (dir / "logged.yaml") + "'");
  const auto b = RunCli("-q --json predict '" + (dir / "runs.yaml") + "' --controller '" + (dir / "hand.yaml") + "'");
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  const auto ca = nlohmann::json::parse(a.out)["curves"], cb = nlohmann::json::parse(b.out)["curves"];
  ASSERT_EQ(ca.size(), cb.size());
  for (std::size_t i = 0; i < ca.size(); ++i) {
    EXPECT_EQ(ca[i]["sim_optimal_M"], cb[i]["sim_optimal_M"]);
    EXPECT_EQ(ca[i]["median_curve_relative_error"], cb[i]["median_curve_relative_error"]);
  }
}

TEST(ScoreCli, BadRunsAreNamedWithWhatIsMissing) {
  TempDir dir;
  // A log without the pose channels the manifest names.
  WriteFile(dir / "run.csv", FiveDpoLog(260, 1.0, /*with_pose=*/false));
  WriteFile(dir / "d.yaml", kRunManifest);
  auto r = RunCli("score '" + (dir / "d.yaml") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("experiments[0].pose"));
  EXPECT_THAT(r.err, HasSubstr("'px'"));
  EXPECT_THAT(r.err, HasSubstr("run.csv"));
  // A manifest without the reference list.
  WriteFile(dir / "run.csv", FiveDpoLog(260, 1.0));
  std::string no_ref = kRunManifest;
  no_ref.replace(no_ref.find(", reference: [px_r, py_r, pth_r]"), std::string(", reference: [px_r, py_r, pth_r]").size(), "");
  WriteFile(dir / "noref.yaml", no_ref);
  r = RunCli("score '" + (dir / "noref.yaml") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("noref.yaml:4"));
  EXPECT_THAT(r.err, HasSubstr("experiments[0].reference: missing"));
  // A run shorter than its trajectory (the square takes about 8.6 s at 1 m/s).
  WriteFile(dir / "run.csv", FiveDpoLog(100, 1.0));
  r = RunCli("score '" + (dir / "d.yaml") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("shorter than its trajectory"));
  EXPECT_THAT(r.err, HasSubstr("run.csv"));
  // A run 1000 times as long as its trajectory: a time logged in milliseconds, read as seconds.
  WriteFile(dir / "run.csv", FiveDpoLog(260, 1.0, /*with_pose=*/true, /*time_scale=*/1000.0));
  r = RunCli("score '" + (dir / "d.yaml") + "'");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("times as long; expected at most 20 times"));
  EXPECT_THAT(r.err, HasSubstr("run.csv"));
  // A span outside the log is reported under its own key (it was reported as `window`).
  WriteFile(dir / "run.csv", FiveDpoLog(260, 1.0));
  std::string spanned = kRunManifest;
  spanned.replace(spanned.find(", pose:"), 0, ", span: [0.0, 500.0]");
  WriteFile(dir / "span.yaml", spanned);
  r = RunCli("score '" + (dir / "span.yaml") + "'");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("experiments[0].span: [0, 500] s is outside the log's time span")) << r.err;
  // A controller whose pose period does not match the runs' sampling.
  WriteFile(dir / "run.csv", FiveDpoLog(260, 1.0));
  std::string c = omnitune::testing::kPaperControllerYaml;
  c.replace(c.find("period: 0.04"), std::string("period: 0.04").size(), "period: 0.02");
  WriteFile(dir / "c.yaml", c);
  r = RunCli("calibrate '" + (dir / "d.yaml") + "' --controller '" + (dir / "c.yaml") + "' -o '" + (dir / "out.yaml") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("run.csv"));
  EXPECT_THAT(r.err, HasSubstr("does not match"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.yaml"));
  // No trajectory runs at all.
  WriteFile(dir / "steps.yaml", "format: omnitune-dataset/1\nexperiments:\n  - {kind: wheel_step, motion: w, file: run.csv, input: px, output: py, read: {preset: 5dpo-trajectory-log}}\n");
  r = RunCli("score '" + (dir / "steps.yaml") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("no experiment of kind trajectory_run"));
  // An unknown preset.
  std::string bad = kRunManifest;
  bad.replace(bad.find("5dpo-trajectory-log"), std::string("5dpo-trajectory-log").size(), "6dpo");
  WriteFile(dir / "preset.yaml", bad);
  r = RunCli("score '" + (dir / "preset.yaml") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("preset.yaml:2"));
  EXPECT_THAT(r.err, HasSubstr("unknown preset '6dpo'"));
}

}  // namespace
}  // namespace omnitune::app
