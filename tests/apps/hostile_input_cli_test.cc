// Inputs a hostile user tries on the built binary (issue 15, second pass): special files where
// a file is expected or written, output folders that hold the inputs, shard documents of the
// wrong shape, and accepted values that would run for hours. Each ends in exit 2 with a located,
// bounded message (or in the normal result), never a crash, an exit 3, a hang or a lost file.
#pragma GCC diagnostic ignored "-Wnull-dereference"  // see export_cli_test.cc
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

#include "testing/cli_expect.h"
#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::string ExampleFolder() { return SourceDir() + "/datasets/example"; }

void CopyExample(const fs::path& to) {
  fs::create_directories(to);
  for (const auto& e : fs::directory_iterator(ExampleFolder())) fs::copy_file(e.path(), to / e.path().filename());
}

// ---- special files where a file is read ----

// A FIFO blocked the reader (no writer ever comes) and /dev/zero never ends: both hung inspect
// and ident until killed. They are refused before they are opened.
TEST(SpecialFileCli, FifoOrDeviceAsManifestOrLogIsRefusedWithoutBlocking) {
  const TempDir dir;
  CopyExample(dir / "ds");
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0644), 0);
  ExpectBadInput(RunCli("inspect " + Quote(dir / "fifo")), {dir / "fifo", "FIFO"});
  const std::string manifest = ReadFile(dir / "ds/dataset.yaml");
  for (const std::string& target : {dir / "fifo", std::string("/dev/zero")}) {
    SCOPED_TRACE(target);
    WriteFile(dir / "ds/dataset.yaml", Replace(manifest, "file: wheel_v.csv", "file: " + target));
    ExpectBadInput(RunCli("inspect " + Quote(dir / "ds/dataset.yaml")),
                   {dir / "ds/dataset.yaml", "experiments[0].file", "not a regular file"});
    // The same through a symbolic link with an innocent name.
    fs::remove(dir / "ds/link.csv");
    fs::create_symlink(target, dir / "ds/link.csv");
    WriteFile(dir / "ds/dataset.yaml", Replace(manifest, "file: wheel_v.csv", "file: link.csv"));
    ExpectBadInput(RunCli("-q ident " + Quote(dir / "ds/dataset.yaml") + " -o " + Quote(dir / "m.json")),
                   {"experiments[0].file", "not a regular file"});
    EXPECT_FALSE(fs::exists(dir / "m.json"));
  }
}

// A regular file whose read fails (EIO from /proc/self/mem) let a stream exception escape as
// exit 3 from the JSON readers (merge, validate --models).
TEST(SpecialFileCli, ReadErrorInAJsonInputIsBadInput) {
  ExpectBadInput(RunCli("merge /proc/self/mem"), {"/proc/self/mem"});
}

// ---- special files where a file is written ----

// As root, `-o /dev/null` renamed the temporary file over the device: /dev/null became a
// regular file. A FIFO (the same code path, safe to test) is now written in place, and one that
// no process reads is refused instead of blocking.
TEST(SpecialFileCli, OutputToAFifoIsWrittenInPlace) {
  const TempDir dir;
  WriteFile(dir / "models.json", kPaperModelsJson);
  const std::string fifo = dir / "out.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  ExpectBadInput(RunCli("-q tune --models " + Quote(dir / "models.json") + " -o " + Quote(fifo)),
                 {fifo, "no process reads"});
  auto reader = std::async(std::launch::async, [&]() {
    std::ifstream in(fifo);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  });
  const CliResult r = RunCli("-q tune --models " + Quote(dir / "models.json") + " -o " + Quote(fifo));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(reader.get(), HasSubstr("format: omnitune-controller/1"));
  EXPECT_TRUE(fs::is_fifo(fifo));
}

