// omnitune deadzone: documents, tables, options, bad input and analysis failures.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "ident/deadzone_sim.h"
#include "testing/cli_expect.h"
#include "testing/test_util.h"

namespace omnitune::testing {
namespace {

namespace fs = std::filesystem;

// One simulated trial per entry: motion, dead zone of every wheel [V], voltage gains.
struct TrialSpec {
  std::string motion;
  double v0;
  std::vector<double> gains;
  std::vector<double> levels;
};

std::string Trial(const TempDir& dir, const std::string& name, const TrialSpec& t, unsigned seed) {
  SimStaircase s;
  s.levels = t.levels;
  s.seed = seed;
  std::vector<SimWheel> wheels;
  for (double g : t.gains) wheels.push_back(SimWheel{t.v0, -1.0, g});
  WriteFile(dir / name, ToCsv(Simulate(s, wheels)));
  std::string in, out;
  for (std::size_t i = 0; i < t.gains.size(); ++i) {
    in += (i ? ", V" : "V") + std::to_string(i + 1);
    out += (i ? ", w" : "w") + std::to_string(i + 1);
  }
  return "  - kind: deadzone\n    motion: " + t.motion + "\n    file: " + name + "\n    input: [" +
         in + "]\n    output: [" + out + "]\n";
}

const std::string kHead = "format: omnitune-dataset/1\nname: sim\nexperiments:\n";

// Two trials per motion: v (wheels 1, 2), vn (wheel 3 at -2x), w (all three).
std::string WriteDataset(const TempDir& dir) {
  std::string m = kHead;
  const auto v_levels = Ladder(2.8, 0.14, 8);
  const auto w_levels = Ladder(1.12, 0.14, 6);
  m += Trial(dir, "v1.csv", {"v", 3.45, {1.0, -1.0}, v_levels}, 1);
  m += Trial(dir, "v2.csv", {"v", 3.3, {1.0, -1.0}, v_levels}, 2);
  m += Trial(dir, "vn1.csv", {"vn", 3.3, {1.0, 1.0, -2.0}, Ladder(1.4, 0.07, 8)}, 3);
  m += Trial(dir, "vn2.csv", {"vn", 3.45, {1.0, 1.0, -2.0}, Ladder(1.4, 0.07, 8)}, 4);
  m += Trial(dir, "w1.csv", {"w", 1.6, {1.0, 1.0, 1.0}, w_levels}, 5);
  m += Trial(dir, "w2.csv", {"w", 1.45, {1.0, 1.0, 1.0}, w_levels}, 6);
  WriteFile(dir / "dataset.yaml", m);
  return dir / "dataset.yaml";
}

TEST(DeadzoneCli, WritesTheDocumentAndTables) {
  const TempDir dir;
  const std::string manifest = WriteDataset(dir);
  const auto r = RunCli("-q deadzone " + Quote(manifest) + " -o " + Quote(dir / "dz.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("statistics per motion"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("V0 = 0.8 x"), std::string::npos) << r.out;
  const auto doc = nlohmann::json::parse(ReadFile(dir / "dz.json"));
  EXPECT_EQ(doc["format"], "omnitune-deadzone/1");
  ASSERT_EQ(doc["trials"].size(), 6u);
  // Known dead zones, read on the staircase: the largest level not above V0.
  const std::vector<std::pair<std::string, double>> expected = {
      {"w1", 3.36}, {"w1", 3.22}, {"w3", 3.22}, {"w3", 3.36}, {"w1", 1.54}, {"w1", 1.40}};
  for (std::size_t i = 0; i < 6; ++i) {
    const auto& t = doc["trials"][i];
    EXPECT_EQ(t["experiment"], i);
    EXPECT_TRUE(t["valid"].get<bool>());
    EXPECT_EQ(t["channel"], expected[i].first) << i;
    EXPECT_NEAR(t["dead_zone"].get<double>(), expected[i].second, 1e-6) << i;
    EXPECT_GT(t["breakaway"].get<double>(), t["dead_zone"].get<double>());
    EXPECT_FALSE(t["holds"].empty());
    EXPECT_FALSE(t["noise"].empty());
  }
  EXPECT_EQ(doc["statistics"]["w"]["n"], 2);
  EXPECT_NEAR(doc["statistics"]["w"]["median"].get<double>(), 1.47, 1e-6);
  const auto& c = doc["compensation"];
  EXPECT_EQ(c["from_motion"], "w");
  EXPECT_NEAR(c["V0"].get<double>(), 0.8 * 1.47, 1e-6);
  EXPECT_NEAR(c["Vd"].get<double>(), 0.4 * 0.8 * 1.47, 1e-6);
  EXPECT_EQ(c["v0_ratio"], 0.8);
  EXPECT_EQ(c["reduction"], 0.6);
}

TEST(DeadzoneCli, JsonOnStdoutIsTheFile) {
  const TempDir dir;
  const std::string manifest = WriteDataset(dir);
  const auto r = RunCli("--json -q deadzone " + Quote(manifest) + " -o " + Quote(dir / "dz.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out), nlohmann::json::parse(ReadFile(dir / "dz.json")));
}

TEST(DeadzoneCli, PlotsOnePngPerTrial) {
  const TempDir dir;
  const std::string manifest = WriteDataset(dir);
  const auto r = RunCli("-q deadzone " + Quote(manifest) + " -o " + Quote(dir / "dz.json") + " --plots " +
                        Quote(dir / "plots/sub"));
  ASSERT_EQ(r.code, 0) << r.err;
  std::size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(dir / "plots/sub")) {
    EXPECT_EQ(e.path().extension(), ".png");
    EXPECT_GT(fs::file_size(e.path()), 1000u);
    ++pngs;
  }
  EXPECT_EQ(pngs, 6u);
  EXPECT_TRUE(fs::exists(dir / "plots/sub/deadzone_02_vn_vn1.png"));
}

TEST(DeadzoneCli, TableAloneReproducesThePaper) {
  const TempDir dir;
  // Trials whose medians are the paper's Table 2 medians.
  WriteFile(dir / "trials.csv",
            "motion,voltage\nv,3.40\nv,3.5162\nv,3.60\nvn,3.5010\nw,1.40\nw,1.6288\nw,1.90\n");
  const auto r =
      RunCli("--json -q deadzone --table " + Quote(dir / "trials.csv") + " -o " + Quote(dir / "dz.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["trials"].size(), 7u);
  EXPECT_EQ(doc["trials"][0]["source"], "table");
  EXPECT_NEAR(doc["statistics"]["v"]["median"].get<double>(), 3.5162, 1e-12);
  EXPECT_NEAR(doc["compensation"]["V0"].get<double>(), 1.3030, 5e-5);
  EXPECT_NEAR(doc["compensation"]["Vd"].get<double>(), 0.5212, 5e-5);
  EXPECT_TRUE(doc["compensation"]["below_all_trials"].get<bool>());
}

TEST(DeadzoneCli, WideTableAndDatasetTogether) {
  const TempDir dir;
  const std::string manifest = WriteDataset(dir);
  WriteFile(dir / "wide.csv", "trial,v_V,vn_V,w_V\n1,3.6,3.0,1.7\n2,3.2,3.3,\n");
  const auto r = RunCli("--json -q deadzone " + Quote(manifest) + " --table " + Quote(dir / "wide.csv") +
                        " -o " + Quote(dir / "dz.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["trials"].size(), 11u);
  EXPECT_EQ(doc["statistics"]["w"]["n"], 3);
}

TEST(DeadzoneCli, WarnsWhenV0IsNotBelowEveryTrial) {
  const TempDir dir;
  WriteFile(dir / "trials.csv", "motion,voltage\nw,1.3\nw,1.6\nw,1.7\n");
  const auto r = RunCli("-q deadzone --table " + Quote(dir / "trials.csv") + " --v0-ratio 0.9 -o " +
                        Quote(dir / "dz.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(
      r.err.find("warning: V0 = 1.4400 V is not below every trial's dead zone (smallest: 1.3000 V"),
      std::string::npos)
      << r.err;
  EXPECT_FALSE(nlohmann::json::parse(ReadFile(dir / "dz.json"))["compensation"]["below_all_trials"]
                   .get<bool>());
}

void ExpectRefused(const std::string& args, const std::string& fragment) {
  const auto r = RunCli(args);
  EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << args << "\n" << r.err;
}

TEST(DeadzoneCli, BadInputExitsTwo) {
  const TempDir dir;
  const std::string manifest = WriteDataset(dir);
  ExpectRefused("deadzone", "give a dataset manifest, a --table of hand-read trials, or both");
  ExpectRefused("deadzone " + Quote(manifest) + " --v0-ratio 1.5",
                 "v0_ratio = 1.5: expected in (0, 1]");
  ExpectRefused("deadzone " + Quote(manifest) + " --reduction 1", "reduction = 1: expected in [0, 1)");
  ExpectRefused("deadzone " + Quote(manifest) + " --min-hold 0", "min_hold = 0: expected > 0 s");
  ExpectRefused("deadzone --table " + Quote(dir / "missing.csv"), "--table: file");
  WriteFile(dir / "bad.csv", "motion,voltage\nw,1.5\nq,1.2\n");
  ExpectRefused("deadzone --table " + Quote(dir / "bad.csv"),
                 "bad.csv:3:1: motion: unknown motion 'q'");
  WriteFile(dir / "steps.yaml",
            kHead +
                "  - kind: wheel_step\n    motion: v\n    file: v1.csv\n    input: V1\n"
                "    output: w1\n");
  ExpectRefused("deadzone " + Quote(dir / "steps.yaml"), "no experiment of kind deadzone");
  WriteFile(dir / "wrong.yaml",
            kHead +
                "  - kind: deadzone\n    motion: v\n    file: v1.csv\n    input: [V1, V2]\n"
                "    output: [w1, w9]\n");
  ExpectRefused("deadzone " + Quote(dir / "wrong.yaml"), "w9");
}

// A dataset of one trial that gives no dead zone, and a good one.
std::string OneBadTrial(const TempDir& dir, const std::string& kind) {
  std::string m =
      kHead + Trial(dir, "good.csv", {"w", 1.6, {1.0, 1.0, 1.0}, Ladder(1.12, 0.14, 6)}, 1);
  if (kind == "no_staircase") m += Trial(dir, "bad.csv", {"w", 1.6, {1.0}, {}}, 2);
  if (kind == "never_moved")
    m += Trial(dir, "bad.csv", {"w", 3.0, {1.0}, Ladder(1.12, 0.14, 6)}, 2);
  if (kind == "never_rested")
    m += Trial(dir, "bad.csv", {"w", 0.5, {1.0}, Ladder(1.12, 0.14, 6)}, 2);
  WriteFile(dir / "dataset.yaml", m);
  return dir / "dataset.yaml";
}

TEST(DeadzoneCli, TrialsWithoutDeadZoneAreLeftOutWithAWarning) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"no_staircase", "no staircase: the inputs [V1] never hold a non-zero level"},
      {"never_moved", "the wheels never moved in the positive direction (highest level 1.8200 V)"},
      {"never_rested", "the wheels moved at every positive level (lowest 1.1200 V)"}};
  for (const auto& [kind, message] : cases) {
    const TempDir dir;
    const std::string manifest = OneBadTrial(dir, kind);
    // By default the degenerate trial is named in a warning and the good trial alone sets V0.
    const auto s = RunCli("--json -q deadzone " + Quote(manifest) + " -o " + Quote(dir / "dz.json"));
    ASSERT_EQ(s.code, 0) << kind << "\n" << s.err;
    EXPECT_NE(s.err.find("trial left out: experiment 1"), std::string::npos) << s.err;
    EXPECT_NE(s.err.find("bad.csv: " + message), std::string::npos) << kind << "\n" << s.err;
    EXPECT_NE(s.err.find("1 invalid trial(s) left out of the statistics, 1 used"), std::string::npos) << s.err;
    const auto doc = nlohmann::json::parse(ReadFile(dir / "dz.json"));
    EXPECT_EQ(doc["statistics"]["w"]["n"], 1);
    EXPECT_FALSE(doc["trials"][1]["valid"].get<bool>());
    EXPECT_EQ(doc["trials"][1]["status"], kind);
    EXPECT_TRUE(doc["trials"][1]["dead_zone"].is_null());
    EXPECT_GT(doc["compensation"]["V0"].get<double>(), 0.0);
    EXPECT_GT(doc["compensation"]["Vd"].get<double>(), 0.0);
    // --skip-invalid (the old opt-in) still means the same.
    EXPECT_EQ(RunCli("-q deadzone " + Quote(manifest) + " --skip-invalid -o " + Quote(dir / "dz2.json")).code, 0);

    // --strict: exit 1 and nothing written.
    WriteFile(dir / "dz.json", "keep me");
    const auto r = RunCli("-q deadzone " + Quote(manifest) + " --strict -o " + Quote(dir / "dz.json"));
    EXPECT_EQ(r.code, 1) << kind << "\n" << r.err;
    EXPECT_NE(r.err.find("bad.csv: " + message), std::string::npos) << kind << "\n" << r.err;
    EXPECT_NE(r.err.find("[" + kind + "]"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("not written"), std::string::npos) << r.err;
    EXPECT_EQ(ReadFile(dir / "dz.json"), "keep me") << kind;
    EXPECT_NE(r.out.find("INVALID"), std::string::npos) << r.out;
  }
}

TEST(DeadzoneCli, RubberFloorTrials) {
  OMNITUNE_REQUIRE_REAL_DATA(real);
  const TempDir dir;
  std::string m =
      "format: omnitune-dataset/1\nname: rubber\nread:\n  header: false\n  columns: [t, enc1, "
      "enc2, enc3, pwm1, "
      "pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]\nchannels:\n  V1: pwm1 * "
      "vbatt / 1023\n"
      "  V2: pwm2 * vbatt / 1023\n  V3: pwm3 * vbatt / 1023\n  w1: enc1 * 2 * _pi / 12288 / 0.01\n"
      "  w2: enc2 * 2 * _pi / 12288 / 0.01\n  w3: enc3 * 2 * _pi / 12288 / 0.01\nexperiments:\n";
  for (const std::string motion : {"v", "vn", "w"}) {
    for (int n = 1; n <= 10; ++n) {
      const auto file = real / "deadzone-rubber" /
                        ("deadzone_floor-rubber_" + motion + "_" + std::to_string(n) + ".txt");
      m += "  - kind: deadzone\n    motion: " + motion + "\n    file: " + file.string() + "\n" +
           (motion == "v" ? "    input: [V1, V2]\n    output: [w1, w2]\n"
                          : "    input: [V1, V2, V3]\n    output: [w1, w2, w3]\n");
    }
  }
  WriteFile(dir / "dataset.yaml", m);
  const auto r = RunCli("-q deadzone " + Quote(dir / "dataset.yaml") + " -o " + Quote(dir / "dz.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(ReadFile(dir / "dz.json"));
  ASSERT_EQ(doc["trials"].size(), 30u);
  EXPECT_NEAR(doc["statistics"]["v"]["median"].get<double>(), 3.3109, 1e-4);
  EXPECT_NEAR(doc["statistics"]["vn"]["median"].get<double>(), 3.2739, 1e-4);
  EXPECT_NEAR(doc["statistics"]["w"]["median"].get<double>(), 1.4688, 1e-4);
  EXPECT_EQ(doc["compensation"]["from_motion"], "w");
  EXPECT_NEAR(doc["compensation"]["V0"].get<double>(), 0.8 * 1.4688, 1e-4);
  EXPECT_TRUE(doc["compensation"]["below_all_trials"].get<bool>());
}

}  // namespace
}  // namespace omnitune::testing
