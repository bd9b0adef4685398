// omnitune fleet on 20 robots simulated with `omnitune simulate` from spread parameters, two of
// them degraded on purpose; drift against a previous report; shards and merge; bad input.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

#include "omnitune/plant/robot.h"
#include "omnitune/evaluation/monte_carlo.h"
#include "testing/test_util.h"

namespace omnitune::app {
namespace {

using ::omnitune::testing::ReadFile;
using ::omnitune::testing::RunCli;
using ::omnitune::testing::SourceDir;
using ::omnitune::testing::TempDir;
using ::omnitune::testing::WriteFile;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr int kRobots = 20;
constexpr int kSlowMotor = 5;   // tau doubled
constexpr int kLargeDeadZone = 13;  // dead zone x 1.6

std::string Name(int i) { return fmt::format("r{:02d}", i); }

// The fleet, simulated once for all tests of this file (about 20 s of robot time each).
class FleetCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    evaluation::PlantSpread spread;  // robot-to-robot spread of a healthy fleet
    spread.K = 0.02;
    spread.tau = 0.03;
    spread.dead_zone = 0.03;
    std::string jobs;
    for (int i = 0; i < kRobots; ++i) {
      evaluation::PlantDraw d = evaluation::DrawPlant(spread, 2026, static_cast<std::size_t>(i));
      if (i == kSlowMotor) d.tau_factor *= 2.0;
      if (i == kLargeDeadZone) d.dead_zone_factor *= 1.6;
      plant::RobotDescription r = evaluation::ApplyDraw(plant::Default5dpoRobot(), d);
      r.name = Name(i);
      WriteFile(*dir_ / (Name(i) + ".yaml"), plant::WriteRobotYaml(r));
      jobs += fmt::format("simulate --robot '{}' --plan '{}/tests/apps/data/fleet_plan.yaml' -o '{}'\n",
                          *dir_ / (Name(i) + ".yaml"), SourceDir(), *dir_ / Name(i));
    }
    WriteFile(*dir_ / "jobs.txt", jobs);
    // Two at a time: the machine's cores.
    const std::string cmd = fmt::format("xargs -P 2 -L 1 '{}' -q < '{}' > '{}' 2>&1", OMNITUNE_BIN,
                                        *dir_ / "jobs.txt", *dir_ / "simulate.log");
    ASSERT_EQ(std::system(cmd.c_str()), 0) << ReadFile(*dir_ / "simulate.log");
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string Datasets() {
    std::string s;
    for (int i = 0; i < kRobots; ++i) s += " '" + (*dir_ / (Name(i) + "/dataset.yaml")) + "'";
    return s;
  }
  static TempDir* dir_;
};
TempDir* FleetCli::dir_ = nullptr;

TEST_F(FleetCli, FlagsExactlyTheTwoDegradedRobotsDriftShardsAndBadInput) {
  const auto r = RunCli("fleet" + Datasets() + " -j 2 -o '" + (*dir_ / "fleet.json") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(ReadFile(*dir_ / "fleet.json"));
  EXPECT_EQ(doc["format"], "omnitune-fleet/1");
  ASSERT_EQ(doc["robots"].size(), static_cast<std::size_t>(kRobots));
  EXPECT_THAT(doc["flagged"].get<std::vector<std::string>>(), ElementsAre(Name(kSlowMotor), Name(kLargeDeadZone)));
  bool tau = false, dead_zone = false;
  for (const auto& o : doc["outliers"]) {
    if (o["robot"] == Name(kSlowMotor) && o["parameter"] == "wheel.tau") tau = o["relative"].get<double>() > 0.6;
    if (o["robot"] == Name(kLargeDeadZone) && o["parameter"] == "dead_zone.w") dead_zone = o["relative"].get<double>() > 0.3;
  }
  EXPECT_TRUE(tau) << doc["outliers"].dump();
  EXPECT_TRUE(dead_zone) << doc["outliers"].dump();
  for (const char* p : {"wheel.K", "wheel.tau", "wheel.L", "dead_zone.w"}) {
    EXPECT_TRUE(doc["spread"].contains(p)) << p;
  }
  EXPECT_EQ(doc["spread"]["wheel.K"]["unit"], "rad/s/V");
  EXPECT_NEAR(doc["spread"]["wheel.K"]["median"].get<double>(), 2.7, 0.15);
  EXPECT_THAT(r.out, HasSubstr("[rad/s/V]"));
  EXPECT_THAT(r.out, HasSubstr("OUTSIDE"));

  // The same report from shards merged, byte for byte.
  for (int i = 0; i < 3; ++i) {
    const auto s = RunCli("fleet" + Datasets() + fmt::format(" -j 1 --shard {}/3 -o '{}'", i,
                                                              *dir_ / fmt::format("fs{}.json", i)));
    ASSERT_EQ(s.code, 0) << s.err;
  }
  const auto m = RunCli("merge '" + (*dir_ / "fs1.json") + "' '" + (*dir_ / "fs0.json") + "' '" +
                        (*dir_ / "fs2.json") + "' -o '" + (*dir_ / "merged.json") + "'");
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_EQ(ReadFile(*dir_ / "fleet.json"), ReadFile(*dir_ / "merged.json"));

  // Drift: against a previous report in which r07's wheel tau was 40 % lower and r19 absent.
  nlohmann::json previous = doc;
  previous["robots"][7]["parameters"]["wheel.tau"] = previous["robots"][7]["parameters"]["wheel.tau"].get<double>() * 0.6;
  previous["robots"].erase(19);
  WriteFile(*dir_ / "previous.json", previous.dump());
  const auto d = RunCli("fleet" + Datasets() + " --previous '" + (*dir_ / "previous.json") + "' -o '" +
                        (*dir_ / "drift.json") + "'");
  ASSERT_EQ(d.code, 0) << d.err;
  const auto drift = nlohmann::json::parse(ReadFile(*dir_ / "drift.json"))["drift"];
  EXPECT_THAT(drift["drifted"].get<std::vector<std::string>>(), ElementsAre(Name(7)));
  EXPECT_THAT(drift["new"].get<std::vector<std::string>>(), ElementsAre(Name(19)));
  ASSERT_EQ(drift["changes"].size(), 1u);
  EXPECT_EQ(drift["changes"][0]["parameter"], "wheel.tau");
  EXPECT_NEAR(drift["changes"][0]["change"].get<double>(), 1.0 / 0.6 - 1.0, 1e-9);
  EXPECT_THAT(d.out, HasSubstr("drift against"));

  // (One test: CTest runs each test in its own process, which would simulate the fleet again.)
  WriteFile(*dir_ / "list.yaml", "format: omnitune-fleet-list/1\nrobots:\n  - {name: alpha, dataset: r00/dataset.yaml}\n"
                                 "  - {name: beta, dataset: r01/dataset.yaml}\n");
  const auto ok = RunCli("fleet --fleet '" + (*dir_ / "list.yaml") + "' --json");
  ASSERT_EQ(ok.code, 0) << ok.err;
  const auto listed = nlohmann::json::parse(ok.out);
  EXPECT_EQ(listed["robots"][1]["name"], "beta");
  EXPECT_TRUE(listed["flagged"].empty());

  WriteFile(*dir_ / "bad.yaml", "format: omnitune-fleet-list/1\nrobots:\n  - {name: alpha, datset: r00/dataset.yaml}\n");
  const auto bad = RunCli("fleet --fleet '" + (*dir_ / "bad.yaml") + "'");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("bad.yaml:3:"));
  EXPECT_THAT(bad.err, HasSubstr("robots[0].datset"));
  // A mapping where the name goes was reported as "missing".
  WriteFile(*dir_ / "map.yaml", "format: omnitune-fleet-list/1\nrobots:\n  - {name: {a: 1}, dataset: r00/dataset.yaml}\n");
  const auto map = RunCli("fleet --fleet '" + (*dir_ / "map.yaml") + "'");
  EXPECT_EQ(map.code, 2);
  EXPECT_THAT(map.err, HasSubstr("map.yaml:3:12: robots[0].name: found a mapping, expected a non-empty string"));
  // An escape sequence in a name would reach the terminal in the tables.
  WriteFile(*dir_ / "esc.yaml",
            "format: omnitune-fleet-list/1\nrobots:\n  - {name: \"a\\e[2Jb\", dataset: r00/dataset.yaml}\n");
  const auto esc = RunCli("fleet --fleet '" + (*dir_ / "esc.yaml") + "'");
  EXPECT_EQ(esc.code, 2);
  EXPECT_THAT(esc.err, HasSubstr("robots[0].name: found 'a\\x1b[2Jb', expected printable text"));
  EXPECT_EQ(esc.err.find('\x1b'), std::string::npos);
  WriteFile(*dir_ / "missing.yaml", "format: omnitune-fleet-list/1\nrobots:\n  - {name: gamma, dataset: none/dataset.yaml}\n");
  const auto missing = RunCli("fleet --fleet '" + (*dir_ / "missing.yaml") + "'");
  EXPECT_EQ(missing.code, 2);
  EXPECT_THAT(missing.err, HasSubstr("robot 'gamma'"));
  const auto twice = RunCli("fleet '" + (*dir_ / "r00/dataset.yaml") + "' '" + (*dir_ / "r00/dataset.yaml") + "'");
  EXPECT_EQ(twice.code, 2);
  EXPECT_THAT(twice.err, HasSubstr("twice"));
  EXPECT_EQ(RunCli("fleet").code, 2);
  const auto z = RunCli("fleet '" + (*dir_ / "r00/dataset.yaml") + "' --z-max 0");
  EXPECT_EQ(z.code, 2);
  EXPECT_THAT(z.err, HasSubstr("z_max"));
  WriteFile(*dir_ / "notfleet.json", "{\"format\": \"omnitune-models/1\"}");
  const auto prev = RunCli("fleet '" + (*dir_ / "r00/dataset.yaml") + "' --previous '" + (*dir_ / "notfleet.json") + "'");
  EXPECT_EQ(prev.code, 2);
  EXPECT_THAT(prev.err, HasSubstr("omnitune-fleet/1"));
  // A broken previous report gave "drift: none" (a parameter of 0 or a string, no parameters) or a
  // table of 300-digit changes (1e-300): each is refused where it is.
  const auto broken = [&](const std::function<void(nlohmann::json&)>& edit, const std::string& fragment) {
    nlohmann::json p = doc;
    edit(p);
    WriteFile(*dir_ / "broken.json", p.dump());
    const auto refused =
        RunCli("fleet '" + (*dir_ / "r00/dataset.yaml") + "' --previous '" + (*dir_ / "broken.json") + "'");
    EXPECT_EQ(refused.code, 2) << fragment;
    EXPECT_THAT(refused.err, HasSubstr(fragment));
    EXPECT_LT(refused.err.size(), 2200u);
  };
  broken([](nlohmann::json& p) { p["robots"][0]["parameters"]["wheel.tau"] = 0.0; },
         "robots[0].parameters.wheel.tau: found 0, expected a value in [1e-9, 1e6]");
  broken([](nlohmann::json& p) { p["robots"][0]["parameters"]["wheel.K"] = "x"; },
         "robots[0].parameters.wheel.K: found \"x\", expected a number");
  broken([](nlohmann::json& p) { p["robots"][0]["parameters"]["wheel.K"] = 1e-300; },
         "expected a value in [1e-9, 1e6]");
  broken([](nlohmann::json& p) { p["robots"][0]["parameters"] = nlohmann::json::object(); },
         "robots[0].parameters: empty");
  broken([](nlohmann::json& p) { p["robots"][1]["name"] = p["robots"][0]["name"]; }, "robots[1].name");
  // --slurm: its merge job would later replace an input named as -o; and --shard runs one shard
  // here, so the two together are refused (--slurm was silently ignored).
  const std::string r00 = *dir_ / "r00/dataset.yaml";
  const std::string two = "'" + r00 + "' '" + (*dir_ / "r01/dataset.yaml") + "'";
  const auto over = RunCli("fleet " + two + " --slurm '" + (*dir_ / "jobs") + "' --shards 2 -o '" + r00 + "'");
  EXPECT_EQ(over.code, 2) << over.err;
  EXPECT_THAT(over.err, HasSubstr("is the dataset of robot r00 input"));
  EXPECT_FALSE(std::filesystem::exists(*dir_ / "jobs"));
  const auto both = RunCli("fleet " + two + " --slurm '" + (*dir_ / "jobs") + "' --shards 2 --shard 0/2 -o '" +
                           (*dir_ / "s.json") + "'");
  EXPECT_EQ(both.code, 2) << both.err;
  EXPECT_THAT(both.err, HasSubstr("--slurm: not with --shard"));
}

}  // namespace
}  // namespace omnitune::app
