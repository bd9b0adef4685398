// Checks for untrusted input: UTF-8, excerpts, paths, YAML documents, bounded JSON parsing.
#include "omnitune/common/input_check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "testing/error_of.h"
#include "testing/test_util.h"

namespace omnitune::common {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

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

// Checks that run on values after reading know the key, not the node: the message gets the
// line and column of the key's value when the key is in the document, and only the file if not.
TEST(LocatedByLeadingKey, FindsTheValueOfADottedKeyWithIndices) {
  const YAML::Node root = YAML::Load("pose:\n  period: 1e9\n  v: {Kc: 3}\nw: [{s: 1}, {s: 2}]\nn: 4\n");
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", "pose.period: found 1e9"), "c.yaml:2:11: pose.period: found 1e9");
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", "pose.v.Kc: bad"), "c.yaml:3:11: pose.v.Kc: bad");
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", "w[1].s = 2, expected"), "c.yaml:4:17: w[1].s = 2, expected");
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", "w[1]: bad"), "c.yaml:4:13: w[1]: bad");
  // Not in the document, or not a key at all: the file alone, never a throw.
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", "pose.tau: missing"), "c.yaml: pose.tau: missing");
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", "w[7].s: bad"), "c.yaml: w[7].s: bad");
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", "w[x].s: bad"), "c.yaml: w[x].s: bad");
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", "w[99999999999999999999].s: bad"), "c.yaml: w[99999999999999999999].s: bad");
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", "n.deeper: bad"), "c.yaml: n.deeper: bad");
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", "n[0]: bad"), "c.yaml: n[0]: bad");
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", "the wheels do not span the plane"),
            "c.yaml: the wheels do not span the plane");
  EXPECT_EQ(LocatedByLeadingKey(root, "c.yaml", ""), "c.yaml: ");
  EXPECT_EQ(LocatedByLeadingKey(YAML::Node(), "c.yaml", "pose: x"), "c.yaml: pose: x");
}

// yaml-cpp's parser does not consume a stray "," outside a flow collection: Load takes the
// stream for an empty document, and asking for the next document gives the same empty document
// forever (a fuzz target's hang). The scan for a second document refuses it as a syntax error.
TEST(LoadYamlText, AStrayCommaIsASyntaxErrorNotAnEndlessStreamOfEmptyDocuments) {
  EXPECT_EQ(ErrorOf([] { (void)LoadYamlText(",\n", "p.yaml", "plan"); }), "p.yaml:1:1: YAML syntax error: unexpected ','");
  EXPECT_EQ(ErrorOf([] { (void)LoadYamlText("a: 1\n---\n,\n", "p.yaml", "plan"); }),
            "p.yaml:3:1: YAML syntax error: unexpected ','");
  EXPECT_THAT(ErrorOf([] { (void)LoadYamlText("\n,i\xd4\xd6,\xd6", "p.yaml", "plan"); }),
              HasSubstr("p.yaml:2:1: YAML syntax error"));
  EXPECT_NO_THROW((void)LoadYamlText("a: 1\n---\n---\n", "p.yaml", "plan"));
  EXPECT_EQ(ErrorOf([] { (void)LoadYamlText("a: 1\n---\nb: 2\n", "p.yaml", "plan"); }),
            "p.yaml:3:1: a second YAML document, expected one document per file (it would be ignored)");
}

TEST(LoadYamlText, NestingPastTheParsersLimitIsNamedWithItsPlace) {
  // Deeper than yaml-cpp's own guard (which says only "bad file"), in flow and block style.
  const std::string flow = "pose: " + std::string(100'000, '[') + std::string(100'000, ']') + "\n";
  EXPECT_THAT(ErrorOf([&] { (void)LoadYamlText(flow, "c.yaml", "controller"); }),
              AllOf(HasSubstr("c.yaml:1:"), HasSubstr("YAML nested deeper than 64 levels"),
                    HasSubstr("expected a flatter controller"), Not(HasSubstr("bad file"))));
  std::string block = "a:\n";
  for (int i = 0; i < 1000; ++i) block += std::string(static_cast<std::size_t>(i), ' ') + "-\n";
  EXPECT_THAT(ErrorOf([&] { (void)LoadYamlText(block, "p.yaml", "plan"); }),
              AllOf(HasSubstr("p.yaml:"), HasSubstr("YAML nested deeper than 64 levels")));
}

// A 167 MB models.json was parsed by tune for half a minute: documents are bounded in size.
TEST(ReadTextFile, ADocumentLargerThanItsBoundIsRefusedBeforeReading) {
  const omnitune::testing::TempDir dir;
  const std::string big = dir / "models.json";
  { std::ofstream(big) << "{}"; }
  std::filesystem::resize_file(big, kMaxDocumentBytes + 1);  // sparse: nothing is written
  EXPECT_EQ(ErrorOf([&] { (void)ReadTextFile(big, "models file"); }),
            big + ": 67108865 bytes, expected a models file of at most 64 MB (is it the right file?)");
  EXPECT_THAT(ErrorOf([&] { (void)ReadTextFile(big, "plan", 1 << 20); }), HasSubstr("expected a plan of at most 1 MB"));
  std::filesystem::resize_file(big, 2);
  EXPECT_EQ(ReadTextFile(big, "models file"), "{}");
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