// `-o /dev/stdout` with stdout redirected to a file renamed the temporary file over /dev/stdout:
// as root the system's /dev/stdout became a regular file, and the result never reached the
// redirection. A path that ends at one of the process's descriptors is written to it, at its
// offset (`>>` appends). The test's own link to /proc/self/fd/1 is what the old code would have
// replaced, harmlessly; /dev/stdout itself is checked after the fix.
TEST(SpecialFileCli, OutputToThisProcesssDescriptorIsWrittenThere) {
  const TempDir dir;
  WriteFile(dir / "models.json", kPaperModelsJson);
  const std::string tune = "-q tune --models " + Quote(dir / "models.json") + " -o ";
  fs::create_symlink("/proc/self/fd/1", dir / "to-stdout");
  for (const std::string& out : {dir / "to-stdout", std::string("/dev/stdout"), std::string("/dev/fd/1"),
                                  std::string("-")}) {
    SCOPED_TRACE(out);
    const CliResult r = RunCli(tune + Quote(out));
    EXPECT_EQ(r.code, 0) << r.err;
    // Stdout holds the output alone: the tables for people went to stderr.
    EXPECT_EQ(r.out.rfind("format: omnitune-controller/1", 0), 0u) << r.out.substr(0, 200);
    EXPECT_THAT(r.err, HasSubstr("wheel PI (IMC, eq. 5)"));
  }
  EXPECT_TRUE(fs::is_symlink(dir / "to-stdout"));
  if (!fs::is_symlink("/dev/stdout")) {  // a regression, as root: put the system's link back
    ADD_FAILURE() << "/dev/stdout was replaced";
    fs::remove("/dev/stdout");
    fs::create_symlink("/proc/self/fd/1", "/dev/stdout");
  }
  // The result document and the output cannot share stdout.
  ExpectBadInput(RunCli("--json " + tune + "-"), {"--json", "both go to standard output"});
  // Appended where the shell appends.
  WriteFile(dir / "log.txt", "earlier line\n");
  const std::string cmd = std::string("'") + OMNITUNE_BIN + "' " + tune + "/dev/stdout >>" + Quote(dir / "log.txt");
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string log = ReadFile(dir / "log.txt");
  EXPECT_EQ(log.rfind("earlier line\n", 0), 0u);
  EXPECT_THAT(log, HasSubstr("format: omnitune-controller/1"));
  // Stdout redirected onto an input is still writing over the input.
  const std::string models = ReadFile(dir / "models.json");
  const std::string over = std::string("'") + OMNITUNE_BIN + "' " + tune + "- >>" + Quote(dir / "models.json") +
                           " 2>" + Quote(dir / "err.txt");
  const int status = std::system(over.c_str());
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 2);
  EXPECT_THAT(ReadFile(dir / "err.txt"), HasSubstr("is an input of this run"));
  EXPECT_EQ(ReadFile(dir / "models.json"), models);
  // More speeds than the window table holds are named by the option, before any tuning.
  std::string speeds;
  for (int i = 0; i < 300; ++i) speeds += " " + std::to_string(0.01 * (i + 1));
  ExpectBadInput(RunCli(tune + Quote(dir / "c.yaml") + " --speeds" + speeds), {"--speeds: 300 speeds, expected at most 256"});
}

// A link named by -o was replaced by a regular file: `-o current.yaml` (a link to
// versions/v3.yaml) left v3.yaml old and the link gone. The file the link ends at is written,
// atomically, and the link stays; a link whose folder is missing, or a loop, is refused.
TEST(OutputPaths, ALinkNamedByTheOutputIsWrittenThrough) {
  const TempDir dir;
  WriteFile(dir / "models.json", kPaperModelsJson);
  const std::string tune = "-q tune --models " + Quote(dir / "models.json") + " -o ";
  fs::create_directories(dir / "versions");
  WriteFile(dir / "versions/v3.yaml", "old\n");
  fs::create_symlink("versions/v3.yaml", dir / "current.yaml");
  EXPECT_EQ(RunCli(tune + Quote(dir / "current.yaml")).code, 0);
  EXPECT_TRUE(fs::is_symlink(dir / "current.yaml"));
  EXPECT_THAT(ReadFile(dir / "versions/v3.yaml"), HasSubstr("format: omnitune-controller/1"));
  // A link to a new file in an existing folder creates it.
  fs::create_symlink("versions/v4.yaml", dir / "next.yaml");
  EXPECT_EQ(RunCli(tune + Quote(dir / "next.yaml")).code, 0);
  EXPECT_THAT(ReadFile(dir / "versions/v4.yaml"), HasSubstr("format: omnitune-controller/1"));
  fs::create_symlink("nowhere/v5.yaml", dir / "dangling.yaml");
  ExpectBadInput(RunCli(tune + Quote(dir / "dangling.yaml")), {"dangling.yaml (a link to '", "nowhere/v5.yaml')",
                                                              "nowhere' does not exist"});
  fs::create_symlink("loop-b", dir / "loop-a");
  fs::create_symlink("loop-a", dir / "loop-b");
  ExpectBadInput(RunCli(tune + Quote(dir / "loop-a")), {"loop-a", "symbolic links that loops"});
  EXPECT_TRUE(fs::is_symlink(dir / "loop-a"));
  // A link to a file this run reads is still an input.
  fs::create_symlink("models.json", dir / "models-link.json");
  ExpectBadInput(RunCli(tune + Quote(dir / "models-link.json")), {"is the --models input"});
}

