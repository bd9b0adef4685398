// Bad input found by fuzzing the command line (issue 15): each case ends in exit 2 with a
// located, bounded message and no partial output; never a crash, exit 3 or a hang.
#pragma GCC diagnostic ignored "-Wnull-dereference"  // see export_cli_test.cc
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "testing/cli_expect.h"
#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::testing {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

std::string Nested(std::size_t depth) { return std::string(depth, '[') + std::string(depth, ']'); }

// ---- models / dead-zone JSON (tune) ----

struct TuneInput : ::testing::Test {
  TempDir dir;
  CliResult Tune(const std::string& models_json) {
    WriteFile(dir / "models.json", models_json);
    return RunCli("-q tune --models " + Quote(dir / "models.json") + " -o " + Quote(dir / "c.yaml"));
  }
  void TearDown() override { EXPECT_FALSE(fs::exists(dir / "c.yaml")); }
};

TEST_F(TuneInput, DeeplyNestedArrayIsRefusedWithoutCrashOrEcho) {
  for (const std::size_t depth : std::initializer_list<std::size_t>{30'000, 100'000}) {
    const CliResult r = Tune(Replace(kPaperModelsJson, "\"segments\": []", "\"segments\": " + Nested(depth)));
    ExpectBadInput(r, {dir / "models.json", "nested deeper than 64"});
  }
}

TEST_F(TuneInput, NumberBeyondDoubleRangeNamesTheFile) {
  const CliResult r = Tune(Replace(kPaperModelsJson, "\"segments\": []", "\"segments\": [], \"ignored\": 1e309"));
  ExpectBadInput(r, {dir / "models.json", "1e309"});
}

