// Input that was accepted although it is wrong (issue 40): now refused with exit 2, naming the
// key or column.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "testing/cli_expect.h"
#include "testing/test_util.h"

namespace omnitune::testing {
namespace {

using ::testing::HasSubstr;

std::string StepLog(const std::string& header) {
  std::string s = header + "\n";
  for (int k = 0; k < 60; ++k) {
    s += std::to_string(0.01 * k) + ",12," + (k < 20 ? "100" : "500") + ",2,3," + (k < 22 ? "10" : "40") + "\n";
  }
  return s;
}

std::string Manifest(const std::string& input, const std::string& output) {
  return "format: omnitune-dataset/1\nname: c\nexperiments:\n  - kind: wheel_step\n    motion: v\n    file: log.csv\n"
         "    input: " + input + "\n    output: " + output + "\n";
}

TEST(WrongInputCli, OneChannelGivenTwiceAsOutputsIsRefused) {
  const TempDir dir;
  WriteFile(dir / "log.csv", StepLog("t,vbatt,pwm,a,b,o"));
  WriteFile(dir / "m.yaml", Manifest("[vbatt, pwm]", "[o, o]"));
  const CliResult r = RunCli("ident " + Quote(dir / "m.yaml") + " -o " + Quote(dir / "out.json"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("m.yaml:8:13: experiments[0].output: 'o' given twice (positions 0 and 1)"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.json"));
}

TEST(WrongInputCli, AHeaderNameThatClashesWithANumberedRepeatIsRefused) {
  const TempDir dir;
  WriteFile(dir / "log.csv", StepLog("t,vbatt,pwm,pwm,pwm#2,o"));
  WriteFile(dir / "m.yaml", Manifest("[pwm#1]", "[o]"));
  const CliResult r = RunCli("ident " + Quote(dir / "m.yaml") + " -o " + Quote(dir / "out.json"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("log.csv: column 5 is named 'pwm#2', which also names column 4"));
}

// A trial label that is not UTF-8 ended in exit 3 (json type_error 316) when the document was
// written: it is written with a replacement character.
TEST(WrongInputCli, ATrialLabelThatIsNotUtf8IsWrittenNotACrash) {
  const TempDir dir;
  WriteFile(dir / "t.csv", "trial,v_V,vn_V,w_V\nA\xff\xfe,1.2,1.3,1.1\nB,1.25,1.35,1.15\nC,1.3,1.3,1.2\n");
  const CliResult r = RunCli("-q deadzone --table " + Quote(dir / "t.csv") + " -o " + Quote(dir / "dz.json"));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(ReadFile(dir / "dz.json"), HasSubstr("\xef\xbf\xbd"));  // U+FFFD
}

// Issue 41: an empty manifest said "empty.yaml: : found nothing"; --input-limit took an integer up
// to 1024 for what may be a voltage or PWM counts.
TEST(WrongInputCli, AnEmptyManifestAndTheInputLimitSayWhatTheyAre) {
  const TempDir dir;
  WriteFile(dir / "empty.yaml", "# nothing here\n");
  CliResult r = RunCli("ident " + Quote(dir / "empty.yaml") + " -o " + Quote(dir / "m.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("empty.yaml: the file holds no YAML document (empty, or comments only)"));
  const std::string dataset = Quote(SourceDir() + "/datasets/example/dataset.yaml");
  r = RunCli("-q ident " + dataset + " --input-limit 1023.5 -o " + Quote(dir / "m.json"));
  EXPECT_EQ(r.code, 0) << r.err;
  r = RunCli("ident " + dataset + " --input-limit -1 -o " + Quote(dir / "m.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--input-limit: found '-1', expected a number >= 0"));
}

// Issue 41: a wheel_step without `motion` (motor logs alone) was shown as motion v by inspect.
TEST(WrongInputCli, InspectShowsNoMotionForAMotorOnlyExperiment) {
  const TempDir dir;
  WriteFile(dir / "log.csv", StepLog("t,vbatt,pwm,a,b,o"));
  std::string manifest = Manifest("[pwm]", "[o]");
  manifest.erase(manifest.find("    motion: v\n"), std::string("    motion: v\n").size());
  WriteFile(dir / "m.yaml", manifest);
  const CliResult r = RunCli("--json inspect " + Quote(dir / "m.yaml"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("\"motion\": \"-\"")) << r.out;
}

TEST(WrongInputCli, AnOutOfRangeCpuCountGetsAShortMessage) {
  const CliResult r = RunCli("validate --controller x.yaml --slurm-cpus 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--slurm-cpus: Value 0 not in range 1 to 1024"));
  EXPECT_LT(r.err.size(), 200u) << r.err;
}

}  // namespace
}  // namespace omnitune::testing
