// The default simulated dataset: regenerated bit for bit by the recorded command, and readable by
// the dataset loader that ident and deadzone use.
#include "omnitune/ident/dataset.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "slurp.h"
#include "testing/test_util.h"

namespace omnitune::plant {
namespace {

namespace fs = std::filesystem;
using omnitune::plant::testing::RunOmnitune;
using omnitune::plant::testing::Slurp;
using omnitune::testing::SourceDir;
using omnitune::testing::TempDir;

TEST(SimDataset, RegeneratesBitForBit) {
  const TempDir tmp;
  const std::string src = SourceDir();
  // The command of datasets/sim-5dpo/README.md, into a scratch folder.
  const auto r =
      RunOmnitune("simulate --quiet --robot '" + src + "/plant/robots/5dpo-msl.yaml' --plan '" +
                  src + "/datasets/sim-5dpo/plan.yaml' -o '" + tmp.path().string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path committed = fs::path(src) / "datasets/sim-5dpo";
  int compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(tmp.path())) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), tmp.path());
    ASSERT_TRUE(fs::exists(committed / rel)) << rel << " is not committed";
    EXPECT_TRUE(Slurp(entry.path().string()) == Slurp((committed / rel).string()))
        << rel << " differs";
    ++compared;
  }
  EXPECT_EQ(compared, 13);  // 12 logs and the manifest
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
