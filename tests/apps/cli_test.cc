// The command line: help and version, inspect, exit codes, atomic output files.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common.h"
#include "testing/test_util.h"

namespace omnitune::app {
namespace {

using ::omnitune::testing::RunCli;
using ::omnitune::testing::SourceDir;
using ::omnitune::testing::TempDir;
using ::omnitune::testing::WriteFile;
using ::omnitune::testing::ReadFile;
using ::testing::HasSubstr;

std::string QuotedExample() { return "'" + SourceDir() + "/datasets/example/dataset.yaml'"; }

TEST(Cli, VersionAndHelp) {
  const auto v = RunCli("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_THAT(v.out, HasSubstr("omnitune " OMNITUNE_VERSION));
  for (const char* cmd : {"inspect", "ident", "deadzone", "tune", "simulate", "validate", "sweep",
                          "autotune", "export", "pipeline"}) {
    const auto r = RunCli(std::string(cmd) + " --help");
    EXPECT_EQ(r.code, 0) << cmd;
    EXPECT_THAT(r.out, HasSubstr(cmd)) << cmd;
  }
}

TEST(Cli, UsageErrorsExit2) {
  EXPECT_EQ(RunCli("").code, 2);
  EXPECT_EQ(RunCli("frobnicate").code, 2);
  const auto r = RunCli("inspect");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("dataset"));
  EXPECT_EQ(RunCli("inspect " + QuotedExample() + " --no-such-option").code, 2);
}

TEST(Cli, InspectPrintsTheExampleDataset) {
  const auto r = RunCli("inspect " + QuotedExample());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("wheel_step (v) wheel_v.csv"));
  EXPECT_THAT(r.out, HasSubstr("800 rows"));
  EXPECT_THAT(r.out, HasSubstr("100.0 Hz"));
  EXPECT_THAT(r.err, HasSubstr("loaded"));  // progress goes to stderr
}

TEST(Cli, InspectJsonDocument) {
  const auto r = RunCli("inspect " + QuotedExample() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["format"], "omnitune-inspect/1");
  ASSERT_EQ(doc["experiments"].size(), 3u);
  const auto& body = doc["experiments"][1];
  EXPECT_EQ(body["kind"], "body_step");
  EXPECT_NEAR(body["sample_rate"].get<double>(), 100.0, 1e-6);
  // The derived body velocity v spans the logged reference 0.25 .. 0.75 m/s.
  bool found = false;
  for (const auto& c : body["channels"]) {
    if (c["name"] == "v") {
      found = true;
      EXPECT_NEAR(c["min"].get<double>(), 0.25, 0.03);
      EXPECT_NEAR(c["max"].get<double>(), 0.75, 0.03);
    }
  }
  EXPECT_TRUE(found);
}

TEST(Cli, BadManifestExit2NamesTheLocation) {
  TempDir dir;
  WriteFile(dir / "m.yaml", "format: omnitune-dataset/1\nexperiments:\n  - {kind: wheel_step, motion: v, file: nope.csv, input: u, output: y}\n");
  const auto r = RunCli("inspect '" + (dir / "m.yaml") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("m.yaml:3:"));
  EXPECT_THAT(r.err, HasSubstr("experiments[0].file"));
  EXPECT_TRUE(r.out.empty());
  const auto missing = RunCli("inspect '" + (dir / "absent.yaml") + "'");
  EXPECT_EQ(missing.code, 2);
  EXPECT_THAT(missing.err, HasSubstr("manifest not found"));
}

TEST(AtomicWrite, ReplacesWholeFileAndLeavesNoTemporary) {
  TempDir dir;
  const std::string path = dir / "out.json";
  WriteFileAtomic(path, "first");
  WriteFileAtomic(path, "second");
  EXPECT_EQ(ReadFile(path), "second");
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
  EXPECT_THROW(WriteFileAtomic(dir / "no/such/folder/x.json", "x"), std::invalid_argument);
  EXPECT_EQ(ReadFile(path), "second");
}

}  // namespace
}  // namespace omnitune::app
