// omnitune tune: the paper's numbers end to end, options, bad input and infeasible requests.
// GCC 12 reports a false -Wnull-dereference inside std::istreambuf_iterator when it inlines
// testing::ReadFile here; the warning is located in <streambuf>, so it is silenced for the file.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "testing/cli_expect.h"
#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::testing {
namespace {


struct TuneCli : ::testing::Test {
  TempDir dir;
  std::string models = dir / "models.json";
  std::string deadzone = dir / "deadzone.json";
  std::string out = dir / "controller.yaml";
  void SetUp() override {
    WriteFile(models, kPaperModelsJson);
    WriteFile(deadzone, kPaperDeadzoneJson);
  }
  CliResult Tune(const std::string& extra) {
    return RunCli("tune --models '" + models + "' -o '" + out + "' " + extra);
  }
};

TEST_F(TuneCli, PaperTuningEndToEnd) {
  const CliResult r = Tune("--deadzone '" + deadzone + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* v : {"0.547957", "0.208736", "5.41763", "4.72252", "4.05981", "0.0744848", "0.0473159",
                        "0.0127506", "1.30304", "0.521216", "M = 5 at 0.5", "M = 8 at 0.75", "M = 10 at 1"}) {
    EXPECT_TRUE(Has(r.out, v)) << v << "\n" << r.out;
  }
  EXPECT_TRUE(Has(r.out, "margins"));
  const YAML::Node doc = YAML::LoadFile(out);
  EXPECT_EQ(doc["format"].as<std::string>(), "omnitune-controller/1");
  EXPECT_NEAR(doc["wheel_pi"]["Kc"].as<double>(), 0.547957, 1e-6);
  EXPECT_NEAR(doc["pose"]["v"]["Kc"].as<double>(), 5.4176, 0.5e-4);
  EXPECT_NEAR(doc["pose"]["w"]["Td"].as<double>(), 0.0128, 0.5e-4);
  EXPECT_NEAR(doc["dead_zone"]["V0"].as<double>(), 1.3030, 0.5e-4);
  EXPECT_NEAR(doc["dead_zone"]["Vd"].as<double>(), 0.5212, 0.5e-4);
  EXPECT_EQ(doc["feedforward"]["mode"].as<std::string>(), "full");
  EXPECT_EQ(doc["robot"]["wheel_diameter"].as<double>(), 0.098566);
  EXPECT_TRUE(doc["margins"]["wheel_pi"]["stable"].as<bool>());
}

TEST_F(TuneCli, JsonPrintsTheDocument) {
  const CliResult r = RunCli("--json tune --models '" + models + "' -o '" + out + "' --body-gain fitted --time-window 0.64");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["format"], "omnitune-controller/1");
  EXPECT_NEAR(doc["pose"]["v"]["Kc"].get<double>(), 5.31322, 1e-5 * 5.31322);
  EXPECT_NEAR(doc["pose"]["vn"]["Kc"].get<double>(), 4.57866, 1e-5 * 4.57866);
  EXPECT_NEAR(doc["pose"]["w"]["Kc"].get<double>(), 4.14804, 1e-5 * 4.14804);
  EXPECT_EQ(doc["feedforward"]["window_sizes"][1]["M"], 12);
  EXPECT_EQ(doc["feedforward"]["window_sizes"][2]["M"], 16);
  // Without --deadzone: no compensation, and a note.
  EXPECT_EQ(doc["dead_zone"]["V0"].get<double>(), 0.0);
  EXPECT_TRUE(Has(r.err, "no compensation") || Has(r.err, "no dead-zone compensation")) << r.err;
  EXPECT_TRUE(std::filesystem::exists(out));
}

TEST_F(TuneCli, TauClAndComputedPoles) {
  const CliResult r = RunCli("--json tune --models '" + models + "' -o '" + out + "' --tau-cl 0.1 --bessel-poles computed");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_NEAR(doc["wheel_pi"]["Kc"].get<double>(), 0.208736 / (2.737442 * 0.1), 1e-9);
  EXPECT_NEAR(doc["pose"]["v"]["Kc"].get<double>(), 5.4176, 0.01 * 5.4176);
}