// `--json ... >/dev/full` ended with exit 0 and the result lost; with stdout closed (`>&-`) the
// first file opened became descriptor 1 and could receive what was printed. Both are reported
// (exit 2), and a file written with -o is whole.
TEST(SpecialFileCli, AStandardOutputThatCannotBeWrittenIsReported) {
  const TempDir dir;
  CopyExample(dir / "ds");
  const std::string bin = std::string("'") + OMNITUNE_BIN + "' ";
  const std::string err = dir / "err.txt";
  auto run = [&](const std::string& args) {
    const int status = std::system((bin + args + " 2>" + Quote(err)).c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(run("--json inspect " + Quote(dir / "ds/dataset.yaml") + " >/dev/full"), 2);
  EXPECT_THAT(ReadFile(err), HasSubstr("omnitune inspect: error: standard output failed"));
  EXPECT_EQ(run("--json inspect " + Quote(dir / "ds/dataset.yaml") + " >&-"), 2);
  EXPECT_THAT(ReadFile(err), HasSubstr("standard output is closed"));
  WriteFile(dir / "models.json", kPaperModelsJson);
  EXPECT_EQ(run("tune --models " + Quote(dir / "models.json") + " -o " + Quote(dir / "c.yaml") + " >&-"), 2);
  EXPECT_EQ(ReadFile(dir / "c.yaml").rfind("format: omnitune-controller/1", 0), 0u);
  // Nothing printed on a closed stdout is no error.
  EXPECT_EQ(run("-q export --controller " + Quote(dir / "c.yaml") + " --format json -o " + Quote(dir / "c.json") +
                " >&-"),
            0)
      << ReadFile(err);
  EXPECT_THAT(ReadFile(dir / "c.json"), HasSubstr("\"format\": \"omnitune-runtime/1\""));
}

// In a working folder that was deleted, an output said "cannot write (permission denied?)":
// the reason is now the system's.
TEST(SpecialFileCli, AnOutputInADeletedWorkingFolderSaysWhy) {
  const TempDir dir;
  WriteFile(dir / "models.json", kPaperModelsJson);
  fs::create_directories(dir / "gone");
  const std::string cmd = "cd " + Quote(dir / "gone") + " && rmdir ../gone && '" + OMNITUNE_BIN +
                          "' -q tune --models " + Quote(dir / "models.json") + " -o c.yaml >/dev/null 2>" +
                          Quote(dir / "err.txt");
  const int status = std::system(cmd.c_str());
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 2);
  EXPECT_THAT(ReadFile(dir / "err.txt"), HasSubstr("c.yaml: cannot write (No such file or directory)"));
}

// ---- pipeline -o, which replaces its folder as a whole ----

// `pipeline DATASET -o <the dataset's folder>` replaced the folder, logs and manifest included,
// with the results; `-o` naming an unrelated folder or a file deleted it too.
TEST(PipelineOutputCli, FolderHoldingTheInputsOrNotWrittenByThePipelineIsRefused) {
  const TempDir dir;
  CopyExample(dir / "ds");
  const std::string manifest = dir / "ds/dataset.yaml";
  ExpectBadInput(RunCli("pipeline " + Quote(manifest) + " --plant ideal -o " + Quote(dir / "ds")),
                 {"-o", "holds the dataset manifest"});
  ExpectBadInput(RunCli("pipeline " + Quote(manifest) + " --plant ideal -o " + Quote(dir.path().string())),
                 {"-o", "holds the dataset manifest"});
  // A log outside the manifest's folder is an input too.
  fs::create_directories(dir / "logs");
  fs::rename(dir / "ds/wheel_v.csv", dir / "logs/wheel_v.csv");
  WriteFile(manifest, Replace(ReadFile(manifest), "file: wheel_v.csv", "file: ../logs/wheel_v.csv"));
  ExpectBadInput(RunCli("pipeline " + Quote(manifest) + " --plant ideal -o " + Quote(dir / "logs")),
                 {"-o", "holds the log"});
  fs::create_directories(dir / "mine");
  WriteFile(dir / "mine/notes.txt", "keep me");
  ExpectBadInput(RunCli("pipeline " + Quote(manifest) + " --plant ideal -o " + Quote(dir / "mine")),
                 {"-o", "no pipeline.json"});
  WriteFile(dir / "file.txt", "keep me too");
  ExpectBadInput(RunCli("pipeline " + Quote(manifest) + " --plant ideal -o " + Quote(dir / "file.txt")),
                 {"-o", "not a folder"});
  EXPECT_EQ(ReadFile(dir / "mine/notes.txt"), "keep me");
  EXPECT_EQ(ReadFile(dir / "file.txt"), "keep me too");
  EXPECT_TRUE(fs::exists(dir / "ds/body_v.csv"));
  EXPECT_TRUE(fs::exists(dir / "logs/wheel_v.csv"));
}

// The pipeline's options for validate are checked before its first step: a speed that would
// simulate for hours, or any other bad case, stops it before ident runs, and nothing is written.
TEST(PipelineArgs, ValidateArgsAreCheckedBeforeTheFirstStep) {
  const TempDir dir;
  const std::string manifest = ExampleFolder() + "/dataset.yaml";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--speeds,0.001", "square at 0.001 m/s lasts"},
      {"--speeds,1e9", "(0, 100] m/s"},
      {"--speeds,-1", "--speeds: "},
      {"--trajectory,circle", "unknown trajectory 'circle'"},
      {"--windows,99", "--windows: M = 99"},
      {"--horizon,-1", "--horizon: -1 s"}};
  for (const auto& [args, fragment] : cases) {
    const CliResult r = RunCli("pipeline " + Quote(manifest) + " --plant ideal --validate-args=" + args + " -o " +
                               Quote(dir / "out"));
    ExpectBadInput(r, {"--validate-args: ", fragment});
    EXPECT_THAT(r.out, Not(HasSubstr("== ident =="))) << args;
    EXPECT_FALSE(fs::exists(dir / "out")) << args;
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

// A robot with a 10 us physics step and 1000 + 1000 solver iterations, every value within its
// range, made a 3 s plan run for minutes (8000 times the default physics per simulated second).
// The work is bounded in default-equivalent seconds, where the run is set up.
TEST(PhysicsWork, AFineStepWithManyIterationsIsRefusedByItsCost) {
  const TempDir dir;
  std::string robot = ReadFile(PaperRobotFile());
  robot = Replace(Replace(Replace(robot, "step: 0.002 ", "step: 0.00001 "), "  solver_iterations: 8 ",
                          "  solver_iterations: 1000 "),
                  "rest_solver_iterations: 40 ", "rest_solver_iterations: 1000 ");
  WriteFile(dir / "slow.yaml", robot);
  WriteFile(dir / "plan.yaml", "format: omnitune-plan/1\nexperiments:\n"
                               "  - {kind: wheel_step, motion: w, file: a.csv, levels: [4.4], hold: 2, lead: 0.5}\n");
  ExpectBadInput(RunCli("-q simulate --robot " + Quote(dir / "slow.yaml") + " --plan " + Quote(dir / "plan.yaml") +
                        " -o " + Quote(dir / "out")),
                 {"plan.yaml on slow.yaml", "physics.step = 1e-05 s with 1000 + 1000 solver iterations",
                  "8e+03 times the default", "at most 3600 s"});
  EXPECT_FALSE(fs::exists(dir / "out"));
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  ExpectBadInput(RunCli("-q validate --controller " + Quote(dir / "c.yaml") + " --robot " + Quote(dir / "slow.yaml") +
                        " --trajectory square --speeds 1 -j 1"),
                 {"validation: square at 1 m/s", "8e+03 times the default", "at most 600 s"});
  // The ideal plant does not step the physics: the same robot runs there.
  EXPECT_EQ(RunCli("-q validate --controller " + Quote(dir / "c.yaml") + " --robot " + Quote(dir / "slow.yaml") +
                   " --plant ideal --trajectory square --speeds 1 --horizon 0.5 -j 1").code, 0);
}

// ---- outputs that would replace another output or someone else's files ----

// Two outputs of one command on the same path: the second replaced the first, exit 0
// (calibrate -o x --report x kept only the report). Refused before any work.
TEST(OutputPaths, TwoOutputsOnOnePathAreRefusedBeforeAnyWork) {
  const TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  ExpectBadInput(RunCli("validate --controller " + Quote(dir / "c.yaml") + " --plant ideal --trajectory square "
                        "--speeds 1 --horizon 0.5 -o " + Quote(dir / "v.json") + " --plots " + Quote(dir / "v.json")),
                 {"--plots: '" + dir / "v.json" + "' is also the -o output"});
  ExpectBadInput(RunCli("calibrate " + Quote(dir / "none.yaml") + " --controller " + Quote(dir / "c.yaml") + " -o " +
                        Quote(dir / "r.yaml") + " --report " + Quote(dir / "./r.yaml")),
                 {"--report", "is also the -o output"});
  EXPECT_FALSE(fs::exists(dir / "v.json"));
  EXPECT_FALSE(fs::exists(dir / "r.yaml"));
  // /dev/null may take both.
  EXPECT_EQ(RunCli("-q validate --controller " + Quote(dir / "c.yaml") + " --plant ideal --trajectory square "
                   "--speeds 1 --horizon 0.5 -j 1 -o /dev/null --plots " + Quote(dir / "plots")).code, 0);
}

// validate --record and simulate -o replaced a dataset.yaml they had not written (a user's
// dataset folder) and exited 0. An earlier recording of their own is still replaced.
TEST(OutputPaths, RecordingsDoNotReplaceSomeoneElsesManifest) {
  const TempDir dir;
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const std::string theirs = "format: omnitune-dataset/1\nname: mine\nexperiments: []\n";
  WriteFile(dir / "ds/dataset.yaml", theirs);
  const std::string record = "-q validate --controller " + Quote(dir / "c.yaml") +
                             " --plant ideal --trajectory square --speeds 1 --horizon 0.5 -j 1 --record ";
  ExpectBadInput(RunCli(record + Quote(dir / "ds")), {"--record", "holds a dataset.yaml that omnitune validate"});
  EXPECT_EQ(ReadFile(dir / "ds/dataset.yaml"), theirs);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "ds"), fs::directory_iterator()), 1);
  ASSERT_EQ(RunCli(record + Quote(dir / "rec")).code, 0);
  ASSERT_EQ(RunCli(record + Quote(dir / "rec")).code, 0);  // its own recording: replaced
  // The controller inside the recording folder: refused before the runs, nothing written.
  fs::create_directories(dir / "rec2");
  WriteFile(dir / "rec2/dataset.yaml", kPaperControllerYaml);
  ExpectBadInput(RunCli("-q validate --controller " + Quote(dir / "rec2/dataset.yaml") +
                        " --plant ideal --trajectory square --speeds 1 --horizon 0.5 -j 1 --record " +
                        Quote(dir / "rec2")),
                 {"--record"});
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "rec2"), fs::directory_iterator()), 1);
  const std::string plan = "format: omnitune-plan/1\nname: small\nexperiments:\n"
                           "  - {kind: wheel_step, motion: w, file: w.csv, levels: [4.4], hold: 0.3, lead: 0.1}\n";
  WriteFile(dir / "plan.yaml", plan);
  const std::string simulate = "-q simulate --robot " + Quote(PaperRobotFile()) + " --plan " +
                               Quote(dir / "plan.yaml") + " -o ";
  ExpectBadInput(RunCli(simulate + Quote(dir / "ds")), {"-o", "holds a dataset.yaml that omnitune simulate"});
  EXPECT_EQ(ReadFile(dir / "ds/dataset.yaml"), theirs);
  ASSERT_EQ(RunCli(simulate + Quote(dir / "sim")).code, 0);
  ASSERT_EQ(RunCli(simulate + Quote(dir / "sim")).code, 0);
}