TEST_F(TuneInput, HugeValueInAMessageIsCut) {
  const std::string big(100'000, 'x');
  const CliResult r = Tune(Replace(kPaperModelsJson, "\"K\": 2.737442", "\"K\": \"" + big + "\""));
  ExpectBadInput(r, {"model.wheel.K", "(100000 bytes)"});
}

TEST_F(TuneInput, AbsurdModelTimeConstantIsRefused) {
  const CliResult r = Tune(Replace(kPaperModelsJson, "\"tau\": 0.208736, \"L\"", "\"tau\": 1e9, \"L\""));
  ExpectBadInput(r, {"model.wheel.tau", "[1e-6, 100] s"});
  ExpectBadInput(Tune(Replace(kPaperModelsJson, "\"tau\": 0.208736, \"L\"", "\"tau\": 1e-300, \"L\"")),
                 {"model.wheel.tau", "found 1e-300, expected a time constant in [1e-6, 100] s"});
}

// The statistics feed the margins' spread: a negative std, a fractional or negative count and a
// spread bound beyond the model's own bounds were accepted (exit 0, or exit 1 as if the margins
// had failed).
TEST_F(TuneInput, StatisticsOutOfRangeAreBadInput) {
  const std::string wheel_tau = "\"tau\": {\"n\": 37, \"mean\": 0.208736, \"std\": 0.07";
  const struct {
    std::string from, to, key, expected;
  } cases[] = {
      {wheel_tau, "\"tau\": {\"n\": 37, \"mean\": 0.208736, \"std\": -1", "statistics.wheel.all.tau.std",
       "found -1, expected a standard deviation >= 0"},
      {wheel_tau, "\"tau\": {\"n\": -5, \"mean\": 0.208736, \"std\": 0.07", "statistics.wheel.all.tau.n",
       "found -5, expected a whole number of segments >= 0"},
      {wheel_tau, "\"tau\": {\"n\": 2.5, \"mean\": 0.208736, \"std\": 0.07", "statistics.wheel.all.tau.n",
       "found 2.5, expected a whole number"},
      {"\"min\": 2.4270, \"max\": 3.0285", "\"min\": 2.4270, \"max\": 1e300", "statistics.wheel.all.K.max",
       "found 1e+300, expected a value in [1e-06, 1000000]"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.to);
    const std::string edited = Replace(kPaperModelsJson, c.from, c.to);
    ASSERT_NE(edited, kPaperModelsJson);
    ExpectBadInput(Tune(edited), {dir / "models.json", c.key, c.expected});
  }
}

// K = 1e-300 gave Kc = 1.5e300 in the controller and in the runtime files, exit 0.
TEST_F(TuneInput, VanishingModelGainIsRefused) {
  const CliResult r = Tune(Replace(kPaperModelsJson, "\"K\": 2.737442", "\"K\": 1e-300"));
  ExpectBadInput(r, {"model.wheel.K", "found 1e-300, expected a gain in [1e-6, 1e6]"});
}

// ---- controller configuration (export, validate) ----

// A replacement in the paper's controller, the key and the bound the message must name.
struct BadController {
  std::string from, to, key, expected;
};

const BadController kControllerCases[] = {
    {"period: 0.04", "period: 1e9", "pose.period", "[0.0001, 10] s"},
    {"period: 0.04", "period: 1e-9", "pose.period", "[0.0001, 10] s"},
    {"period: 0.01", "period: 1e-9", "wheel_pi.period", "[0.0001, 10] s"},
    {"K: 2.7374", "K: -2.7374", "wheel_pi.K", "[1e-06, 1000000]"},
    {"K: 2.7374", "K: 1e-300", "wheel_pi.K", "[1e-06, 1000000] (rad/s)/V"},
    {"Kc: 0.5480", "Kc: 1e300", "wheel_pi.Kc", "(0, 1000000] V/(rad/s)"},
    {"Kc: 5.4176", "Kc: 1e300", "pose.v.Kc", "(0, 1000000] 1/s"},
    {"time_window: 0.40}", "time_window: 0.40, window_sizes: [{speed: 0.5, M: 5}, {speed: 0.5, M: 20}]}",
     "feedforward.window_sizes[1].speed", "found 0.5 m/s again (entry 0)"},
    {"time_window: 0.40}", "time_window: 0.40}\nruntime: {derivative_filter_tau: 1e6}", "c.yaml:12:34: runtime.derivative_filter_tau",
     "[0, 10] s"},
    {"time_window: 0.40}", "time_window: 0.40}\nruntime: {back_calculation_gain: 1e12}",
     "c.yaml:12:34: runtime.back_calculation_gain", "[0, 1000]"},
    {"tau: 0.2087, L", "tau: -0.2087, L", "wheel_pi.tau", "(0, 100] s"},
    {"L: 0.0", "L: -0.5", "wheel_pi.L", "[0, 10] s"},
    {"tau_cl: 0.1392", "tau_cl: -0.1392", "wheel_pi.tau_cl", "(0, 100] s"},
    {"Kc: 0.5480", "Kc: 0.5480, Kc: -7", "wheel_pi.Kc", "duplicate key"},
    {"time_window: 0.40}", "time_window: 0.40}\n---\nformat: other", "c.yaml:13:1", "a second YAML document"},
    {"settling_time: 0.7", "settling_time: 0.7\n  settling_time: 9", "pose.settling_time", "duplicate key (first at line 7)"},
    {"wheel_diameter: 0.098566", "wheel_diameter: 1e300", "robot", "diameter"},
    {"time_window: 0.40}", "time_window: 0.40, point_spacing: 1e-9}", "feedforward.point_spacing",
     "[0.0001, 10] m"},
    {"time_window: 0.40}", "time_window: 0.40}\nruntime: {trajectory_dt: 1e-9}", "runtime.trajectory_dt",
     "[0.0001, 10] s"},
};

TEST(ControllerInputCli, ExportAndValidateRefuseAbsurdValues) {
  for (const BadController& c : kControllerCases) {
    SCOPED_TRACE(c.to);
    const TempDir dir;
    const std::string yaml = Replace(kPaperControllerYaml, c.from, c.to);
    ASSERT_NE(yaml, kPaperControllerYaml);
    WriteFile(dir / "c.yaml", yaml);
    const CliResult e = RunCli("export --controller " + Quote(dir / "c.yaml") + " --format json -o " +
                               Quote(dir / "out.json"));
    ExpectBadInput(e, {dir / "c.yaml", c.key, c.expected});
    EXPECT_FALSE(fs::exists(dir / "out.json"));
    const CliResult v = RunCli("validate --controller " + Quote(dir / "c.yaml") + " -o " + Quote(dir / "r.json"));
    ExpectBadInput(v, {dir / "c.yaml", c.key});
    EXPECT_FALSE(fs::exists(dir / "r.json"));
  }
}

TEST(ControllerInputCli, DuplicateKeyIsLocatedAtItsSecondOccurrence) {
  const TempDir dir;
  WriteFile(dir / "c.yaml", Replace(kPaperControllerYaml, "Kc: 0.5480", "Kc: 0.5480, Kc: -7"));
  const CliResult r = RunCli("export --controller " + Quote(dir / "c.yaml") + " --format json");
  // Line 3, the column of the second "Kc".
  ExpectBadInput(r, {dir / "c.yaml" + ":3:", "wheel_pi.Kc: duplicate key"});
}

// ---- paths on the command line ----

TEST(PathCli, OverlongComponentIsBadInput) {
  const TempDir dir;
  const std::string longname = dir / std::string(300, 'm');
  ExpectBadInput(RunCli("tune --models " + Quote(longname)), {"--models", "component of 300 bytes"});
  ExpectBadInput(RunCli("export --format json --controller " + Quote(longname)), {"--controller", "300 bytes"});
  WriteFile(dir / "plan.yaml", "format: omnitune-plan/1\n");
  ExpectBadInput(RunCli("simulate --robot " + Quote(SourceDir() + "/plant/robots/5dpo-msl.yaml") + " --plan " +
                        Quote(dir / "plan.yaml") + " -o " + Quote(longname + "/out")),
                 {"-o", "300 bytes"});
}

// A list of numbers is no path: `validate --speeds` with 30 speeds of 8 characters was refused as a
// path with a component of 269 bytes.
TEST(PathCli, ANumberListLongerThanAFileNameIsNoPath) {
  const TempDir dir;
  std::string speeds;
  for (int i = 0; i < 30; ++i) speeds += (i ? "," : "") + std::to_string(0.5 + 1e-6 * i).substr(0, 8);
  ASSERT_GT(speeds.size(), 255u);
  // It reaches the command, which then names its missing controller.
  ExpectBadInput(RunCli("validate --controller " + Quote(dir / "absent.yaml") + " --speeds " + speeds),
                 {"--controller", "not found"});
}

// A configuration is kilobytes, and yaml-cpp reads about 1 MB/s: larger documents are refused
// by their size before they are parsed.
TEST(PathCli, AConfigurationOfMegabytesIsRefusedBeforeParsing) {
  const TempDir dir;
  std::string big = "# padding\n";
  while (big.size() <= (std::size_t{4} << 20)) big += std::string(1000, '#') + "\n";
  WriteFile(dir / "c.yaml", big);
  ExpectBadInput(RunCli("export --format json --controller " + Quote(dir / "c.yaml")),
                 {"c.yaml", "expected a controller configuration of at most 4 MB"});
  ExpectBadInput(RunCli("simulate --robot " + Quote(dir / "c.yaml") + " --plan " + Quote(dir / "c.yaml") + " -o " +
                        Quote(dir / "out")),
                 {"c.yaml", "of at most 4 MB"});
}

TEST(PathCli, FolderOrDeviceGivenForAFileSaysWhatItIs) {
  const TempDir dir;
  ExpectBadInput(RunCli("tune --models " + Quote(dir.path().string())), {"--models", "is a folder, expected a file"});
  ExpectBadInput(RunCli("validate --controller /dev/null"), {"--controller", "not a regular file"});
  ExpectBadInput(RunCli("tune --models " + Quote(dir / "absent.json")), {"--models", "not found"});
}

TEST(PathCli, ArgumentThatIsNotUtf8IsBadInput) {
  const TempDir dir;
  ExpectBadInput(RunCli("inspect " + Quote(dir / "bad\xff.yaml")), {"not valid UTF-8", "\\xff"});
}

// ---- dataset manifest and logs (inspect, ident) ----

const char* kManifest = R"(format: omnitune-dataset/1
name: hardening
channels:
  V1: pwm1 * vbatt / 1023
  w1: o1 * 2 * _pi / 12288 / 0.01
experiments:
  - kind: wheel_step
    motion: v
    file: wheel_v.csv
    input: V1
    output: w1
)";

