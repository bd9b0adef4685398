#include "omnitune/ident/deadzone.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <set>

#include "ident/deadzone_sim.h"
#include "omnitune/ident/dataset.h"
#include "omnitune/ident/deadzone_plot.h"
#include "omnitune/ident/deadzone_table.h"
#include "testing/test_util.h"

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;
namespace {

using testing::Ladder;
using testing::Names;
using testing::SimStaircase;
using testing::Simulate;
using testing::SimWheel;
using testing::ToTimeSeries;

DeadzoneTrialResult Analyse(const SimStaircase& s, const std::vector<SimWheel>& wheels,
                            const DeadzoneOptions& options = {}) {
  const auto ts = ToTimeSeries(Simulate(s, wheels));
  return AnalyseDeadzone(ts, Names("V", wheels.size()), Names("w", wheels.size()), options);
}

// Largest staircase level whose voltage (gain * level) does not exceed v0, and the next one.
std::pair<double, double> Expected(const std::vector<double>& levels, double v0,
                                   double gain = 1.0) {
  double dz = 0.0, ba = 1e9;
  for (double l : levels) {
    const double v = std::abs(gain * l);
    if (v <= v0) dz = std::max(dz, v);
    if (v > v0) ba = std::min(ba, v);
  }
  return {dz, ba};
}

// A level is recovered "within one staircase level" when it is off by at most one step
// (plus float fuzz on the voltages).
constexpr double kLevelFuzz = 1e-9;

TEST(Deadzone, SimulatedStaircasesRecoverTheDeadZoneWithinOneLevel) {
  int exact = 0, clear = 0;
  for (double v0 : {1.37, 1.63, 3.11, 3.52}) {
    for (double step : {0.07, 0.14, 0.28}) {
      for (bool encoder : {true, false}) {
        for (unsigned seed : {1u, 2u}) {
          SimStaircase s;
          s.levels = Ladder(step * std::floor(0.6 * v0 / step), step,
                            static_cast<std::size_t>(std::ceil(0.4 * v0 / step)) + 4);
          s.encoder = encoder;
          s.seed = seed;
          const auto r = Analyse(s, {SimWheel{v0}});
          SCOPED_TRACE(::testing::Message() << "v0 " << v0 << " step " << step << " encoder "
                                            << encoder << " seed " << seed << ": " << r.message);
          ASSERT_TRUE(r.ok());
          const auto [dz, ba] = Expected(s.levels, v0);
          EXPECT_NEAR(r.dead_zone, dz, step + kLevelFuzz);
          EXPECT_NEAR(r.breakaway, ba, step + kLevelFuzz);
          EXPECT_NEAR(r.breakaway - r.dead_zone, step, kLevelFuzz);  // adjacent levels
          EXPECT_EQ(r.channel, "w1");
          EXPECT_EQ(r.errors, 0u);
          // Exact whenever the first level above V0 turns the wheel clearly faster than the
          // at-rest band; a level barely above V0 may be read as rest (one level off).
          if (s.K * (ba - v0) > 2.0 * r.noise[0].band) {
            EXPECT_NEAR(r.dead_zone, dz, kLevelFuzz);
            ++clear;
          }
          exact += std::abs(r.dead_zone - dz) < kLevelFuzz;
        }
      }
    }
  }
  EXPECT_GE(clear, 24);  // the grid keeps most cases clear of the detection limit
  EXPECT_GE(exact, clear);
}

TEST(Deadzone, EncoderBandIsOneQuantum) {
  SimStaircase s;
  s.levels = Ladder(1.0, 0.14, 8);
  const auto r = Analyse(s, {SimWheel{1.6}});
  ASSERT_TRUE(r.ok()) << r.message;
  const double q = 2.0 * M_PI / testing::kTicksPerRev / s.dt;
  ASSERT_EQ(r.noise.size(), 1u);
  EXPECT_NEAR(r.noise[0].quantum, q, 1e-9 * q);
  EXPECT_DOUBLE_EQ(r.noise[0].band, r.noise[0].quantum);  // flicker on 5 % of samples: MAD 0
  EXPECT_EQ(r.noise[0].offset, 0.0);
}

TEST(Deadzone, AnalogueBandIsThreeRobustSigmas) {
  SimStaircase s;
  s.levels = Ladder(1.0, 0.14, 8);
  s.encoder = false;
  s.sigma = 0.04;
  const auto r = Analyse(s, {SimWheel{1.6}});
  ASSERT_TRUE(r.ok()) << r.message;
  // Several hundred zero-input samples: the MAD estimate is within ~10 % of sigma.
  EXPECT_NEAR(r.noise[0].sigma, s.sigma, 0.15 * s.sigma);
  EXPECT_NEAR(r.noise[0].band, 3.0 * r.noise[0].sigma, 1e-12);
  const auto [dz, ba] = Expected(s.levels, 1.6);
  EXPECT_NEAR(r.dead_zone, dz, 0.14 + kLevelFuzz);
  (void)ba;
}

TEST(Deadzone, LargerNoiseWidensTheBandAndTheDetectionLimit) {
  SimStaircase s;
  s.levels = Ladder(2.0, 0.14, 12);
  s.encoder = false;
  for (double sigma : {0.01, 0.1, 0.3}) {
    s.sigma = sigma;
    const auto r = Analyse(s, {SimWheel{3.0}});
    ASSERT_TRUE(r.ok()) << sigma << ": " << r.message;
    const auto [dz, ba] = Expected(s.levels, 3.0);
    // A wheel turning slower than the band, K * (V - V0) < band, cannot be told from rest:
    // the reading is late by at most one level plus band / K, never early.
    EXPECT_GE(r.dead_zone, dz - kLevelFuzz) << sigma;
    EXPECT_LE(r.dead_zone, dz + 0.14 + r.noise[0].band / s.K + kLevelFuzz) << sigma;
    if (sigma <= 0.1) {
      EXPECT_NEAR(r.dead_zone, dz, kLevelFuzz) << sigma;
    }
    (void)ba;
  }
}

TEST(Deadzone, GlitchesWindupAndPushesAtZeroInputDoNotMoveTheResult) {
  SimStaircase s;
  s.levels = Ladder(1.0, 0.14, 8);
  s.glitch = 0.3;
  s.windup = 150.0;
  auto log = Simulate(s, {SimWheel{1.5}});
  // Someone pushes the robot back during the zero-input hold after the last level.
  const std::size_t n = log.t.size();
  for (std::size_t k = n - 120; k < n - 60; ++k) log.y[0][k] = 8.0;
  const auto r = AnalyseDeadzone(ToTimeSeries(log), {"V1"}, {"w1"});
  ASSERT_TRUE(r.ok()) << r.message;
  const auto [dz, ba] = Expected(s.levels, 1.5);
  EXPECT_NEAR(r.dead_zone, dz, kLevelFuzz);
  EXPECT_NEAR(r.breakaway, ba, kLevelFuzz);
  EXPECT_DOUBLE_EQ(r.noise[0].band, r.noise[0].quantum);
}

TEST(Deadzone, StaircaseWithoutReturnToZero) {
  SimStaircase s;
  s.levels = Ladder(1.0, 0.14, 8);
  s.rest = 0.0;
  const auto r = Analyse(s, {SimWheel{1.6}});
  ASSERT_TRUE(r.ok()) << r.message;
  const auto [dz, ba] = Expected(s.levels, 1.6);
  EXPECT_NEAR(r.dead_zone, dz, kLevelFuzz);
  EXPECT_NEAR(r.breakaway, ba, kLevelFuzz);
  // Levels entered while the wheel was turning are listed but not used.
  std::size_t not_from_rest = 0;
  for (const auto& h : r.holds) not_from_rest += !h.zero && !h.from_rest;
  EXPECT_EQ(not_from_rest, 2u);  // 1.84 and 1.98 V follow a moving level
}

TEST(Deadzone, BatteryRippleAndDriftStayWithinALevel) {
  SimStaircase s;
  s.levels = Ladder(1.0, 0.14, 8);
  auto log = Simulate(s, {SimWheel{1.6}});
  // V = pwm * vbatt / 1023 with a battery reading that ripples by +-0.2 % and sags 0.4 % per hold.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ripple(-0.002, 0.002);
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    const double sag =
        0.004 * std::fmod(log.t[k] - log.t.front(), s.hold + s.rest) / (s.hold + s.rest);
    log.V[0][k] *= 1.0 + ripple(rng) - sag;
  }
  const auto r = AnalyseDeadzone(ToTimeSeries(log), {"V1"}, {"w1"});
  ASSERT_TRUE(r.ok()) << r.message;
  std::size_t levels = 0;
  for (const auto& h : r.holds) levels += !h.zero;
  EXPECT_EQ(levels, s.levels.size());
  EXPECT_NEAR(r.dead_zone, Expected(s.levels, 1.6).first, 0.01);
}

