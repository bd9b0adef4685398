// The runtime file (omnitune-runtime/1): writers and the Eigen-only loader of omnitune::control,
// the one mapping to controller parameters, and the loader's error messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <regex>
#include <stdexcept>
#include <string>

#include "omnitune/control/kinematics.h"
#include "omnitune/control/runtime_config.h"
#include "omnitune/control/runtime_file.h"

namespace omnitune::control {
namespace {

RuntimeConfig PaperConfig() {
  RuntimeConfig c;
  c.robot.wheel_angles_deg = {-60.0, 60.0, 180.0};
  c.robot.wheel_distance = {0.191367, 0.191367, 0.191367};
  c.robot.wheel_diameter = {0.098566, 0.098566, 0.098566};
  c.robot.wheel_signs = {-1.0, -1.0, -1.0};
  c.wheel_pi.K = 2.737442, c.wheel_pi.tau = 0.208736, c.wheel_pi.L = 5e-05, c.wheel_pi.tau_cl = 0.139157;
  c.wheel_pi.Kc = 0.5479568, c.wheel_pi.Ti = 0.208736, c.dead_zone.V0 = 1.3030, c.dead_zone.Vd = 0.5212;
  c.pose.axes[0] = {1.0, 0.1212, 5.4176, 0.0745};
  c.pose.axes[1] = {1.0, 0.1057, 4.7225, 0.0473};
  c.pose.axes[2] = {1.0, 0.0908, 4.0598, 0.0128};
  c.feedforward.window_sizes = {{0.5, 5}, {0.75, 8}, {1.0, 10}};
  return c;
}

// Every non-default setting, to see each one survive a round trip.
RuntimeConfig Unusual() {
  RuntimeConfig c = PaperConfig();
  c.feedforward.mode = FeedForwardMode::kPaper;
  c.settings.anti_windup = AntiWindup::kBackCalculation;
  c.settings.back_calculation_gain = 3.25;
  c.settings.reset_on_zero_reference = false;
  c.settings.derivative_filter_tau = 0.015;
  c.settings.frame_rotation_term = false;
  c.settings.paper_acceleration_scale = PaperAccelerationScale::kTimeScale;
  c.settings.trajectory_dt = 0.02;
  c.settings.window_min = 4;
  c.settings.window_max = 40;
  c.robot.wheel_angles_deg = {-60.000000000000007, 60.1, 180.0};
  c.wheel_pi.Kc = 1.0 / 3.0;
  c.pose.axes[0].K = 0.937;
  return c;
}

// Bitwise equality of the whole aggregate (the JSON writer prints every field exactly).
void ExpectSame(const RuntimeConfig& a, const RuntimeConfig& b) { EXPECT_EQ(WriteRuntimeJson(a), WriteRuntimeJson(b)); }

std::string Message(const std::string& text, const std::string& name, const LoadOptions& o = {}) {
  try {
    (void)ParseRuntimeConfig(text, name, o);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(RuntimeFile, EveryFormatRoundTripsBitForBit) {
  for (const RuntimeConfig& c : {PaperConfig(), Unusual()}) {
    WriteOptions o;
    o.tool_version = "0.1.0";
    o.source = "dir/controller.yaml";
    o.notes = {"a note"};
    ExpectSame(ParseRuntimeConfig(WriteRuntimeRos2(c, o), "a.yaml"), c);
    ExpectSame(ParseRuntimeConfig(WriteRuntimeRos1(c, o), "a.yaml"), c);
    o.ros1_namespace = "";
    ExpectSame(ParseRuntimeConfig(WriteRuntimeRos1(c, o), "a.yaml"), c);
    ExpectSame(ParseRuntimeConfig(WriteRuntimeJson(c, o), "a.json"), c);
    ExpectSame(ParseRuntimeConfig(WriteRuntimeHeader(c, o), "a.h"), c);
    o.header_prefix = "robot7";
    LoadOptions lo;
    lo.header_prefix = "robot7";
    ExpectSame(ParseRuntimeConfig(WriteRuntimeHeader(c, o), "a.h", lo), c);
    o.ros2_node = "/**";
    ExpectSame(ParseRuntimeConfig(WriteRuntimeRos2(c, o), "a.yaml"), c);
    o.ros2_node = "/base/omni_controller";
    ExpectSame(ParseRuntimeConfig(WriteRuntimeRos2(c, o), "a.yaml"), c);
  }
}

// A mecanum robot: the wheels' positions (derived from the half sizes) and the roller angles
// are written; read back, the layout is mecanum again with the same half sizes and map.
TEST(RuntimeFile, MecanumRoundTrips) {
  RuntimeConfig c = PaperConfig();
  c.robot.SetMecanum(0.235, 0.15, MecanumRollers(45.0), std::vector<double>(4, 0.1), std::vector<double>(4, 1.0));
  for (const std::string& text : {WriteRuntimeRos2(c), WriteRuntimeJson(c), WriteRuntimeHeader(c)}) {
    const RuntimeConfig back = ParseRuntimeConfig(text, text.front() == '{' ? "a.json" : text.front() == '/' ? "a.h" : "a.yaml");
    EXPECT_EQ(back.robot.kinematics, "mecanum");
    EXPECT_NEAR(back.robot.half_length, 0.235, 1e-15);
    EXPECT_NEAR(back.robot.half_width, 0.15, 1e-15);
    EXPECT_EQ(back.robot.roller_angles_deg, c.robot.roller_angles_deg);
    const OmniKinematics a(c.robot.KinematicsParams()), b(back.robot.KinematicsParams());
    EXPECT_TRUE(a.jacobian().isApprox(b.jacobian(), 1e-14));
  }
  // The positions must be a mecanum rectangle, and a roller angle of 90 deg is singular.
  const std::string yaml = WriteRuntimeRos2(c);
  EXPECT_NE(Message(Replace(yaml, "roller_angles_deg: [45.0, -45.0, -45.0, 45.0]", "roller_angles_deg: [45.0, -45.0, 90.0, 45.0]"),
                    "a.yaml")
                .find("robot.roller_angles_deg[2]: found 90 deg"),
            std::string::npos)
      << yaml;
  // An omni robot writes no roller angles (its file is as before).
  EXPECT_EQ(WriteRuntimeRos2(PaperConfig()).find("roller_angles"), std::string::npos);
}

TEST(RuntimeFile, EmptyWindowTableRoundTrips) {
  RuntimeConfig c = PaperConfig();
  c.feedforward.window_sizes.clear();
  ExpectSame(ParseRuntimeConfig(WriteRuntimeHeader(c), "a.h"), c);
  ExpectSame(ParseRuntimeConfig(WriteRuntimeRos2(c), "a.yaml"), c);
  ExpectSame(ParseRuntimeConfig(WriteRuntimeJson(c), "a.json"), c);
}

TEST(RuntimeFile, NumbersHaveADecimalPointAndYaml11ReadsThemAsFloats) {
  EXPECT_EQ(FormatRuntimeDouble(5e-05), "5.0e-05");
  EXPECT_EQ(FormatRuntimeDouble(24.0), "24.0");
  EXPECT_EQ(FormatRuntimeDouble(1e20), "1.0e+20");
  EXPECT_EQ(FormatRuntimeDouble(-0.5), "-0.5");
  EXPECT_EQ(FormatRuntimeDouble(1.0 / 3.0), "0.3333333333333333");
  // YAML 1.1's float (and int) patterns: anything else in a ROS 1 file would become a string.
  const std::regex yaml11_float(R"([-+]?([0-9][0-9_]*)?\.[0-9.]*([eE][-+][0-9]+)?)");
  const std::regex yaml11_int(R"([-+]?(0|[1-9][0-9_]*))");
  const std::regex number_like(R"([-+]?[0-9.][0-9.eE+-]*)");
  const std::string text = WriteRuntimeRos1(Unusual());
  int floats = 0;
  const std::regex value(R"((: |\[|, )([-+0-9.][^,\]\s]*))");
  for (std::sregex_iterator it(text.begin(), text.end(), value), end; it != end; ++it) {
    const std::string v = (*it)[2];
    if (!std::regex_match(v, number_like)) continue;
    EXPECT_TRUE(std::regex_match(v, yaml11_float) || std::regex_match(v, yaml11_int)) << v;
    floats += std::regex_match(v, yaml11_float) ? 1 : 0;
  }
  EXPECT_GT(floats, 40);
  EXPECT_NE(text.find("L: 5.0e-05"), std::string::npos) << text;
}

TEST(RuntimeFile, HeaderEnumsAreTheLibraryValues) {
  const std::string h = WriteRuntimeHeader(PaperConfig());
  EXPECT_NE(h.find("#define OMNITUNE_FEEDFORWARD_MODE_FULL " + std::to_string(static_cast<int>(FeedForwardMode::kFull))),
            std::string::npos);
  EXPECT_NE(h.find("#define OMNITUNE_FEEDFORWARD_MODE_NONE " + std::to_string(static_cast<int>(FeedForwardMode::kNone))),
            std::string::npos);
  EXPECT_NE(h.find("omnitune_feedforward_mode = OMNITUNE_FEEDFORWARD_MODE_FULL;"), std::string::npos) << h;
  EXPECT_NE(h.find("omnitune_wheel_pi_anti_windup = OMNITUNE_WHEEL_PI_ANTI_WINDUP_CONDITIONAL;"), std::string::npos);
  // A header whose enum constants disagree with the library is refused, naming the constant.
  const std::string bad = Replace(h, "#define OMNITUNE_FEEDFORWARD_MODE_FULL 0", "#define OMNITUNE_FEEDFORWARD_MODE_FULL 2");
  EXPECT_NE(Message(bad, "c.h").find("OMNITUNE_FEEDFORWARD_MODE_FULL: found 2, expected 0"), std::string::npos)
      << Message(bad, "c.h");
}

TEST(RuntimeFile, ParametersMapToTheControllers) {
  const RuntimeConfig c = Unusual();
  const WheelPiParams pi = WheelPiParamsFrom(c);
  EXPECT_EQ(pi.Kc, c.wheel_pi.Kc);
  EXPECT_EQ(pi.anti_windup, AntiWindup::kBackCalculation);
  EXPECT_EQ(pi.back_calculation_gain, 3.25);
  EXPECT_FALSE(pi.reset_on_zero_reference);
  EXPECT_EQ(pi.dead_zone.V0, 1.3030);
  const PoseControllerParams pose = PoseParamsFrom(c, 12);
  EXPECT_EQ(pose.feedforward, FeedForwardMode::kPaper);
  EXPECT_EQ(pose.window, 12);
  EXPECT_EQ(pose.derivative_filter_tau, 0.015);
  EXPECT_FALSE(pose.frame_rotation_term);
  EXPECT_EQ(pose.paper_acceleration_scale, PaperAccelerationScale::kTimeScale);
  EXPECT_EQ(pose.v.K, 0.937);
  EXPECT_EQ(PoseParamsFrom(c, 12, FeedForwardMode::kNone).feedforward, FeedForwardMode::kNone);
  EXPECT_EQ(pose.kinematics.wheels.size(), 3u);
  EXPECT_DOUBLE_EQ(pose.kinematics.wheels[1].mount_angle, 60.1 * 3.14159265358979323846 / 180.0);
}

TEST(RuntimeFile, WindowRuleUsesTheTableThenTheFormulaWithinTheLimits) {
  RuntimeConfig c = PaperConfig();
  EXPECT_EQ(WindowForSpeed(c, 0.75), 8);                 // table
  EXPECT_EQ(WindowForSpeed(c, 0.6), 6);                  // 0.40 * 0.6 / 0.04 = 6
  EXPECT_EQ(WindowForSpeed(c, 0.05), kMinWindow);        // 0.5 -> 3
  EXPECT_EQ(WindowForSpeed(c, 20.0), kMaxWindow);        // 200 -> 64
  c.settings.window_min = 5;
  c.settings.window_max = 9;
  EXPECT_EQ(WindowForSpeed(c, 1.0), 9);  // the table entry 10 is clamped too
  EXPECT_EQ(WindowForSpeed(c, 0.1), 5);
  EXPECT_THROW((void)WindowForSpeed(c, 0.0), std::invalid_argument);
  EXPECT_THROW((void)PoseParamsFrom(c, 65), std::invalid_argument);
}

TEST(RuntimeFile, CheckNamesTheKey) {
  RuntimeConfig c = PaperConfig();
  c.feedforward.window_sizes[2].M = 100;
  ASSERT_TRUE(c.Check());
  EXPECT_EQ(c.Check()->key, "feedforward.window_M[2]");
  EXPECT_EQ(c.Check()->what, "found 100, expected an integer in [3, 64]");
  c = PaperConfig();
  c.dead_zone.Vd = 2.0;
  EXPECT_EQ(c.Check()->key, "dead_zone.Vd");
  c = PaperConfig();
  c.robot.wheel_signs.pop_back();
  EXPECT_EQ(c.Check()->key, "robot.wheel_signs");
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  EXPECT_THROW((void)WriteRuntimeRos2(c), std::invalid_argument);
}

TEST(RuntimeFile, BadNamesAreRefused) {
  WriteOptions o;
  for (const char* node : {"bad name", "a//b", "trailing/", "", "1abc", "/*x"}) {
    o.ros2_node = node;
    EXPECT_THROW((void)WriteRuntimeRos2(PaperConfig(), o), std::invalid_argument) << node;
  }
  o = {};
  o.ros1_namespace = "/**";
  EXPECT_THROW((void)WriteRuntimeRos1(PaperConfig(), o), std::invalid_argument);
  o = {};
  o.header_prefix = "my-robot";
  EXPECT_THROW((void)WriteRuntimeHeader(PaperConfig(), o), std::invalid_argument);
}

// Bad input: every message names the file, the line and column (when there is one), the key and
// what was expected.
TEST(RuntimeFile, YamlErrorsAreLocated) {
  const std::string good = WriteRuntimeRos1(PaperConfig());
  const auto line_of = [&](const std::string& what) {
    const std::size_t at = good.find(what);
    return std::to_string(1 + std::count(good.begin(), good.begin() + static_cast<long>(at), '\n'));
  };
  const std::string kc = line_of("    Kc: 0.5479568");
  EXPECT_EQ(Message(Replace(good, "Kc: 0.5479568", "Kc: '5.0e-01'"), "p.yaml"),
            "p.yaml:" + kc + ":9: wheel_pi.Kc: found the string '5.0e-01', expected a finite number");
  EXPECT_EQ(Message(Replace(good, "    Kc: 0.5479568", "    Kcc: 0.5479568"), "p.yaml"),
            "p.yaml:" + kc + ":10: wheel_pi.Kcc: unknown key, expected an omnitune-runtime/1 key (docs/control.md)");
  EXPECT_EQ(Message(Replace(good, "    Kc: 0.5479568\n", ""), "p.yaml"), "p.yaml: wheel_pi.Kc: missing");
  EXPECT_EQ(Message(Replace(good, "window_M: [5, 8, 10]", "window_M: [5, 8, 100]"), "p.yaml"),
            "p.yaml:" + line_of("    window_M:") + ":22: feedforward.window_M[2]: found 100, expected an integer in [3, 64]");
  EXPECT_EQ(Message(Replace(good, "window_M: [5, 8, 10]", "window_M: [5, 8.5, 10]"), "p.yaml"),
            "p.yaml:" + line_of("    window_M:") + ":19: feedforward.window_M[1]: found '8.5', expected an integer");
  EXPECT_EQ(Message(Replace(good, "mode: full", "mode: fast"), "p.yaml"),
            "p.yaml:" + line_of("mode: full") + ":11: feedforward.mode: found 'fast', expected one of full, velocity, "
            "none, paper");
  EXPECT_EQ(Message(Replace(good, "reset_on_zero_reference: true", "reset_on_zero_reference: maybe"), "p.yaml"),
            "p.yaml:" + line_of("reset_on_zero_reference") + ":30: wheel_pi.reset_on_zero_reference: found 'maybe', "
            "expected true or false");
  EXPECT_NE(Message(Replace(good, "    Kc: 0.5479568", "\tKc: 0.5479568"), "p.yaml").find("found a tab"),
            std::string::npos);
  EXPECT_NE(Message(Replace(good, "    Ti:", "      Ti:"), "p.yaml").find(":" + line_of("    Ti:") + ":7: "),
            std::string::npos)
      << Message(Replace(good, "    Ti:", "      Ti:"), "p.yaml");
  EXPECT_NE(Message(Replace(good, "ff_velocity_gain: 1.0", "ff_velocity_gain: 1.5"), "p.yaml")
                .find("pose.v.ff_velocity_gain: found 1.5, expected 1.0 (1 / K of the axis)"),
            std::string::npos);
  EXPECT_NE(Message(Replace(good, "Vd: 0.5212", "Vd: 2.5"), "p.yaml").find("dead_zone.Vd: found 2.5, expected 0 <= Vd"),
            std::string::npos);
  EXPECT_EQ(Message("a: 1\n", "p.yaml"), "p.yaml: wheel_pi: missing (no omnitune runtime parameters in the file)");
  EXPECT_NE(Message(good + "other:\n  wheel_pi:\n    Kc: 1.0\n", "p.yaml").find("several parameter trees"),
            std::string::npos);
  EXPECT_NE(Message(Replace(good, "wheel_signs: [-1.0, -1.0, -1.0]", "wheel_signs:\n    - -1.0"), "p.yaml")
                .find("found a block list item"),
            std::string::npos);
}

TEST(RuntimeFile, JsonAndHeaderErrorsAreLocated) {
  const std::string json = WriteRuntimeJson(PaperConfig());
  EXPECT_NE(Message(Replace(json, "\"Kc\": 0.5479568", "\"Kc\": \"0.5\""), "p.json")
                .find("p.json:16:11: wheel_pi.Kc: found the string '0.5', expected a finite number"),
            std::string::npos)
      << Message(Replace(json, "\"Kc\": 0.5479568", "\"Kc\": \"0.5\""), "p.json") << json;
  EXPECT_NE(Message(Replace(json, "\"Kc\": 0.5479568,", "\"Kc\": 0.5479568"), "p.json")
                .find("p.json:17:5: wheel_pi.Kc: expected ',' or '}' after the value"),
            std::string::npos)
      << Message(Replace(json, "\"Kc\": 0.5479568,", "\"Kc\": 0.5479568"), "p.json");
  EXPECT_NE(Message(json.substr(0, json.size() / 2), "p.json").find("p.json:"), std::string::npos);

  const std::string h = WriteRuntimeHeader(PaperConfig());
  EXPECT_NE(Message(Replace(h, "omnitune_wheel_pi_Kc =", "omnitune_wheel_pi_Kcc ="), "c.h")
                .find("omnitune_wheel_pi_Kcc: unknown constant"),
            std::string::npos);
  EXPECT_NE(Message(Replace(h, "omnitune_pose_v_Kc = 5.4176;", "omnitune_pose_v_Kc = 5.4176"), "c.h").find("c.h:"),
            std::string::npos);
  EXPECT_NE(Message(Replace(h, "omnitune_num_wheels = 3", "omnitune_num_wheels = 4"), "c.h")
                .find("robot.num_wheels: found 4, expected 3"),
            std::string::npos);
  LoadOptions other;
  other.header_prefix = "robot7";
  EXPECT_NE(Message(h, "c.h", other).find("expected a constant 'ROBOT7_CONST double|int|char robot7_<name>"), std::string::npos)
      << Message(h, "c.h", other);
}

TEST(RuntimeFile, LoadingAFileThatIsNotThereNamesIt) {
  EXPECT_THROW((void)LoadRuntimeConfig("/nonexistent/omni.yaml"), std::invalid_argument);
}

}  // namespace
// The seeds of the runtime-file fuzz target load: the first byte picks the form, the rest is
// what `omnitune export` wrote for the bundled dataset.
TEST(RuntimeFile, FuzzSeedsLoad) {
  const std::string corpus = std::string(OMNITUNE_SOURCE_DIR) + "/tests/fuzz/corpus/runtime/";
  const RuntimeFileFormat formats[] = {RuntimeFileFormat::kAuto, RuntimeFileFormat::kYaml, RuntimeFileFormat::kJson,
                                       RuntimeFileFormat::kHeader};
  for (const char* name : {"ros2", "ros1", "json", "header"}) {
    SCOPED_TRACE(name);
    std::ifstream in(corpus + name, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(text.size(), 1u);
    LoadOptions options;
    options.format = formats[static_cast<unsigned char>(text[0]) % 4];
    const RuntimeConfig c = ParseRuntimeConfig(text.substr(1), name, options);
    EXPECT_EQ(c.robot.size(), 3u);
  }
}

}  // namespace omnitune::control
