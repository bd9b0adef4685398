// validate, sweep, autotune and pipeline through the command line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>

#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::app {
namespace {

using ::omnitune::testing::ReadFile;
using ::omnitune::testing::RunCli;
using ::omnitune::testing::SourceDir;
using ::omnitune::testing::TempDir;
using ::omnitune::testing::WriteFile;
using ::omnitune::testing::kPaperControllerYaml;
using ::testing::HasSubstr;


TEST(ValidateCli, WritesTheReportOfEveryRun) {
  TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const auto r = RunCli("validate --controller '" + (dir / "c.yaml") + "' --trajectory square,eight --speeds 0.5,1.0 -o '" +
                        (dir / "report.json") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(ReadFile(dir / "report.json"));
  EXPECT_EQ(doc["format"], "omnitune-validation/1");
  ASSERT_EQ(doc["runs"].size(), 4u);
  for (const auto& run : doc["runs"]) {
    for (const char* key : {"trajectory", "speed", "M", "feedforward", "metrics"}) EXPECT_TRUE(run.contains(key)) << key;
    for (const char* key : {"e_d_avg", "e_d_max", "e_t_avg", "e_t_max", "e_theta_avg_deg", "e_theta_max_deg", "e_h", "e_h_paper"}) {
      EXPECT_TRUE(run["metrics"].contains(key)) << key;
    }
  }
  EXPECT_EQ(doc["runs"][1]["M"], 10);
  EXPECT_TRUE(doc["accepted"].get<bool>());
  EXPECT_THAT(r.out, HasSubstr("eight"));
}

TEST(ValidateCli, AcceptanceAndBadInput) {
  TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const std::string c = "--controller '" + (dir / "c.yaml") + "' --plant ideal --trajectory square --speeds 1.0";
  const auto strict = RunCli("validate " + c + " --max-e-h 0.01 -o '" + (dir / "r.json") + "'");
  EXPECT_EQ(strict.code, 1);
  EXPECT_THAT(strict.err, HasSubstr("e_h"));
  EXPECT_EQ(RunCli("validate --controller '" + (dir / "none.yaml") + "'").code, 2);
  const auto shape = RunCli("validate " + c + " --trajectory circle");
  EXPECT_EQ(shape.code, 2);
  EXPECT_THAT(shape.err, HasSubstr("unknown trajectory 'circle'"));
  WriteFile(dir / "bad.yaml", std::string(kPaperControllerYaml) + "extra: 1\n");
  const auto bad = RunCli("validate --controller '" + (dir / "bad.yaml") + "'");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("extra"));
  const auto sweep = RunCli("sweep " + c + " --m-min 2");
  EXPECT_EQ(sweep.code, 2);
}

TEST(ValidateCli, SweepFindsAWindowAndAutotuneWritesAConfiguration) {
  TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const std::string c = "--controller '" + (dir / "c.yaml") + "' --plant ideal --trajectory square --speeds 1.0";
  const auto sweep = RunCli("sweep " + c + " --m-min 4 --m-max 14 --json");
  ASSERT_EQ(sweep.code, 0) << sweep.err;
  const auto doc = nlohmann::json::parse(sweep.out);
  ASSERT_EQ(doc["runs"].size(), 11u);
  const int best = doc["best"][0]["M"].get<int>();
  EXPECT_GE(best, 4);
  EXPECT_LE(best, 14);
  const auto tune = RunCli("autotune " + c + " --max-evaluations 5 -o '" + (dir / "better.yaml") + "'");
  ASSERT_EQ(tune.code, 0) << tune.err;
  EXPECT_THAT(ReadFile(dir / "better.yaml"), HasSubstr("format: omnitune-controller/1"));
}

TEST(PipelineCli, RunsEveryStepOnTheSimulatedDataset) {
  TempDir dir;
  const std::string out = dir / "out";
  const auto r = RunCli("-q pipeline '" + SourceDir() + "/datasets/sim-5dpo/dataset.yaml' -o '" + out +
                        "' --plant ideal --validate-args=--trajectory,square,--speeds,1.0");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"models.json", "deadzone.json", "controller.yaml", "validation.json", "omni_controller.ros2.yaml",
                        "omni_controller.ros1.yaml", "omni_controller.h", "omni_controller.json", "report.md", "pipeline.json"}) {
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(out) / f)) << f;
  }
  EXPECT_THAT(ReadFile(out + "/report.md"), HasSubstr("| wheel |"));
  // Nothing else in the parent folder: the work folder was renamed into place.
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) entries += e.path().filename() == "out" ? 0 : 1;
  EXPECT_EQ(entries, 0);
}

TEST(PipelineCli, BadManifestLeavesNoOutput) {
  TempDir dir;
  WriteFile(dir / "m.yaml", "format: omnitune-dataset/1\nexperiments: []\n");
  const auto r = RunCli("pipeline '" + (dir / "m.yaml") + "' -o '" + (dir / "out") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("experiments"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

}  // namespace
}  // namespace omnitune::app