TEST(Deadzone, AHoldEnteredWhileTheRobotIsPushedIsNotUsed) {
  SimStaircase s;
  s.levels = Ladder(1.0, 0.14, 8);
  auto log = Simulate(s, {SimWheel{1.6}});
  // A push at the end of the zero hold before the third level (1.28 V).
  const double t_third = log.t.front() + s.lead + 2 * (s.hold + s.rest);
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    if (log.t[k] >= t_third - 0.4 && log.t[k] < t_third) log.y[0][k] = 5.0;
  }
  const auto r = AnalyseDeadzone(ToTimeSeries(log), {"V1"}, {"w1"});
  ASSERT_TRUE(r.ok()) << r.message;
  std::size_t excluded = 0;
  for (const auto& h : r.holds) {
    if (!h.zero && !h.from_rest) {
      ++excluded;
      EXPECT_NEAR(h.drive, 1.28, 1e-6);
      EXPECT_FALSE(h.used);
    }
  }
  EXPECT_EQ(excluded, 1u);
  EXPECT_NEAR(r.dead_zone, Expected(s.levels, 1.6).first, kLevelFuzz);
}

TEST(Deadzone, RepeatedAndUnorderedLevels) {
  SimStaircase s;
  s.levels = {1.5, 1.2, 1.8, 1.5, 1.8, 2.1, 1.65};
  const auto r = Analyse(s, {SimWheel{1.7}});
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.dead_zone, 1.65, kLevelFuzz);
  EXPECT_NEAR(r.breakaway, 1.8, kLevelFuzz);
}

