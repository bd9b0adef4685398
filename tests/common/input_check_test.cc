// Checks for untrusted input: UTF-8, excerpts, paths, YAML documents, bounded JSON parsing.
#include "omnitune/common/input_check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "testing/error_of.h"

namespace omnitune::common {
namespace {

using ::testing::HasSubstr;

using omnitune::testing::ErrorOf;

TEST(Utf8, AcceptsWellFormedAndRejectsTheClassicMistakes) {
  EXPECT_TRUE(IsUtf8(""));
  EXPECT_TRUE(IsUtf8("plain ascii"));
  EXPECT_TRUE(IsUtf8("\xc3\xa9t\xc3\xa9"));            // été
  EXPECT_TRUE(IsUtf8("\xe2\x82\xac"));                 // euro sign
  EXPECT_TRUE(IsUtf8("\xf0\x9f\xa4\x96"));             // robot face, 4 bytes
  EXPECT_FALSE(IsUtf8("\xff"));                        // never valid
  EXPECT_FALSE(IsUtf8("\xc3"));                        // truncated
  EXPECT_FALSE(IsUtf8("\xc0\xaf"));                    // overlong '/'
  EXPECT_FALSE(IsUtf8("\xe0\x80\xaf"));                // overlong, 3 bytes
  EXPECT_FALSE(IsUtf8("\xed\xa0\x80"));                // UTF-16 surrogate
  EXPECT_FALSE(IsUtf8("\xf4\x90\x80\x80"));            // beyond U+10FFFF
  EXPECT_EQ(FirstBadUtf8("ab\xe9" "cd"), 2u);
}

TEST(Excerpt, EscapesAndCutsOnACharacterBoundary) {
  EXPECT_EQ(Excerpt("a\xff\nb"), "a\\xff\\x0ab");
  EXPECT_EQ(Excerpt(std::string(100, 'x'), 10), "xxxxxxxxxx... (100 bytes)");
  // A two-byte character that would straddle the cut is left out whole.
  EXPECT_EQ(Excerpt("abc\xc3\xa9", 4), "abc... (5 bytes)");
  EXPECT_EQ(Excerpt("short"), "short");
}

TEST(CheckPath, RefusesWhatTheFileSystemWouldRefuseOrMangle) {
  EXPECT_NO_THROW(CheckPath("motors/run_v1.csv", "file"));
  EXPECT_THAT(ErrorOf([] { CheckPath(std::string(256, 'a'), "file"); }), HasSubstr("component of 256 bytes"));
  EXPECT_NO_THROW(CheckPath(std::string(255, 'a'), "file"));
  EXPECT_THAT(ErrorOf([] { CheckPath(std::string(2100, 'a') + "/" + std::string(2100, 'b'), "-o"); }),
              HasSubstr("-o: path"));
  EXPECT_THAT(ErrorOf([] { CheckPath("a\xff", "file"); }), HasSubstr("not valid UTF-8 (byte 2)"));
  EXPECT_THAT(ErrorOf([] { CheckPath("a\nb", "file"); }), HasSubstr("control character"));
  EXPECT_THAT(ErrorOf([] { CheckPath("", "file"); }), HasSubstr("empty"));
}

TEST(CheckYamlDocument, FindsRepeatedKeysAtTheirSecondOccurrence) {
  const YAML::Node ok = YAML::Load("a: 1\nb: {c: 2, d: [1, 2]}\n");
  EXPECT_NO_THROW(CheckYamlDocument(ok, "f.yaml"));
  const YAML::Node flow = YAML::Load("wheel_pi: {Kc: 0.52, Kc: -7}\n");
  EXPECT_THAT(ErrorOf([&] { CheckYamlDocument(flow, "f.yaml"); }),
              HasSubstr("f.yaml:1:22: wheel_pi.Kc: duplicate key (first at line 1)"));
  const YAML::Node nested = YAML::Load("list:\n  - x: 1\n    y: 2\n    x: 3\n");
  EXPECT_THAT(ErrorOf([&] { CheckYamlDocument(nested, "f.yaml"); }),
              HasSubstr("f.yaml:4:5: list[0].x: duplicate key (first at line 2)"));
}

TEST(CheckYamlDocument, RefusesKeysThatAreNotNames) {
  // Found by fuzz_robot: a list as a key reached yaml-cpp's as<std::string>() (exit 3).
  EXPECT_THAT(ErrorOf([] { CheckYamlDocument(YAML::Load("wheels:\n  [a, b]: 1\n"), "f.yaml"); }),
              HasSubstr("f.yaml:2:3: wheels: found a key that is a list, expected a name"));
  EXPECT_THAT(ErrorOf([] { CheckYamlDocument(YAML::Load("{a: 1}: 2\n"), "f.yaml"); }),
              HasSubstr("a key that is a mapping"));
}

TEST(CheckYamlDocument, RefusesTextThatIsNotUtf8AndDeepNesting) {
  const YAML::Node bad = YAML::Load("name: \"a\xff\"\n");
  EXPECT_THAT(ErrorOf([&] { CheckYamlDocument(bad, "f.yaml"); }), HasSubstr("f.yaml:1:7: name: 'a\\xff' is not valid UTF-8"));
  std::string deep;
  for (int i = 0; i < 100; ++i) deep += "[";
  for (int i = 0; i < 100; ++i) deep += "]";
  EXPECT_THAT(ErrorOf([&] { CheckYamlDocument(YAML::Load(deep), "f.yaml"); }), HasSubstr("nested deeper than 64"));
}

TEST(ParseJson, BoundsDepthAndReportsOverflowWithTheFile) {
  std::istringstream ok(R"({"a": [1, 2, {"b": null}]})");
  EXPECT_EQ(ParseJson(ok, "m.json")["a"][2].size(), 1u);
  std::istringstream deep(std::string(200'000, '[') + std::string(200'000, ']'));
  EXPECT_THAT(ErrorOf([&] { (void)ParseJson(deep, "m.json"); }), HasSubstr("m.json: JSON nested deeper than 64"));
  std::istringstream huge(R"({"ignored": 1e309})");
  EXPECT_THAT(ErrorOf([&] { (void)ParseJson(huge, "m.json"); }), HasSubstr("m.json: not valid JSON"));
  // nlohmann quotes the whole token it read: a long one is cut.
  std::istringstream broken(R"({"a": ")" + std::string(1000, 'a') + "\n");
  const std::string e = ErrorOf([&] { (void)ParseJson(broken, "m.json"); });
  EXPECT_THAT(e, HasSubstr("m.json: not valid JSON at byte"));
  EXPECT_LT(e.size(), 400u);
  std::istringstream long_number(R"({"a": )" + std::string(1000, '1') + "}");
  const std::string n = ErrorOf([&] { (void)ParseJson(long_number, "m.json"); });
  EXPECT_THAT(n, HasSubstr("number overflow"));
  EXPECT_LT(n.size(), 400u);
}

TEST(Describe, QuotesScalarsAndNamesContainers) {
  EXPECT_EQ(Describe(nlohmann::json::array({1, 2, 3})), "a list of 3");
  EXPECT_EQ(Describe(nlohmann::json::object()), "an object");
  EXPECT_EQ(Describe(nlohmann::json("x")), "\"x\"");
  EXPECT_EQ(Describe(nlohmann::json(2.5)), "2.5");
  EXPECT_EQ(DumpJson(nlohmann::json("a\xff"), -1), "\"a\xef\xbf\xbd\"");
}

}  // namespace
}  // namespace omnitune::common