// A file given to a step through --validate-args inside the pipeline's old output folder was
// deleted when the folder was replaced.
TEST(OutputPaths, PipelineStepFilesInsideTheOutputFolderAreRefused) {
  const TempDir dir;
  const std::string manifest = ExampleFolder() + "/dataset.yaml";
  fs::create_directories(dir / "out");
  WriteFile(dir / "out/pipeline.json", "{}");
  WriteFile(dir / "out/mine.yaml", kPaperControllerYaml);
  ExpectBadInput(RunCli("pipeline " + Quote(manifest) + " --plant ideal -o " + Quote(dir / "out") +
                        " --validate-args=--compare-paper,--paper-controller," + dir / "out/mine.yaml"),
                 {"holds the --validate-args --paper-controller"});
  ExpectBadInput(RunCli("pipeline " + Quote(manifest) + " --plant ideal -o " + Quote(dir / "out") +
                        " --validate-args=--record," + dir / "out/rec"),
                 {"holds the --validate-args --record folder"});
  EXPECT_EQ(ReadFile(dir / "out/mine.yaml"), kPaperControllerYaml);
}

// ---- merge: shard documents are input too ----

struct MergeInput : ::testing::Test {
  static inline TempDir* dir = nullptr;
  static void SetUpTestSuite() {
    dir = new TempDir;
    WriteFile(*dir / "models.json", kPaperModelsJson);
    WriteFile(*dir / "c.yaml", kPaperControllerYaml);
    for (const char* shard : {"0/2", "1/2"}) {
      const std::string out = *dir / (std::string("s") + shard[0] + ".json");
      const CliResult r = RunCli("-q validate --controller " + Quote(*dir / "c.yaml") + " --models " +
                                 Quote(*dir / "models.json") + " --plant ideal --trajectory square --speeds 1 "
                                 "--horizon 0.5 -j 1 --samples 4 --shard " + shard + " -o " + Quote(out));
      ASSERT_EQ(r.code, 0) << r.err;
    }
  }
  static void TearDownTestSuite() {
    delete dir;
    dir = nullptr;
  }
  // Merges shard 0 with shard 1 edited by `edit`.
  CliResult Merge(const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json doc = nlohmann::json::parse(ReadFile(*dir / "s1.json"));
    edit(doc);
    WriteFile(*dir / "bad.json", doc.dump());
    return RunCli("merge " + Quote(*dir / "s0.json") + " " + Quote(*dir / "bad.json") + " -o " +
                  Quote(*dir / "merged.json"));
  }
  void TearDown() override { fs::remove(*dir / "merged.json"); }
};

