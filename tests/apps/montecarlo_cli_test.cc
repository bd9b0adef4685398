// validate --samples through the command line: the document, determinism over workers and
// shards, merge, replay, the Slurm scripts and bad input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <nlohmann/json.hpp>

#include <filesystem>

#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::app {
namespace {

using ::omnitune::testing::ReadFile;
using ::omnitune::testing::RunCli;
using ::omnitune::testing::TempDir;
using ::omnitune::testing::WriteFile;
using ::testing::HasSubstr;

// Short runs: the first 1.5 s of the square at two speeds, Bullet plant.
struct Fixture {
  TempDir dir;
  std::string args;
  Fixture() {
    WriteFile(dir / "c.yaml", ::omnitune::testing::kPaperControllerYaml);
    WriteFile(dir / "models.json", ::omnitune::testing::kPaperModelsJson);
    WriteFile(dir / "deadzone.json", ::omnitune::testing::kPaperDeadzoneJson);
    args = "validate --controller '" + (dir / "c.yaml") + "' --models '" + (dir / "models.json") + "' --deadzone '" +
           (dir / "deadzone.json") + "' --trajectory square --speeds 0.5,1.0 --horizon 1.5 --samples 12 --seed 5";
  }
};

TEST(MonteCarloCli, DocumentIsTheSameForAnyWorkersAndShards) {
  Fixture f;
  const auto one = RunCli(f.args + " -j 1 -o '" + (f.dir / "j1.json") + "'");
  ASSERT_EQ(one.code, 0) << one.err;
  const auto two = RunCli(f.args + " -j 2 -o '" + (f.dir / "j2.json") + "'");
  ASSERT_EQ(two.code, 0) << two.err;
  const std::string reference = ReadFile(f.dir / "j1.json");
  EXPECT_EQ(reference, ReadFile(f.dir / "j2.json"));

  // Three shards in separate processes, merged in a scrambled order.
  for (int i = 0; i < 3; ++i) {
    const auto s = RunCli(f.args + " -j 1 --shard " + std::to_string(i) + "/3 -o '" +
                          (f.dir / ("s" + std::to_string(i) + ".json")) + "'");
    ASSERT_EQ(s.code, 0) << s.err;
  }
  const auto merged = RunCli("merge '" + (f.dir / "s2.json") + "' '" + (f.dir / "s0.json") + "' '" +
                             (f.dir / "s1.json") + "' -o '" + (f.dir / "merged.json") + "'");
  ASSERT_EQ(merged.code, 0) << merged.err;
  EXPECT_EQ(reference, ReadFile(f.dir / "merged.json"));

  // The same shards run locally through the Slurm job's layout.
  const auto local = RunCli(f.args + " --slurm '" + (f.dir / "job") + "' --shards 4 --local-shards -o '" +
                            (f.dir / "local.json") + "'");
  ASSERT_EQ(local.code, 0) << local.err;
  EXPECT_EQ(reference, ReadFile(f.dir / "local.json"));
  EXPECT_TRUE(std::filesystem::exists(f.dir / "job/shard_3.json"));

  const auto doc = nlohmann::json::parse(reference);
  EXPECT_EQ(doc["format"], "omnitune-montecarlo/1");
  ASSERT_EQ(doc["runs"].size(), 12u);
  const auto& s = doc["summary"];
  for (const char* m : {"e_d_avg", "e_d_max", "e_t_avg", "e_t_max", "e_theta_avg_deg", "e_theta_max_deg", "e_h",
                        "e_h_paper"}) {
    const auto& d = s["metrics"][m];
    EXPECT_LE(d["median"].get<double>(), d["p95"].get<double>()) << m;
    EXPECT_LE(d["p95"].get<double>(), d["worst"].get<double>()) << m;
    EXPECT_TRUE(d.contains("unit")) << m;
  }
  EXPECT_EQ(s["metrics"]["e_d_max"]["unit"], "m");
  EXPECT_EQ(s["cases"].size(), 2u);
  EXPECT_EQ(s["cases"][0]["runs"], 6u);
  EXPECT_GT(doc["spread"]["tau"].get<double>(), 0.0);
  EXPECT_GT(doc["spread"]["dead_zone"].get<double>(), 0.0);
  ASSERT_EQ(doc["worst"].size(), 5u);
  EXPECT_GE(doc["worst"][0]["e_h"].get<double>(), doc["worst"][1]["e_h"].get<double>());
  EXPECT_THAT(one.out, HasSubstr("[m/s]"));
  EXPECT_THAT(one.out, HasSubstr("passed:"));
}

TEST(MonteCarloCli, ReplayGivesTheSampleAgain) {
  Fixture f;
  const auto all = RunCli(f.args + " -o '" + (f.dir / "mc.json") + "'");
  ASSERT_EQ(all.code, 0) << all.err;
  const auto doc = nlohmann::json::parse(ReadFile(f.dir / "mc.json"));
  const auto& worst = doc["worst"][0];
  const auto sample = worst["sample"].get<std::size_t>();
  const auto r = RunCli(f.args + " --replay " + std::to_string(sample) + " --write-robot '" + (f.dir / "drawn.yaml") +
                        "' -o '" + (f.dir / "replay.json") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto replay = nlohmann::json::parse(ReadFile(f.dir / "replay.json"));
  EXPECT_EQ(replay["run"], doc["runs"][sample]);
  // The drawn robot with the sample's seed replays it with plain validate, too.
  const auto& c = doc["cases"][doc["runs"][sample]["case"].get<std::size_t>()];
  const auto plain = RunCli("validate --controller '" + (f.dir / "c.yaml") + "' --robot '" + (f.dir / "drawn.yaml") +
                            "' --seed " + std::to_string(worst["seed"].get<std::uint64_t>()) +
                            " --trajectory square --horizon 1.5 --speeds " + c["speed"].dump() + " -o '" +
                            (f.dir / "plain.json") + "'");
  ASSERT_EQ(plain.code, 0) << plain.err;
  const auto p = nlohmann::json::parse(ReadFile(f.dir / "plain.json"));
  EXPECT_EQ(p["runs"][0]["metrics"]["e_h"], worst["e_h"]);
  EXPECT_THAT(worst["replay"].get<std::string>(), HasSubstr("--replay " + std::to_string(sample)));
}

TEST(MonteCarloCli, SlurmScriptsRunShardsAndMerge) {
  Fixture f;
  const auto r = RunCli(f.args + " --slurm '" + (f.dir / "job") + "' --shards 3 --slurm-cpus 2 --sbatch-option "
                        "partition=short --slurm-prologue 'module load bullet' -o '" + (f.dir / "out.json") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string array = ReadFile(f.dir / "job/array.sbatch");
  EXPECT_THAT(array, HasSubstr("#SBATCH --array=0-2"));
  EXPECT_THAT(array, HasSubstr("#SBATCH --cpus-per-task=2"));
  EXPECT_THAT(array, HasSubstr("#SBATCH --partition=short"));
  EXPECT_THAT(array, HasSubstr("\nmodule load bullet\nexec "));
  EXPECT_THAT(array, ::testing::Not(HasSubstr("prologue")));
  EXPECT_THAT(array, HasSubstr("--shard \"$SLURM_ARRAY_TASK_ID/3\""));
  EXPECT_THAT(array, HasSubstr("--samples 12"));
  EXPECT_THAT(array, ::testing::Not(HasSubstr("--slurm ")));
  const std::string merge = ReadFile(f.dir / "job/merge.sbatch");
  EXPECT_THAT(merge, HasSubstr(" merge -o "));
  EXPECT_THAT(r.out, HasSubstr("--dependency=afterok:"));
  EXPECT_FALSE(std::filesystem::exists(f.dir / "out.json"));
}

// --submit takes from sbatch only a job id: a stand-in sbatch that prints "4242 && touch X" (which
// was pasted into the next command line, creating X), one that refuses, and none on PATH are
// exit 2 with sbatch's own words; a folder name with a line break is refused before any script.
TEST(MonteCarloCli, SubmitTrustsOnlyAJobIdFromSbatch) {
  Fixture f;
  const std::string bin = f.dir / "bin";
  std::filesystem::create_directories(bin);
  const std::string old_path = std::getenv("PATH") ? std::getenv("PATH") : "/usr/bin:/bin";
  const std::string touched = f.dir / "X";
  const auto with_sbatch = [&](const std::string& body) {
    WriteFile(bin + "/sbatch", "#!/bin/sh\n" + body + "\n");
    std::filesystem::permissions(bin + "/sbatch", std::filesystem::perms::owner_all);
    ::setenv("PATH", (bin + ":" + old_path).c_str(), 1);
    const auto r = RunCli(f.args + " --slurm '" + (f.dir / "job") + "' --shards 2 --submit -o '" + (f.dir / "o.json") + "'");
    ::setenv("PATH", old_path.c_str(), 1);
    return r;
  };
  const auto injected = with_sbatch("echo '4242 && touch " + touched + "'");
  EXPECT_EQ(injected.code, 2) << injected.err;
  EXPECT_THAT(injected.err, HasSubstr("expected a job id (digits)"));
  EXPECT_FALSE(std::filesystem::exists(touched));
  const auto refused = with_sbatch("echo 'sbatch: error: invalid partition' >&2; exit 1");
  EXPECT_EQ(refused.code, 2) << refused.err;
  EXPECT_THAT(refused.err, HasSubstr("sbatch: error: invalid partition"));
  std::filesystem::remove(bin + "/sbatch");
  ::setenv("PATH", bin.c_str(), 1);  // no sbatch anywhere (the shell is found by its full path)
  const auto missing = RunCli(f.args + " --slurm '" + (f.dir / "job") + "' --shards 2 --submit -o '" + (f.dir / "o.json") + "'");
  ::setenv("PATH", old_path.c_str(), 1);
  EXPECT_EQ(missing.code, 2) << missing.err;
  EXPECT_THAT(missing.err, HasSubstr("--submit: sbatch"));
  // Run from a working folder whose name holds a line break (the option checks refuse one in an
  // argument; the folder a job runs in is not an argument).
  const std::filesystem::path here = std::filesystem::current_path();
  const std::filesystem::path odd = f.dir / ("w\n; touch " + touched);
  std::filesystem::create_directories(odd);
  std::filesystem::current_path(odd);
  const auto newline = RunCli(f.args + " --slurm job --shards 2 -o '" + (f.dir / "o.json") + "'");
  std::filesystem::current_path(here);
  EXPECT_EQ(newline.code, 2) << newline.err;
  EXPECT_THAT(newline.err, HasSubstr("holds a line break"));
  EXPECT_FALSE(std::filesystem::exists(odd / "job"));
  EXPECT_FALSE(std::filesystem::exists(touched));
  // The merge job's -o must not be an input of this run, and --slurm takes no --shard or --replay.
  const auto over = RunCli(f.args + " --slurm '" + (f.dir / "job2") + "' --shards 2 -o '" + (f.dir / "models.json") + "'");
  EXPECT_EQ(over.code, 2) << over.err;
  EXPECT_THAT(over.err, HasSubstr("is an input of this run"));
  EXPECT_FALSE(std::filesystem::exists(f.dir / "job2"));
  for (const char* extra : {" --shard 0/2", " --replay 1"}) {
    const auto combo = RunCli(f.args + " --slurm '" + (f.dir / "job2") + "' --shards 2" + extra + " -o '" +
                              (f.dir / "o.json") + "'");
    EXPECT_EQ(combo.code, 2) << combo.err;
    EXPECT_THAT(combo.err, HasSubstr("--slurm: not with"));
  }
}

TEST(MonteCarloCli, BadInput) {
  Fixture f;
  const auto no_models = RunCli("validate --controller '" + (f.dir / "c.yaml") + "' --samples 4");
  EXPECT_EQ(no_models.code, 2);
  EXPECT_THAT(no_models.err, HasSubstr("--models"));
  const auto shard = RunCli(f.args + " --shard 3/3 -o '" + (f.dir / "s.json") + "'");
  EXPECT_EQ(shard.code, 2);
  EXPECT_THAT(shard.err, HasSubstr("--shard"));
  const auto shard_text = RunCli(f.args + " --shard one/3 -o '" + (f.dir / "s.json") + "'");
  EXPECT_EQ(shard_text.code, 2);
  const auto many = RunCli(f.args + " --shard 0/13 -o '" + (f.dir / "s.json") + "'");
  EXPECT_EQ(many.code, 2);
  EXPECT_THAT(many.err, HasSubstr("samples"));
  const auto replay = RunCli(f.args + " --replay 12");
  EXPECT_EQ(replay.code, 2);
  EXPECT_THAT(replay.err, HasSubstr("--replay"));
  WriteFile(f.dir / "wrong.json", R"({"format": "omnitune-deadzone/1"})");
  const auto wrong = RunCli("validate --controller '" + (f.dir / "c.yaml") + "' --samples 4 --models '" +
                            (f.dir / "wrong.json") + "'");
  EXPECT_EQ(wrong.code, 2);
  EXPECT_THAT(wrong.err, HasSubstr("omnitune-models/1"));
  const auto horizon = RunCli(f.args + " --horizon 0.1");
  EXPECT_EQ(horizon.code, 2);
  EXPECT_THAT(horizon.err, HasSubstr("--horizon"));

  const auto windows = RunCli(f.args + " --windows 5");
  EXPECT_EQ(windows.code, 2);
  EXPECT_THAT(windows.err, HasSubstr("--windows"));
  const auto share = RunCli(f.args + " --min-pass-share 2");
  EXPECT_EQ(share.code, 2);
  EXPECT_THAT(share.err, HasSubstr("--min-pass-share"));
  const auto no_out = RunCli(f.args + " --slurm '" + (f.dir / "job") + "' --shards 2");
  EXPECT_EQ(no_out.code, 2);
  EXPECT_THAT(no_out.err, HasSubstr("-o"));
  const auto no_shards = RunCli(f.args + " --slurm '" + (f.dir / "job") + "' -o '" + (f.dir / "x.json") + "'");
  EXPECT_EQ(no_shards.code, 2);
  EXPECT_THAT(no_shards.err, HasSubstr("--shards"));
  const auto models_alone = RunCli("validate --controller '" + (f.dir / "c.yaml") + "' --models '" +
                                   (f.dir / "models.json") + "'");
  EXPECT_EQ(models_alone.code, 2);
  EXPECT_THAT(models_alone.err, HasSubstr("--samples"));

  // Acceptance: every run beyond --max-e-h, so the share passed is 0: exit 1, the document written.
  const auto rejected = RunCli(f.args + " --max-e-h 0.001 -o '" + (f.dir / "rejected.json") + "'");
  EXPECT_EQ(rejected.code, 1) << rejected.err;
  EXPECT_THAT(rejected.err, HasSubstr("--min-pass-share"));
  EXPECT_EQ(nlohmann::json::parse(ReadFile(f.dir / "rejected.json"))["summary"]["passed"], 0u);

  // merge: a missing shard, a shard of another job, a file that is no shard.
  ASSERT_EQ(RunCli(f.args + " --shard 0/2 -o '" + (f.dir / "a.json") + "'").code, 0);
  const auto missing = RunCli("merge '" + (f.dir / "a.json") + "' -o '" + (f.dir / "m.json") + "'");
  EXPECT_EQ(missing.code, 2);
  EXPECT_THAT(missing.err, HasSubstr("shard 1/2 missing"));
  EXPECT_FALSE(std::filesystem::exists(f.dir / "m.json"));
  ASSERT_EQ(RunCli(f.args + " --loop-spread 0.3 --shard 1/2 -o '" + (f.dir / "b.json") + "'").code, 0);
  const auto other = RunCli("merge '" + (f.dir / "a.json") + "' '" + (f.dir / "b.json") + "'");
  EXPECT_EQ(other.code, 2);
  EXPECT_THAT(other.err, HasSubstr("header"));
  const auto twice = RunCli("merge '" + (f.dir / "a.json") + "' '" + (f.dir / "a.json") + "'");
  EXPECT_EQ(twice.code, 2);
  const auto not_shard = RunCli("merge '" + (f.dir / "wrong.json") + "'");
  EXPECT_EQ(not_shard.code, 2);
  EXPECT_THAT(not_shard.err, HasSubstr("format"));
  // A shard count is the file's word: 2^64 - 1 or 4e9 once asked for a vector of that many
  // slots (exit 3, or 20 s); the first missing shard is named without one.
  for (const char* count : {"18446744073709551615", "4000000000"}) {
    const std::string text = ReadFile(f.dir / "a.json");
    const std::size_t at = text.find("\"count\": 2");
    ASSERT_NE(at, std::string::npos);
    WriteFile(f.dir / "huge.json", text.substr(0, at) + "\"count\": " + count + text.substr(at + 10));
    const auto huge = RunCli("merge '" + (f.dir / "huge.json") + "' -o '" + (f.dir / "m.json") + "'");
    EXPECT_EQ(huge.code, 2) << huge.err;
    EXPECT_THAT(huge.err, HasSubstr(std::string("shard 1/") + count + " missing"));
    EXPECT_FALSE(std::filesystem::exists(f.dir / "m.json"));
  }
}

}  // namespace
}  // namespace omnitune::app
