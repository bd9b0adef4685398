// The workflow as a library: steps called with names the command line would have refused, the
// one shard mechanism behind validate --samples and fleet, and the documents it hands out as text.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "omnitune/workflow/commands.h"
#include "omnitune/workflow/shards.h"
#include "omnitune/workflow/steps.h"
#include "testing/test_util.h"

namespace omnitune::workflow {
namespace {

namespace fs = std::filesystem;
using ::omnitune::testing::ReadFile;
using ::omnitune::testing::RunCli;
using ::omnitune::testing::SourceDir;
using ::omnitune::testing::TempDir;
using ::omnitune::testing::WriteFile;
using ::testing::HasSubstr;

const std::string kSimManifest = SourceDir() + "/datasets/sim-5dpo/dataset.yaml";

GlobalOptions QuietOptions() {
  GlobalOptions g;
  g.quiet = true;
  return g;
}

// A library caller gets std::invalid_argument naming the option, where the command line's own
// check would have stopped the name.
TEST(WorkflowOptions, UnknownNamesAreRefusedNamingTheOption) {
  IdentStepOptions io;
  io.manifest = kSimManifest;
  io.wheel_rule = "average";
  try {
    (void)RunIdentStep(io, QuietOptions());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("--wheel-rule: found 'average', expected paper, mean or median"));
  }
  RunOptions ro;
  ro.plant = "mujoco";
  try {
    (void)PrepareRuns(ro, tuning::ControllerConfig{}, plant::Default5dpoRobot());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("--plant: found 'mujoco', expected bullet, ideal"));
  }
}

// merge names every kind of sharded job it knows when the format is none of them.
TEST(Shards, MergeNamesEveryKindOfShard) {
  TempDir dir;
  WriteFile(dir / "a.json", R"({"format": "omnitune-sweep/1"})");
  try {
    (void)RunMerge({dir / "a.json"}, "", QuietOptions());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("expected omnitune-montecarlo-shard/1 or omnitune-fleet-shard/1"));
  }
}

// One mechanism for both kinds: the fleet's shards, written by --shard and merged, give the
// document of the whole run byte for byte, and a key of the job that differs between two shards
// is refused.
TEST(Shards, FleetShardsMergeToTheWholeRun) {
  TempDir dir;
  const std::string example = SourceDir() + "/datasets/example/dataset.yaml";
  const std::string robots = "'" + kSimManifest + "' '" + example + "'";
  ASSERT_EQ(RunCli("-q fleet " + robots + " -o '" + (dir / "whole.json") + "'").code, 0);
  for (int i = 0; i < 2; ++i) {
    const auto r = RunCli("-q fleet " + robots + " --shard " + std::to_string(i) + "/2 -o '" +
                          (dir / ("s" + std::to_string(i) + ".json")) + "'");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const auto m = RunCli("-q merge '" + (dir / "s0.json") + "' '" + (dir / "s1.json") + "' -o '" +
                        (dir / "merged.json") + "'");
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_EQ(ReadFile(dir / "merged.json"), ReadFile(dir / "whole.json"));

  nlohmann::json other = nlohmann::json::parse(ReadFile(dir / "s1.json"));
  other["header"]["options"]["z_max"] = 9.0;
  WriteFile(dir / "s1.json", other.dump());
  const auto bad = RunCli("-q merge '" + (dir / "s0.json") + "' '" + (dir / "s1.json") + "'");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("header: differs from"));
}

// The documents leave the workflow as the text the files hold: validate's document in memory is
// what -o writes.
TEST(WorkflowDocuments, TheDocumentTextIsWhatTheFileHolds) {
  TempDir dir;
  ASSERT_EQ(RunCli("-q ident '" + kSimManifest + "' -o '" + (dir / "models.json") + "'").code, 0);
  ASSERT_EQ(RunCli("-q tune --models '" + (dir / "models.json") + "' -o '" + (dir / "c.yaml") + "'").code, 0);
  ValidateStepOptions v;
  v.controller = dir / "c.yaml";
  v.trajectories = {"square"};
  v.speeds = {0.5};
  v.plant = "ideal";
  v.output = dir / "validation.json";
  const ValidateStepResult r = RunValidateStep(v, LoadRuns(v), 0.0, QuietOptions());
  ASSERT_EQ(r.runs.size(), 1u);
  ASSERT_EQ(FinishValidate(r, v, QuietOptions()), kExitOk);
  EXPECT_EQ(ReadFile(dir / "validation.json"), r.document + "\n");
  const nlohmann::json doc = nlohmann::json::parse(r.document);
  EXPECT_EQ(doc["format"], "omnitune-validation/1");
  EXPECT_EQ(doc["runs"].size(), 1u);
}

}  // namespace
}  // namespace omnitune::workflow