TEST_F(MergeInput, TheGoodShardsMerge) {
  const CliResult r = Merge([](nlohmann::json&) {});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(*dir / "merged.json"));
}

// merge counted each run's own `passed` flag: a run edited to e_d,max = 99 m (acceptance 0.25 m)
// still passed, and a negative e_h was taken as it was.
TEST_F(MergeInput, AVerdictTheMetricsDoNotGiveIsRefused) {
  ExpectBadInput(Merge([](nlohmann::json& d) {
                   d["runs"][0]["metrics"]["e_d_max"] = 99.0;
                   d["runs"][0]["passed"] = true;
                 }),
                 {"bad.json", "runs[0].passed", "found true, but its metrics give false", "at most 0.25 m"});
  ExpectBadInput(Merge([](nlohmann::json& d) { d["runs"][1]["metrics"]["e_h"] = -1.0; }),
                 {"bad.json", "runs[1].metrics.e_h", "found -1, expected a value >= 0"});
  EXPECT_FALSE(fs::exists(*dir / "merged.json"));
}

// A run out of its place named no file ("SHARDS: run 2 is sample 0").
TEST_F(MergeInput, ARunOutOfPlaceNamesItsShardFile) {
  ExpectBadInput(Merge([](nlohmann::json& d) { d["runs"][0]["sample"] = 0; }),
                 {"bad.json: runs[0]: run 2 of the merge is sample 0, expected 2"});
  EXPECT_FALSE(fs::exists(*dir / "merged.json"));
}