struct DatasetInput : ::testing::Test {
  TempDir dir;
  void SetUp() override { fs::copy_file(SourceDir() + "/datasets/example/wheel_v.csv", dir / "wheel_v.csv"); }
  CliResult Run(const std::string& command, const std::string& manifest) {
    WriteFile(dir / "dataset.yaml", manifest);
    return RunCli(command + " " + Quote(dir / "dataset.yaml"));
  }
};

TEST_F(DatasetInput, TheGoodManifestLoads) {
  const CliResult r = Run("inspect --json", kManifest);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("\"hardening\""));
}

TEST_F(DatasetInput, NameThatIsNotUtf8IsLocated) {
  for (const char* command : {"inspect --json", "ident -o models.json"}) {
    const CliResult r = Run(command, Replace(kManifest, "name: hardening", "name: hard\xc3\x28ning"));
    ExpectBadInput(r, {dir / "dataset.yaml" + ":2:", "name", "hard\\xc3(ning"});
  }
}

TEST_F(DatasetInput, CsvHeaderCellThatIsNotUtf8IsLocated) {
  std::string csv = ReadFile(dir / "wheel_v.csv");
  csv.replace(0, 1, "\xfe");  // first header cell
  WriteFile(dir / "wheel_v.csv", csv);
  for (const char* command : {"inspect --json", "ident"}) {
    ExpectBadInput(Run(command, kManifest), {dir / "wheel_v.csv" + ":1:1", "not valid UTF-8"});
  }
}

