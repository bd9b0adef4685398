// File-system failures on real file systems: a full disk and a read-only one are tmpfs mounts in
// a private mount namespace (`unshare -r -m`, no privileges needed), so the system itself gives
// ENOSPC and EROFS. Every command exits 2 naming the path and the reason, and leaves no partial
// file (nor its temporary) behind.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "omnitune/common/output.h"
#include "testing/cli_expect.h"
#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

bool CanMountPrivately() {
  return std::system("unshare -r -m sh -c 'mount -t tmpfs tmpfs /mnt' >/dev/null 2>&1") == 0;
}

// Runs `script` (bash) in a private mount namespace with a tmpfs of `kib` KiB at $M, filled up to
// `free_kib` KiB free (or read-only when free_kib < 0); its stdout is returned, the exit status of
// the script's last command in *status.
std::string InMount(const TempDir& dir, int kib, int free_kib, const std::string& script) {
  const std::string mnt = dir / "mnt";
  fs::create_directories(mnt);
  std::string prelude = "set -u\nM=" + Quote(mnt) + "\nmount -t tmpfs -o size=" + std::to_string(kib) + "k tmpfs \"$M\"\n";
  if (free_kib >= 0) {
    prelude += "dd if=/dev/zero of=\"$M/fill\" bs=1k count=" + std::to_string(kib - free_kib) + " 2>/dev/null\n";
  } else {
    prelude += "mkdir -p \"$M/existing\"\nmount -o remount,ro \"$M\"\n";
  }
  WriteFile(dir / "script.sh", prelude + "B=" + Quote(OMNITUNE_BIN) + "\nD=" + Quote(SourceDir() + "/datasets/example/dataset.yaml") +
                                   "\nR=" + Quote(SourceDir() + "/plant/robots/5dpo-msl.yaml") + "\nP=" +
                                   Quote(SourceDir() + "/datasets/sim-5dpo/plan.yaml") + "\n" + script);
  const std::string out = dir / "out.txt";
  (void)std::system(("unshare -r -m bash " + Quote(dir / "script.sh") + " >" + Quote(out) + " 2>&1").c_str());
  return ReadFile(out);
}

// "name rc files" per command: the command's exit code, its message, and what is left.
constexpr const char* kRun =
    "run() { name=$1; shift; timeout 60 \"$B\" -q \"$@\" >/dev/null 2>\"$M/../err_$name\"; "
    "echo \"$name rc=$?\"; head -c 300 \"$M/../err_$name\"; echo; }\n"
    "left() { echo \"left: $(cd \"$M\" && find . -type f ! -name fill | sort | tr '\\n' ' ')\"; }\n";

TEST(FileSystemCli, AFullDiskGivesExit2WithTheReasonAndNoPartialFile) {
  if (!CanMountPrivately()) GTEST_SKIP() << "unshare -r -m (util-linux) cannot mount a private tmpfs here";
  const TempDir dir;
  // 90 KiB free: the models and dead-zone files fit (21 and 11 KB), the plots do not (the
  // dead-zone trial's PNG is 100 KB).
  const std::string out = InMount(dir, 400, 90,
                                  std::string(kRun) +
                                      "cd \"$M\"\n"
                                      "run ident ident \"$D\" -o m.json --plots p\n"
                                      "run deadzone deadzone \"$D\" -o d.json --plots dz\n"
                                      "run simulate simulate --robot \"$R\" --plan \"$P\" -o sim\n"
                                      "run pipeline pipeline \"$D\" -o out\n"
                                      "left\n"
                                      "for f in $(find . -name '*.png'); do tail -c 8 \"$f\" | grep -q IEND || echo \"cut $f\"; done\n");
  EXPECT_THAT(out, HasSubstr("ident rc=2"));
  EXPECT_THAT(out, HasSubstr("deadzone rc=2"));
  EXPECT_THAT(out, HasSubstr("simulate rc=2"));
  EXPECT_THAT(out, HasSubstr("pipeline rc=2"));
  EXPECT_THAT(out, HasSubstr("No space left on device")) << out;
  EXPECT_THAT(out, HasSubstr("write failed")) << out;
  EXPECT_THAT(out, ::testing::Not(HasSubstr("internal error"))) << out;
  EXPECT_THAT(out, ::testing::Not(HasSubstr("cut "))) << out;   // every PNG left is whole
  EXPECT_THAT(out, ::testing::Not(HasSubstr(".tmp"))) << out;   // no temporary left behind
  std::printf("%s", out.c_str());
}