// A case index past the header's cases was used to index a vector: SIGSEGV.
TEST_F(MergeInput, CaseBeyondTheHeaderIsLocated) {
  ExpectBadInput(Merge([](nlohmann::json& d) { d["runs"][0]["case"] = 100'000'000; }),
                 {"bad.json", "runs[0].case", "expected below the header's 1 cases"});
  EXPECT_FALSE(fs::exists(*dir / "merged.json"));
}

// These were exits 3 (nlohmann type errors).
TEST_F(MergeInput, RecordOfTheWrongShapeIsLocated) {
  ExpectBadInput(Merge([](nlohmann::json& d) { d["runs"][0] = nlohmann::json::array({1}); }),
                 {"bad.json", "runs[0]", "expected a run record"});
  ExpectBadInput(Merge([](nlohmann::json& d) { d["runs"][1].erase("passed"); }), {"runs[1].passed", "missing"});
  ExpectBadInput(Merge([](nlohmann::json& d) { d["runs"][0]["metrics"] = 5; }), {"runs[0].metrics", "an object"});
  ExpectBadInput(Merge([](nlohmann::json& d) { d["runs"] = "none"; }), {"bad.json", "runs", "expected a list"});
  // Found by scripts/cli-mutate (two lines swapped): a metric missing from a run was read through
  // operator[] of a const document (undefined behaviour) and `"e_h": ,` was written, exit 0.
  ExpectBadInput(Merge([](nlohmann::json& d) { d["runs"][0]["metrics"].erase("e_h"); }),
                 {"bad.json", "runs[0].metrics.e_h", "missing"});
  ExpectBadInput(Merge([](nlohmann::json& d) { d["runs"][1]["metrics"]["e_d_max"] = "x"; }),
                 {"runs[1].metrics.e_d_max", "expected a number or null"});
  EXPECT_FALSE(fs::exists(*dir / "merged.json"));
}