TEST_F(DatasetInput, LogFileNameThatIsNotUtf8IsLocated) {
  fs::copy_file(dir / "wheel_v.csv", dir / "w\xe9.csv");
  ExpectBadInput(Run("inspect --json", Replace(kManifest, "file: wheel_v.csv", "file: \"w\xe9.csv\"")),
                 {dir / "dataset.yaml" + ":", "not valid UTF-8"});
}

TEST_F(DatasetInput, OverlongFileComponentIsLocated) {
  ExpectBadInput(Run("ident", Replace(kManifest, "file: wheel_v.csv", "file: " + std::string(300, 'f') + ".csv")),
                 {dir / "dataset.yaml" + ":9:", "experiments[0].file", "component of 304 bytes"});
}

TEST_F(DatasetInput, FolderAsFileNamesTheKey) {
  ExpectBadInput(Run("inspect", Replace(kManifest, "file: wheel_v.csv", "file: .")),
                 {dir / "dataset.yaml" + ":9:", "experiments[0].file", "folder"});
}

TEST_F(DatasetInput, FolderAsManifestIsBadInput) {
  ExpectBadInput(RunCli("inspect " + Quote(dir.path().string())), {dir.path().string(), "folder"});
}

TEST_F(DatasetInput, DuplicateKeyIsLocated) {
  ExpectBadInput(Run("inspect", Replace(kManifest, "motion: v\n", "motion: v\n    motion: w\n")),
                 {dir / "dataset.yaml" + ":9:", "experiments[0].motion: duplicate key (first at line 8)"});
}

TEST_F(DatasetInput, AbsurdWheelDiameterNamesFileAndKey) {
  const std::string robot = "robot: {kinematics: omni3, wheel_distance: 0.19, wheel_diameter: 1e300}\n";
  ExpectBadInput(Run("inspect", Replace(kManifest, "channels:\n", robot + "channels:\n")),
                 {dir / "dataset.yaml" + ":3:", "robot", "diameter", "(0, 2] m"});
}

