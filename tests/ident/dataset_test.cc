// Manifest parsing, log reading, derived channels, body velocity and every bad-input case.
#include "omnitune/ident/dataset.h"
#include "omnitune/ident/models.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "testing/test_util.h"

namespace omnitune::ident {
namespace {

using ::omnitune::testing::TempDir;
using ::omnitune::testing::WriteFile;
using ::testing::HasSubstr;

constexpr char kRobot[] =
    "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, "
    "wheel_signs: [-1, -1, -1]}\n";

// A header log: t, u, y with a step at t = 0.1.
std::string HeaderLog(int rows = 20) {
  std::string s = "t (s),u (V),y\n";
  for (int i = 0; i < rows; ++i) {
    s += std::to_string(0.01 * i) + "," + (i < 10 ? "1" : "2") + "," + std::to_string(0.5 * i) + "\n";
  }
  return s;
}

std::string Manifest(const std::string& body) { return "format: omnitune-dataset/1\nname: test\n" + body; }

// Loads the manifest and its first experiment; returns the error message if any.
std::string LoadError(const TempDir& dir, const std::string& manifest) {
  WriteFile(dir / "m.yaml", manifest);
  try {
    const Dataset ds = LoadManifest(dir / "m.yaml");
    for (const auto& x : ds.experiments) (void)LoadExperiment(ds, x);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// The segments are fitted in parallel: the models document is the same whatever the thread count.
TEST(Identify, SameModelsForAnyNumberOfThreads) {
  const Dataset ds = LoadManifest(::omnitune::testing::SourceDir() + "/datasets/sim-5dpo/dataset.yaml");
  std::vector<TimeSeries> logs;
  for (const auto& x : ds.experiments) logs.push_back(LoadExperiment(ds, x));
  IdentOptions one;
  one.threads = 1;
  IdentOptions three;
  three.threads = 3;
  const std::string a = ModelsJson(Identify(ds, logs, one), ds);
  EXPECT_GT(Identify(ds, logs, one).valid_count(), 10u);
  EXPECT_EQ(a, ModelsJson(Identify(ds, logs, three), ds));
  IdentOptions bad;
  bad.threads = -1;
  EXPECT_THROW((void)Identify(ds, logs, bad), std::invalid_argument);
}

TEST(Dataset, ReadsHeaderLogWithAliasesAndDerivedChannels) {
  TempDir dir;
  WriteFile(dir / "log.csv", HeaderLog());
  WriteFile(dir / "m.yaml", Manifest("channels:\n  V: u * 2\n  W: V + col3\n"
                                     "experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: V, output: W}\n"));
  const Dataset ds = LoadManifest(dir / "m.yaml");
  ASSERT_EQ(ds.experiments.size(), 1u);
  const TimeSeries s = LoadExperiment(ds, ds.experiments[0]);
  ASSERT_EQ(s.size(), 20u);
  EXPECT_DOUBLE_EQ(s.Channel("V")[15], 4.0);
  EXPECT_DOUBLE_EQ(s.Channel("W")[15], 4.0 + 7.5);
  EXPECT_DOUBLE_EQ(s.time()[3], 0.03);
  EXPECT_NEAR(s.MedianPeriod(), 0.01, 1e-12);
}

// muparser evaluates "a, b" to b: a decimal comma made a channel a constant with exit 0.
TEST(Dataset, AListOfExpressionsIsRefusedWhereverItIsWritten) {
  TempDir dir;
  WriteFile(dir / "log.csv", HeaderLog());
  const auto error = [&](const std::string& channels) {
    WriteFile(dir / "m.yaml", Manifest(channels + "experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, "
                                                  "input: V, output: col3}\n"));
    try {
      const Dataset ds = LoadManifest(dir / "m.yaml");
      (void)LoadExperiment(ds, ds.experiments[0]);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_THAT(error("channels:\n  V: u * 0,0235\n"),
              ::testing::HasSubstr("channels.V: expression 'u * 0,0235' does not parse: a list of expressions (',' at "
                                   "character 6 outside parentheses), expected one expression (for a decimal comma, "
                                   "write a point)"));
  EXPECT_THAT(error("channels:\n  V: u * 1000, u\n"),
              ::testing::HasSubstr("channels.V: expression 'u * 1000, u' does not parse: a list of expressions"));
  EXPECT_THAT(error("channels:\n  V: (u * 1000, u)\n"),  // muparser's own check, inside parentheses
              ::testing::HasSubstr("channels.V: expression '(u * 1000, u)' does not parse"));
  EXPECT_EQ(error("channels:\n  V: min(u, 3) + max(u, col3, 2)\n"), "(no error)");
}

// A spreadsheet export: a UTF-8 byte-order mark before the header and CRLF line ends.
TEST(Dataset, ByteOrderMarkAndCrlfAreNotPartOfTheCells) {
  TempDir dir;
  std::string log = "\xEF\xBB\xBF";
  for (const char ch : HeaderLog()) log += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  WriteFile(dir / "log.csv", log);
  WriteFile(dir / "m.yaml", Manifest("experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y}\n"));
  const Dataset ds = LoadManifest(dir / "m.yaml");
  const TimeSeries s = LoadExperiment(ds, ds.experiments[0]);
  ASSERT_EQ(s.size(), 20u);
  EXPECT_DOUBLE_EQ(s.time()[3], 0.03);
  EXPECT_DOUBLE_EQ(s.Channel("y")[19], 9.5);
}

TEST(Dataset, HeaderlessLogWithNamedColumnsAndWindow) {
  TempDir dir;
  std::string log;
  for (int i = 0; i < 50; ++i) log += std::to_string(i * 0.1) + ";" + std::to_string(i) + "\n";
  WriteFile(dir / "log.txt", log);
  WriteFile(dir / "m.yaml", Manifest("read: {header: false, columns: [time, x], delimiter: ';', time: time}\n"
                                     "experiments:\n  - {kind: deadzone, motion: w, file: log.txt, input: x, output: col2, window: [1.0, 2.0]}\n"));
  const Dataset ds = LoadManifest(dir / "m.yaml");
  const TimeSeries s = LoadExperiment(ds, ds.experiments[0]);
  EXPECT_EQ(s.size(), 11u);
  EXPECT_DOUBLE_EQ(s.Channel("col2").front(), 10.0);
  EXPECT_DOUBLE_EQ(s.Channel("x").back(), 20.0);
}

TEST(Dataset, PerExperimentOverridesReplaceManifestChannels) {
  TempDir dir;
  WriteFile(dir / "log.csv", HeaderLog());
  WriteFile(dir / "m.yaml", Manifest("channels:\n  V: u * 2\n"
                                     "experiments:\n  - kind: wheel_step\n    motion: v\n    file: log.csv\n"
                                     "    channels: {V: u * 3}\n    input: V\n    output: y\n"));
  const Dataset ds = LoadManifest(dir / "m.yaml");
  const TimeSeries s = LoadExperiment(ds, ds.experiments[0]);
  EXPECT_DOUBLE_EQ(s.Channel("V")[0], 3.0);
}

TEST(Dataset, ManifestChannelsMissingColumnsAreSkippedUnlessNeeded) {
  TempDir dir;
  WriteFile(dir / "log.csv", HeaderLog());
  WriteFile(dir / "m.yaml", Manifest("channels:\n  P: pwm1 * 2\n"
                                     "experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y}\n"));
  const Dataset ds = LoadManifest(dir / "m.yaml");
  const TimeSeries s = LoadExperiment(ds, ds.experiments[0]);
  EXPECT_FALSE(s.HasChannel("P"));
  const std::string err = LoadError(dir, Manifest("channels:\n  P: pwm1 * 2\n"
                                                  "experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: P, output: y}\n"));
  EXPECT_THAT(err, HasSubstr("channels.P: needed by experiments[0].input"));
  EXPECT_THAT(err, HasSubstr("refers to 'pwm1'"));
}

TEST(Dataset, BodyVelocityInvertsEquations3And4) {
  // Wheel speeds of v = 0.5, vn = -0.2, w = 1.5 through eq. 3-4 with signs -1.
  const control::OmniKinematics kin(control::OmniKinematicsParams::Omni3(0.191367, 0.098566, -Eigen::Vector3d::Ones()));
  const auto phi = kin.WheelSpeeds({0.5, -0.2, 1.5});
  TempDir dir;
  std::string log = "t,a,b,c\n";
  for (int i = 0; i < 12; ++i) {
    log += std::to_string(i * 0.01) + "," + std::to_string(phi[0]) + "," + std::to_string(phi[1]) + "," + std::to_string(phi[2]) + "\n";
  }
  WriteFile(dir / "log.csv", log);
  WriteFile(dir / "m.yaml", Manifest(std::string(kRobot) + "body_velocity: [a, b, c]\n"
                                     "experiments:\n  - {kind: body_step, motion: v, file: log.csv, input: a, output: v}\n"));
  const Dataset ds = LoadManifest(dir / "m.yaml");
  const TimeSeries s = LoadExperiment(ds, ds.experiments[0]);
  EXPECT_NEAR(s.Channel("v")[5], 0.5, 1e-5);
  EXPECT_NEAR(s.Channel("vn")[5], -0.2, 1e-5);
  EXPECT_NEAR(s.Channel("w")[5], 1.5, 1e-5);
}

// ---- bad input: each case names file/line/column or key ---------------------------------

struct BadCase {
  const char* name;
  std::string log;
  std::string manifest;
  std::vector<std::string> expected;  // substrings of the message
};

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, ThrowsWithLocation) {
  const BadCase& c = GetParam();
  TempDir dir;
  if (!c.log.empty()) WriteFile(dir / "log.csv", c.log);
  const std::string err = LoadError(dir, c.manifest);
  ASSERT_FALSE(err.empty()) << c.name << ": no error";
  for (const auto& s : c.expected) EXPECT_THAT(err, HasSubstr(s)) << c.name;
}

const std::string kExp = "experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y}\n";

INSTANTIATE_TEST_SUITE_P(
    Cases, BadInput,
    ::testing::Values(
        BadCase{"missing_file", "", Manifest(kExp), {"m.yaml:4:", "experiments[0].file", "not found"}},
        BadCase{"home_tilde_file", HeaderLog(), Manifest("experiments:\n  - {kind: wheel_step, motion: v, file: ~/log.csv, input: u, output: y}\n"),
                {"m.yaml:4:", "experiments[0].file", "not found (a leading '~' is not expanded"}},
        BadCase{"unknown_top_key", HeaderLog(), Manifest("colours: red\n" + kExp), {"m.yaml:3:1", "colours", "unknown key"}},
        BadCase{"unknown_experiment_key", HeaderLog(),
                Manifest("experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y, speed: 3}\n"),
                {"experiments[0].speed", "unknown key"}},
        BadCase{"unknown_kind", HeaderLog(),
                Manifest("experiments:\n  - {kind: ramp, motion: v, file: log.csv, input: u, output: y}\n"),
                {"m.yaml:4:", "experiments[0].kind", "unknown kind 'ramp'"}},
        BadCase{"unknown_motion", HeaderLog(),
                Manifest("experiments:\n  - {kind: wheel_step, motion: diagonal, file: log.csv, input: u, output: y}\n"),
                {"experiments[0].motion", "expected v, vn or w"}},
        BadCase{"wrong_format", HeaderLog(), "format: omnitune-dataset/9\n" + kExp, {"m.yaml:1:", "format", "omnitune-dataset/1"}},
        BadCase{"missing_column", HeaderLog(),
                Manifest("experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: speed}\n"),
                {"experiments[0].output", "'speed'", "col1='t (s)'"}},
        BadCase{"channel_unknown_var", HeaderLog(),
                Manifest("experiments:\n  - kind: wheel_step\n    motion: v\n    file: log.csv\n    channels: {V: foo * 2}\n    input: V\n    output: y\n"),
                {"m.yaml:7:", "channels.V", "'foo'"}},
        BadCase{"expression_syntax", HeaderLog(),
                Manifest("channels:\n  V: u * (2 +\n" + kExp), {"m.yaml:4:", "channels.V", "does not parse"}},
        BadCase{"self_reference", HeaderLog(), Manifest("channels:\n  V: V + 1\n" + kExp), {"channels.V", "refers to itself", "V -> V"}},
        BadCase{"cycle", HeaderLog(), Manifest("channels:\n  A: B + 1\n  B: A * 2\n" + kExp), {"refers to itself", "A -> B -> A"}},
        BadCase{"non_numeric_cell", "t,u,y\n0,1,2\n0.01,abc,3\n", Manifest(kExp), {"log.csv:3:2", "non-numeric cell 'abc'", "column 2 ('u')"}},
        BadCase{"empty_cell", "t,u,y\n0,1,2\n0.01,,3\n", Manifest(kExp), {"log.csv:3:2", "empty cell"}},
        BadCase{"ragged_row", "t,u,y\n0,1,2\n0.01,1\n", Manifest(kExp), {"log.csv:3", "ragged row", "2 fields, expected 3"}},
        BadCase{"nan_value", "t,u,y\n0,1,2\n0.01,nan,3\n", Manifest(kExp), {"log.csv:3:2", "not finite"}},
        BadCase{"inf_value", "t,u,y\n0,1,2\n0.01,1,inf\n", Manifest(kExp), {"log.csv:3:3", "not finite"}},
        BadCase{"time_backwards", "t,u,y\n0,1,2\n0.02,1,2\n0.01,1,2\n", Manifest(kExp), {"log.csv:4:1", "not strictly increasing"}},
        BadCase{"time_repeated", "t,u,y\n0,1,2\n0.01,1,2\n0.01,1,2\n", Manifest(kExp), {"log.csv:4:1", "not strictly increasing"}},
        BadCase{"too_few_samples", "t,u,y\n0,1,2\n0.01,1,2\n0.02,1,2\n", Manifest(kExp), {"only 3 samples", "at least 10"}},
        BadCase{"window_outside", HeaderLog(),
                Manifest("experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y, window: [0.1, 5.0]}\n"),
                {"experiments[0].window", "outside the log's time span"}},
        BadCase{"missing_time_column", HeaderLog(), Manifest("read: {time: time}\n" + kExp), {"read.time", "'time' not found"}},
        BadCase{"body_velocity_without_robot", HeaderLog(), Manifest("body_velocity: [u, y, t]\n" + kExp), {"body_velocity", "robot"}},
        BadCase{"bad_robot", HeaderLog(),
                Manifest("robot: {kinematics: omni3, wheel_distance: -1, wheel_diameter: 0.1}\n" + kExp),
                {"robot", "distance", "> 0"}},
        BadCase{"header_row_in_headerless_log", HeaderLog(), Manifest("read: {header: false}\n" + kExp), {"header row"}},
        BadCase{"yaml_syntax", HeaderLog(), Manifest("experiments: [\n"), {"m.yaml:", "YAML syntax error"}}),
    [](const ::testing::TestParamInfo<BadCase>& p) { return std::string(p.param.name); });

// ---- the real logs of the 5DPO robot (skipped when absent) --------------------------------

constexpr char kBodyColumns[] =
    "[t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]";

TEST(RealLogs, MotorStepLogWithHeaderLoads) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  TempDir dir;
  WriteFile(dir / "m.yaml",
            Manifest(std::string(kRobot) + "channels:\n  V1: pwm1 * vbatt / 1023\n  w1: o1 * 2 * _pi / 12288 / 0.01\n"
                     "experiments:\n  - {kind: wheel_step, motion: w, file: '" +
                     (real / "motors-step" / "run-1_pwm_w(1)_raw.csv").string() + "', input: V1, output: w1}\n"));
  const Dataset ds = LoadManifest(dir / "m.yaml");
  const TimeSeries s = LoadExperiment(ds, ds.experiments[0]);
  EXPECT_GT(s.size(), 3000u);
  // Our wheel speed from raw ticks agrees with the logged wWh1 (rad/s) column.
  const auto& mine = s.Channel("w1");
  const auto& theirs = s.Channel("wWh1 (rad/s)");
  double worst = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) worst = std::max(worst, std::abs(mine[i] - theirs[i]));
  EXPECT_LT(worst, 0.01);
}

class RealBodyStep : public ::testing::TestWithParam<std::pair<const char*, const char*>> {};

TEST_P(RealBodyStep, BodyVelocityFollowsTheReference) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  const auto [file, motion] = GetParam();
  TempDir dir;
  const std::string ref = std::string(motion) + "_ref";
  WriteFile(dir / "m.yaml",
            Manifest(std::string(kRobot) + "read: {header: false, columns: " + kBodyColumns + "}\n" +
                     "channels:\n  w1: enc1 * 2 * _pi / 12288 / 0.01\n  w2: enc2 * 2 * _pi / 12288 / 0.01\n"
                     "  w3: enc3 * 2 * _pi / 12288 / 0.01\nbody_velocity: [w1, w2, w3]\n"
                     "experiments:\n  - {kind: body_step, motion: " + motion + ", file: '" +
                     (real / "body-step" / file).string() + "', input: " + ref + ", output: " + motion + "}\n"));
  const Dataset ds = LoadManifest(dir / "m.yaml");
  const TimeSeries s = LoadExperiment(ds, ds.experiments[0]);
  const auto& r = s.Channel(ref);
  const auto& y = s.Channel(motion);
  // Where the reference is held at a large value, the median measured velocity has its sign
  // and size (the raw encoder doubles some samples, so the median, not the mean).
  std::vector<double> ratio;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (std::abs(r[i]) > 0.3) ratio.push_back(y[i] / r[i]);
  }
  ASSERT_GT(ratio.size(), 100u);
  std::nth_element(ratio.begin(), ratio.begin() + static_cast<std::ptrdiff_t>(ratio.size() / 2), ratio.end());
  const double median = ratio[ratio.size() / 2];
  EXPECT_GT(median, 0.8) << file;
  EXPECT_LT(median, 1.3) << file;
}

INSTANTIATE_TEST_SUITE_P(Files, RealBodyStep,
                         ::testing::Values(std::make_pair("v_1.csv", "v"), std::make_pair("vn.csv", "vn"),
                                           std::make_pair("w_1.csv", "w")),
                         [](const auto& p) { return std::string(p.param.second); });

TEST(RealLogs, DeadZoneStaircaseHeaderlessLoads) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  TempDir dir;
  WriteFile(dir / "m.yaml",
            Manifest(std::string("read: {header: false, columns: ") + kBodyColumns + "}\n" +
                     "channels:\n  V1: pwm1 * vbatt / 1023\n  w1: enc1 * 2 * _pi / 12288 / 0.01\n"
                     "experiments:\n  - {kind: deadzone, motion: v, file: '" +
                     (real / "deadzone-rubber" / "deadzone_floor-rubber_v_1.txt").string() + "', input: V1, output: w1}\n"));
  const Dataset ds = LoadManifest(dir / "m.yaml");
  const TimeSeries s = LoadExperiment(ds, ds.experiments[0]);
  const auto& v = s.Channel("V1");
  EXPECT_GT(*std::max_element(v.begin(), v.end()), 2.0);  // a staircase of several volts
}

}  // namespace
}  // namespace omnitune::ident
