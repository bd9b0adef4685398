// Tracking beyond the paper on the calibrated robot (plant/robots/5dpo-msl-real.yaml): autotune
// with the feed-forward lead against the authors' controller with the best M per case.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <map>
#include <regex>
#include <string>

#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::app {
namespace {

using ::omnitune::testing::ReadFile;
using ::omnitune::testing::RunCli;
using ::omnitune::testing::SourceDir;
using ::omnitune::testing::TempDir;
using ::omnitune::testing::WriteFile;
using ::testing::HasSubstr;

std::string RealRobotFile() { return SourceDir() + "/plant/robots/5dpo-msl-real.yaml"; }

// The pipeline's controller for the bundled dataset (the paper's tuning rules on sim-5dpo).
std::string PipelineController(const TempDir& dir) {
  const auto r = RunCli("-q pipeline '" + SourceDir() + "/datasets/sim-5dpo/dataset.yaml' -o '" + (dir / "pipe") +
                        "' --validate-args=--trajectory,square,--speeds,1.0");
  EXPECT_EQ(r.code, 0) << r.err;
  return dir / "pipe/controller.yaml";
}

TEST(TrackingCli, AutotuneFindsALeadOnTheCalibratedRobot) {
  TempDir dir;
  const std::string c = PipelineController(dir);
  // The calibrated robot's loop has a delay: autotune searches the lead by default (issue 37).
  const auto r = RunCli("--json autotune --controller '" + c + "' --robot '" + RealRobotFile() +
                        "' --feedforward full --trajectory square --speeds 1.0 --max-evaluations 12 -o '" +
                        (dir / "tuned.yaml") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("the feed-forward lead is searched as well (--no-search-lead keeps it)"));
  EXPECT_THAT(r.err, HasSubstr("simulated runs"));
  EXPECT_THAT(r.err, HasSubstr("wrote"));
  const auto doc = nlohmann::json::parse(r.out);
  const double lead = doc["runtime"]["feedforward_lead"].get<double>();
  EXPECT_GT(lead, 0.02) << "the calibrated loop lags by 0.16 s: some lead must pay";
  // The tuned file exports (export recomputes the margins and accepts them).
  const auto e = RunCli("export --controller '" + (dir / "tuned.yaml") + "' --format json -o '" + (dir / "rt.json") + "'");
  EXPECT_EQ(e.code, 0) << e.err;
  EXPECT_THAT(ReadFile(dir / "rt.json"), HasSubstr("\"lead\""));
  // --no-search-lead keeps the configuration's lead (0); both flags at once is exit 2.
  const auto kept = RunCli("--json autotune --controller '" + c + "' --robot '" + RealRobotFile() +
                           "' --feedforward full --no-search-lead --trajectory square --speeds 1.0 --max-evaluations 4");
  ASSERT_EQ(kept.code, 0) << kept.err;
  EXPECT_EQ(nlohmann::json::parse(kept.out)["runtime"]["feedforward_lead"].get<double>(), 0.0);
  const auto both = RunCli("autotune --controller '" + c + "' --robot '" + RealRobotFile() +
                           "' --search-lead --no-search-lead --trajectory square --speeds 1.0");
  EXPECT_EQ(both.code, 2) << both.err;
  EXPECT_THAT(both.err, HasSubstr("--search-lead, --no-search-lead: give one of them"));
}

// Issue 37: the Monte-Carlo objective. With --draws N and ident's models, every evaluation also
// runs each case on N plants drawn from the models' spread (the same plants at every evaluation);
// the output gives the objective on the robot and on the draws, the run count includes them.
TEST(TrackingCli, AutotuneWithDrawnPlants) {
  TempDir dir;
  const std::string c = PipelineController(dir);
  const std::string models = dir / "pipe/models.json";
  const std::string common = "autotune --controller '" + c + "' --robot '" + RealRobotFile() +
                             "' --feedforward full --trajectory square --speeds 1.0 --max-evaluations 4 "
                             "--grid-points 0 --no-search-lead";
  const auto r = RunCli(common + " --draws 2 --models '" + models + "' -o '" + (dir / "mc.yaml") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("Monte-Carlo objective: every case on the robot and on 2 drawn plants"));
  EXPECT_THAT(r.out, HasSubstr("on the 2 drawn plants"));
  // 3 runs (the robot and 2 draws) per simulated point, the starting point included.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("; ([0-9]+) simulated runs"))) << r.out;
  EXPECT_EQ(std::stoi(m[1]) % 3, 0) << r.out;
  // The same command twice: the same controller (the draws are seeded).
  const auto again = RunCli(common + " --draws 2 --models '" + models + "' -o '" + (dir / "mc2.yaml") + "'");
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(ReadFile(dir / "mc.yaml"), ReadFile(dir / "mc2.yaml"));
  // Both or neither; a missing models file is named.
  auto bad = RunCli(common + " --draws 2");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--draws, --models: the Monte-Carlo objective needs both"));
  bad = RunCli(common + " --draws 2 --models '" + (dir / "none.json") + "'");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("none.json"));
  bad = RunCli(common + " --draws 65 --models '" + models + "'");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--draws: found 65, expected 0 to 64"));
  EXPECT_FALSE(std::filesystem::exists(dir / "none.yaml"));
}

