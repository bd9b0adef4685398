// What a first-time user meets on the command line (issue 14): messages that point at the
// right help, defaults and global flags in every command's help, no silent overwrite, verdict
// and "wrote" lines, units in the tables, progress lines, the short form of inspect.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::app {
namespace {

namespace fs = std::filesystem;
using ::omnitune::testing::CliResult;
using ::omnitune::testing::ReadFile;
using ::omnitune::testing::RunCli;
using ::omnitune::testing::SourceDir;
using ::omnitune::testing::TempDir;
using ::omnitune::testing::WriteFile;
using ::omnitune::testing::kPaperControllerYaml;
using ::testing::HasSubstr;
using ::testing::Not;

const std::string kSim = SourceDir() + "/datasets/sim-5dpo/dataset.yaml";

// Runs omnitune with `dir` as the working folder.
CliResult RunIn(const fs::path& dir, const std::string& args) {
  const TempDir tmp;
  const std::string out = tmp / "stdout", err = tmp / "stderr";
  const std::string cmd = "cd '" + dir.string() + "' && '" + OMNITUNE_BIN + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  return r;
}

TEST(CliMessages, AFolderAsTheManifestIsBadInput) {
  TempDir dir;
  for (const char* cmd : {"inspect", "ident", "deadzone", "pipeline"}) {
    const auto r = RunCli(std::string(cmd) + " '" + dir.path().string() + "'" +
                          (std::string(cmd) == "pipeline" ? " -o '" + (dir / "out") + "'" : ""));
    EXPECT_EQ(r.code, 2) << cmd << ": " << r.err;
    EXPECT_THAT(r.err, HasSubstr("is a folder")) << cmd;
    EXPECT_THAT(r.err, Not(HasSubstr("internal error"))) << cmd;
  }
}

TEST(CliMessages, IdentWithoutOutputDoesNotReplaceAnExistingModelsFile) {
  TempDir dir;
  WriteFile(dir / "models.json", "mine\n");
  auto r = RunIn(dir.path(), "-q ident '" + kSim + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("-o not given and 'models.json' exists"));
  EXPECT_EQ(ReadFile(dir / "models.json"), "mine\n");
  // Given explicitly, the same path is replaced.
  r = RunIn(dir.path(), "-q ident '" + kSim + "' -o models.json");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(ReadFile(dir / "models.json"), HasSubstr("omnitune-models/1"));
  // Without an existing file, the default is written as before.
  fs::remove(dir / "models.json");
  r = RunIn(dir.path(), "-q ident '" + kSim + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "models.json"));
}

TEST(CliMessages, DeadzoneWithoutOutputDoesNotReplaceAnExistingFile) {
  TempDir dir;
  WriteFile(dir / "deadzone.json", "mine\n");
  const auto r = RunIn(dir.path(), "-q deadzone '" + kSim + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(ReadFile(dir / "deadzone.json"), "mine\n");
}

TEST(CliMessages, HelpShowsDefaultsAndTheGlobalFlags) {
  for (const char* cmd : {"inspect", "ident", "deadzone", "tune", "simulate", "validate", "sweep", "autotune",
                          "export", "score", "calibrate", "pipeline", "check", "experiment"}) {
    const auto r = RunCli(std::string(cmd) + " --help");
    EXPECT_EQ(r.code, 0) << cmd;
    EXPECT_THAT(r.out, HasSubstr("--json")) << cmd;
    EXPECT_THAT(r.out, HasSubstr("-q,--quiet")) << cmd;
  }
  const auto r = RunCli("ident --help");
  EXPECT_THAT(r.out, HasSubstr("=fit"));
  EXPECT_THAT(r.out, HasSubstr("=models.json"));
  EXPECT_THAT(RunCli("validate --help").out, HasSubstr("=bullet"));
}

TEST(CliMessages, AMissingOptionPointsAtTheCommandsHelp) {
  const auto r = RunCli("validate");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--controller is required"));
  EXPECT_THAT(r.err, HasSubstr("omnitune validate --help"));
}

TEST(CliMessages, AnUnknownOptionIsEchoedAsTypedWithASuggestion) {
  TempDir dir;
  const auto r = RunCli("tune --models '" + (dir / "m.json") + "' --settling 0.5");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("unknown option '--settling' (did you mean --settling-time?)"));
  EXPECT_THAT(r.err, HasSubstr("omnitune tune --help"));
  EXPECT_THAT(r.err, Not(HasSubstr("0.5 --settling")));
  const auto typo = RunCli("validate --controler c.yaml");
  EXPECT_THAT(typo.err, HasSubstr("did you mean --controller?"));
}