TEST_F(DatasetInput, LongExpressionIsQuotedAsAnExcerpt) {
  const std::string deep = std::string(50'000, '(') + "pwm1" + std::string(50'000, ')');
  const CliResult r = Run("inspect", Replace(kManifest, "V1: pwm1 * vbatt / 1023", "V1: " + deep + " +"));
  ExpectBadInput(r, {dir / "dataset.yaml" + ":4:", "channels.V1", "(100006 bytes)"});
  EXPECT_LT(r.err.size(), 600u);
}

TEST_F(DatasetInput, WideHeaderGivesAShortMessage) {
  std::string header = "a0";
  std::string row = "0";
  for (int c = 1; c < 200'000; ++c) {  // 1.4 MB of names; the fuzzing pass had a million
    header += ",a" + std::to_string(c);
    row += ",0";
  }
  WriteFile(dir / "wheel_v.csv", header + "\n" + row + "\n");
  ExpectBadInput(Run("inspect", kManifest), {"time column 't' not found", "and 199980 more"});
}

// ---- robot description and plan (simulate) ----

const char* kTwoLogPlan = R"(format: omnitune-plan/1
name: hardening
experiments:
  - kind: wheel_step
    motion: w
    file: FIRST
    levels: [4.4]
    hold: 0.2
    lead: 0.1
  - kind: wheel_step
    motion: w
    file: SECOND
    levels: [4.4]
    hold: 0.2
    lead: 0.1
)";

struct PlanInput : ::testing::Test {
  TempDir dir;
  CliResult Simulate(const std::string& first, const std::string& second, const std::string& robot = PaperRobotFile()) {
    WriteFile(dir / "plan.yaml", Replace(Replace(kTwoLogPlan, "FIRST", first), "SECOND", second));
    return RunCli("simulate --plant ideal --robot " + Quote(robot) + " --plan " + Quote(dir / "plan.yaml") +
                  " -o " + Quote(dir / "out"));
  }
  void ExpectNoOutput() {
    EXPECT_FALSE(fs::exists(dir / "out"));
    EXPECT_FALSE(fs::exists(dir / "escaped.csv"));
  }
};