TEST(TrackingCli, ValidateSetsTheAuthorsControllerBeside) {
  TempDir dir;
  WriteFile(dir / "c.yaml", omnitune::testing::kPaperControllerYaml);
  const auto r = RunCli("validate --controller '" + (dir / "c.yaml") + "' --robot '" + RealRobotFile() +
                        "' --trajectory eight --speeds 1.0 --compare-paper -o '" + (dir / "v.json") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("against the authors' controller"));
  const auto doc = nlohmann::json::parse(ReadFile(dir / "v.json"));
  const auto& run = doc["runs"][0];
  ASSERT_TRUE(run.contains("paper"));
  EXPECT_GE(run["paper"]["M"].get<int>(), 3);
  EXPECT_LE(run["paper"]["M"].get<int>(), 22);
  EXPECT_NEAR(run["e_h_change_vs_paper"].get<double>(),
              run["metrics"]["e_h"].get<double>() / run["paper"]["e_h"].get<double>() - 1.0, 1e-12);
  EXPECT_TRUE(doc.contains("paper_comparison"));
}

// Issue 17's acceptance, with autotune's defaults (issue 37: the lead is searched on a robot whose
// loop has a delay) (about 3 minutes on 2 cores, so behind OMNITUNE_LONG_TESTS=1): over the
// three trajectories at three speeds, mean e_h at least 25 % below the authors' controller with
// the best M per case from a sweep, no case worse, every pose loop's Ms within 2.
TEST(TrackingCli, TunedLeadBeatsTheAuthorsControllerByAQuarter) {
  const char* long_tests = std::getenv("OMNITUNE_LONG_TESTS");
  if (long_tests == nullptr || std::string(long_tests) != "1") {
    GTEST_SKIP() << "long experiment (about 3 min): set OMNITUNE_LONG_TESTS=1 to run it";
  }
  TempDir dir;
  const std::string c = PipelineController(dir);
  const auto paper = RunCli("-q --json sweep --controller '" + c + "' --robot '" + RealRobotFile() +
                            "' --feedforward paper --m-min 3 --m-max 22");
  ASSERT_EQ(paper.code, 0) << paper.err;
  std::map<std::pair<std::string, double>, double> theirs;
  double their_mean = 0.0;
  const nlohmann::json paper_doc = nlohmann::json::parse(paper.out);
  ASSERT_EQ(paper_doc["best"].size(), 9u);
  for (const auto& b : paper_doc["best"]) {
    theirs[{b["trajectory"].get<std::string>(), b["speed"].get<double>()}] = b["e_h"].get<double>();
    their_mean += b["e_h"].get<double>() / 9.0;
  }
  const auto tuned = RunCli("--json autotune --controller '" + c + "' --robot '" + RealRobotFile() +
                            "' --feedforward full --max-evaluations 40 -o '" + (dir / "tuned.yaml") + "'");  // the lead by default
  ASSERT_EQ(tuned.code, 0) << tuned.err;
  const auto v = RunCli("-q --json validate --controller '" + (dir / "tuned.yaml") + "' --robot '" + RealRobotFile() +
                        "' --feedforward full");
  ASSERT_EQ(v.code, 0) << v.err;
  double our_mean = 0.0;
  const nlohmann::json validation = nlohmann::json::parse(v.out);
  ASSERT_EQ(validation["runs"].size(), 9u);
  for (const auto& run : validation["runs"]) {
    const double ours = run["metrics"]["e_h"].get<double>();
    const double their = theirs.at({run["trajectory"].get<std::string>(), run["speed"].get<double>()});
    our_mean += ours / 9.0;
    std::cout << "[ case ] " << run["trajectory"] << " at " << run["speed"] << " m/s: e_h " << ours << " against "
              << their << "\n";
    EXPECT_LE(ours, their) << run["trajectory"] << " at " << run["speed"];
  }
  std::cout << "[ mean ] " << our_mean << " against " << their_mean << " (" << 100.0 * (our_mean / their_mean - 1.0)
            << " %)\n";
  EXPECT_LE(our_mean, 0.75 * their_mean);
  const auto e = RunCli("export --controller '" + (dir / "tuned.yaml") + "' --format ros2 -o '" + (dir / "x.yaml") + "'");
  EXPECT_EQ(e.code, 0) << "margins out of bounds: " << e.err;
}

}  // namespace
}  // namespace omnitune::app
