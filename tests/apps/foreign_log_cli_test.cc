// A foreign robot's logs read through the manifest alone, no preprocessing: a four-wheeled
// robot's motor-tuning logs from its ROS driver (50 Hz, split time stamps secs/nsecs, then for
// each of the 4 motors the same five names sample_period, pwm, encoder_delta, ticks_per_rev,
// angular_speed; the battery voltage only in the file name). Synthetic first-order motors with
// a dead zone, each motor stepped 0 -> A -> 2A -> 0 -> -A -> -2A; a staircase log for the dead
// zone. Runs inspect, ident and deadzone; then the manifest's errors on repeated names.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "testing/cli_expect.h"
#include "testing/motor_logs.h"
#include "testing/test_util.h"

namespace {

using ::omnitune::testing::Quote;

using omnitune::testing::ReadFile;
using omnitune::testing::RunCli;
using omnitune::testing::TempDir;
using omnitune::testing::WriteFile;
using omnitune::testing::ForeignManifest;
using omnitune::testing::MotorLog;
using omnitune::testing::kDeadZone;
using omnitune::testing::kGain;
using omnitune::testing::kPwmMax;
using omnitune::testing::kTau;
using omnitune::testing::kVbatt;

class ForeignLog : public ::testing::Test {
 protected:
  void SetUp() override {
    const double a = 60.0;  // [pwm]: 2.9 V, above the dead zone
    WriteFile(tmp_ / "steps_batt-12.3.csv", MotorLog({0, a, 2 * a, 0, -a, -2 * a, 0}, 2.0, 7));
    std::vector<double> stairs;
    for (int p = 0; p <= 60; p += 6) stairs.push_back(p);
    stairs.push_back(0);
    WriteFile(tmp_ / "stairs_batt-12.3.csv", MotorLog(stairs, 1.0, 8));
    WriteFile(tmp_ / "rover4.yaml", ForeignManifest());
  }
  TempDir tmp_;
};

TEST_F(ForeignLog, InspectShowsNumberedColumnsAndTimeFromZero) {
  const auto r = RunCli("inspect " + Quote(tmp_ / "rover4.yaml"));
  ASSERT_EQ(r.code, 0) << r.err;
  // The repeated names are listed as the expressions name them, once each.
  for (const char* name : {"pwm#1", "pwm#4", "encoder_delta#3", "sample_period#2"}) {
    EXPECT_NE(r.out.find(name), std::string::npos) << name << "\n" << r.out;
  }
  // The time starts at zero (not at the epoch) and follows the logged periods: 7 x 2 s.
  EXPECT_NE(r.out.find("t = 0.000 .. 13.980 s, 50.0 Hz"), std::string::npos) << r.out;
}

TEST_F(ForeignLog, IdentFitsEveryMotorFromTheManifestAlone) {
  const auto r = RunCli("-q ident " + Quote(tmp_ / "rover4.yaml") + " --dead-time zero -o " + Quote(tmp_ / "models.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(ReadFile(tmp_ / "models.json"));
  // Steps between two levels above the dead zone (A -> 2A, -A -> -2A) give each motor's K and
  // tau; vbatt came from the file name (a wrong voltage would scale every K).
  int checked = 0;
  for (const auto& s : doc["segments"]) {
    if (!s["valid"].get<bool>()) continue;
    const std::string out = s["output"];
    const auto m = static_cast<std::size_t>(out.back() - '1');
    ASSERT_LT(m, 4u) << out;
    EXPECT_NEAR(s["K"].get<double>() / kGain[m], 1.0, 0.05) << out << " t = " << s["t_step"];
    EXPECT_NEAR(s["tau"].get<double>() / kTau[m], 1.0, 0.25) << out << " t = " << s["t_step"];
    ++checked;
  }
  EXPECT_GE(checked, 8);  // at least two steps of each motor
  // The other four steps of each motor go from or to zero (0 -> A, 2A -> 0, 0 -> -A, -2A -> 0):
  // against the motor's gain they give its dead zone, 1.2 V in this simulation, per motor with
  // an interval of the mean (four steps), and pooled.
  const auto& dz = doc["dead_zone_from_steps"];
  ASSERT_EQ(dz["motors"].size(), 4u) << dz.dump();
  for (const auto& [motor, d] : dz["motors"].items()) {
    EXPECT_EQ(d["n"], 4) << motor;
    EXPECT_EQ(d["from_zero"], 2) << motor;
    EXPECT_NEAR(d["mean"].get<double>(), kDeadZone, 0.1) << motor;
    EXPECT_LE(d["mean_ci95"][0].get<double>(), d["mean"].get<double>()) << motor;
    EXPECT_GE(d["mean_ci95"][1].get<double>(), d["mean"].get<double>()) << motor;
  }
  EXPECT_EQ(dz["all"]["n"], 16);
  EXPECT_NEAR(dz["all"]["mean"].get<double>(), kDeadZone, 0.05);
  EXPECT_LE(dz["all"]["mean_ci95"][0].get<double>(), kDeadZone);
  EXPECT_GE(dz["all"]["mean_ci95"][1].get<double>(), kDeadZone);
  for (const auto& z : dz["steps"]) EXPECT_EQ(z["K_source"], "motor+motion") << z.dump();
}

TEST_F(ForeignLog, DeadzoneReadsTheStaircase) {
  const auto r = RunCli("-q deadzone " + Quote(tmp_ / "rover4.yaml") + " -o " + Quote(tmp_ / "dz.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(ReadFile(tmp_ / "dz.json"));
  ASSERT_EQ(doc["trials"].size(), 1u);
  const auto& t = doc["trials"][0];
  ASSERT_TRUE(t["valid"].get<bool>()) << t.dump();
  // The largest staircase level at which no motor turned: 24 pwm = 1.16 V < 1.2 V < 30 pwm.
  EXPECT_NEAR(t["dead_zone"].get<double>(), 24.0 / kPwmMax * kVbatt, 1e-6);
}

// Issue 41: motor-only staircases need no `motion` (deadzone required one); their trials are
// counted in the group "motors", which then sets V0 and Vd.
TEST_F(ForeignLog, DeadzoneWithoutMotionCountsTheMotorsGroup) {
  std::string m = ForeignManifest();
  const std::string with = "{kind: deadzone, motion: v, ";
  ASSERT_NE(m.find(with), std::string::npos);
  m.replace(m.find(with), with.size(), "{kind: deadzone, ");
  WriteFile(tmp_ / "rover4.yaml", m);
  const auto r = RunCli("-q deadzone " + Quote(tmp_ / "rover4.yaml") + " -o " + Quote(tmp_ / "dz.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("motors"), std::string::npos) << r.out;
  const auto doc = nlohmann::json::parse(ReadFile(tmp_ / "dz.json"));
  ASSERT_EQ(doc["trials"].size(), 1u);
  EXPECT_EQ(doc["trials"][0]["motion"], "motors");
  ASSERT_TRUE(doc["statistics"].contains("motors")) << doc["statistics"].dump();
  EXPECT_EQ(doc["statistics"].size(), 1u);
  EXPECT_EQ(doc["compensation"]["from_motion"], "motors");
  EXPECT_NEAR(doc["compensation"]["V0"].get<double>(), 0.8 * 24.0 / kPwmMax * kVbatt, 1e-6);
  // The rest of the chain reads it.
  ASSERT_EQ(RunCli("-q ident " + Quote(tmp_ / "rover4.yaml") + " -o " + Quote(tmp_ / "models.json")).code, 0);
  const auto t = RunCli("-q tune --models " + Quote(tmp_ / "models.json") + " --deadzone " + Quote(tmp_ / "dz.json") +
                        " -o " + Quote(tmp_ / "controller.yaml"));
  EXPECT_EQ(t.code, 0) << t.err;
  EXPECT_NE(ReadFile(tmp_ / "controller.yaml").find("V0: "), std::string::npos);
}

// The whole chain a user of such a robot runs, from the manifest alone: ident, deadzone, then the
// wheel-only tune (no body steps): the wheel PI at the data's 50 Hz with the compensation.
TEST_F(ForeignLog, TheChainEndsInAWheelControllerWithCompensation) {
  // The controller document carries the robot's geometry: four omni wheels at 45 deg.
  WriteFile(tmp_ / "rover4.yaml",
            ForeignManifest() + "robot: {kinematics: omni, wheel_angles: [45, 135, 225, 315], wheel_distance: 0.2, "
                         "wheel_diameter: 0.1}\n");
  ASSERT_EQ(RunCli("-q ident " + Quote(tmp_ / "rover4.yaml") + " -o " + Quote(tmp_ / "models.json")).code, 0);
  ASSERT_EQ(RunCli("-q deadzone " + Quote(tmp_ / "rover4.yaml") + " -o " + Quote(tmp_ / "dz.json")).code, 0);
  const auto r = RunCli("tune --models " + Quote(tmp_ / "models.json") + " --deadzone " + Quote(tmp_ / "dz.json") + " -o " +
                        Quote(tmp_ / "controller.yaml"));
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const std::string c = ReadFile(tmp_ / "controller.yaml");
  EXPECT_NE(c.find("period: 0.02"), std::string::npos) << c;  // the logged sample period
  EXPECT_EQ(c.find("pose:"), std::string::npos) << c;          // no body models, no pose loop
  EXPECT_NE(c.find("dead_zone: {V0: "), std::string::npos) << c;
  EXPECT_EQ(c.find("dead_zone: {V0: 0,"), std::string::npos) << c;  // compensation kept
  EXPECT_NE(r.out.find("wheel_pi"), std::string::npos) << r.out;    // its margins are printed
}

TEST_F(ForeignLog, ABareRepeatedNameIsAnErrorNamingItsColumns) {
  WriteFile(tmp_ / "rover4.yaml", ForeignManifest("encoder_delta"));
  const auto r = RunCli("inspect " + Quote(tmp_ / "rover4.yaml"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.err.find("column name 'encoder_delta' is ambiguous: columns 5, 10, 15, 20"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("encoder_delta#1 .. encoder_delta#4"), std::string::npos) << r.err;
  // The same through ident, and no output.
  const auto i = RunCli("ident " + Quote(tmp_ / "rover4.yaml") + " -o " + Quote(tmp_ / "m.json"));
  EXPECT_EQ(i.code, 2);
  EXPECT_NE(i.err.find("is ambiguous"), std::string::npos) << i.err;
  EXPECT_NE(i.err.find("rover4.yaml:"), std::string::npos) << i.err;  // the manifest's line, not only the log
  EXPECT_FALSE(std::filesystem::exists(tmp_ / "m.json"));
}

TEST_F(ForeignLog, FileNamePatternAndSamplePeriodErrorsAreLocated) {
  std::string m = ForeignManifest();
  m.replace(m.find("batt-([0-9.]+)"), 14, "volts-([0-9.]+)");
  WriteFile(tmp_ / "rover4.yaml", m);
  auto r = RunCli("inspect " + Quote(tmp_ / "rover4.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("rover4.yaml:5:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("does not match the file name 'steps_batt-12.3.csv'"), std::string::npos) << r.err;

  m = ForeignManifest();
  m.replace(m.find("batt-([0-9.]+)"), 14, "batt-[0-9.]+");
  WriteFile(tmp_ / "rover4.yaml", m);
  r = RunCli("inspect " + Quote(tmp_ / "rover4.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("channels.vbatt.from_filename: pattern 'batt-[0-9.]+' has no group"), std::string::npos) << r.err;

  m = ForeignManifest();
  m.replace(m.find("sample_period: 'sample_period#1'"), 32, "sample_period: 'sample_period#1 - 0.03'");
  WriteFile(tmp_ / "rover4.yaml", m);
  r = RunCli("inspect " + Quote(tmp_ / "rover4.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("steps_batt-12.3.csv:3: experiments[0].read.sample_period"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("expected a period in (0, 1000) s"), std::string::npos) << r.err;
}

// The driver's first row logs a sample period of 0 (no previous sample), so that row's speed
// (encoder_delta / sample_period) is not finite: the reader leaves out rows whose logged period
// is 0 or missing, says so, and the manifest of docs/dataset.md needs no guard (issue 36).
TEST_F(ForeignLog, RowsWithALoggedPeriodOfZeroAreLeftOutAndNamed) {
  const double a = 60.0;
  WriteFile(tmp_ / "steps_batt-12.3.csv", MotorLog({0, a, 2 * a, 0, -a, -2 * a, 0}, 2.0, 7, true));
  auto r = RunCli("inspect -b " + Quote(tmp_ / "rover4.yaml"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("steps_batt-12.3.csv: 1 row with a logged sample period of 0 or none left out (line 2)"),
            std::string::npos)
      << r.err;
  r = RunCli("ident " + Quote(tmp_ / "rover4.yaml") + " -o " + Quote(tmp_ / "models.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  // These motors have no dead time, and ident says the data cannot tell one (issue 41).
  EXPECT_NE(r.out.find("dead time (wheel): L = 0.0000 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("these data do not determine it; --dead-time zero fits K and tau alone"), std::string::npos);
  const nlohmann::json models = nlohmann::json::parse(ReadFile(tmp_ / "models.json"));
  for (int m = 0; m < 4; ++m) {
    const auto& fit = models["motors"]["w" + std::to_string(m + 1)]["model"];
    EXPECT_NEAR(fit["K"].get<double>(), kGain[static_cast<std::size_t>(m)], 0.1 * kGain[static_cast<std::size_t>(m)]);
  }
  // A period of 0 on every row is no log of periods at all: bad input, named.
  std::string m = ForeignManifest();
  m.replace(m.find("sample_period: 'sample_period#1'"), 32, "sample_period: 'sample_period#1 * 0'");
  WriteFile(tmp_ / "rover4.yaml", m);
  r = RunCli("inspect " + Quote(tmp_ / "rover4.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("is 0 or missing on every row"), std::string::npos) << r.err;
}

}  // namespace