TEST(Deadzone, TheFirstWheelToMoveDecides) {
  SimStaircase s;
  s.levels = Ladder(1.0, 0.1, 12);
  const auto r = Analyse(s, {SimWheel{1.65}, SimWheel{1.45}, SimWheel{1.85}});
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.channel, "w2");
  EXPECT_EQ(r.input, "V2");
  EXPECT_NEAR(r.dead_zone, 1.4, kLevelFuzz);
  EXPECT_NEAR(r.breakaway, 1.5, kLevelFuzz);
}

TEST(Deadzone, VnLikeTrialReportsTheDoubleVoltageWheel) {
  // vn: wheel 3 gets -2x the voltage of wheels 1 and 2 and moves first.
  SimStaircase s;
  s.levels = Ladder(1.2, 0.07, 10);
  const auto r =
      Analyse(s, {SimWheel{3.2, -1.0, 1.0}, SimWheel{3.2, -1.0, 1.0}, SimWheel{3.2, -1.0, -2.0}});
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.channel, "w3");
  const auto [dz, ba] = Expected(s.levels, 3.2, 2.0);
  EXPECT_NEAR(r.dead_zone, dz, kLevelFuzz);
  EXPECT_NEAR(r.breakaway, ba, kLevelFuzz);
  EXPECT_EQ(r.direction, 1);  // the sign of the first driven input, V1
}

