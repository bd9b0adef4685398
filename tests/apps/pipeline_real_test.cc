// The default chain on the authors' real logs (motor steps, body steps, the thirty rubber-floor
// staircases) with one simulated staircase that never rests added: exit 0, a controller with
// dead-zone compensation, margins within their bound over the uncertainty region.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "ident/deadzone_sim.h"
#include "testing/cli_expect.h"
#include "testing/test_util.h"

namespace omnitune::testing {
namespace {

namespace fs = std::filesystem;

// A manifest over the real logs where they are (never copied), plus `extra` experiments.
std::string RealManifest(const fs::path& real, const std::string& extra) {
  const std::string m = (real / "motors-step").string();
  const std::string b = (real / "body-step").string();
  const std::string d = (real / "deadzone-rubber").string();
  const std::string raw =
      "read: {header: false, columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, "
      "vn_ref, w_ref, vbatt]}, channels: {w1: enc1 * 2 * _pi / 12288 / 0.01, w2: enc2 * 2 * _pi / 12288 / 0.01, "
      "w3: enc3 * 2 * _pi / 12288 / 0.01, V1: pwm1 * vbatt / 1023, V2: pwm2 * vbatt / 1023, V3: pwm3 * vbatt / 1023}";
  std::string y =
      "format: omnitune-dataset/1\n"
      "name: 5dpo real\n"
      "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n"
      "channels:\n"
      "  V1: pwm1 * vbatt / 1023\n  V2: pwm2 * vbatt / 1023\n  V3: pwm3 * vbatt / 1023\n"
      "  w1: o1 * 2 * _pi / 12288 / 0.01\n  w2: o2 * 2 * _pi / 12288 / 0.01\n  w3: o3 * 2 * _pi / 12288 / 0.01\n"
      "experiments:\n"
      "  - {kind: wheel_step, motion: w, file: \"" + m + "/run-1_pwm_w(1)_raw.csv\", input: [V1, V2, V3], output: [w1, w2, w3]}\n"
      "  - {kind: wheel_step, motion: v, file: \"" + m + "/run-2_pwm_v(1)_raw.csv\", input: [V1, V2, V3], output: [w1, w2, w3]}\n"
      "  - {kind: wheel_step, motion: vn, file: \"" + m + "/run-2_pwm_vn(1)_raw.csv\", input: [V1, V2, V3], output: [w1, w2, w3]}\n";
  for (const char* motion : {"v", "vn", "w"}) {
    const std::string file = std::string(motion) == "vn" ? "vn.csv" : std::string(motion) + "_1.csv";
    y += "  - {kind: body_step, motion: " + std::string(motion) + ", file: " + b + "/" + file + ", " + raw +
         ", body_velocity: [w1, w2, w3], input: " + motion + "_ref, output: " + motion + "}\n";
  }
  for (const char* motion : {"v", "vn", "w"}) {
    const bool v = std::string(motion) == "v";  // v: wheels 1 and 2 only
    for (int n = 1; n <= 10; ++n) {
      y += "  - {kind: deadzone, motion: " + std::string(motion) + ", file: " + d + "/deadzone_floor-rubber_" + motion +
           "_" + std::to_string(n) + ".txt, " + raw +
           (v ? ", input: [V1, V2], output: [w1, w2]}\n" : ", input: [V1, V2, V3], output: [w1, w2, w3]}\n");
    }
  }
  return y + extra;
}

TEST(PipelineReal, DefaultChainGivesACompensatedControllerWithinItsMargins) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  const TempDir dir;
  // A staircase whose wheels turn at every level (dead zone 0.5 V below the first level of
  // 1.12 V): it never rests, so it shows no dead zone and must be left out, not sink the rest.
  SimStaircase s;
  s.levels = Ladder(1.12, 0.14, 6);
  s.seed = 7;
  WriteFile(dir / "never_rests.csv", ToCsv(Simulate(s, {SimWheel{0.5, -1.0, 1.0}, SimWheel{0.5, -1.0, 1.0},
                                                        SimWheel{0.5, -1.0, 1.0}})));
  const std::string extra = "  - {kind: deadzone, motion: w, file: " + (dir / "never_rests.csv") +
                            ", input: [V1, V2, V3], output: [w1, w2, w3]}\n";
  WriteFile(dir / "dataset.yaml", RealManifest(real, extra));
  const auto r = RunCli("pipeline " + Quote(dir / "dataset.yaml") + " -o " + Quote(dir / "out"));
  ASSERT_EQ(r.code, 0) << r.err;
  // The degenerate trial is named in a warning; the thirty real ones decide.
  EXPECT_NE(r.err.find("trial left out: experiment 36"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("never_rests.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("1 invalid trial(s) left out of the statistics, 30 used"), std::string::npos) << r.err;

  const YAML::Node c = YAML::LoadFile(dir / "out/controller.yaml");
  const double V0 = c["dead_zone"]["V0"].as<double>();
  const double Vd = c["dead_zone"]["Vd"].as<double>();
  EXPECT_GT(V0, 0.5);  // 0.8 x the w median (1.47 V on these trials)
  EXPECT_GT(Vd, 0.0);
  EXPECT_LT(Vd, V0);
  const double max_ms = c["margins"]["max_ms"].as<double>();
  for (const char* loop : {"wheel_pi", "v", "vn", "w"}) {
    const YAML::Node m = c["margins"][loop];
    EXPECT_TRUE(m["stable"].as<bool>()) << loop;
    EXPECT_TRUE(m["stable_over_spread"].as<bool>()) << loop;
    EXPECT_LE(m["Ms"].as<double>(), max_ms) << loop;
    EXPECT_LE(m["worst_Ms"].as<double>(), max_ms) << loop;
    EXPECT_GT(m["worst_Ms"].as<double>(), 1.0) << loop;  // the region was checked
  }

  // The models carry per-motor results and per-group regions that never mix motions.
  const auto models = nlohmann::json::parse(ReadFile(dir / "out/models.json"));
  for (const char* motor : {"w1", "w2", "w3"}) {
    ASSERT_TRUE(models["motors"].contains(motor)) << motor;
    EXPECT_GT(models["motors"][motor]["model"]["K"].get<double>(), 2.0) << motor;
  }
  std::size_t wheel_groups = 0;
  for (const auto& g : models["uncertainty"]["wheel"]) {
    ++wheel_groups;
    const double tau_lo = g["tau"]["lo"].get<double>();
    const double tau_hi = g["tau"]["hi"].get<double>();
    // The w motion's tau (about 0.1 s) never shares a box with v and vn (about 0.24 s).
    EXPECT_LT(tau_hi / tau_lo, 2.0) << g.dump();
    EXPECT_LE(g["L"]["hi"].get<double>(), 0.05) << g.dump();
  }
  EXPECT_EQ(wheel_groups, 8u);  // w1, w2 in v, vn, w; w3 in vn, w (the v run drives wheels 1, 2)
}

}  // namespace
}  // namespace omnitune::testing
