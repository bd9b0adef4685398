// omnitune experiment and omnitune check (issue 39): the designed plan simulates into a dataset
// that check passes and the pipeline accepts; a step far below its noise is refused naming its
// experiment; limits that the plan cannot meet are bad input naming the experiment and the limit.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "testing/cli_expect.h"
#include "testing/test_util.h"

namespace omnitune::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

TEST(ExperimentCli, PlanSimulatesIntoADatasetThatCheckPassesAndThePipelineAccepts) {
  const TempDir dir;
  const CliResult plan = RunCli("experiment -o " + Quote(dir / "plan.yaml"));
  ASSERT_EQ(plan.code, 0) << plan.err;
  const std::string text = ReadFile(dir / "plan.yaml");
  EXPECT_THAT(text, HasSubstr("kind: wheel_step, motion: vn"));
  EXPECT_THAT(text, HasSubstr("kind: deadzone, motion: w"));
  EXPECT_THAT(text, HasSubstr("kind: body_step, motion: v"));
  const CliResult sim = RunCli("-q simulate --robot " + Quote(SourceDir() + "/plant/robots/5dpo-msl.yaml") + " --plan " +
                               Quote(dir / "plan.yaml") + " -o " + Quote(dir / "sim"));
  ASSERT_EQ(sim.code, 0) << sim.err;
  const CliResult check = RunCli("-q check " + Quote(dir / "sim/dataset.yaml") + " -o " + Quote(dir / "check.json"));
  EXPECT_EQ(check.code, 0) << check.out;
  EXPECT_THAT(check.out, HasSubstr("verdict: identifiable"));
  const nlohmann::json doc = nlohmann::json::parse(ReadFile(dir / "check.json"));
  EXPECT_EQ(doc["format"], "omnitune-check/1");
  EXPECT_TRUE(doc["identifiable"].get<bool>());
  const CliResult pipeline = RunCli("-q pipeline " + Quote(dir / "sim/dataset.yaml") + " -o " + Quote(dir / "out"));
  EXPECT_EQ(pipeline.code, 0) << pipeline.err;
  EXPECT_THAT(ReadFile(dir / "out/report.md"), HasSubstr("Accepted: yes"));
}

TEST(CheckCli, AStepFarBelowItsNoiseIsRefusedNamingTheExperiment) {
  const TempDir dir;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::string csv = "t,V1,w1\n";
  double w = 0.0;
  for (int k = 0; k < 600; ++k) {
    const double v = k < 200 ? 2.0 : k < 400 ? 2.02 : 2.0;  // a 0.02 V step on 1 rad/s of noise
    w += 0.01 / 0.1 * (2.7 * v - w);
    char line[96];
    std::snprintf(line, sizeof line, "%.2f,%.4f,%.4f\n", k * 0.01, v, w + noise(rng));
    csv += line;
  }
  WriteFile(dir / "m.csv", csv);
  WriteFile(dir / "dataset.yaml",
            "format: omnitune-dataset/1\nname: noisy\nexperiments:\n"
            "  - {kind: wheel_step, file: m.csv, input: [V1], output: [w1]}\n");
  const CliResult r = RunCli("check " + Quote(dir / "dataset.yaml"));
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("  0 m.csv"));
  EXPECT_THAT(r.out, HasSubstr("step size        FAIL"));
  EXPECT_THAT(r.out, HasSubstr("-> record larger steps"));
  EXPECT_THAT(r.out, HasSubstr("w1 step 2 -> 2.02 at t = 2 s"));
  EXPECT_THAT(r.out, HasSubstr("verdict: not identifiable"));
}

TEST(ExperimentCli, LimitsThePlanCannotMeetAreBadInputNamingTheExperimentAndTheLimit) {
  const TempDir dir;
  CliResult r = RunCli("experiment --area 1 -o " + Quote(dir / "p.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("wheel_step v: travels about"));
  EXPECT_THAT(r.err, HasSubstr("more than the floor area allows"));
  r = RunCli("experiment --max-time 60 -o " + Quote(dir / "p.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--max-time: the experiments take"));
  r = RunCli("experiment --max-voltage 2 -o " + Quote(dir / "p.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("leave no room for steps above the dead zone"));
  EXPECT_FALSE(fs::exists(dir / "p.yaml"));
}

}  // namespace
}  // namespace omnitune::testing