// Issue 41: the figure of a vn trial. Wheels 1 and 2 get the same voltage (one line, "V1 = V2"),
// wheel 3 turns backwards and decides: its holds' dots sit below zero with its trace (they were
// |median|, mirrored above it); both panels reserve one legend width (their boxes line up).
TEST(Deadzone, FigureOfAVnTrial) {
  SimStaircase s;
  s.levels = Ladder(1.2, 0.07, 10);
  const auto ts = ToTimeSeries(
      Simulate(s, {SimWheel{3.2, -1.0, 1.0}, SimWheel{3.2, -1.0, 1.0}, SimWheel{3.2, -1.0, -2.0}}));
  const auto r = AnalyseDeadzone(ts, Names("V", 3), Names("w", 3));
  ASSERT_TRUE(r.ok()) << r.message;
  const std::vector<Plot> panels = DeadzonePlots("vn trial", ts, Names("V", 3), Names("w", 3), r);
  ASSERT_EQ(panels.size(), 2u);
  std::vector<std::string> inputs;
  for (const auto& series : panels[0].series) {
    if (series.label.rfind("V", 0) == 0) inputs.push_back(series.label);
  }
  EXPECT_EQ(inputs, (std::vector<std::string>{"V1 = V2", "V3"}));
  EXPECT_EQ(panels[0].legend_chars, panels[1].legend_chars);
  EXPECT_GT(panels[0].legend_chars, 0u);
  std::size_t moving = 0;
  for (const auto& series : panels[1].series) {
    if (series.label != "hold moving") continue;
    for (double y : series.y) {
      EXPECT_LT(y, 0.0);
      ++moving;
    }
  }
  EXPECT_GT(moving, 0u);
}

TEST(Deadzone, BothDirectionsReportTheSmallerDeadZone) {
  SimStaircase s;
  const auto up = Ladder(1.0, 0.14, 8);
  s.levels = up;
  for (double l : up) s.levels.push_back(-l);
  const auto r = Analyse(s, {SimWheel{1.6, 1.3}});
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.directions.size(), 2u);
  EXPECT_EQ(r.directions[0].sign, 1);
  EXPECT_NEAR(r.directions[0].dead_zone, Expected(up, 1.6).first, kLevelFuzz);
  EXPECT_EQ(r.directions[1].sign, -1);
  EXPECT_NEAR(r.directions[1].dead_zone, Expected(up, 1.3).first, kLevelFuzz);
  EXPECT_EQ(r.direction, -1);
  EXPECT_NEAR(r.dead_zone, Expected(up, 1.3).first, kLevelFuzz);
}

TEST(Deadzone, InconsistentHoldsAreCountedNotObeyed) {
  SimStaircase s;
  s.levels = Ladder(1.0, 0.14, 10);
  auto log = Simulate(s, {SimWheel{1.5}});
  // The driver drops out during the last level: the wheel stays still at the top voltage.
  const double t_top = log.t.front() + s.lead + 9 * (s.hold + s.rest);
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    if (log.t[k] >= t_top) log.y[0][k] = 0.0;
  }
  const auto r = AnalyseDeadzone(ToTimeSeries(log), {"V1"}, {"w1"});
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.errors, 1u);
  EXPECT_NE(r.message.find("disagree"), std::string::npos);
  const auto [dz, ba] = Expected(s.levels, 1.5);
  EXPECT_NEAR(r.dead_zone, dz, kLevelFuzz);
  EXPECT_NEAR(r.breakaway, ba, kLevelFuzz);
}