// ---- accepted values that ran for minutes to hours ----

struct LongRuns : ::testing::Test {
  TempDir dir;
  void SetUp() override {
    WriteFile(dir / "c.yaml", kPaperControllerYaml);
    WriteFile(dir / "models.json", kPaperModelsJson);
  }
  std::string Validate(const std::string& options) {
    return "-q validate --controller " + Quote(dir / "c.yaml") + " --plant ideal --trajectory square -j 1 " + options;
  }
};

// The square at 0.001 m/s simulated 19440 s (hours of work); 1e9 m/s "passed" in no time.
TEST_F(LongRuns, SpeedOutsideTheBoundsIsRefusedWithTheLimit) {
  ExpectBadInput(RunCli(Validate("--speeds 0.001")), {"square at 0.001 m/s", "at most 600 s"});
  ExpectBadInput(RunCli(Validate("--speeds 0.01")), {"lasts 972 s of simulated time", "at most 600 s"});
  ExpectBadInput(RunCli(Validate("--speeds 1e9")), {"speed = 1000000000 m/s", "(0, 100] m/s"});
  ExpectBadInput(RunCli("-q sweep --controller " + Quote(dir / "c.yaml") +
                        " --plant ideal --trajectory square --speeds 0.001 -j 1"),
                 {"at most 600 s"});
  // A horizon makes the slow run short again (60 s at 0.01 m/s: 16 reference poses).
  const CliResult r = RunCli(Validate("--speeds 0.01 --horizon 60"));
  EXPECT_EQ(r.code, 0) << r.err;
}

// 10^9 samples ended in std::bad_alloc (exit 3).
TEST_F(LongRuns, SampleCountIsBounded) {
  ExpectBadInput(RunCli(Validate("--speeds 1 --horizon 0.5 --models " + Quote(dir / "models.json") +
                                 " --samples 1000000000")),
                 {"--samples", "at most 100000"});
}

// --pose-period 1e-9 gave std::bad_alloc (a state per delayed sample); 1e-4, accepted by the
// controller reader, ran for minutes in the margin computation.
TEST_F(LongRuns, TinyLoopPeriodsAreBoundedOrFast) {
  const std::string tune = "-q tune --models " + Quote(dir / "models.json") + " -o " + Quote(dir / "out.yaml") + " ";
  ExpectBadInput(RunCli(tune + "--pose-period 1e-9"), {"--pose-period", "[0.0001, 10] s"});
  ExpectBadInput(RunCli(tune + "--wheel-period 1e-9"), {"--wheel-period", "[0.0001, 10] s"});
  EXPECT_FALSE(fs::exists(dir / "out.yaml"));
  // 65 delayed samples in the v loop (L = 6.5 ms at 0.1 ms), 66 states: the Hessenberg path.
  WriteFile(dir / "models.json",
            Replace(kPaperModelsJson, "\"tau\": 0.121203, \"L\": 0.0", "\"tau\": 0.121203, \"L\": 0.0065"));
  const CliResult r = RunCli(tune + "--pose-period 1e-4 --force");
  EXPECT_THAT(r.code, ::testing::AnyOf(0, 1)) << r.err;
}

