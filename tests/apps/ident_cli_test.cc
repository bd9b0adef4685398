// omnitune ident through the command line: output document, options, exit codes, bad input.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "testing/cli_expect.h"
#include "testing/test_util.h"

namespace {

using ::omnitune::testing::Quote;

using omnitune::testing::ReadFile;
using omnitune::testing::RunCli;
using omnitune::testing::SourceDir;
using omnitune::testing::TempDir;
using omnitune::testing::WriteFile;

// A wheel-step log: u steps 0 -> 2 -> 3.5 -> 0 V, y first order (K 2.5, tau 0.15 s), 100 Hz.
std::string StepLog(bool with_steps) {
  std::string csv = "t,u,y\n";
  double x = 0.0;
  const double a = std::exp(-0.01 / 0.15);
  for (int k = 0; k < 800; ++k) {
    double u = 0.0;
    if (with_steps) u = k < 100 ? 0.0 : k < 400 ? 2.0 : k < 700 ? 3.5 : 0.0;
    else u = 1.5;
    csv += std::to_string(0.01 * k) + "," + std::to_string(u) + "," + std::to_string(2.5 * x + 0.01 * std::sin(k)) + "\n";
    x = a * x + (1.0 - a) * u;
  }
  return csv;
}

std::string Manifest(const std::string& log, const std::string& extra_robot = "") {
  return "format: omnitune-dataset/1\n" + extra_robot +
         "experiments:\n"
         "  - {kind: wheel_step, motion: w, file: " + log + ", input: u, output: y}\n";
}

TEST(IdentCli, ExampleDatasetWritesTheModelsDocument) {
  const TempDir tmp;
  const std::string out = tmp / "models.json";
  const auto r = RunCli("ident " + Quote(SourceDir() + "/datasets/example/dataset.yaml") + " -o " + Quote(out));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("statistics (wheel"), std::string::npos);
  // Issue 41: the regions' K and tau are conditioned on the pooled L, and the table says so.
  EXPECT_NE(r.out.find("every group shares the pooled dead time of its kind"), std::string::npos) << r.out;
  const auto doc = nlohmann::json::parse(ReadFile(out));
  EXPECT_EQ(doc["format"], "omnitune-models/1");
  ASSERT_FALSE(doc["segments"].empty());
  for (const char* key : {"experiment", "file", "kind", "motion", "input", "output", "t_step", "t_end", "u_before",
                          "u_after", "y_before", "K", "tau", "L", "K_ci95", "tau_ci95", "fit_percent", "mae_percent",
                          "valid", "reason"}) {
    EXPECT_TRUE(doc["segments"][0].contains(key)) << key;
  }
  EXPECT_EQ(doc["segments"][0]["file"], "wheel_v.csv");  // as written in the manifest
  // The example's wheel motors are K = 2.74, tau = 0.25 s; its body v tau = 0.12 s.
  EXPECT_NEAR(doc["model"]["wheel"]["K"].get<double>() / 2.74, 1.0, 0.03);
  EXPECT_NEAR(doc["model"]["body"]["v"]["tau"].get<double>() / 0.12, 1.0, 0.15);
  EXPECT_GE(doc["statistics"]["wheel"]["v"]["K"]["n"].get<int>(), 2);
  EXPECT_TRUE(doc["statistics"]["wheel"].contains("all"));
  // The robot section for the tuning step: scalars when every wheel agrees, no angles for omni3.
  EXPECT_EQ(doc["robot"]["kinematics"], "omni3");
  EXPECT_DOUBLE_EQ(doc["robot"]["wheel_distance"].get<double>(), 0.191367);
  EXPECT_DOUBLE_EQ(doc["robot"]["wheel_diameter"].get<double>(), 0.098566);
  EXPECT_EQ(doc["robot"]["wheel_signs"], nlohmann::json::array({-1.0, -1.0, -1.0}));
  EXPECT_FALSE(doc["robot"].contains("wheel_angles"));
  // --json prints the same document.
  const auto j = RunCli("--json ident " + Quote(SourceDir() + "/datasets/example/dataset.yaml") + " -o " +
                        Quote(tmp / "again.json"));
  ASSERT_EQ(j.code, 0) << j.err;
  EXPECT_EQ(nlohmann::json::parse(j.out), doc);
}