TEST(Deadzone, NoStaircase) {
  SimStaircase s;  // no level: zero input throughout
  s.lead = 10.0;
  const auto r = Analyse(s, {SimWheel{1.6}});
  EXPECT_EQ(r.status, DeadzoneStatus::kNoStaircase);
  EXPECT_NE(r.message.find("no staircase"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("sim.csv"), std::string::npos) << r.message;
}

TEST(Deadzone, NoZeroInputHold) {
  SimStaircase s;
  s.levels = Ladder(1.0, 0.14, 8);
  s.lead = 0.0;
  s.rest = 0.0;
  const auto r = Analyse(s, {SimWheel{1.6}});
  EXPECT_EQ(r.status, DeadzoneStatus::kNoRestReference);
  EXPECT_NE(r.message.find("at-rest noise"), std::string::npos) << r.message;
}

TEST(Deadzone, WheelNeverMoves) {
  SimStaircase s;
  s.levels = Ladder(0.5, 0.14, 6);
  const auto r = Analyse(s, {SimWheel{3.0}});
  EXPECT_EQ(r.status, DeadzoneStatus::kNeverMoved);
  EXPECT_NE(r.message.find("never moved"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("1.2000 V"), std::string::npos) << r.message;  // highest level
}

TEST(Deadzone, WheelNeverRests) {
  SimStaircase s;
  s.levels = Ladder(2.0, 0.14, 6);
  const auto r = Analyse(s, {SimWheel{1.0}});
  EXPECT_EQ(r.status, DeadzoneStatus::kNeverRested);
  EXPECT_NE(r.message.find("moved at every"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("2.0000 V"), std::string::npos) << r.message;  // lowest level
}

TEST(Deadzone, MovingBelowAndRestingAboveHasNoThreshold) {
  TimeSeries ts("odd.csv");
  std::vector<double> t, u, y;
  for (int k = 0; k < 600; ++k) {
    t.push_back(0.01 * k);
    const int phase = k / 100;  // 0: rest, 1: 1 V moving, 2: rest, 3: 2 V still, 4..5: rest
    u.push_back(phase == 1 ? 1.0 : phase == 3 ? 2.0 : 0.0);
    y.push_back(phase == 1 && k % 100 >= 10 ? 1.0 + 0.01 * (k % 7) : 0.0);
  }
  ts.set_time(t);
  ts.SetChannel("V1", u);
  ts.SetChannel("w1", y);
  const auto r = AnalyseDeadzone(ts, {"V1"}, {"w1"});
  EXPECT_EQ(r.status, DeadzoneStatus::kNoThreshold) << r.message;
}

TEST(Deadzone, BadArgumentsThrow) {
  SimStaircase s;
  s.levels = Ladder(1.0, 0.14, 4);
  const auto ts = ToTimeSeries(Simulate(s, {SimWheel{1.2}}));
  EXPECT_THROW((void)AnalyseDeadzone(ts, {"V1"}, {}), std::invalid_argument);
  try {
    (void)AnalyseDeadzone(ts, {"V1"}, {"w9"});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("w9"), std::string::npos) << e.what();
  }
  DeadzoneOptions bad;
  bad.settle_time = -1.0;
  try {
    (void)AnalyseDeadzone(ts, {"V1"}, {"w1"}, bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("settle_time = -1"), std::string::npos) << e.what();
  }
}

// ---- statistics and compensation (paper Table 2, section 3.2) ----

std::map<std::string, SummaryStatistics> PaperTable2() {
  // n, mean, std, median, min, max of the carpet trials (paper Table 2).
  return {{"v", {10, 3.4490, 0.2883, 3.5162, 2.7019, 3.6581}},
          {"vn", {10, 3.3955, 0.1390, 3.5010, 3.2317, 3.5061}},
          {"w", {10, 1.6299, 0.1828, 1.6288, 1.3563, 2.0418}}};
}

// The paper prints four decimals.
constexpr double kPaperDigits = 5e-5;

TEST(DeadzoneCompensation, ReproducesThePaper) {
  const auto c = ComputeCompensation(PaperTable2());
  EXPECT_EQ(c.status, CompensationStatus::kOk) << c.message;
  EXPECT_EQ(c.from_motion, "w");
  EXPECT_NEAR(c.V0, 1.3030, kPaperDigits);
  EXPECT_NEAR(c.Vd, 0.5212, kPaperDigits);
  EXPECT_NEAR(c.min_dead_zone, 1.3563, 1e-12);
}

TEST(DeadzoneCompensation, RatiosAreSettings) {
  // The authors' simulator: 0.9 x the median.
  CompensationOptions o;
  o.v0_ratio = 0.9;
  const auto c = ComputeCompensation(PaperTable2(), o);
  EXPECT_NEAR(c.V0, 0.9 * 1.6288, 1e-12);
  EXPECT_NEAR(c.Vd, 0.4 * 0.9 * 1.6288, 1e-12);
  o.reduction = 0.0;
  EXPECT_NEAR(ComputeCompensation(PaperTable2(), o).Vd, 0.9 * 1.6288, 1e-12);
}

TEST(DeadzoneCompensation, WarnsWhenV0IsNotBelowEveryTrial) {
  CompensationOptions o;
  o.v0_ratio = 1.0;  // V0 = 1.6288 V >= the smallest w trial, 1.3563 V
  const auto c = ComputeCompensation(PaperTable2(), o);
  EXPECT_EQ(c.status, CompensationStatus::kV0NotBelowAll);
  EXPECT_NE(c.message.find("1.3563"), std::string::npos) << c.message;
}

TEST(DeadzoneCompensation, FromTrials) {
  const std::vector<std::pair<std::string, double>> trials = {
      {"v", 3.5}, {"v", 3.6}, {"v", 3.4}, {"w", 1.7}, {"w", 1.5}};
  const auto stats = SummariseDeadzones(trials);
  ASSERT_EQ(stats.size(), 2u);
  EXPECT_EQ(stats.at("v").n, 3u);
  EXPECT_NEAR(stats.at("v").median, 3.5, 1e-12);
  EXPECT_NEAR(stats.at("w").median, 1.6, 1e-12);
  const auto c = ComputeCompensation(stats);
  EXPECT_NEAR(c.V0, 0.8 * 1.6, 1e-12);
  EXPECT_EQ(c.status, CompensationStatus::kOk);
  EXPECT_EQ(ComputeCompensation({}).status, CompensationStatus::kNoTrials);
}

TEST(DeadzoneCompensation, OptionsAreValidated) {
  CompensationOptions o;
  o.v0_ratio = 1.5;
  try {
    (void)ComputeCompensation(PaperTable2(), o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("v0_ratio = 1.5"), std::string::npos) << e.what();
  }
  o = {};
  o.reduction = 1.0;  // Vd = 0: the motors could not stop
  EXPECT_THROW((void)ComputeCompensation(PaperTable2(), o), std::invalid_argument);
}

// ---- hand-read trial tables ----

TEST(DeadzoneTable, LongLayout) {
  const testing::TempDir tmp;
  testing::WriteFile(tmp / "t.csv", "# hand-read\nmotion,voltage\nv,3.5\n\"vn\", 3.25\nW,1.6\n");
  const auto rows = ReadDeadzoneTable(tmp / "t.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1].motion, control::Axis::kVn);
  EXPECT_DOUBLE_EQ(rows[1].voltage, 3.25);
  EXPECT_EQ(rows[2].motion, control::Axis::kW);
  EXPECT_EQ(rows[2].line, 5u);
}

// A spreadsheet's UTF-8 byte-order mark before the header, as the logs' reader allows it.
TEST(DeadzoneTable, ByteOrderMarkIsNotPartOfTheFirstColumnName) {
  const testing::TempDir tmp;
  testing::WriteFile(tmp / "t.csv", "\xEF\xBB\xBFmotion,voltage\r\nv,3.5\r\nvn,3.5\r\nw,1.6\r\n");
  const auto rows = ReadDeadzoneTable(tmp / "t.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[2].motion, control::Axis::kW);
  EXPECT_DOUBLE_EQ(rows[2].voltage, 1.6);
}

TEST(DeadzoneTable, WideLayout) {
  const testing::TempDir tmp;
  testing::WriteFile(tmp / "t.csv", "trial,v_V,vn_V,w_V\r\n1,3.6,3.0,1.7\r\n2,3.2,,1.8\r\n");
  const auto rows = ReadDeadzoneTable(tmp / "t.csv");
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[3].motion, control::Axis::kV);
  EXPECT_EQ(rows[3].trial, "2");
  EXPECT_EQ(rows[4].motion, control::Axis::kW);
  EXPECT_DOUBLE_EQ(rows[4].voltage, 1.8);
}

void ExpectTableError(const std::string& content, const std::string& fragment) {
  const testing::TempDir tmp;
  testing::WriteFile(tmp / "t.csv", content);
  try {
    (void)ReadDeadzoneTable(tmp / "t.csv");
    ADD_FAILURE() << "no error for: " << content;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("t.csv"), std::string::npos) << e.what();
  }
}

TEST(DeadzoneTable, BadTables) {
  ExpectTableError("motion,voltage\nv,3.5\nx,2\n",
                   "t.csv:3:1: motion: unknown motion 'x', expected v, vn or w");
  ExpectTableError("motion,voltage\nv,abc\n", "t.csv:2:3: voltage: 'abc' is not a voltage");
  ExpectTableError("motion,voltage\nv,-1\n", "expected a positive number");
  ExpectTableError("motion,speed\nv,1\n", "expected the columns motion and voltage");
  ExpectTableError("a,b\n1,2\n", "expected 'motion,voltage' or 'trial,v_V,vn_V,w_V'");
  ExpectTableError("motion,voltage\nv,1,2\n", "t.csv:2: 3 cells, expected 2");
  ExpectTableError("motion,voltage\n", "no trial");
  ExpectTableError("", "empty trial table");
  // A repeated column took the last one's values; a dead zone of a megavolt was written as V0.
  ExpectTableError("motion,voltage,motion\nv,3.5,w\n", "t.csv:1:16: header: column 'motion' again (also column 1)");
  ExpectTableError("motion,voltage\nv,1e6\n", "t.csv:2:3: voltage: 1000000 V, expected a dead-zone voltage in (0, 1000] V");
}

// ---- the authors' rubber-floor trials ----

constexpr const char* kRealManifestHead = R"(format: omnitune-dataset/1
name: 5dpo-msl deadzone-rubber
read:
  header: false
  columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]
channels:
  V1: pwm1 * vbatt / 1023
  V2: pwm2 * vbatt / 1023
  V3: pwm3 * vbatt / 1023
  w1: enc1 * 2 * _pi / 12288 / 0.01
  w2: enc2 * 2 * _pi / 12288 / 0.01
  w3: enc3 * 2 * _pi / 12288 / 0.01
experiments:
)";

