// `tune` on models without body models (motor logs alone): the margins table has a heading for
// every column, and --plots draws the wheel loop alone (issue 41).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "testing/cli_expect.h"
#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::testing {
namespace {

using ::testing::HasSubstr;

TEST(TuneWheelOnlyCli, MarginsTableHeadingsLineUpAndPlotsAreDrawn) {
  const TempDir dir;
  nlohmann::json models = nlohmann::json::parse(kPaperModelsJson);
  models["model"].erase("body");
  WriteFile(dir / "models.json", models.dump(2));
  const CliResult r = RunCli("tune --models " + Quote(dir / "models.json") + " -o " + Quote(dir / "c.yaml") +
                             " --plots " + Quote(dir / "plots"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "plots/margins.png"));
  // The heading lines and the wheel row have the same columns: GM [ratio], GM [dB], PM [deg], ...
  std::istringstream out(r.out);
  std::string line, units, row;
  while (std::getline(out, line)) {
    if (line.find("[ratio]") != std::string::npos) units = line;
    if (line.rfind("  wheel_pi", 0) == 0) row = line;
  }
  ASSERT_FALSE(units.empty()) << r.out;
  ASSERT_FALSE(row.empty()) << r.out;
  EXPECT_THAT(units, HasSubstr("[dB]"));
  // Each unit ends where its figure ends ("[deg]" above the phase margin, 88.52).
  const std::size_t deg = units.find("[deg]") + 5, pm = row.find("88.52") + 5;
  EXPECT_EQ(deg, pm) << units << "\n" << row;
}

}  // namespace
}  // namespace omnitune::testing