TEST_F(PlanInput, TheGoodPlanSimulates) {
  const CliResult r = Simulate("a.csv", "b/c.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "out/b/c.csv"));
}

TEST_F(PlanInput, LogThatIsAlsoAFolderIsRefusedBeforeWriting) {
  ExpectBadInput(Simulate("a.csv", "a.csv/b.csv"), {dir / "plan.yaml", "experiments[1].file", "inside 'a.csv'"});
  ExpectNoOutput();
}

TEST_F(PlanInput, LogOutsideTheOutputFolderIsRefused) {
  ExpectBadInput(Simulate("../escaped.csv", "b.csv"), {dir / "plan.yaml", "experiments[0].file", "'..'"});
  ExpectBadInput(Simulate("a.csv", "x/../../escaped.csv"), {"experiments[1].file", "'..'"});
  ExpectNoOutput();
}

// An output folder holding a link to a folder elsewhere (out/sub -> ../elsewhere): a log named
// sub/a.csv was written outside the output folder, with exit 0.
TEST_F(PlanInput, LogThroughALinkInsideTheOutputFolderIsRefused) {
  fs::create_directories(dir / "out");
  fs::create_directories(dir / "elsewhere");
  fs::create_directory_symlink(dir / "elsewhere", dir / "out/sub");
  ExpectBadInput(Simulate("a.csv", "sub/b.csv"), {"out/sub' is a symbolic link", "would land outside the output folder"});
  EXPECT_TRUE(fs::is_empty(dir / "elsewhere"));
  EXPECT_FALSE(fs::exists(dir / "out/a.csv"));
}

TEST_F(PlanInput, LogNamedLikeTheManifestIsRefused) {
  ExpectBadInput(Simulate("dataset.yaml", "b.csv"), {"experiments[0].file", "manifest"});
  ExpectBadInput(Simulate("./dataset.yaml", "b.csv"), {"experiments[0].file"});
  ExpectNoOutput();
}

TEST_F(PlanInput, DuplicateKeyInThePlanIsLocated) {
  ExpectBadInput(Simulate("a.csv\n    hold: 0.3", "b.csv"),
                 {dir / "plan.yaml" + ":9:", "experiments[0].hold: duplicate key (first at line 7)"});
  ExpectNoOutput();
}

TEST_F(PlanInput, RobotWithCollinearWheelsNamesFileAndKey) {
  WriteFile(dir / "robot.yaml", Replace(ReadFile(PaperRobotFile()), "angles: [-60, 60, 180]", "angles: [0, 0, 0]"));
  ExpectBadInput(Simulate("a.csv", "b.csv", dir / "robot.yaml"), {dir / "robot.yaml", "wheels.angles", "do not span"});
  ExpectNoOutput();
}

TEST_F(PlanInput, RobotWithHugeWheelNamesFileAndKey) {
  WriteFile(dir / "robot.yaml", Replace(ReadFile(PaperRobotFile()), "diameter: 0.098566", "diameter: 1e300"));
  ExpectBadInput(Simulate("a.csv", "b.csv", dir / "robot.yaml"), {dir / "robot.yaml", "diameter", "[0.005, 2] m"});
  ExpectNoOutput();
}

TEST_F(PlanInput, ListAsAKeyInTheRobotIsLocated) {
  // Found by fuzz_robot: exit 3 from yaml-cpp's conversion of a key.
  WriteFile(dir / "robot.yaml", Replace(ReadFile(PaperRobotFile()), "name: 5dpo-msl", "name: 5dpo-msl\n[x]: 1"));
  ExpectBadInput(Simulate("a.csv", "b.csv", dir / "robot.yaml"), {dir / "robot.yaml" + ":8:1", "a key that is a list"});
  ExpectNoOutput();
}

TEST_F(PlanInput, DuplicateKeyInTheRobotIsLocated) {
  WriteFile(dir / "robot.yaml", Replace(ReadFile(PaperRobotFile()), "name: 5dpo-msl", "name: 5dpo-msl\nname: other"));
  ExpectBadInput(Simulate("a.csv", "b.csv", dir / "robot.yaml"), {dir / "robot.yaml" + ":8:", "name: duplicate key"});
  ExpectNoOutput();
}

// Found by scripts/cli-mutate: `-o` naming an input file replaced the input with the output.
TEST(OutputOverInput, IsRefusedAndTheInputKept) {
  TempDir dir;
  WriteFile(dir / "models.json", kPaperModelsJson);
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const std::string models = dir / "models.json";
  const std::string controller = dir / "c.yaml";
  ExpectBadInput(RunCli("-q tune --models " + Quote(models) + " -o " + Quote(models)), {"-o", "is the --models input"});
  EXPECT_EQ(ReadFile(models), kPaperModelsJson);
  // The same file by another path.
  ExpectBadInput(RunCli("-q tune --models " + Quote(models) + " -o " + Quote(dir.path().string() + "/./models.json")),
                 {"is the --models input"});
  ExpectBadInput(RunCli("-q export --controller " + Quote(controller) + " --format ros2 -o " + Quote(controller)),
                 {"is the --controller input"});
  EXPECT_EQ(ReadFile(controller), kPaperControllerYaml);
  const std::string manifest = SourceDir() + "/datasets/example/dataset.yaml";
  ExpectBadInput(RunCli("-q ident " + Quote(manifest) + " -o " + Quote(manifest)), {"is the dataset input"});
  ExpectBadInput(RunCli("-q deadzone " + Quote(manifest) + " -o " + Quote(manifest)), {"is the dataset input"});
  // A different output is written as before.
  EXPECT_EQ(RunCli("-q tune --models " + Quote(models) + " -o " + Quote(dir / "out.yaml")).code, 0);
}

// CLI11 took "nan" for a number (every comparison with it false: `--max-distance-error nan`
// accepted every run) and "-1" or 10^23 for an unsigned seed. Refused before any work, exit 2.
TEST(NumericOptions, NanAndWholeNumbersOutOfRangeAreRefused) {
  TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const std::string validate = "validate --controller " + Quote(dir / "c.yaml") + " --trajectory square -o " +
                               Quote(dir / "r.json") + " ";
  const struct {
    std::string args, key, expected;
  } cases[] = {
      {"--max-distance-error nan", "--max-distance-error", "found nan, expected a number > 0"},
      {"--max-distance-error -1", "--max-distance-error", "found -1, expected a number > 0"},
      {"--max-e-h -0.5", "--max-e-h", "found -0.5, expected a number >= 0"},
      {"--speeds 0.5,NaN", "--speeds", "found 'NaN', expected a number (not NaN)"},
      {"--seed -1", "--seed", "found '-1', expected a whole number in [0, 18446744073709551615]"},
      {"--seed 99999999999999999999999", "--seed", "expected a whole number in [0, 18446744073709551615]"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    ExpectBadInput(RunCli(validate + c.args), {c.key, c.expected});
    EXPECT_FALSE(fs::exists(dir / "r.json"));
  }
  ExpectBadInput(RunCli(validate + "--samples 4 --min-pass-share nan"), {"--min-pass-share", "not NaN"});
  ExpectBadInput(RunCli(validate + "--samples 4 --replay -7"), {"--replay: found -7, expected a sample index >= 0"});
}

// A trajectory, speed or window given twice would run and count the same cases twice.
TEST(ListOptions, AValueGivenTwiceIsRefused) {
  TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const std::string c = " --controller " + Quote(dir / "c.yaml") + " ";
  const struct {
    std::string args, expected;
  } cases[] = {
      {"validate" + c + "--trajectory square --trajectory eight square", "--trajectory: square given twice"},
      {"sweep" + c + "--trajectory eight --speeds 0.5,0.75,0.5", "--speeds: 0.5 m/s given twice"},
      {"autotune" + c + "--trajectory eight square eight", "--trajectory: eight given twice"},
      {"validate" + c + "--trajectory eight 8", "--trajectory: 8 given twice (as eight)"},
      {"validate" + c + "--trajectory square --speeds 0.5 --windows 4,8,4", "--windows: 4 given twice"},
  };
  for (const auto& x : cases) {
    SCOPED_TRACE(x.args);
    ExpectBadInput(RunCli(x.args + " -o " + Quote(dir / "r.json")), {x.expected, "expected each value once"});
    EXPECT_FALSE(fs::exists(dir / "r.json"));
  }
}

// autotune searched a time window up to 1e300 s, ran 10^9 evaluations if NLopt let it, and clamped
// a lead start outside [0, --max-lead] without a word.
TEST(AutotuneOptions, BoundsOfTheSearchAreChecked) {
  TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const std::string autotune = "autotune --controller " + Quote(dir / "c.yaml") + " --plant ideal --trajectory square ";
  const struct {
    std::string args, expected;
  } cases[] = {
      {"--min-window 1e-300 --max-window 1e300", "expected time windows within [0.001, 10] s"},
      {"--max-window 11", "--max-window 11 s"},
      {"--max-evaluations 1000000000", "--max-evaluations: found 1000000000, expected 1 to 10000"},
      {"--search-lead --lead-start 1e9", "--lead-start: found 1000000000 s, expected a lead in [0, 0.4] s"},
      {"--search-lead --lead-start -5", "--lead-start: found -5 s"},
  };
  for (const auto& x : cases) {
    SCOPED_TRACE(x.args);
    ExpectBadInput(RunCli(autotune + x.args + " -o " + Quote(dir / "t.yaml")), {x.expected});
    EXPECT_FALSE(fs::exists(dir / "t.yaml"));
  }
}

// A failed command made its --plots folder (and the folders above it) before the runs and left
// them empty. Folders that existed before are kept, empty or not.
TEST(OutputFolders, AFailedCommandLeavesNoNewEmptyFolderBehind) {
  TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const CliResult r = RunCli("validate --controller " + Quote(dir / "c.yaml") + " --trajectory square --speeds inf -o " +
                             Quote(dir / "w/r.json") + " --plots " + Quote(dir / "w/plots"));
  ExpectBadInput(r, {"speed = inf m/s"});
  EXPECT_FALSE(fs::exists(dir / "w"));
  fs::create_directories(dir / "kept/plots");
  ExpectBadInput(RunCli("validate --controller " + Quote(dir / "c.yaml") + " --trajectory square --speeds inf -o " +
                        Quote(dir / "kept/r.json") + " --plots " + Quote(dir / "kept/plots")),
                 {"speed = inf m/s"});
  EXPECT_TRUE(fs::is_directory(dir / "kept/plots"));
}

}  // namespace
}  // namespace omnitune::testing