TEST(IdentCli, DeadTimeZeroAndRules) {
  const TempDir tmp;
  const std::string ds = SourceDir() + "/datasets/example/dataset.yaml";
  const auto r = RunCli("--json ident " + Quote(ds) + " -o " + Quote(tmp / "m.json") + " --dead-time zero --wheel-rule median");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  for (const auto& s : doc["segments"]) {
    if (!s["L"].is_null()) {
      EXPECT_EQ(s["L"].get<double>(), 0.0);
    }
  }
  EXPECT_DOUBLE_EQ(doc["model"]["wheel"]["K"].get<double>(),
                   doc["statistics"]["wheel"]["all"]["K"]["median"].get<double>());
  EXPECT_EQ(doc["options"]["dead_time"], "zero");
  const auto m = RunCli("--json ident " + Quote(ds) + " -o " + Quote(tmp / "m2.json") + " --body-rule mean");
  ASSERT_EQ(m.code, 0) << m.err;
  const auto d2 = nlohmann::json::parse(m.out);
  EXPECT_DOUBLE_EQ(d2["model"]["body"]["v"]["tau"].get<double>(),
                   d2["statistics"]["body"]["v"]["tau"]["mean"].get<double>());
}

TEST(IdentCli, OmniRobotKeepsPerWheelValuesAndAngles) {
  const TempDir tmp;
  WriteFile(tmp / "log.csv", StepLog(true));
  WriteFile(tmp / "d.yaml", Manifest("log.csv",
                                     "robot: {kinematics: omni, wheel_angles: [45, 135, 225, 315], "
                                     "wheel_distance: [0.2, 0.2, 0.2, 0.21], wheel_diameter: 0.1, "
                                     "wheel_signs: [1, 1, 1, 1]}\n"));
  const auto r = RunCli("--json ident " + Quote(tmp / "d.yaml") + " -o " + Quote(tmp / "m.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["robot"]["wheel_angles"].size(), 4u);
  EXPECT_TRUE(doc["robot"]["wheel_distance"].is_array());
  EXPECT_DOUBLE_EQ(doc["robot"]["wheel_diameter"].get<double>(), 0.1);
  // The synthetic log: one valid step 2 -> 3.5 V (the others go from or to zero).
  int valid = 0;
  for (const auto& s : doc["segments"]) valid += s["valid"].get<bool>() ? 1 : 0;
  EXPECT_EQ(valid, 1);
  EXPECT_NEAR(doc["model"]["wheel"]["K"].get<double>(), 2.5, 0.05);
  EXPECT_NEAR(doc["model"]["wheel"]["tau"].get<double>(), 0.15, 0.015);
}

TEST(IdentCli, LogWithoutAnyStepExitsOne) {
  const TempDir tmp;
  WriteFile(tmp / "flat.csv", StepLog(false));
  WriteFile(tmp / "d.yaml", Manifest("flat.csv"));
  const auto r = RunCli("ident " + Quote(tmp / "d.yaml") + " -o " + Quote(tmp / "m.json"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no step found"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "m.json"));
}

TEST(IdentCli, NoValidStepExitsOneAndKeepsTheOldFile) {
  const TempDir tmp;
  // Steps only from and to zero.
  std::string csv = "t,u,y\n";
  for (int k = 0; k < 600; ++k) {
    const double u = (k >= 100 && k < 400) ? 2.0 : 0.0;
    csv += std::to_string(0.01 * k) + "," + std::to_string(u) + "," + std::to_string(u * 2.0) + "\n";
  }
  WriteFile(tmp / "zero.csv", csv);
  WriteFile(tmp / "d.yaml", Manifest("zero.csv"));
  WriteFile(tmp / "m.json", "old");
  const auto r = RunCli("ident " + Quote(tmp / "d.yaml") + " -o " + Quote(tmp / "m.json"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no valid step"), std::string::npos) << r.err;
  EXPECT_EQ(ReadFile(tmp / "m.json"), "old");
}

TEST(IdentCli, BadInputFailsCleanlyWithExitTwo) {
  const TempDir tmp;
  WriteFile(tmp / "log.csv", StepLog(true));
  WriteFile(tmp / "m.json", "old");
  {  // missing manifest
    const auto r = RunCli("ident " + Quote(tmp / "nope.yaml") + " -o " + Quote(tmp / "m.json"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("nope.yaml"), std::string::npos) << r.err;
  }
  {  // unknown channel
    WriteFile(tmp / "bad.yaml", "format: omnitune-dataset/1\nexperiments:\n"
                                "  - {kind: wheel_step, motion: w, file: log.csv, input: V9, output: y}\n");
    const auto r = RunCli("ident " + Quote(tmp / "bad.yaml") + " -o " + Quote(tmp / "m.json"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("V9"), std::string::npos) << r.err;
  }
  {  // a bad cell in the log
    WriteFile(tmp / "broken.csv", "t,u,y\n0,1,2\n0.01,x,2\n");
    WriteFile(tmp / "b.yaml", Manifest("broken.csv"));
    const auto r = RunCli("ident " + Quote(tmp / "b.yaml") + " -o " + Quote(tmp / "m.json"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("broken.csv:3"), std::string::npos) << r.err;
  }
  {  // bad option values
    WriteFile(tmp / "d.yaml", Manifest("log.csv"));
    EXPECT_EQ(RunCli("ident " + Quote(tmp / "d.yaml") + " --dead-time maybe").code, 2);
    EXPECT_EQ(RunCli("ident " + Quote(tmp / "d.yaml") + " --wheel-rule best").code, 2);
    EXPECT_EQ(RunCli("ident " + Quote(tmp / "d.yaml") + " --glitches some").code, 2);
  }
  {  // output folder missing
    const auto r = RunCli("ident " + Quote(tmp / "d.yaml") + " -o " + Quote(tmp / "no/such/m.json"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
  }
  EXPECT_EQ(ReadFile(tmp / "m.json"), "old");
}

// The logs are read in parallel (workflow::LoadDataset), but what the user sees is that of
// reading them in order: with two bad logs of four, a note for each log before the first bad
// one, then the first bad one's error (never the later one's), exit 2, the old file kept.
TEST(IdentCli, ParallelReadingReportsAsInOrder) {
  const TempDir tmp;
  WriteFile(tmp / "good.csv", StepLog(true));
  WriteFile(tmp / "bad_a.csv", "t,u,y\n0,1,2\n0.01,1,2\n0.02,x,2\n");
  WriteFile(tmp / "bad_b.csv", "t,u,y\n0,1,2\n0.01,y,2\n");
  WriteFile(tmp / "m.json", "old");
  std::string y = "format: omnitune-dataset/1\nexperiments:\n";
  for (const char* f : {"good.csv", "good.csv", "bad_a.csv", "bad_b.csv"}) {
    y += std::string("  - {kind: wheel_step, motion: w, file: ") + f + ", input: u, output: y}\n";
  }
  WriteFile(tmp / "d.yaml", y);
  for (int run = 0; run < 3; ++run) {  // the same whatever the schedule
    const auto r = RunCli("ident " + Quote(tmp / "d.yaml") + " -o " + Quote(tmp / "m.json"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("bad_a.csv:4"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("bad_b.csv"), std::string::npos) << r.err;
    std::size_t notes = 0;
    for (std::size_t at = r.err.find("loaded "); at != std::string::npos; at = r.err.find("loaded ", at + 1)) ++notes;
    EXPECT_EQ(notes, 2u) << r.err;
    EXPECT_LT(r.err.rfind("loaded "), r.err.find("bad_a.csv:4")) << r.err;
  }
  EXPECT_EQ(ReadFile(tmp / "m.json"), "old");
}

// Issue 41: ident compares each group's fits with L free and with L = 0 (an information
// criterion) and says which the data support: a motor with a 40 ms delay, and the same without.
std::string DelayedStepLog(int delay_samples, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::string csv = "t,u,y\n";
  const double a = std::exp(-0.01 / 0.12);
  std::vector<double> u(1200, 0.0);
  for (std::size_t k = 0; k < u.size(); ++k) u[k] = k < 100 ? 0.5 : k < 400 ? 2.0 : k < 700 ? 3.5 : k < 1000 ? 1.0 : 2.5;
  double x = 0.5;
  for (std::size_t k = 0; k < u.size(); ++k) {
    csv += std::to_string(0.01 * static_cast<double>(k)) + "," + std::to_string(u[k]) + "," +
           std::to_string(2.5 * x + noise(rng)) + "\n";
    const std::size_t j = k >= static_cast<std::size_t>(delay_samples) ? k - static_cast<std::size_t>(delay_samples) : 0;
    x = a * x + (1.0 - a) * u[j];
  }
  return csv;
}

TEST(IdentCli, SaysPerGroupWhetherTheDataSupportADeadTime) {
  const TempDir tmp;
  for (const int delay : {4, 0}) {
    SCOPED_TRACE(delay);
    WriteFile(tmp / "log.csv", DelayedStepLog(delay, 11));
    WriteFile(tmp / "d.yaml", Manifest("log.csv"));
    const auto r = RunCli("ident " + Quote(tmp / "d.yaml") + " -o " + Quote(tmp / "m.json"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("dead time by group"), std::string::npos) << r.out;
    const auto doc = nlohmann::json::parse(ReadFile(tmp / "m.json"));
    ASSERT_TRUE(doc.contains("dead_time_choice")) << doc.dump();
    const auto& groups = doc["dead_time_choice"]["groups"];
    ASSERT_EQ(groups.size(), 1u);
    EXPECT_EQ(groups[0]["motor"], "y");
    EXPECT_EQ(groups[0]["segments"], 4);
    const double d_aic = groups[0]["delta_aic"];
    if (delay > 0) {
      EXPECT_EQ(groups[0]["verdict"], "supported") << d_aic;
      EXPECT_GT(d_aic, 50.0);
      EXPECT_NE(r.out.find("every group's fits improve with the dead time: keep it fitted"), std::string::npos) << r.out;
    } else {
      EXPECT_EQ(groups[0]["verdict"], "not supported") << d_aic;
      EXPECT_LT(d_aic, 2.0);
      EXPECT_NE(r.out.find("--dead-time zero gives the simpler model"), std::string::npos) << r.out;
    }
  }
  // With the dead time fixed at zero there is nothing to compare.
  const auto r = RunCli("ident " + Quote(tmp / "d.yaml") + " -o " + Quote(tmp / "m.json") + " --dead-time zero");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.find("dead time by group"), std::string::npos) << r.out;
  EXPECT_FALSE(nlohmann::json::parse(ReadFile(tmp / "m.json")).contains("dead_time_choice"));
}

TEST(IdentCli, PlotsOnePerSegmentAndAnOverview) {
  const TempDir tmp;
  WriteFile(tmp / "log.csv", StepLog(true));
  WriteFile(tmp / "d.yaml", Manifest("log.csv"));
  // The overview pages by default (issue 41: 707 segment pages took 34 s on three logs).
  auto r = RunCli("ident " + Quote(tmp / "d.yaml") + " -o " + Quote(tmp / "m.json") + " --plots " + Quote(tmp / "plots"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadFile(tmp / "plots/overview.png").substr(1, 3), "PNG");
  EXPECT_FALSE(std::filesystem::exists(tmp / "plots/segment_000.png"));
  EXPECT_NE(r.err.find("plots: 1/1 figures"), std::string::npos) << r.err;  // the progress line's close
  // Every segment's own page on request.
  r = RunCli("ident " + Quote(tmp / "d.yaml") + " -o " + Quote(tmp / "m.json") + " --plots " + Quote(tmp / "plots2") +
             " --plots-segments");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"segment_000.png", "segment_001.png", "segment_002.png", "overview.png"}) {
    const std::string png = ReadFile(tmp / (std::string("plots2/") + f));
    ASSERT_GT(png.size(), 1000u) << f;
    EXPECT_EQ(png.substr(1, 3), "PNG") << f;
  }
}

}  // namespace