TEST(FileSystemCli, AReadOnlyFileSystemGivesExit2) {
  if (!CanMountPrivately()) GTEST_SKIP() << "unshare -r -m (util-linux) cannot mount a private tmpfs here";
  const TempDir dir;
  const std::string out = InMount(dir, 400, -1,
                                  std::string(kRun) +
                                      "cd \"$M\"\n"
                                      "run ident ident \"$D\" -o m.json\n"
                                      "run simulate simulate --robot \"$R\" --plan \"$P\" -o sim\n"
                                      "run pipeline pipeline \"$D\" -o out\n"
                                      "run ident-plots ident \"$D\" -o ../m.json --plots existing\n");
  EXPECT_THAT(out, HasSubstr("ident rc=2"));
  EXPECT_THAT(out, HasSubstr("simulate rc=2"));
  EXPECT_THAT(out, HasSubstr("pipeline rc=2"));
  EXPECT_THAT(out, HasSubstr("ident-plots rc=2"));
  EXPECT_THAT(out, HasSubstr("Read-only file system")) << out;
  EXPECT_THAT(out, ::testing::Not(HasSubstr("internal error"))) << out;
}

TEST(FileSystemCli, EmptyAndLongOutputNames) {
  const TempDir dir;
  WriteFile(dir / "models.json", kPaperModelsJson);
  const std::string dataset = SourceDir() + "/datasets/example/dataset.yaml";
  for (const std::string& cmd : {"ident " + Quote(dataset), "deadzone " + Quote(dataset),
                                 "tune --models " + Quote(dir / "models.json"), "pipeline " + Quote(dataset)}) {
    const CliResult r = RunCli(cmd + " -o ''");
    EXPECT_EQ(r.code, 2) << cmd << ": " << r.err;
    EXPECT_THAT(r.err, HasSubstr("empty")) << r.err;
  }
  // A 250-byte file name is a valid name: the temporary file beside it must not be longer.
  const std::string name = std::string(245, 'm') + ".json";
  const CliResult r = RunCli("-q ident " + Quote(dataset) + " -o " + Quote(dir / name));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / name));
}

// Several outputs of one command: all or none (calibrate's robot file and report, say).
TEST(WriteFilesAtomic, AnOutputThatFailsLeavesTheOthersAsTheyWere) {
  const TempDir dir;
  WriteFile(dir / "a.yaml", "old\n");
  EXPECT_THROW(common::WriteFilesAtomic({{dir / "a.yaml", "new\n"}, {"/dev/full", "report\n"}}), std::invalid_argument);
  EXPECT_EQ(ReadFile(dir / "a.yaml"), "old\n");
  EXPECT_THROW(common::WriteFilesAtomic({{dir / "a.yaml", "new\n"}, {"", "x"}}), std::invalid_argument);
  EXPECT_EQ(ReadFile(dir / "a.yaml"), "old\n");
  for (const auto& e : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
  common::WriteFilesAtomic({{dir / "a.yaml", "new\n"}, {dir / "b.yaml", "b\n"}});
  EXPECT_EQ(ReadFile(dir / "a.yaml"), "new\n");
  EXPECT_EQ(ReadFile(dir / "b.yaml"), "b\n");
}

}  // namespace
}  // namespace omnitune::testing
