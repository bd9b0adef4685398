// omnitune export: ROS 2 / ROS 1 parameter files, the firmware header and JSON.
// GCC 12 reports a false -Wnull-dereference inside std::istreambuf_iterator when it inlines
// testing::ReadFile here; the warning is located in <streambuf>, so it is silenced for the file.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <filesystem>

#include "testing/cli_expect.h"
#include "testing/test_util.h"
#include "tuning/paper_controller.h"

namespace omnitune::testing {
namespace {


struct ExportCli : PaperControllerTest {};

TEST_F(ExportCli, Ros2ParameterFileCarriesTheGains) {
  const CliResult r = Export("--format ros2");
  ASSERT_EQ(r.code, 0) << r.err;
  const YAML::Node p = YAML::Load(r.out)["omni_controller"]["ros__parameters"];
  ASSERT_TRUE(p.IsMap()) << r.out;
  EXPECT_NEAR(p["wheel_pi"]["Kc"].as<double>(), 0.547957, 1e-6);
  EXPECT_NEAR(p["pose"]["vn"]["Kc"].as<double>(), 4.7225, 0.5e-4);
  EXPECT_NEAR(p["pose"]["vn"]["Td"].as<double>(), 0.0473, 0.5e-4);
  EXPECT_NEAR(p["dead_zone"]["Vd"].as<double>(), 0.5212, 0.5e-4);
  EXPECT_EQ(p["feedforward"]["window_M"][0].as<int>(), 5);

  const std::string file = dir / "params.yaml";
  ASSERT_EQ(Export("--format ros2 --node base/pose_ctl -o '" + file + "'").code, 0);
  EXPECT_TRUE(YAML::LoadFile(file)["base/pose_ctl"]["ros__parameters"]["wheel_pi"]["Ti"].IsScalar());
}

TEST_F(ExportCli, Ros1UsesTheNamespace) {
  const CliResult r = Export("--format ros1 --namespace omni");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NEAR(YAML::Load(r.out)["omni"]["pose"]["w"]["Kc"].as<double>(), 4.0598, 0.5e-4);
}

TEST_F(ExportCli, HeaderCompilesAsCAndCxx) {
  const std::string header = dir / "omni_config.h";
  ASSERT_EQ(Export("--format header -o '" + header + "'").code, 0);
  const std::string h = ReadFile(header);
  EXPECT_TRUE(Has(h, "#ifndef OMNITUNE_CONTROLLER_CONFIG_H_"));
  EXPECT_TRUE(Has(h, "omnitune_wheel_pi_Kc = 0.54795"));
  EXPECT_TRUE(Has(h, "[V/(rad/s)]"));
  if (std::system("command -v c++ >/dev/null 2>&1 && command -v cc >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "no C/C++ compiler on PATH";
  }
  WriteFile(dir / "use.cc",
            "#include \"omni_config.h\"\n#include \"omni_config.h\"\n"
            "static_assert(omnitune_window_M[2] == 10, \"M\");\n"
            "static_assert(omnitune_wheel_pi_Kc > 0.5479 && omnitune_wheel_pi_Kc < 0.5480, \"Kc\");\nint main() { return 0; }\n");
  WriteFile(dir / "use.c", "#include \"omni_config.h\"\nint main(void) { return omnitune_window_M[0] == 5 ? 0 : 1; }\n");
  const std::string d = "'" + dir.path().string() + "'";
  EXPECT_EQ(std::system(("c++ -std=c++17 -Wall -Werror -fsyntax-only -I" + d + " " + d + "/use.cc").c_str()), 0);
  EXPECT_EQ(std::system(("cc -std=c99 -Wall -Werror -fsyntax-only -I" + d + " " + d + "/use.c").c_str()), 0);
}

TEST_F(ExportCli, JsonIsTheRuntimeTree) {
  const CliResult r = Export("--format json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["format"], "omnitune-runtime/1");
  EXPECT_EQ(doc["wheel_pi"]["Kc"].get<double>(), YAML::LoadFile(controller)["wheel_pi"]["Kc"].as<double>());
  EXPECT_EQ(doc["feedforward"]["window_M"][2].get<int>(), 10);
  EXPECT_EQ(doc["wheel_pi"]["anti_windup"], "conditional");
  EXPECT_EQ(doc["generator"]["source"], controller);
  // The controller document itself stays available as `tune --json`.
}

TEST_F(ExportCli, BadControllerIsBadInputAndLeavesNoOutput) {
  WriteFile(controller, Replace(ReadFile(controller), "Ti:", "Tii:"));
  const std::string file = dir / "out.yaml";
  const CliResult r = Export("--format ros2 -o '" + file + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, controller + ":3:")) << r.err;
  EXPECT_TRUE(Has(r.err, "wheel_pi.Tii: unknown key")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(file));
  EXPECT_EQ(RunCli("export --controller '" + dir / "none.yaml" + "' --format ros2").code, 2);
  EXPECT_EQ(Export("--format xml").code, 2);
  EXPECT_EQ(Export("--format ros2 --node 'bad name'").code, 2);
}

}  // namespace
}  // namespace omnitune::testing