TEST(CliMessages, ValidatePrintsAVerdictAndUnitsAndProgress) {
  TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const auto r = RunCli("validate --plant ideal --controller '" + (dir / "c.yaml") +
                        "' --trajectory square --speeds 1.0 -o '" + (dir / "v.json") + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("verdict: accepted"));
  EXPECT_THAT(r.out, HasSubstr("[m/s]"));
  EXPECT_THAT(r.out, HasSubstr("[deg]"));
  // Not a terminal: plain lines, the closing one with the count.
  EXPECT_THAT(r.err, HasSubstr("validate: 1/1 runs in"));
  EXPECT_THAT(r.err, HasSubstr("wrote " + (dir / "v.json")));
  const auto quiet = RunCli("-q validate --plant ideal --controller '" + (dir / "c.yaml") +
                            "' --trajectory square --speeds 1.0");
  EXPECT_EQ(quiet.err, "");
  const auto rejected = RunCli("validate --plant ideal --controller '" + (dir / "c.yaml") +
                               "' --trajectory square --speeds 1.0 --max-distance-error 0.0001");
  EXPECT_EQ(rejected.code, 1);
  EXPECT_THAT(rejected.out, HasSubstr("verdict: rejected"));
}

TEST(CliMessages, ExportWithOutputSaysWhatItWrote) {
  TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const auto r = RunCli("export --controller '" + (dir / "c.yaml") + "' --format json -o '" + (dir / "c.json") + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("wrote " + (dir / "c.json") + " (json)"));
}

TEST(CliMessages, TuneMarginsSayGainMarginAsRatioAndDb) {
  TempDir dir;
  ASSERT_EQ(RunCli("-q ident '" + kSim + "' -o '" + (dir / "m.json") + "'").code, 0);
  const auto r = RunCli("tune --models '" + (dir / "m.json") + "' -o '" + (dir / "c.yaml") + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("[ratio]"));
  EXPECT_THAT(r.out, HasSubstr("[dB]"));
}

TEST(CliMessages, AutotuneShowsProgressWroteAndTheRecheckedMargins) {
  TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const auto r = RunCli("autotune --plant ideal --controller '" + (dir / "c.yaml") +
                        "' --trajectory square --speeds 1.0 --max-evaluations 3 --window-only -o '" +
                        (dir / "better.yaml") + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("autotune: 3/3 evaluations in"));
  EXPECT_THAT(r.err, HasSubstr("wrote " + (dir / "better.yaml")));
  EXPECT_THAT(r.out, HasSubstr("margins (re-checked on the new gains"));
  EXPECT_THAT(r.out, HasSubstr("wheel_pi"));
}

TEST(CliMessages, InspectHasAShortForm) {
  const auto full = RunCli("-q inspect '" + kSim + "'");
  const auto brief = RunCli("-q inspect --brief '" + kSim + "'");
  EXPECT_EQ(brief.code, 0) << brief.err;
  const auto lines = [](const std::string& s) { return std::count(s.begin(), s.end(), '\n'); };
  EXPECT_LE(lines(brief.out), 16);  // header, robot, column names, 12 experiments
  EXPECT_GT(lines(full.out), 3 * lines(brief.out));
  EXPECT_THAT(brief.out, HasSubstr("rate [Hz]"));
}

TEST(CliMessages, IdentExplainsTheStepsLeftOutOnPurpose) {
  TempDir dir;
  const auto r = RunCli("ident '" + kSim + "' -o '" + (dir / "m.json") + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("steps from or to zero left out on purpose"));
  // The table's rows are numbered as the plots are.
  EXPECT_THAT(r.out, HasSubstr("seg exp"));
}

TEST(CliMessages, TheBundledExampleGivesAClearErrorNamingNoTemporaryFolder) {
  TempDir dir;
  const auto r = RunCli("pipeline '" + SourceDir() + "/datasets/example/dataset.yaml' -o '" + (dir / "out") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("no valid body_step experiment for motion vn, w"));
  EXPECT_THAT(r.err, Not(HasSubstr(".tmp")));
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// The pipeline's headings and "wrote" lines: checked on the report test's run (report_cli_test.cc).

}  // namespace
}  // namespace omnitune::app