TEST_F(TuneCli, MissingAxisIsBadInput) {
  WriteFile(models, Replace(kPaperModelsJson, R"("vn": {"K": 1.031418, "tau": 0.105652, "L": 0.0},)", ""));
  const CliResult r = Tune("");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, models + ": model.body.vn: missing")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(TuneCli, NonPositiveTauOrKIsBadInput) {
  WriteFile(models, Replace(kPaperModelsJson, R"("tau": 0.121203, "L")", R"("tau": 0.0, "L")"));
  CliResult r = Tune("");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "model.body.v.tau: found 0")) << r.err;
  WriteFile(models, Replace(kPaperModelsJson, R"("K": 2.737442)", R"("K": -2.7)"));
  r = Tune("");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "model.wheel.K: found -2.7")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(TuneCli, InfeasibleSettlingTimeIsBadInputAndKeepsTheOldFile) {
  WriteFile(out, "old\n");
  const CliResult r = Tune("--settling-time 0.8");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "--settling-time")) << r.err;
  EXPECT_TRUE(Has(r.err, "axis w")) << r.err;
  EXPECT_TRUE(Has(r.err, "feasible settling times")) << r.err;
  EXPECT_TRUE(Has(r.err, "0.7362")) << r.err;  // 8.106 x 0.090826
  EXPECT_EQ(ReadFile(out), "old\n");
}

TEST_F(TuneCli, FailedMarginsExitOneAndWriteNothingUnlessForced) {
  CliResult r = Tune("--max-ms 1.05");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "warning")) << r.err;
  EXPECT_TRUE(Has(r.err, "exceeds --max-ms")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  r = Tune("--max-ms 1.05 --force");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(std::filesystem::exists(out));
}

// A saturation of 1e300 V, a nominal speed of 1e-300 m/s and an Ms bound of 1e300 were accepted
// and written.
TEST_F(TuneCli, AbsurdSaturationSpeedOrMsBoundIsRefusedWithItsRange) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--v-max 1e300", "--v-max: found 1e+300, expected a voltage in (0, 1000] V"},
      {"--speeds 1e-300", "--speeds: found 1e-300, expected speeds in [0.001, 100] m/s"},
      {"--max-ms 1e300", "--max-ms: found 1e+300, expected a bound in (1, 100]"},
      {"--max-ms 1", "expected a bound in (1, 100]"}};
  for (const auto& [args, message] : cases) {
    const CliResult r = Tune(args);
    EXPECT_EQ(r.code, 2) << args << r.err;
    EXPECT_TRUE(Has(r.err, message)) << args << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  }
}

TEST_F(TuneCli, FastSettlingTimeIsUnstableAtTheSpreadCorners) {
  // 0.2 s is just above the 25 Hz stability bound of the nominal v axis (0.188 s).
  const CliResult r = Tune("--settling-time 0.2 --max-ms 100");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_TRUE(Has(r.err, "UNSTABLE at a corner")) << r.err;
  EXPECT_EQ(Tune("--settling-time 0.2 --max-ms 100 --nominal-only").code, 0);
}

TEST_F(TuneCli, RobotFromOptionsOrManifest) {
  WriteFile(models, Replace(kPaperModelsJson,
                            R"("robot": {"kinematics": "omni3", "wheel_distance": 0.191367, "wheel_diameter": 0.098566, "wheel_signs": [-1, -1, -1]})",
                            R"("extra": 1)"));
  CliResult r = Tune("");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "robot: missing")) << r.err;
  EXPECT_TRUE(Has(r.err, "--dataset")) << r.err;
  r = Tune("--robot-wheel-distance 0.2 --robot-wheel-diameter 0.1 --robot-wheel-signs -1");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(YAML::LoadFile(out)["robot"]["wheel_distance"].as<double>(), 0.2);
  EXPECT_EQ(YAML::LoadFile(out)["robot"]["wheel_signs"][2].as<double>(), -1.0);
  r = Tune("--dataset '" + SourceDir() + "/datasets/example/dataset.yaml'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(YAML::LoadFile(out)["robot"]["wheel_distance"].as<double>(), 0.191367);
  r = Tune("--robot-wheel-distance 0.2");
  EXPECT_EQ(r.code, 2);
}

TEST_F(TuneCli, BadOptionsAndFiles) {
  CliResult r = Tune("--pi-speedup -1");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "--pi-speedup")) << r.err;
  r = Tune("--time-window 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "--time-window")) << r.err;
  r = Tune("--body-gain median");
  EXPECT_EQ(r.code, 2);
  r = RunCli("tune --models '" + dir / "none.json" + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "--models")) << r.err;
  r = Tune("--deadzone '" + models + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "format")) << r.err;
}

}  // namespace
}  // namespace omnitune::testing
