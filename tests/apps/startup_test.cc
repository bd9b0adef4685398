// Start-up: commands that neither simulate nor plot do not map Bullet or PLplot (they live in
// modules loaded on first use, omnitune/common/module.h); a missing module is named with the
// folders searched. The dynamic loader's own trace (LD_DEBUG=files) says what was mapped.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <sys/wait.h>

#include "testing/cli_expect.h"
#include "testing/test_util.h"

namespace omnitune {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::CliResult;
using testing::PaperRobotFile;
using testing::ReadFile;
using testing::SourceDir;
using testing::TempDir;
using testing::WriteFile;

// `omnitune <args>` with `env` (VAR=value ...) in front of it.
CliResult RunWithEnv(const std::string& env, const std::string& args) {
  const TempDir tmp;
  const std::string out = tmp / "stdout";
  const std::string err = tmp / "stderr";
  const std::string cmd = env + " '" + OMNITUNE_BIN + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  return r;
}

const char* kStartupPlan = R"(format: omnitune-plan/1
name: small
experiments:
  - kind: wheel_step
    motion: w
    file: motors/w.csv
    levels: [4.4, 1.7]
    hold: 0.3
    lead: 0.1
)";

std::string ExampleManifest() { return SourceDir() + "/datasets/example/dataset.yaml"; }
// Ceres' solver and its libraries (SuiteSparse's cholmod, glog, BLAS) are in the fitting module:
// ident with the dead time fixed never needs a ceres::Problem on these logs.
TEST(StartUp, VersionInspectAndIdentMapNeitherBulletNorPlplotNorCeres) {
  const TempDir tmp;
  for (const std::string& args :
       {std::string("--version"), "inspect '" + ExampleManifest() + "'",
        "-q ident '" + ExampleManifest() + "' --dead-time zero -o '" + tmp / "models.json" + "'"}) {
    const auto r = RunWithEnv("LD_DEBUG=files", args);
    ASSERT_LE(r.code, 1) << args << "\n" << r.err.substr(0, 2000);
    EXPECT_THAT(r.err, HasSubstr("libc.so")) << "no loader trace for " << args;
    EXPECT_THAT(r.err, Not(HasSubstr("libBullet"))) << args;
    EXPECT_THAT(r.err, Not(HasSubstr("libplplot"))) << args;
    EXPECT_THAT(r.err, Not(HasSubstr("libomnitune_"))) << args;
    EXPECT_THAT(r.err, Not(HasSubstr("libcholmod"))) << args;
    EXPECT_THAT(r.err, Not(HasSubstr("libglog"))) << args;
  }
}

// With the dead time free, some passes of these fits end on a bound and go through a
// ceres::Problem: the fitting module and Ceres' libraries are mapped then, and the physics not.
TEST(StartUp, IdentWithTheDeadTimeFreeLoadsTheFittingModule) {
  const TempDir tmp;
  const auto r = RunWithEnv("LD_DEBUG=files", "-q ident '" + ExampleManifest() + "' -o '" + tmp / "models.json" + "'");
  ASSERT_LE(r.code, 1) << r.err.substr(r.err.size() > 3000 ? r.err.size() - 3000 : 0);
  EXPECT_THAT(r.err, HasSubstr("libomnitune_fit.so"));
  EXPECT_THAT(r.err, HasSubstr("libcholmod"));
  EXPECT_THAT(r.err, Not(HasSubstr("libBullet")));
  EXPECT_TRUE(std::filesystem::exists(tmp / "models.json"));
}

TEST(StartUp, SimulateLoadsThePhysicsModuleAndPlotsThePlottingModule) {
  const TempDir tmp;
  WriteFile(tmp / "plan.yaml", kStartupPlan);
  const auto sim = RunWithEnv("LD_DEBUG=files", "-q simulate --robot '" + PaperRobotFile() + "' --plan '" + tmp / "plan.yaml" +
                                                    "' -o '" + tmp / "out" + "'");
  ASSERT_EQ(sim.code, 0) << sim.err.substr(sim.err.size() > 3000 ? sim.err.size() - 3000 : 0);
  EXPECT_THAT(sim.err, HasSubstr("libomnitune_physics.so"));
  EXPECT_THAT(sim.err, HasSubstr("libBulletDynamics"));
  EXPECT_THAT(sim.err, Not(HasSubstr("libplplot")));
  const auto plot = RunWithEnv("LD_DEBUG=files", "-q ident '" + ExampleManifest() + "' -o '" + tmp / "models.json" +
                                                     "' --plots '" + tmp / "plots" + "'");
  ASSERT_LE(plot.code, 1) << plot.err.substr(plot.err.size() > 3000 ? plot.err.size() - 3000 : 0);
  EXPECT_THAT(plot.err, HasSubstr("libomnitune_plot.so"));
  EXPECT_THAT(plot.err, HasSubstr("libplplot"));
  EXPECT_THAT(plot.err, Not(HasSubstr("libBullet")));
  EXPECT_FALSE(std::filesystem::is_empty(tmp / "plots"));
}

TEST(StartUp, MissingModuleIsNamedWithTheFolderSearchedAndLeavesNoOutput) {
  const TempDir tmp;
  const TempDir empty;
  WriteFile(tmp / "plan.yaml", kStartupPlan);
  const auto r = RunWithEnv("OMNITUNE_MODULE_DIR='" + empty.path().string() + "'",
                            "-q simulate --robot '" + PaperRobotFile() + "' --plan '" + tmp / "plan.yaml" + "' -o '" +
                                tmp / "out" + "'");
  // The user's OMNITUNE_MODULE_DIR is input: exit 2 naming it (a module missing from the
  // installation itself, with the variable unset, is an internal error, exit 3).
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("libomnitune_physics.so is not there"));
  EXPECT_THAT(r.err, HasSubstr("OMNITUNE_MODULE_DIR='" + empty.path().string() + "'"));
  EXPECT_THAT(r.err, Not(HasSubstr("internal error")));
  EXPECT_FALSE(std::filesystem::exists(tmp / "out/motors/w.csv"));
}

}  // namespace
}  // namespace omnitune
