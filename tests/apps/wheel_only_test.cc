// Motor-only logs (wheel_step experiments, no body steps, `motion` left out): ident gives
// per-motor models, tune the wheel PI (and dead-zone compensation) with its margins at the
// period the data were logged at, no pose loop; commands that need the pose loop say so (exit 2).
#pragma GCC diagnostic ignored "-Wnull-dereference"  // GCC 12, std::istreambuf_iterator (as tune_cli_test)
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "testing/cli_expect.h"
#include "testing/test_util.h"

namespace omnitune::testing {
namespace {
// Two motors at 50 Hz, each stepped 0 -> A -> 2A -> 0 -> -A -> -2A -> 0 a few times; motor 2
// is slower (tau 0.15 s against 0.10 s) and weaker (K 2.2 against 2.6); quantised speeds.
std::string TwoMotorLog() {
  const double T = 0.02;
  const double K[2] = {2.6, 2.2}, tau[2] = {0.10, 0.15}, L = 0.02;
  const double levels[] = {0.0, 3.0, 6.0, 0.0, -3.0, -6.0, 0.0, 3.0, 6.0, 0.0, -3.0, -6.0, 0.0};
  std::string csv = "t,V1,V2,w1,w2\n";
  double x[2] = {0.0, 0.0};
  std::vector<double> u;
  for (double lv : levels) {
    for (int k = 0; k < 100; ++k) u.push_back(lv);  // 2 s per level
  }
  const auto delay = static_cast<std::size_t>(L / T);
  for (std::size_t k = 0; k < u.size(); ++k) {
    const double uk = k >= delay ? u[k - delay] : 0.0;
    char line[160];
    const double q = 0.05;  // speed quantum [rad/s]
    std::snprintf(line, sizeof line, "%.4f,%.4f,%.4f,%.4f,%.4f\n", static_cast<double>(k) * T, u[k], u[k],
                  std::round(K[0] * x[0] / q) * q, std::round(K[1] * x[1] / q) * q);
    csv += line;
    for (int m = 0; m < 2; ++m) x[m] = uk + (x[m] - uk) * std::exp(-T / tau[m]);
  }
  return csv;
}

TEST(WheelOnly, MotorLogsGiveAWheelController) {
  const TempDir dir;
  WriteFile(dir / "motors.csv", TwoMotorLog());
  WriteFile(dir / "dataset.yaml",
            "format: omnitune-dataset/1\nname: motors only\n"
            "robot: {kinematics: omni3, wheel_distance: 0.2, wheel_diameter: 0.1}\n"
            "experiments:\n"
            "  - {kind: wheel_step, file: motors.csv, input: [V1, V2], output: [w1, w2]}\n");
  const auto id = RunCli("ident " + Quote(dir / "dataset.yaml") + " -o " + Quote(dir / "models.json"));
  ASSERT_EQ(id.code, 0) << id.err << id.out;
  EXPECT_TRUE(Has(id.out, "per motor")) << id.out;
  const auto models = nlohmann::json::parse(ReadFile(dir / "models.json"));
  EXPECT_FALSE(models["model"].contains("body"));
  EXPECT_NEAR(models["model"]["wheel"]["sample_period"].get<double>(), 0.02, 1e-9);
  // Per-motor models beside the pooled one, each near its own motor.
  EXPECT_NEAR(models["motors"]["w1"]["model"]["K"].get<double>(), 2.6, 0.05);
  EXPECT_NEAR(models["motors"]["w2"]["model"]["K"].get<double>(), 2.2, 0.05);
  EXPECT_NEAR(models["motors"]["w1"]["model"]["tau"].get<double>(), 0.10, 0.015);
  EXPECT_NEAR(models["motors"]["w2"]["model"]["tau"].get<double>(), 0.15, 0.02);
  EXPECT_TRUE(models["segments"][0]["motion"].is_null());
  ASSERT_EQ(models["uncertainty"]["wheel"].size(), 2u);  // one group per motor

  const auto tune = RunCli("tune --models " + Quote(dir / "models.json") + " -o " + Quote(dir / "controller.yaml"));
  ASSERT_EQ(tune.code, 0) << tune.err << tune.out;
  EXPECT_TRUE(Has(tune.out, "pose loop: none")) << tune.out;
  const YAML::Node c = YAML::LoadFile(dir / "controller.yaml");
  EXPECT_FALSE(c["pose"]);
  EXPECT_FALSE(c["feedforward"]);
  EXPECT_DOUBLE_EQ(c["wheel_pi"]["period"].as<double>(), 0.02);  // the data's rate
  EXPECT_GT(c["wheel_pi"]["Kc"].as<double>(), 0.0);
  EXPECT_TRUE(c["margins"]["wheel_pi"]["stable"].as<bool>());
  EXPECT_LE(c["margins"]["wheel_pi"]["worst_Ms"].as<double>(), c["margins"]["max_ms"].as<double>());
  EXPECT_GT(c["margins"]["wheel_pi"]["worst_Ms"].as<double>(), 1.0);

  // What needs the pose loop says so, exit 2.
  for (const std::string& cmd : {"validate --controller " + Quote(dir / "controller.yaml") + " -o " + Quote(dir / "v.json"),
                                "export --controller " + Quote(dir / "controller.yaml") + " --format ros2 -o " +
                                    Quote(dir / "c.yaml")}) {
    const auto r = RunCli(cmd);
    EXPECT_EQ(r.code, 2) << cmd << "\n" << r.err;
    // validate reads the controller for its pose loop; export names the format that needs it
    // (and the one a wheel-only controller takes: firmware).
    EXPECT_TRUE(Has(r.err, "pose: missing: this controller has only the wheel loop") ||
                Has(r.err, "has only the wheel loops (tuned without body models), and this format needs the pose loop"))
        << r.err;
  }
}

// A body model file without body models used to fail; a file with body models still tunes the
// pose loop (the wheel-only path is only taken without them).
TEST(WheelOnly, ModelsWithoutBodyAndWithoutStatistics) {
  const TempDir dir;
  WriteFile(dir / "models.json",
            R"({"format": "omnitune-models/1", "robot": {"kinematics": "omni3", "wheel_distance": 0.2,
                "wheel_diameter": 0.1, "wheel_signs": [1, 1, 1]},
                "model": {"wheel": {"K": 2.7, "tau": 0.2, "L": 0.0}}})");
  const auto r = RunCli("--json tune --models " + Quote(dir / "models.json") + " -o " + Quote(dir / "c.yaml"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_FALSE(doc.contains("pose"));
  EXPECT_NEAR(doc["wheel_pi"]["Kc"].get<double>(), 1.5 / 2.7, 1e-9);
  EXPECT_DOUBLE_EQ(doc["wheel_pi"]["period"].get<double>(), 0.01);  // no sample period given: the default
}

}  // namespace
}  // namespace omnitune::testing
