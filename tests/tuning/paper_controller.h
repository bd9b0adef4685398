#pragma once
// The paper's controller configuration as `omnitune tune` writes it, for command-line tests.
#include <gtest/gtest.h>

#include <string>

#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::testing {

/// Writes the paper's models.json and deadzone.json into `dir` and tunes them into `controller`.
inline CliResult TunePaperController(const TempDir& dir, const std::string& controller) {
  WriteFile(dir / "models.json", kPaperModelsJson);
  WriteFile(dir / "deadzone.json", kPaperDeadzoneJson);
  return RunCli("-q tune --models '" + dir / "models.json" + "' --deadzone '" + dir / "deadzone.json" + "' -o '" +
                controller + "'");
}

/// A test with the paper's controller configuration in `controller`, and `omnitune export` on it.
struct PaperControllerTest : ::testing::Test {
  TempDir dir;
  std::string controller = dir / "controller.yaml";
  void SetUp() override {
    const CliResult r = TunePaperController(dir, controller);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  CliResult Export(const std::string& extra) { return RunCli("export --controller '" + controller + "' " + extra); }
  /// Replaces the first `from` in the configuration file.
  void Edit(const std::string& from, const std::string& to) { WriteFile(controller, Replace(ReadFile(controller), from, to)); }
};

}  // namespace omnitune::testing
