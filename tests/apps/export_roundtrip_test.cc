// `omnitune export` into every format, loaded back by omnitune::control's own loader, replayed
// tick by tick against a closed-loop run recorded with the in-process controllers that
// `validate` builds: the outputs must be bit-identical. Plus export's own checks.
#pragma GCC diagnostic ignored "-Wnull-dereference"  // GCC 12 false positive in <streambuf>, see export_cli_test
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <array>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "omnitune/control/runtime_file.h"
#include "omnitune/plant/robot.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/trajectory/reference.h"
#include "omnitune/evaluation/validation.h"
#include "testing/cli_expect.h"
#include "testing/test_util.h"
#include "tuning/paper_controller.h"

namespace omnitune::testing {
namespace {

bool Same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct ExportRoundTrip : PaperControllerTest {};

// One closed-loop run recorded at the wheel rate: what each controller saw and what it output.
struct Recording {
  std::vector<evaluation::TraceSample> pose;  // measured pose in, body command out (validate's trace)
  std::vector<std::array<double, 2>> wheel_in;  // reference, measured
  std::vector<control::WheelPiCommand> wheel_out;
  double speed = 0.75;
  trajectory::ReferenceShape shape = trajectory::ReferenceShape::kSquareVaryingHeading;
};

Recording Record(const tuning::ControllerConfig& c) {
  Recording rec;
  evaluation::ValidationCase run;
  run.shape = rec.shape;
  run.speed = rec.speed;
  run.feedforward = control::FeedForwardMode::kFull;
  evaluation::ValidationOptions options;
  options.plant = plant::PlantKind::kIdeal;  // the ideal plant: fast and deterministic
  options.keep_trace = true;
  const evaluation::ValidationResult v = evaluation::RunValidation(c, plant::Default5dpoRobot(), run, options);
  EXPECT_TRUE(v.completed);
  rec.pose = v.trace;
  // The wheel PI in closed loop with a first-order wheel (K = 2.74 rad/s/V, tau = 0.21 s),
  // tracking the wheel-speed references of the recorded pose commands.
  control::WheelPi pi(evaluation::WheelPiParamsFrom(c));
  const control::OmniKinematics kin(control::KinematicsParamsFrom(tuning::RuntimeConfigFrom(c)));
  double w = 0.0;
  for (const evaluation::TraceSample& s : rec.pose) {
    const double ref = kin.WheelSpeeds(s.command)[0] * 15.0;  // scaled up so saturation and windup occur
    for (int k = 0; k < 4; ++k) {
      const control::WheelPiCommand u = pi.Update(ref, w);
      rec.wheel_in.push_back({ref, w});
      rec.wheel_out.push_back(u);
      w += 0.01 / 0.2087 * (2.7374 * u.voltage - w);
    }
  }
  return rec;
}

void Replay(const Recording& rec, const control::RuntimeConfig& rc, const std::string& what) {
  SCOPED_TRACE(what);
  control::PoseController pose(control::PoseParamsFrom(rc, control::WindowForSpeed(rc, rec.speed)));
  control::Trajectory trajectory;
  trajectory.dt = rc.settings.trajectory_dt;
  trajectory.poses = trajectory::GenerateReferenceTrajectory(rec.shape);
  pose.Start(trajectory, 0.0, rec.speed);
  std::size_t mismatches = 0;
  for (const evaluation::TraceSample& s : rec.pose) {
    const control::PoseControlCommand cmd = pose.Update(s.robot, s.t);
    const bool same = Same(cmd.body.v, s.command.v) && Same(cmd.body.vn, s.command.vn) && Same(cmd.body.w, s.command.w) &&
                      Same(cmd.reference.x, s.reference.x) && Same(cmd.reference.y, s.reference.y) &&
                      Same(cmd.reference.theta, s.reference.theta);
    if (!same) ++mismatches;
  }
  EXPECT_EQ(mismatches, 0u) << "of " << rec.pose.size() << " pose ticks";
  control::WheelPi pi(control::WheelPiParamsFrom(rc));
  std::size_t wheel_mismatches = 0, saturated = 0;
  for (std::size_t k = 0; k < rec.wheel_in.size(); ++k) {
    const control::WheelPiCommand u = pi.Update(rec.wheel_in[k][0], rec.wheel_in[k][1]);
    const bool same = Same(u.voltage, rec.wheel_out[k].voltage) && u.saturated == rec.wheel_out[k].saturated &&
                      u.in_dead_band == rec.wheel_out[k].in_dead_band;
    if (!same) ++wheel_mismatches;
    if (u.saturated) ++saturated;
  }
  EXPECT_EQ(wheel_mismatches, 0u) << "of " << rec.wheel_in.size() << " wheel ticks";
  EXPECT_GT(saturated, 0u);  // the anti-windup path is exercised
}

TEST_F(ExportRoundTrip, EveryFormatReplaysTheRecordedRunBitForBit) {
  // Non-default runtime settings and a tiny dead time (5e-05 s, the number YAML 1.1 used to
  // read as a string) so that every setting has to travel through the file.
  Edit("L: 0.0,", "L: 5.0e-05,");
  Edit("runtime: {anti_windup: conditional, back_calculation_gain: 0.0",
       "runtime: {anti_windup: back_calculation, back_calculation_gain: 2.5");
  Edit("reset_on_zero_reference: true, derivative_filter_tau: 0.0,", "reset_on_zero_reference: false, derivative_filter_tau: 0.012,");
  const tuning::ControllerConfig c = tuning::ReadControllerConfig(controller);
  ASSERT_EQ(c.settings.anti_windup, control::AntiWindup::kBackCalculation);
  ASSERT_EQ(c.wheel_pi.L, 5e-05);
  const Recording rec = Record(c);
  ASSERT_GT(rec.pose.size(), 100u);
  for (const auto& [format, file] : {std::pair{"ros2", "p2.yaml"}, {"ros1", "p1.yaml"}, {"header", "omni.h"},
                                     {"json", "omni.json"}}) {
    const std::string path = dir / file;
    const CliResult r = Export(std::string("--format ") + format + " -o '" + path + "'");
    ASSERT_EQ(r.code, 0) << r.err;
    const control::RuntimeConfig loaded = control::LoadRuntimeConfig(path);
    EXPECT_EQ(loaded.wheel_pi.L, 5e-05) << format;
    EXPECT_EQ(loaded.settings.derivative_filter_tau, 0.012) << format;
    EXPECT_EQ(control::WriteRuntimeJson(loaded), control::WriteRuntimeJson(tuning::RuntimeConfigFrom(c))) << format;
    Replay(rec, loaded, format);
    // Each file records the tool version and its source.
    const std::string text = ReadFile(path);
    EXPECT_TRUE(Has(text, OMNITUNE_VERSION)) << format;
    EXPECT_TRUE(Has(text, controller)) << format;
  }
  // A node name and namespace variant of the ROS files load the same.
  ASSERT_EQ(Export("--format ros2 --node '/**' -o '" + dir / "any.yaml" + "'").code, 0);
  Replay(rec, control::LoadRuntimeConfig(dir / "any.yaml"), "ros2 /**");
  ASSERT_EQ(Export("--format ros2 --node /omni_controller -o '" + dir / "abs.yaml" + "'").code, 0);
  ASSERT_EQ(Export("--format ros1 --namespace '' -o '" + dir / "top.yaml" + "'").code, 0);
  Replay(rec, control::LoadRuntimeConfig(dir / "top.yaml"), "ros1 top level");
}

TEST_F(ExportRoundTrip, HeaderEnumsMatchTheLibraryAtCompileTime) {
  const std::string header = dir / "omni_config.h";
  ASSERT_EQ(Export("--format header -o '" + header + "'").code, 0);
  if (std::system("command -v c++ >/dev/null 2>&1") != 0) GTEST_SKIP() << "no C++ compiler on PATH";
  WriteFile(dir / "check.cc",
            "#include \"omni_config.h\"\n"
            "#include \"omnitune/control/pose_controller.h\"\n"
            "#include \"omnitune/control/wheel_pi.h\"\n"
            "namespace oc = omnitune::control;\n"
            "static_assert(OMNITUNE_FEEDFORWARD_MODE_FULL == static_cast<int>(oc::FeedForwardMode::kFull), \"full\");\n"
            "static_assert(OMNITUNE_FEEDFORWARD_MODE_VELOCITY == static_cast<int>(oc::FeedForwardMode::kVelocity), \"v\");\n"
            "static_assert(OMNITUNE_FEEDFORWARD_MODE_NONE == static_cast<int>(oc::FeedForwardMode::kNone), \"none\");\n"
            "static_assert(OMNITUNE_FEEDFORWARD_MODE_PAPER == static_cast<int>(oc::FeedForwardMode::kPaper), \"paper\");\n"
            "static_assert(OMNITUNE_WHEEL_PI_ANTI_WINDUP_CONDITIONAL == static_cast<int>(oc::AntiWindup::kConditional), \"\");\n"
            "static_assert(OMNITUNE_WHEEL_PI_ANTI_WINDUP_BACK_CALCULATION == "
            "static_cast<int>(oc::AntiWindup::kBackCalculation), \"\");\n"
            "static_assert(OMNITUNE_POSE_PAPER_ACCELERATION_SCALE_KT_SQUARED_OVER_25 == "
            "static_cast<int>(oc::PaperAccelerationScale::kTimeScaleSquaredOver25), \"\");\n"
            "static_assert(OMNITUNE_POSE_PAPER_ACCELERATION_SCALE_KT == "
            "static_cast<int>(oc::PaperAccelerationScale::kTimeScale), \"\");\n"
            // The configured mode is the library's kFull (the issue: the old header's 'full' was kNone).
            "static_assert(static_cast<oc::FeedForwardMode>(omnitune_feedforward_mode) == oc::FeedForwardMode::kFull, \"\");\n"
            "static_assert(omnitune_feedforward_window_max == oc::kMaxWindow, \"\");\n"
            "int main() { return 0; }\n");
  const std::string d = "'" + dir.path().string() + "'";
  const std::string cmd = "c++ -std=c++17 -Wall -Werror -fsyntax-only -I" + d + " -I'" + SourceDir() +
                          "/control/include' -isystem '" OMNITUNE_EIGEN_INCLUDE "' " + d + "/check.cc";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

TEST_F(ExportRoundTrip, WindowOutOfRangeIsBadInputAndWritesNothing) {
  Edit("{speed: 1.0, M: 10}", "{speed: 1.0, M: 100}");
  const std::string file = dir / "out.yaml";
  const CliResult r = Export("--format ros1 -o '" + file + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, controller + ":")) << r.err;
  EXPECT_TRUE(Has(r.err, "feedforward.window_sizes[2].M: found 100, expected an integer in [3, 64]")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(file));
}

TEST_F(ExportRoundTrip, FailingMarginsAreRecomputedAndRefusedUnlessForced) {
  // A hand-edited gain: the stored margins still say the loop is fine.
  const tuning::ControllerConfig c = tuning::ReadControllerConfig(controller);
  Edit("Kc: " + fmt::format("{}", c.pose.axes[0].Kc), "Kc: 400.0");
  const std::string file = dir / "out.h";
  CliResult r = Export("--format header -o '" + file + "'");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(Has(r.err, "pose loop v is unstable")) << r.err;
  EXPECT_TRUE(Has(r.err, "the block is stale")) << r.err;
  EXPECT_TRUE(Has(r.err, "nothing written")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(file));
  r = Export("--format header --force -o '" + file + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.err, "--force")) << r.err;
  EXPECT_TRUE(Has(ReadFile(file), "omnitune_pose_v_Kc = 400.0;"));
  EXPECT_TRUE(Has(ReadFile(file), "pose loop v: stable NO"));
}

TEST_F(ExportRoundTrip, StoredMarginsAreReportedNotTrusted) {
  // A margins block that contradicts the gains is stale: said so, the recomputed margins decide.
  Edit("wheel_pi: {stable: true", "wheel_pi: {stable: false");
  CliResult r = Export("--format json");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.err, "wheel PI loop: the margins block says Ms = 1.03819 (unstable)")) << r.err;
  EXPECT_TRUE(Has(r.err, "the block is stale")) << r.err;
  // tune's verdict over the fitted spread (which only tune can compute) is passed on as a warning.
  Edit("wheel_pi: {stable: false", "wheel_pi: {stable: true");
  Edit("stable_over_spread: true", "stable_over_spread: false");
  r = Export("--format json");
  EXPECT_EQ(r.code, 0);
  EXPECT_TRUE(Has(r.err, "unstable at a corner of the fitted spread")) << r.err;
  EXPECT_FALSE(r.out.empty());
}

TEST_F(ExportRoundTrip, BadRuntimeBlockIsLocated) {
  Edit("anti_windup: conditional", "anti_windup: sometimes");
  const CliResult r = Export("--format ros2");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, controller + ":")) << r.err;
  EXPECT_TRUE(Has(r.err, "runtime.anti_windup: found 'sometimes', expected conditional or back_calculation")) << r.err;
}

TEST_F(ExportRoundTrip, Ros2NodeNames) {
  for (const char* node : {"/**", "/omni_controller", "/base/omni_controller", "omni_controller"}) {
    const CliResult r = Export(std::string("--format ros2 --node '") + node + "'");
    EXPECT_EQ(r.code, 0) << node << r.err;
    EXPECT_TRUE(Has(r.out, std::string("\n") + node + ":\n  ros__parameters:\n")) << r.out;
  }
  for (const char* node : {"bad name", "/", "a//b", "/omni/"}) {
    const CliResult r = Export(std::string("--format ros2 --node '") + node + "'");
    EXPECT_EQ(r.code, 2) << node;
    EXPECT_TRUE(Has(r.err, "--node: found")) << r.err;
  }
}

}  // namespace
}  // namespace omnitune::testing
