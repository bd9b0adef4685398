// The tuning pipeline on the paper's fixtures, the controller document's writers and strict
// reader, the readers of models.json / deadzone.json, and the export formats.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/export.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/tuning/tune.h"
#include "testing/error_of.h"
#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"
#include "testing/constants.h"

namespace omnitune::tuning {
namespace {

using ::testing::HasSubstr;
using omnitune::testing::kPaperDeadzoneJson;
using omnitune::testing::kPaperModelsJson;
using omnitune::testing::ErrorOf;
using omnitune::testing::Replace;
using omnitune::testing::TempDir;
using omnitune::testing::WriteFile;

using omnitune::testing::kPrinted4;

struct Fixture : ::testing::Test {
  TempDir dir;
  std::string models = dir / "models.json";
  std::string deadzone = dir / "deadzone.json";
  void SetUp() override {
    WriteFile(models, kPaperModelsJson);
    WriteFile(deadzone, kPaperDeadzoneJson);
  }
  TuneResult Run(const TuneOptions& o = {}) {
    const ModelsInput m = ReadModels(models);
    return Tune(m, ReadDeadzone(deadzone), *m.robot, o);
  }
};

TEST_F(Fixture, TunesThePapersNumbers) {
  const TuneResult r = Run();
  ASSERT_EQ(r.status, TuneResult::Status::kOk) << (r.messages.empty() ? "" : r.messages[0]);
  const ControllerConfig& c = r.config;
  EXPECT_NEAR(c.wheel_pi.Kc, 0.547957, 1e-6);
  EXPECT_NEAR(c.wheel_pi.Ti, 0.208736, 1e-12);
  EXPECT_NEAR(c.dead_zone.V0, 1.3030, kPrinted4);
  EXPECT_NEAR(c.dead_zone.Vd, 0.5212, kPrinted4);
  const double kc[3] = {5.4176, 4.7225, 4.0598};
  const double td[3] = {0.0745, 0.0473, 0.0128};
  for (std::size_t a = 0; a < 3; ++a) {
    EXPECT_EQ(c.pose.axes[a].K, 1.0);
    EXPECT_NEAR(c.pose.axes[a].Kc, kc[a], kPrinted4);
    EXPECT_NEAR(c.pose.axes[a].Td, td[a], kPrinted4);
    EXPECT_EQ(r.pose[a].corners.size(), 8u);
    EXPECT_TRUE(r.pose[a].nominal.stable);
  }
  EXPECT_EQ(r.wheel.corners.size(), 8u);
  ASSERT_EQ(c.feedforward.window_sizes.size(), 3u);
  EXPECT_EQ(c.feedforward.window_sizes[0].M, 5);
  EXPECT_EQ(c.feedforward.window_sizes[1].M, 8);
  EXPECT_EQ(c.feedforward.window_sizes[2].M, 10);
  ASSERT_TRUE(c.margins.has_value());
  EXPECT_LT(c.margins->wheel_pi.Ms, 2.0);
}

TEST_F(Fixture, FittedBodyGain) {
  TuneOptions o;
  o.body_gain = BodyGain::kFitted;
  const TuneResult r = Run(o);
  const double kc[3] = {5.31322, 4.57866, 4.14804};
  for (std::size_t a = 0; a < 3; ++a) EXPECT_NEAR(r.config.pose.axes[a].Kc, kc[a], 1e-5 * kc[a]);
}

TEST_F(Fixture, RealWindowOf064Seconds) {
  TuneOptions o;
  o.time_window = 0.64;
  const TuneResult r = Run(o);
  EXPECT_EQ(r.config.feedforward.window_sizes[0].M, 8);
  EXPECT_EQ(r.config.feedforward.window_sizes[1].M, 12);
  EXPECT_EQ(r.config.feedforward.window_sizes[2].M, 16);
}

TEST_F(Fixture, InfeasibleSettlingTimeWritesNoGains) {
  TuneOptions o;
  o.pd.settling_time = 0.8;  // > 8.106 x 0.090826 = 0.736 s for axis w
  const TuneResult r = Run(o);
  EXPECT_EQ(r.status, TuneResult::Status::kInfeasible);
  ASSERT_FALSE(r.messages.empty());
  EXPECT_NE(r.messages[0].find("--settling-time"), std::string::npos) << r.messages[0];
  EXPECT_NE(r.messages[0].find("axis w"), std::string::npos) << r.messages[0];
}

TEST_F(Fixture, TightMsBoundFailsMargins) {
  TuneOptions o;
  o.max_ms = 1.05;
  EXPECT_EQ(Run(o).status, TuneResult::Status::kMarginsFailed);
}

TEST_F(Fixture, YamlAndJsonRoundTrip) {
  const ControllerConfig c = Run().config;
  for (const std::string& text : {WriteControllerYaml(c), WriteControllerJson(c)}) {
    const std::string path = dir / "controller.yaml";
    WriteFile(path, text);
    const ControllerConfig back = ReadControllerConfig(path);
    EXPECT_EQ(back.robot.wheel_distance, c.robot.wheel_distance);
    EXPECT_EQ(back.robot.wheel_signs, c.robot.wheel_signs);
    EXPECT_EQ(back.wheel_pi.Kc, c.wheel_pi.Kc);  // shortest round-trip text: exact
    EXPECT_EQ(back.wheel_pi.tau_cl, c.wheel_pi.tau_cl);
    EXPECT_EQ(back.dead_zone.V0, c.dead_zone.V0);
    for (std::size_t a = 0; a < 3; ++a) {
      EXPECT_EQ(back.pose.axes[a].Kc, c.pose.axes[a].Kc);
      EXPECT_EQ(back.pose.axes[a].Td, c.pose.axes[a].Td);
    }
    EXPECT_EQ(back.feedforward.mode, control::FeedForwardMode::kFull);
    EXPECT_EQ(back.feedforward.window_sizes.size(), 3u);
    ASSERT_TRUE(back.margins.has_value());
    EXPECT_EQ(back.margins->pose[2].Ms, c.margins->pose[2].Ms);
  }
}

// The range checks run on the values once read; their messages carry the value's line and column.
TEST(ControllerConfigReader, RangeMessagesNameTheLineOfTheValue) {
  const std::string paper = omnitune::testing::kPaperControllerYaml;
  const auto error = [&](const std::string& from, const std::string& to) {
    return ErrorOf([&] { (void)ParseControllerConfig(Replace(paper, from, to), "c.yaml"); });
  };
  EXPECT_EQ(error("period: 0.04", "period: 1e9"),
            "c.yaml:6:11: pose.period: found 1000000000, expected a value in [0.0001, 10] s");
  EXPECT_EQ(error("K: 2.7374", "K: -2.7374").rfind("c.yaml:3:17: wheel_pi.K: found -2.7374", 0), 0U);
  EXPECT_EQ(error("Kc: 5.4176", "Kc: 1e300").rfind("c.yaml:8:33: pose.v.Kc: found 1e+300", 0), 0U);
  EXPECT_EQ(error("V0: 1.3030", "V0: 1e9").rfind("c.yaml:4:18: dead_zone.V0: found 1000000000 V", 0), 0U);
  // A saturation of 1e300 V, a nominal speed of 1e-300 m/s and an Ms bound of 1e300 were read.
  EXPECT_EQ(error("v_max: 24.0", "v_max: 1e300"),
            "c.yaml:3:107: wheel_pi.v_max: found 1e+300, expected a value in (0, 1000] V");
  EXPECT_THAT(error("time_window: 0.40}", "time_window: 0.40, window_sizes: [{speed: 1e-300, M: 3}]}"),
              HasSubstr("feedforward.window_sizes[0].speed: found 1e-300, expected a value in [0.001, 100] m/s"));
}

TEST_F(Fixture, AnMsBoundOutsideItsRangeIsRefused) {
  ControllerConfig c = Run().config;
  const std::pair<double, const char*> cases[] = {{1e300, "1e+300"}, {1.0, "1"}, {0.5, "0.5"}};
  for (const auto& [bound, shown] : cases) {
    c.margins->max_ms = bound;
    EXPECT_THAT(ErrorOf([&] { (void)ParseControllerConfig(WriteControllerYaml(c), "c.yaml"); }),
                HasSubstr(std::string("margins.max_ms: found ") + shown + ", expected a value in (1, 100]"))
        << shown;
  }
}

TEST_F(Fixture, InfiniteMarginsRoundTrip) {
  ControllerConfig c = Run().config;
  c.margins->pose[0].gain_margin = std::numeric_limits<double>::infinity();
  for (const std::string& text : {WriteControllerYaml(c), WriteControllerJson(c)}) {
    const std::string path = dir / "controller.yaml";
    WriteFile(path, text);
    EXPECT_TRUE(std::isinf(ReadControllerConfig(path).margins->pose[0].gain_margin));
  }
}

TEST_F(Fixture, WheelSpreadFromPerMotionStatistics) {
  // Without statistics.wheel.all the spread is the envelope over the motions.
  WriteFile(models, Replace(kPaperModelsJson, R"("wheel": { "all": {)",
                            R"("wheel": { "v": { "K": {"min": 2.6, "max": 2.8}, "tau": {"min": 0.22, "max": 0.31} },
                                          "w": { "K": {"min": 2.7, "max": 3.0}, "tau": {"min": 0.09, "max": 0.15} },
                                          "unused": {)"));
  const ModelsInput m = ReadModels(models);
  ASSERT_TRUE(m.wheel_spread.has_value());
  EXPECT_EQ(m.wheel_spread->K_min, 2.6);
  EXPECT_EQ(m.wheel_spread->K_max, 3.0);
  EXPECT_EQ(m.wheel_spread->tau_min, 0.09);
  EXPECT_EQ(m.wheel_spread->tau_max, 0.31);
}

TEST_F(Fixture, InterfacesExampleIsReadable) {
  const std::string path = dir / "c.yaml";
  WriteFile(path, ::omnitune::testing::kPaperControllerYaml);
  const ControllerConfig c = ReadControllerConfig(path);
  EXPECT_EQ(c.pose.axes[1].Kc, 4.7225);
  EXPECT_EQ(c.robot.wheel_signs, std::vector<double>({-1, -1, -1}));
  EXPECT_FALSE(c.margins.has_value());
}

TEST_F(Fixture, StrictReaderNamesFileLineColumnAndKey) {
  const std::string good = WriteControllerYaml(Run().config);
  const std::string path = dir / "bad.yaml";
  const auto err = [&](const std::string& text) {
    WriteFile(path, text);
    return ErrorOf([&] { (void)ReadControllerConfig(path); });
  };
  std::string e = err(Replace(good, "dead_zone: {V0:", "dead_zone: {V00: 1, V0:"));
  EXPECT_NE(e.find(path + ":4:"), std::string::npos) << e;
  EXPECT_NE(e.find("dead_zone.V00: unknown key"), std::string::npos) << e;
  e = err(Replace(good, "Ti: ", "Tx: "));
  EXPECT_NE(e.find("wheel_pi.Tx: unknown key"), std::string::npos) << e;
  e = err(Replace(good, "  settling_time: 0.7\n", ""));
  EXPECT_NE(e.find("pose.settling_time: missing"), std::string::npos) << e;
  e = err(Replace(good, "omnitune-controller/1", "omnitune-controller/9"));
  EXPECT_NE(e.find(":1:9: format"), std::string::npos) << e;
  e = err(Replace(good, "mode: full", "mode: turbo"));
  EXPECT_NE(e.find("feedforward.mode"), std::string::npos) << e;
  e = err(Replace(good, "Kc: 0.5", "Kc: abc0.5"));
  EXPECT_NE(e.find("wheel_pi.Kc: found 'abc0.5"), std::string::npos) << e;
  e = err(Replace(good, "wheel_signs: [-1.0, -1.0, -1.0]", "wheel_signs: [-1.0, -1.0]"));
  EXPECT_NE(e.find("robot.wheel_signs"), std::string::npos) << e;
  e = err("format: [unclosed\n");
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;
  e = ErrorOf([&] { (void)ReadControllerConfig(dir / "nope.yaml"); });
  EXPECT_NE(e.find("not found"), std::string::npos) << e;
}

TEST_F(Fixture, ModelsReaderErrorsNameTheKey) {
  const auto err = [&](const std::string& text) {
    WriteFile(models, text);
    return ErrorOf([&] { (void)ReadModels(models); });
  };
  EXPECT_NE(err(Replace(kPaperModelsJson, R"("vn": {"K": 1.031418, "tau": 0.105652, "L": 0.0},)", ""))
                .find("model.body.vn: missing"),
            std::string::npos);
  EXPECT_NE(err(Replace(kPaperModelsJson, R"("tau": 0.090826, "L")", R"("tau": -0.1, "L")")).find("model.body.w.tau"),
            std::string::npos);
  EXPECT_NE(err(Replace(kPaperModelsJson, R"("K": 2.737442)", R"("K": 0)")).find("model.wheel.K"), std::string::npos);
  EXPECT_NE(err(Replace(kPaperModelsJson, "omnitune-models/1", "omnitune-models/2")).find("format"), std::string::npos);
  EXPECT_NE(err("{ not json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(err(Replace(kPaperModelsJson, R"("wheel_distance": 0.191367)", R"("wheel_distance": -1)")).find("robot"),
            std::string::npos);
  WriteFile(deadzone, Replace(kPaperDeadzoneJson, R"("Vd": 0.521216)", R"("Vd": 2.0)"));
  EXPECT_NE(ErrorOf([&] { (void)ReadDeadzone(deadzone); }).find("compensation.Vd"), std::string::npos);
}

TEST_F(Fixture, Ros2ExportParsesAndCarriesTheGains) {
  const ControllerConfig c = Run().config;
  const YAML::Node doc = YAML::Load(ExportRos2(c, "omni_controller"));
  const YAML::Node p = doc["omni_controller"]["ros__parameters"];
  ASSERT_TRUE(p.IsMap());
  EXPECT_EQ(p["wheel_pi"]["Kc"].as<double>(), c.wheel_pi.Kc);
  EXPECT_EQ(p["wheel_pi"]["Ti"].as<double>(), c.wheel_pi.Ti);
  EXPECT_EQ(p["dead_zone"]["V0"].as<double>(), c.dead_zone.V0);
  for (const char* axis : {"v", "vn", "w"}) EXPECT_TRUE(p["pose"][axis]["Kc"].IsScalar()) << axis;
  EXPECT_EQ(p["pose"]["w"]["Td"].as<double>(), c.pose.axes[2].Td);
  EXPECT_EQ(p["feedforward"]["window_M"][2].as<int>(), 10);
  // ROS 2 types by syntax: every real value must carry a decimal point.
  EXPECT_EQ(p["wheel_pi"]["v_max"].Scalar(), "24.0");
  EXPECT_EQ(p["robot"]["wheel_signs"][0].Scalar(), "-1.0");
  EXPECT_THROW((void)ExportRos2(c, "bad name"), std::invalid_argument);
}

TEST_F(Fixture, Ros1AndHeaderExports) {
  const ControllerConfig c = Run().config;
  const YAML::Node ros1 = YAML::Load(ExportRos1(c, "robot1"));
  EXPECT_EQ(ros1["robot1"]["pose"]["v"]["Kc"].as<double>(), c.pose.axes[0].Kc);
  EXPECT_EQ(YAML::Load(ExportRos1(c, ""))["wheel_pi"]["Kc"].as<double>(), c.wheel_pi.Kc);
  const std::string h = ExportHeader(c, "omni");
  EXPECT_NE(h.find("#ifndef OMNI_CONTROLLER_CONFIG_H_"), std::string::npos);
  EXPECT_NE(h.find("double omni_wheel_pi_Kc = 0.54795"), std::string::npos) << h;
  EXPECT_NE(h.find("omni_window_M[3] = {5, 8, 10}"), std::string::npos) << h;
}

}  // namespace
}  // namespace omnitune::tuning

namespace omnitune::tuning {
namespace {

// 100,000 window sizes took export 15 s (each speed is compared with those before it); the
// table is bounded where it is read and where a configuration is checked.
TEST_F(Fixture, TheWindowTableIsBounded) {
  const std::string yaml = WriteControllerYaml(Run().config);
  auto with_entries = [&](std::size_t n) {
    std::string table = "window_sizes: [";
    for (std::size_t i = 0; i < n; ++i) table += (i ? ", " : "") + fmt::format("{{speed: {}, M: 5}}", 0.01 + 0.01 * static_cast<double>(i));
    const std::size_t at = yaml.find("window_sizes: [");
    return yaml.substr(0, at) + table + yaml.substr(yaml.find(']', yaml.find("}]", at)));
  };
  EXPECT_EQ(ParseControllerConfig(with_entries(kMaxWindowSizes), "c.yaml").feedforward.window_sizes.size(),
            kMaxWindowSizes);
  EXPECT_THAT(ErrorOf([&] { (void)ParseControllerConfig(with_entries(kMaxWindowSizes + 1), "c.yaml"); }),
              HasSubstr("feedforward.window_sizes: 257 entries, expected at most 256 speeds"));
  ControllerConfig c = Run().config;
  c.feedforward.window_sizes.assign(kMaxWindowSizes + 1, WindowSize{1.0, 5});
  EXPECT_THAT(ErrorOf([&] { ValidateControllerConfig(c); }),
              HasSubstr("feedforward.window_sizes: 257 entries, expected at most 256"));
}

}  // namespace
}  // namespace omnitune::tuning