TEST(DeadzoneReal, RubberFloorTrialsAgainstTheAuthorsReading) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  const auto dir = real / "deadzone-rubber";
  const testing::TempDir tmp;
  std::string manifest = kRealManifestHead;
  for (const char* m : {"v", "vn", "w"}) {
    for (int n = 1; n <= 10; ++n) {
      const bool v = std::string(m) == "v";  // v: wheels 1 and 2 only
      manifest +=
          std::string("  - kind: deadzone\n    motion: ") + m + "\n    file: " +
          (dir / ("deadzone_floor-rubber_" + std::string(m) + "_" + std::to_string(n) + ".txt"))
              .string() +
          (v ? "\n    input: [V1, V2]\n    output: [w1, w2]\n"
             : "\n    input: [V1, V2, V3]\n    output: [w1, w2, w3]\n");
    }
  }
  testing::WriteFile(tmp / "dataset.yaml", manifest);
  const Dataset ds = LoadManifest(tmp / "dataset.yaml");
  ASSERT_EQ(ds.experiments.size(), 30u);

  // The authors' reading, through the wide-layout table reader.
  const auto author_rows = ReadDeadzoneTable((dir / "author_dead_zone_table.csv").string());
  std::map<std::pair<control::Axis, std::string>, double> author;
  for (const auto& row : author_rows) author[{row.motion, row.trial}] = row.voltage;
  ASSERT_EQ(author.size(), 30u);

  std::map<control::Axis, std::vector<double>> ours, theirs;
  std::vector<std::pair<std::string, double>> trials;
  int same = 0, one_below = 0, two_below = 0, above = 0;
  double largest = 0.0;
  for (const auto& x : ds.experiments) {
    const auto log = LoadExperiment(ds, x);
    const auto r = AnalyseDeadzone(log, x.input, x.output);
    ASSERT_TRUE(r.ok()) << x.file << ": " << r.message;
    const std::string trial = std::to_string(x.index % 10 + 1);
    const double a = author.at({x.motion, trial});
    // Distinct levels of the deciding wheel in this trial, to count the difference in levels.
    const std::size_t c = static_cast<std::size_t>(
        std::find(x.output.begin(), x.output.end(), r.channel) - x.output.begin());
    std::set<long> level_mv;
    for (const auto& h : r.holds) {
      if (!h.zero) level_mv.insert(std::lround(std::abs(h.level[c]) * 1000.0));
    }
    const std::vector<long> levels(level_mv.begin(), level_mv.end());
    auto index_of = [&](double v) {
      std::size_t best = 0;
      for (std::size_t i = 0; i < levels.size(); ++i) {
        if (std::abs(static_cast<double>(levels[i]) - v * 1000.0) <
            std::abs(static_cast<double>(levels[best]) - v * 1000.0)) {
          best = i;
        }
      }
      return static_cast<long>(best);
    };
    const long diff = index_of(r.dead_zone) - index_of(a);
    same += diff == 0;
    one_below += diff == -1;
    two_below += diff == -2;
    above += diff > 0;
    largest = std::max(largest, std::abs(r.dead_zone - a));
    std::printf("  %-3s %2s  ours %.4f V (%s, breakaway %.4f V)  authors %.4f V  %+ld level(s)\n",
                control::AxisName(x.motion), trial.c_str(), r.dead_zone, r.channel.c_str(), r.breakaway, a,
                diff);
    ours[x.motion].push_back(r.dead_zone);
    theirs[x.motion].push_back(a);
    trials.emplace_back(control::AxisName(x.motion), r.dead_zone);
    // Where we disagree, the authors' level is one at which the robot moved (our breakaway or
    // above), never one at which we saw it move less.
    if (diff != 0) {
      EXPECT_LE(r.breakaway, a + 1e-3) << x.file;
      EXPECT_LT(diff, 0) << x.file;
    }
    // vn trials are decided by wheel 3, which gets twice the voltage of wheels 1 and 2.
    if (x.motion == control::Axis::kVn) {
      EXPECT_EQ(r.channel, "w3") << x.file;
    }
  }
  std::printf(
      "  same level %d / 30, one level lower %d, two lower %d, higher %d; largest difference %.4f "
      "V\n",
      same, one_below, two_below, above, largest);
  EXPECT_EQ(same, 22);
  EXPECT_EQ(one_below, 7);
  EXPECT_EQ(two_below, 1);
  EXPECT_EQ(above, 0);
  EXPECT_LT(largest, 0.28);  // two levels of 5 PWM counts (0.139 V) at most

  // Medians per motion: v and vn equal the authors'; w is one level (5 PWM, ~0.14 V) lower
  // because in six w trials the authors listed a level at which the wheels turned.
  const auto stats = SummariseDeadzones(trials);
  for (const auto& [motion, values] : theirs) {
    const double their_median = Summarise(values).median;
    const double our_median = stats.at(control::AxisName(motion)).median;
    std::printf("  %-3s median ours %.4f V, authors %.4f V\n", control::AxisName(motion), our_median,
                their_median);
    EXPECT_LE(std::abs(our_median - their_median), 0.14) << control::AxisName(motion);  // within one level
  }
  EXPECT_NEAR(stats.at("v").median, Summarise(theirs[control::Axis::kV]).median, 1e-3);
  EXPECT_NEAR(stats.at("vn").median, Summarise(theirs[control::Axis::kVn]).median, 1e-3);
  EXPECT_LT(stats.at("w").median, Summarise(theirs[control::Axis::kW]).median - 0.1);

  const auto c = ComputeCompensation(stats);
  EXPECT_EQ(c.from_motion, "w");
  EXPECT_EQ(c.status, CompensationStatus::kOk) << c.message;
  EXPECT_NEAR(c.V0, 0.8 * stats.at("w").median, 1e-12);
}

}  // namespace
}  // namespace omnitune::ident
