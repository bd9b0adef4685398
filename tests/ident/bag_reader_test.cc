// The ROS 1 bag reader on bags built byte by byte here (format 2.0), so that it is tested
// without ROS installed; tests/ros1 reads bags written by a real `rosbag record`.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "omnitune/ident/bag_reader.h"
#include "omnitune/ident/dataset.h"
#include "testing/test_util.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::testing {
namespace {

using Bytes = std::string;

template <typename T>
Bytes Le(T v) {
  Bytes b(sizeof v, '\0');
  std::memcpy(b.data(), &v, sizeof v);
  return b;
}

Bytes Field(const std::string& name, const Bytes& value) {
  const Bytes f = name + "=" + value;
  return Le(static_cast<std::uint32_t>(f.size())) + f;
}

Bytes Record(const Bytes& header, const Bytes& data) {
  return Le(static_cast<std::uint32_t>(header.size())) + header + Le(static_cast<std::uint32_t>(data.size())) + data;
}

Bytes Str(const std::string& s) { return Le(static_cast<std::uint32_t>(s.size())) + s; }

// A custom type with everything the reader has to walk over: a header, a constant, a string, a
// float32, fixed and variable arrays, a nested type of the same package and one of another.
const char* kDefinition =
    "# A test message\n"
    "Header header\n"
    "uint8 MODE_AUTO=1  # a constant takes no bytes\n"
    "string name\n"
    "float32 battery\n"
    "int16[2] pwm\n"
    "Wheel[] wheels\n"
    "geometry_msgs/Vector3 accel\n"
    "bool ok\n"
    "================================================================================\n"
    "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n"
    "================================================================================\n"
    "MSG: robot_msgs/Wheel\nfloat64 speed\nint64 ticks\nduration age\nstring[] labels\n"
    "================================================================================\n"
    "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";

Bytes Message(std::uint32_t k, std::size_t wheels) {
  Bytes m = Le(k) + Le(std::uint32_t{10 + k}) + Le(std::uint32_t{500000000}) + Str("base");
  m += Str("robot-" + std::to_string(k)) + Le(24.5f) + Le(std::int16_t{-3}) + Le(static_cast<std::int16_t>(k));
  m += Le(static_cast<std::uint32_t>(wheels));
  for (std::size_t w = 0; w < wheels; ++w) {
    m += Le(0.25 * static_cast<double>(w + k)) + Le(static_cast<std::int64_t>(-1000 * static_cast<int>(w)));
    m += Le(std::int32_t{-1}) + Le(std::int32_t{0}) + Le(std::uint32_t{1}) + Str("x");
  }
  m += Le(1.0) + Le(2.0) + Le(9.81) + Bytes(1, '\1');
  return m;
}

// A bag of one connection (/robot, robot_msgs/State with `definition`) holding `payloads`.
Bytes BagOf(const std::string& definition, const std::vector<Bytes>& payloads, const std::string& compression = "none") {
  Bytes chunk = Record(Field("op", "\x07") + Field("conn", Le(std::uint32_t{0})) + Field("topic", "/robot"),
                       Field("topic", "/robot") + Field("type", "robot_msgs/State") +
                           Field("md5sum", "0123456789abcdef0123456789abcdef") + Field("message_definition", definition));
  for (std::size_t k = 0; k < payloads.size(); ++k) {
    chunk += Record(Field("op", "\x02") + Field("conn", Le(std::uint32_t{0})) +
                        Field("time", Le(static_cast<std::uint32_t>(100 + k)) + Le(std::uint32_t{0})),
                    payloads[k]);
  }
  const Bytes header = Record(Field("op", "\x03") + Field("index_pos", Le(std::uint64_t{0})) +
                                  Field("conn_count", Le(std::uint32_t{1})) + Field("chunk_count", Le(std::uint32_t{1})),
                              Bytes(64, ' '));
  return "#ROSBAG V2.0\n" + header +
         Record(Field("op", "\x05") + Field("compression", compression) +
                    Field("size", Le(static_cast<std::uint32_t>(chunk.size()))),
                chunk);
}

Bytes Bag(std::size_t messages, const std::string& compression = "none") {
  std::vector<Bytes> payloads;
  for (std::uint32_t k = 0; k < messages; ++k) payloads.push_back(Message(k, 3));
  return BagOf(kDefinition, payloads, compression);
}

std::string ErrorOf(const std::string& path, const ident::BagOptions& o) {
  try {
    (void)ident::ReadBag(path, o);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

struct BagReader : ::testing::Test {
  TempDir dir;
  std::string bag = dir / "run.bag";
  ident::BagOptions options;
  void SetUp() override {
    WriteFile(bag, Bag(4));
    options.topic = "/robot";
    options.where = "m.yaml:3:5";
  }
};

TEST_F(BagReader, DecodesEveryFieldKindFromTheStoredDefinition) {
  options.fields = {{"t", "header.stamp"}, {"seq", "header.seq"},     {"vbatt", "battery"},     {"pwm1", "pwm[1]"},
                    {"w2", "wheels[2].speed"}, {"ticks", "wheels[1].ticks"}, {"age", "wheels[0].age"},
                    {"az", "accel.z"},       {"ok", "ok"},              {"rx", "@time"}};
  const ident::CsvTable t = ident::ReadBag(bag, options);
  ASSERT_EQ(t.rows(), 4u);
  ASSERT_EQ(t.names.size(), 10u);
  for (std::size_t k = 0; k < 4; ++k) {
    const double kk = static_cast<double>(k);
    EXPECT_EQ(t.columns[0][k], 10.0 + kk + 0.5);
    EXPECT_EQ(t.columns[1][k], kk);
    EXPECT_EQ(t.columns[2][k], 24.5);
    EXPECT_EQ(t.columns[3][k], kk);
    EXPECT_EQ(t.columns[4][k], 0.25 * (2.0 + kk));
    EXPECT_EQ(t.columns[5][k], -1000.0);
    EXPECT_DOUBLE_EQ(t.columns[6][k], -1.0);  // duration: signed sec + nsec
    EXPECT_EQ(t.columns[7][k], 9.81);
    EXPECT_EQ(t.columns[8][k], 1.0);
    EXPECT_EQ(t.columns[9][k], 100.0 + kk);
    EXPECT_EQ(t.line(k), k + 1);
  }
  EXPECT_EQ(ident::ListBagTopics(bag), std::vector<std::string>{"/robot (robot_msgs/State)"});
}

TEST_F(BagReader, BadInputNamesWhatExists) {
  options.fields = {{"t", "header.stamp"}};
  ident::BagOptions o = options;
  o.topic = "/nope";
  EXPECT_EQ(ErrorOf(bag, o), "m.yaml:3:5: read.topic: found '/nope', expected a topic of " + bag +
                                 ": /robot (robot_msgs/State)");
  o = options;
  o.fields = {{"w", "wheels[0].sped"}};
  EXPECT_EQ(ErrorOf(bag, o),
            "m.yaml:3:5: read.fields.w: found 'wheels[0].sped', expected a numeric field of robot_msgs/State (topic "
            "/robot): header.seq, header.stamp, battery, pwm[], wheels[].speed, wheels[].ticks, wheels[].age, accel.x, "
            "accel.y, accel.z, ok, or @time");
  for (const char* wrong : {"wheels.speed", "battery[0]", "name", "accel", "wheels[x].speed", "header"}) {
    o.fields = {{"w", wrong}};
    EXPECT_NE(ErrorOf(bag, o).find("expected a numeric field of robot_msgs/State"), std::string::npos) << wrong;
  }
  o.fields = {{"w", "wheels[3].speed"}};
  EXPECT_EQ(ErrorOf(bag, o), bag + ": message 1 of /robot: wheels[3].speed: index out of range (read.fields.w)");
  o = options;
  o.topic.clear();
  EXPECT_NE(ErrorOf(bag, o).find("read.topic: missing, expected the topic to read from"), std::string::npos);
  // Compressed chunks are read (bag_compressed_test.cc); one whose data is not what it says, or
  // with an unknown compression, is an error naming the chunk.
  WriteFile(bag, Bag(2, "bz2"));
  EXPECT_NE(ErrorOf(bag, options).find(": chunk at byte "), std::string::npos) << ErrorOf(bag, options);
  WriteFile(bag, Bag(2, "zstd"));
  EXPECT_NE(ErrorOf(bag, options).find("is compressed with 'zstd', expected none, bz2 or lz4"), std::string::npos)
      << ErrorOf(bag, options);
  WriteFile(bag, "#ROSBAG V1.2\n");
  EXPECT_NE(ErrorOf(bag, options).find("not a ROS bag version 2.0"), std::string::npos);
}

// A message definition comes from the bag, so it is untrusted input like the rest: an array size
// that is not a count (std::stol threw out_of_range: exit 3) and a field defined twice are refused.
TEST_F(BagReader, DefinitionsWithBadArraySizesOrRepeatedFieldsAreRefused) {
  options.fields = {{"t", "@time"}, {"v", "a"}};
  const Bytes payload = Le(1.5) + Le(2.5);
  for (const char* type : {"float64[99999999999999999999]", "float64[[2]]", "float64[2", "float64[-1]", "float64[0]",
                           "float64[2000000]", "float64[2]x"}) {
    WriteFile(bag, BagOf(std::string("float64 a\n") + type + " x\n", {payload}));
    EXPECT_EQ(ErrorOf(bag, options), bag + ": message definition of robot_msgs/State: field 'x': found the type '" +
                                         type + "', expected T[] or T[N] with N in [1, 1000000]");
  }
  WriteFile(bag, BagOf("float64 a\nfloat64 b\nfloat64 a\n", {payload + Le(3.5)}));
  EXPECT_EQ(ErrorOf(bag, options),
            bag + ": message definition of robot_msgs/State: field 'a' defined twice, expected each field once");
  WriteFile(bag, BagOf("float64 a\nfloat64[2] b\n", {payload + Le(3.5)}));
  EXPECT_EQ(ident::ReadBag(bag, options).columns[1][0], 1.5);
}

// An array's length comes from the message: 2^32 - 1 elements in a message of a few bytes is
// refused at once (it would be read element by element until the bytes ran out), and elements
// of a type without fields take no bytes, so there is nothing to loop over (a 2^32-turn loop
// per message before).
TEST_F(BagReader, ArrayLengthsAreBoundedByTheBytesLeft) {
  options.fields = {{"t", "@time"}, {"v", "a"}};
  const Bytes huge = Le(std::uint32_t{0xFFFFFFFFu});
  WriteFile(bag, BagOf("float64 a\nstring[] names\n", {Le(1.5) + huge}));
  EXPECT_EQ(ErrorOf(bag, options), bag + ": message 1 is shorter than its definition: the array names of 4294967295 "
                                         "elements needs at least 4 bytes each, and 0 bytes are left");
  WriteFile(bag, BagOf("float64 a\nPair[3] p\n===\nMSG: robot_msgs/Pair\nfloat64 x\nfloat32 y\n",
                       {Le(1.5) + Le(1.0) + Le(2.0f) + Le(1.0) + Le(2.0f)}));
  EXPECT_EQ(ErrorOf(bag, options), bag + ": message 1 is shorter than its definition: the array p of 3 elements "
                                         "needs at least 12 bytes each, and 24 bytes are left");
  WriteFile(bag, BagOf("float64 a\nEmpty[] e\nfloat64 b\n===\nMSG: robot_msgs/Empty\n",
                       {Le(1.5) + huge + Le(2.5), Le(4.5) + huge + Le(5.5)}));
  options.fields = {{"t", "@time"}, {"v", "a"}, {"w", "b"}};
  const ident::CsvTable t = ident::ReadBag(bag, options);
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.columns[1][1], 4.5);
  EXPECT_EQ(t.columns[2][1], 5.5);
}

TEST_F(BagReader, EveryTruncationIsBadInputNeverACrash) {
  options.fields = {{"t", "header.stamp"}, {"w", "wheels[2].speed"}};
  const Bytes full = Bag(3);
  // Every cut in the headers and the first records, then every 7th byte.
  for (std::size_t n = 0; n < full.size(); n += n < 400 ? 1 : 7) {
    WriteFile(bag, full.substr(0, n));
    EXPECT_THROW((void)ident::ReadBag(bag, options), std::invalid_argument) << n << " of " << full.size() << " bytes";
  }
  WriteFile(bag, full.substr(0, full.size() - 5));
  EXPECT_NE(ErrorOf(bag, options).find(bag + ": truncated bag: the record at byte "), std::string::npos)
      << ErrorOf(bag, options);
}

TEST_F(BagReader, AManifestReadsABagLikeACsv) {
  WriteFile(dir / "dataset.yaml",
            "format: omnitune-dataset/1\n"
            "read:\n  topic: /robot\n  fields:\n    t: header.stamp\n    pwm: pwm[1]\n    w: wheels[1].speed\n"
            "channels:\n  V: pwm * battery_scale\n  battery_scale: 0.5\n"
            "experiments:\n  - kind: wheel_step\n    motion: v\n    file: run.bag\n    input: V\n    output: w\n");
  const ident::Dataset ds = ident::LoadManifest(dir / "dataset.yaml");
  ASSERT_EQ(ds.experiments.size(), 1u);
  WriteFile(bag, Bag(12));
  const ident::TimeSeries ts = ident::LoadExperiment(ds, ds.experiments[0]);
  ASSERT_EQ(ts.size(), 12u);
  EXPECT_EQ(ts.time()[3], 3.0);  // the stamps 10.5, 11.5, ... from the first message: 0, 1, ...
  EXPECT_EQ(ts.Channel("t")[3], 13.5);  // the stamp itself stays a channel
  EXPECT_EQ(ts.Channel("V")[3], 1.5);
  EXPECT_EQ(ts.Channel("w")[3], 1.0);
  WriteFile(dir / "dataset.yaml", Replace(ReadFile(dir / "dataset.yaml"), "w: wheels[1].speed", "w: wheels[1].sped"));
  try {
    const ident::Dataset bad = ident::LoadManifest(dir / "dataset.yaml");
    (void)ident::LoadExperiment(bad, bad.experiments[0]);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dataset.yaml:7:8: read.fields.w: found 'wheels[1].sped'"), std::string::npos)
        << e.what();
  }
}

// Definitions whose types share field types name exponentially many paths: 16 types of 6 fields
// of the next type are 6^16 paths (the list of fields for a wrong path took 64 s and then
// std::bad_alloc; decoding a chain that ends in a type of no fields never consumed the message).
// Both walks are bounded: a wrong path lists the first fields and "...", and decoding refuses a
// definition that expands past what the bag's bytes can hold.
std::string ChainDefinition(const std::string& last) {
  std::string d = "T0 a\n";
  for (int k = 0; k < 16; ++k) {
    d += "================================================================================\nMSG: robot_msgs/T" +
         std::to_string(k) + "\n";
    for (int f = 0; f < 6; ++f) d += (k == 15 ? std::string() : "T" + std::to_string(k + 1) + " f" + std::to_string(f) + "\n");
    if (k == 15) d += last;
  }
  return d;
}

TEST_F(BagReader, DefinitionsThatExpandExponentiallyAreBounded) {
  WriteFile(bag, BagOf(ChainDefinition("float64 x\n"), {Le(1.0)}));
  options.fields = {{"x", "nope"}};
  const std::string e = ErrorOf(bag, options);
  EXPECT_NE(e.find("a.f0.f0.f0"), std::string::npos) << e.substr(0, 400);
  EXPECT_NE(e.find("..., or @time"), std::string::npos) << e.substr(0, 400);
  EXPECT_LT(e.size(), 20000u);
  WriteFile(bag, BagOf(ChainDefinition(""), {Le(1.0)}));
  options.fields = {{"t", "@time"}};
  EXPECT_NE(ErrorOf(bag, options).find("nested values, more than the bag's bytes can hold"), std::string::npos)
      << ErrorOf(bag, options);
  // A type with four fields of its own type (64 s, then std::bad_alloc): no numeric field to list,
  // and decoding stops at the nesting bound on its first branch.
  WriteFile(bag, BagOf("Node a\n================================================================================\n"
                       "MSG: robot_msgs/Node\nNode c0\nNode c1\nNode c2\nNode c3\n",
                       {Le(1.0)}));
  options.fields = {{"x", "a.c0"}};
  EXPECT_NE(ErrorOf(bag, options).find("expected a numeric field"), std::string::npos) << ErrorOf(bag, options);
  options.fields = {{"t", "@time"}};
  EXPECT_NE(ErrorOf(bag, options).find("nests too deep"), std::string::npos) << ErrorOf(bag, options);
}

// The seeds of the bag fuzz target are valid bags: its first byte picks the options (topic and
// field), the rest is the bag, which the reader decodes in full.
TEST(BagFuzzSeeds, AreValidBags) {
  const fs::path corpus = fs::path(SourceDir()) / "tests/fuzz/corpus/bag";
  const std::pair<const char*, ident::BagOptions> seeds[] = {
      {"robot-state", {"/robot", {{"t", "@time"}, {"x", "wheels[1].speed"}}, "", {}, {}}},
      {"motors-array", {"/motors", {{"t", "@time"}, {"x", "data[0]"}}, "", {}, {}}}};
  for (const auto& [name, options] : seeds) {
    SCOPED_TRACE(name);
    const std::string text = ReadFile(corpus / name);
    ASSERT_GT(text.size(), 1u);
    const ident::CsvTable table =
        ident::ReadBagBytes(std::vector<unsigned char>(text.begin() + 1, text.end()), name, options);
    EXPECT_GE(table.rows(), 3u);
  }
}

}  // namespace
}  // namespace omnitune::testing