// Each experiment was bounded to an hour, the plan was not: 1000 trials of a 10-minute
// staircase, or many experiments of 59 minutes, simulated for days.
TEST(LongPlanCli, TheWholePlanIsBounded) {
  const TempDir dir;
  WriteFile(dir / "plan.yaml", "format: omnitune-plan/1\nname: x\nexperiments:\n  - {kind: deadzone, motion: w, "
                               "file: 'd_{n}.txt', repeat: 1000, start: 0.1, step: 0.001, stop: 1.0, hold: 0.5, "
                               "rest: 0.2, lead: 1.0}\n");
  ExpectBadInput(RunCli("-q simulate --plant ideal --robot " + Quote(SourceDir() + "/plant/robots/5dpo-msl.yaml") +
                        " --plan " + Quote(dir / "plan.yaml") + " -o " + Quote(dir / "out")),
                 {"plan.yaml", "experiments[0].repeat", "expected at most 3600 s in all"});
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(JobsCli, OutOfRangeMessageIsShortAndStatesTheLimit) {
  const CliResult r = RunCli("validate --controller x.yaml -j -1");
  ExpectBadInput(r, {"--jobs", "1024"});
  EXPECT_LT(r.err.size(), 200U) << r.err;
}

// ---- an output over an input ----

// Only tune, export, ident and deadzone compared -o with their own options: `validate -o` the
// controller, `calibrate --report` the manifest, `ident -o` one of the logs, `merge -o` a shard
// or a plan log named like the plan replaced what had been read. Every reader now records the
// files it read and no writer replaces one.
TEST(OutputOverInputCli, NoCommandReplacesAFileItRead) {
  const TempDir dir;
  CopyExample(dir / "ds");
  WriteFile(dir / "c.yaml", kPaperControllerYaml);
  const std::string log = ReadFile(dir / "ds/wheel_v.csv");
  ExpectBadInput(RunCli("-q ident " + Quote(dir / "ds/dataset.yaml") + " -o " + Quote(dir / "ds/wheel_v.csv")),
                 {"wheel_v.csv", "is an input of this run"});
  EXPECT_EQ(ReadFile(dir / "ds/wheel_v.csv"), log);
  ExpectBadInput(RunCli("-q validate --controller " + Quote(dir / "c.yaml") +
                        " --plant ideal --trajectory square --speeds 1 --horizon 0.5 -j 1 -o " + Quote(dir / "c.yaml")),
                 {"c.yaml", "is an input of this run"});
  EXPECT_EQ(ReadFile(dir / "c.yaml"), kPaperControllerYaml);
  // A plan whose log is named like the plan, written into the plan's folder.
  WriteFile(dir / "plan.yaml", "format: omnitune-plan/1\nname: x\nexperiments:\n  - {kind: wheel_step, motion: w, "
                               "file: plan.yaml, levels: [4.4], hold: 0.2, lead: 0.1}\n");
  const std::string plan = ReadFile(dir / "plan.yaml");
  ExpectBadInput(RunCli("-q simulate --plant ideal --robot " + Quote(SourceDir() + "/plant/robots/5dpo-msl.yaml") +
                        " --plan " + Quote(dir / "plan.yaml") + " -o " + Quote(dir.path().string())),
                 {"plan.yaml", "is an input of this run"});
  EXPECT_EQ(ReadFile(dir / "plan.yaml"), plan);
  EXPECT_FALSE(fs::exists(dir / "dataset.yaml"));
}

TEST_F(MergeInput, OutputOverAShardIsRefused) {
  const std::string shard = ReadFile(*dir / "s1.json");
  ExpectBadInput(RunCli("merge " + Quote(*dir / "s0.json") + " " + Quote(*dir / "s1.json") + " -o " +
                        Quote(*dir / "s1.json")),
                 {"s1.json", "is an input of this run"});
  EXPECT_EQ(ReadFile(*dir / "s1.json"), shard);
}

// ---- logs ----

// A wheel whose input and output have opposite signs (a swapped column) fits a negative gain;
// the dead-zone estimate from the steps threw "EstimateStepDeadZone: ... expected K > 0" and
// ident failed as a whole. The steps of that motor now give no dead-zone estimate.
TEST(LogCli, NegativeWheelGainDoesNotStopIdent) {
  const TempDir dir;
  CopyExample(dir / "ds");
  std::string csv = ReadFile(dir / "ds/wheel_v.csv");
  // pwm2 := pwm1 on every data row: wheel 2 is driven one way and turns the other.
  std::string out;
  std::size_t pos = 0;
  bool header = true;
  while (pos < csv.size()) {
    const std::size_t end = csv.find('\n', pos);
    std::string line = csv.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    pos = end == std::string::npos ? csv.size() : end + 1;
    if (!header && !line.empty()) {
      std::vector<std::string> cells;
      std::size_t a = 0;
      for (std::size_t b; (b = line.find(',', a)) != std::string::npos; a = b + 1) cells.push_back(line.substr(a, b - a));
      cells.push_back(line.substr(a));
      cells[3] = cells[2];
      line.clear();
      for (std::size_t i = 0; i < cells.size(); ++i) line += (i ? "," : "") + cells[i];
    }
    header = false;
    out += line + "\n";
  }
  WriteFile(dir / "ds/wheel_v.csv", out);
  const CliResult r = RunCli("-q ident " + Quote(dir / "ds/dataset.yaml") + " -o " + Quote(dir / "m.json"));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, Not(HasSubstr("EstimateStepDeadZone")));
  EXPECT_TRUE(fs::exists(dir / "m.json"));
}

}  // namespace
}  // namespace omnitune::testing
