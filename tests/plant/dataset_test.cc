// The default simulated dataset: regenerated bit for bit by the recorded command, and readable by
// the dataset loader that ident and deadzone use.
#include "omnitune/ident/dataset.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <utility>

#include "slurp.h"
#include "testing/test_util.h"

namespace omnitune::plant {
namespace {

namespace fs = std::filesystem;
using omnitune::plant::testing::RunOmnitune;
using omnitune::plant::testing::Slurp;
using omnitune::testing::SourceDir;
using omnitune::testing::TempDir;

// Without its simulated_robot line (a path relative to where the manifest was written).
std::string WithoutRobotPath(const std::string& text) {
  const std::size_t at = text.find("\nsimulated_robot: ");
  if (at == std::string::npos) return text;
  return text.substr(0, at) + text.substr(text.find('\n', at + 1));
}

TEST(SimDataset, RegeneratesBitForBit) {
  const std::string src = SourceDir();
  // The commands of the READMEs of datasets/sim-5dpo, sim-omni4 and sim-mecanum, into scratch
  // folders.
  for (const auto& [dataset, robot] : {std::pair<std::string, std::string>{"sim-5dpo", "5dpo-msl"},
                                       std::pair<std::string, std::string>{"sim-omni4", "omni4-rf"},
                                       std::pair<std::string, std::string>{"sim-mecanum", "mecanum-yb"}}) {
    SCOPED_TRACE(dataset);
    const TempDir tmp;
    const auto r = RunOmnitune("simulate --quiet --robot '" + src + "/plant/robots/" + robot + ".yaml' --plan '" + src +
                               "/datasets/" + dataset + "/plan.yaml' -o '" + tmp.path().string() + "'");
    ASSERT_EQ(r.code, 0) << r.err;
    const fs::path committed = fs::path(src) / "datasets" / dataset;
    int compared = 0;
    for (const auto& entry : fs::recursive_directory_iterator(tmp.path())) {
      if (!entry.is_regular_file()) continue;
      const fs::path rel = fs::relative(entry.path(), tmp.path());
      ASSERT_TRUE(fs::exists(committed / rel)) << rel << " is not committed";
      EXPECT_TRUE(WithoutRobotPath(Slurp(entry.path().string())) == WithoutRobotPath(Slurp((committed / rel).string())))
          << rel << " differs";
      ++compared;
    }
    EXPECT_EQ(compared, 13);  // 12 logs and the manifest
  }
}

// The manifest of a simulated dataset names the robot it was recorded from.
TEST(SimDataset, NamesTheRobotItWasRecordedFrom) {
  for (const auto& [dataset, robot] : {std::pair<std::string, std::string>{"sim-5dpo", "5dpo-msl"},
                                       std::pair<std::string, std::string>{"sim-omni4", "omni4-rf"},
                                       std::pair<std::string, std::string>{"sim-mecanum", "mecanum-yb"}}) {
    const ident::Dataset ds = ident::LoadManifest(SourceDir() + "/datasets/" + dataset + "/dataset.yaml");
    EXPECT_EQ(fs::weakly_canonical(ds.simulated_robot), fs::weakly_canonical(SourceDir() + "/plant/robots/" + robot + ".yaml"))
        << dataset;
  }
}

TEST(SimDataset, LoadsWithTheDatasetReader) {
  const ident::Dataset ds = ident::LoadManifest(SourceDir() + "/datasets/sim-5dpo/dataset.yaml");
  ASSERT_EQ(ds.experiments.size(), 12u);
  for (const auto& x : ds.experiments) {
    const ident::TimeSeries log = ident::LoadExperiment(ds, x);
    EXPECT_GT(log.size(), 300u) << x.file;
    for (const auto& name : x.input) EXPECT_TRUE(log.HasChannel(name)) << x.file << " " << name;
    for (const auto& name : x.output) EXPECT_TRUE(log.HasChannel(name)) << x.file << " " << name;
  }
}

}  // namespace
}  // namespace omnitune::plant
