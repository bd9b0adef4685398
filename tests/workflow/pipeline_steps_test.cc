// The pipeline composed of the library's steps (workflow/steps.h): the step functions give what the
// subcommands write, a step that fails inside the pipeline gives its own message and exit code
// and leaves no folder behind, and the documents name the output folder, never the temporary one.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "omnitune/workflow/steps.h"
#include "testing/test_util.h"

namespace omnitune::workflow {
namespace {

namespace fs = std::filesystem;
using ::omnitune::testing::ReadFile;
using ::omnitune::testing::RunCli;
using ::omnitune::testing::SourceDir;
using ::omnitune::testing::TempDir;
using ::testing::HasSubstr;
using ::testing::Not;

const std::string kSimDataset = SourceDir() + "/datasets/sim-5dpo/dataset.yaml";

// Entries of `dir` other than `keep` (a temporary folder left behind shows up here).
int OtherEntries(const std::string& dir, const std::string& keep) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename() == keep ? 0 : 1;
  return n;
}

// ident -> tune through the step functions, in this process, gives the controller that the
// subcommands write through their files: the same functions behind both.
TEST(PipelineSteps, IdentThenTuneInProcessGivesTheControllerTheCommandsWrite) {
  TempDir dir;
  GlobalOptions g;
  g.quiet = true;
  IdentStepOptions io;
  io.manifest = kSimDataset;
  const IdentStepResult ident = RunIdentStep(io, g);
  ASSERT_GT(ident.report.valid_count(), 0u);
  const tuning::ModelsInput models = tuning::ParseModels(ident.document, "models.json");
  ASSERT_TRUE(models.has_body);
  DeadzoneStepOptions dzo;
  dzo.manifest = kSimDataset;
  const DeadzoneStepResult dz = RunDeadzoneStep(dzo, g);
  ASSERT_TRUE(dz.failures.empty());
  TuneStepOptions to;
  const TuneStepResult tune = RunTuneStep(to, models, DeadzoneInputOf(dz, "deadzone.json"), g);
  ASSERT_EQ(tune.result.status, tuning::TuneResult::Status::kOk);

  ASSERT_EQ(RunCli("-q ident '" + kSimDataset + "' -o '" + (dir / "models.json") + "'").code, 0);
  ASSERT_EQ(RunCli("-q deadzone '" + kSimDataset + "' -o '" + (dir / "deadzone.json") + "'").code, 0);
  const auto t = RunCli("-q tune --models '" + (dir / "models.json") + "' --deadzone '" + (dir / "deadzone.json") +
                        "' -o '" + (dir / "controller.yaml") + "'");
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_EQ(ReadFile(dir / "models.json"), ident.document);
  EXPECT_EQ(ReadFile(dir / "deadzone.json"), dz.text);
  EXPECT_EQ(ReadFile(dir / "controller.yaml"), tuning::WriteControllerYaml(tune.result.config));
}

TEST(PipelineSteps, ParseModelsNamesTheFileItStandsFor) {
  try {
    (void)tuning::ParseModels("{\"format\": \"omnitune-models/1\"}", "out/models.json");
    FAIL() << "a models document without a model was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("out/models.json"));
    EXPECT_THAT(e.what(), HasSubstr("model"));
  }
  EXPECT_THROW((void)tuning::ParseModels("{", "out/models.json"), std::invalid_argument);
}

// A step's own bad input, found after ident, deadzone and tune have written their files into the
// work folder: the step's message and exit code 2, and no folder left.
TEST(PipelineSteps, AFailingStepGivesItsOwnMessageAndLeavesNoFolder) {
  TempDir dir;
  const auto r = RunCli("-q pipeline '" + kSimDataset + "' -o '" + (dir / "out") +
                        "' --plant ideal --validate-args=--trajectory,square,--record,/dev/null/runs");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("omnitune validate: error: --record: cannot create folder '/dev/null/runs'"));
  EXPECT_THAT(r.err, HasSubstr("left as it was"));
  EXPECT_THAT(r.err, Not(HasSubstr(".tmp")));
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_EQ(OtherEntries(dir.path(), ""), 0);
}

// --tune-args and --validate-args are read by the steps' own option definitions before any work.
TEST(PipelineSteps, AnUnknownStepOptionFailsBeforeAnyWork) {
  TempDir dir;
  const auto r = RunCli("-q pipeline '" + kSimDataset + "' -o '" + (dir / "out") + "' --tune-args=--settling,0.5");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--tune-args: '--settling' is not an option of tune"));
  EXPECT_THAT(r.err, Not(HasSubstr("pipeline: ident")));
  EXPECT_EQ(OtherEntries(dir.path(), ""), 0);
  const auto v = RunCli("-q pipeline '" + kSimDataset + "' -o '" + (dir / "out") + "' --validate-args=--speeds,fast");
  EXPECT_EQ(v.code, 2);
  EXPECT_THAT(v.err, HasSubstr("--validate-args: "));
  EXPECT_THAT(v.err, HasSubstr("fast"));
  EXPECT_EQ(OtherEntries(dir.path(), ""), 0);
}

// A validation that fails its acceptance: exit 1, and the folder with its report is still
// written (the verdict is a result); no document names the temporary folder. --tune-args reach
// tune (an option whose "given" state matters: --wheel-period).
TEST(PipelineSteps, ARejectedValidationGivesExitOneWithTheReport) {
  TempDir dir;
  const auto r = RunCli("-q pipeline '" + kSimDataset + "' -o '" + (dir / "out") +
                        "' --plant ideal --tune-args=--wheel-period,0.02"
                        " --validate-args=--trajectory,square,--speeds,1.0,--max-distance-error,1e-6");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(ReadFile(dir / "out/controller.yaml"), HasSubstr("period: 0.02,"));
  EXPECT_THAT(ReadFile(dir / "out/report.md"), HasSubstr("Accepted: no"));
  EXPECT_EQ(OtherEntries(dir.path(), "out"), 0);
  for (const auto& e : fs::recursive_directory_iterator(dir / "out")) {
    if (!e.is_regular_file() || e.path().extension() == ".png") continue;
    const std::string text = ReadFile(e.path().string());
    EXPECT_EQ(text.find(".tmp"), std::string::npos) << e.path();
  }
  EXPECT_THAT(ReadFile(dir / "out/validation.json"), HasSubstr("\"controller\": \"" + (dir / "out/controller.yaml") + "\""));
}

}  // namespace
}  // namespace omnitune::workflow
