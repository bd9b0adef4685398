// Compressed ROS bags (rosbag record --bz2 / --lz4): the same messages written by Python's rosbag
// with compression none, bz2 and lz4 (several chunks each) read back to the same table; a damaged
// compressed chunk is an error naming the chunk, never a crash.
#include <gtest/gtest.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "omnitune/ident/bag_reader.h"
#include "testing/test_util.h"

namespace omnitune::testing {
namespace {

constexpr const char* kWriter = R"(import sys, rosbag, rospy
from geometry_msgs.msg import PoseStamped
with rosbag.Bag(sys.argv[1], 'w', compression=sys.argv[2], chunk_threshold=2048) as b:
    for k in range(500):
        m = PoseStamped()
        m.header.seq = k
        m.header.stamp = rospy.Time(100 + k * 0.04)
        m.header.frame_id = 'odom'
        m.pose.position.x = 0.01 * k
        m.pose.position.y = (k % 7) * 0.5
        m.pose.orientation.w = 1.0
        b.write('/pose', m, m.header.stamp)
)";

ident::BagOptions Options() {
  ident::BagOptions o;
  o.topic = "/pose";
  o.fields = {{"t", "header.stamp"}, {"seq", "header.seq"}, {"x", "pose.position.x"}, {"y", "pose.position.y"}};
  return o;
}

TEST(CompressedBag, Bz2AndLz4ChunksReadAsTheUncompressedBag) {
  if (std::system("/usr/bin/python3 -c 'import rosbag, roslz4, geometry_msgs.msg' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "python3-rosbag, python3-roslz4 or python3-geometry-msgs missing (scripts/setup installs them)";
  }
  const TempDir dir;
  WriteFile(dir / "write.py", kWriter);
  for (const char* c : {"none", "bz2", "lz4"}) {
    ASSERT_EQ(std::system(("/usr/bin/python3 '" + dir / "write.py" + "' '" + dir / (std::string(c) + ".bag") + "' " + c).c_str()), 0);
  }
  const ident::CsvTable plain = ident::ReadBag(dir / "none.bag", Options());
  ASSERT_EQ(plain.rows(), 500u);
  for (const char* c : {"bz2", "lz4"}) {
    const ident::CsvTable t = ident::ReadBag(dir / (std::string(c) + ".bag"), Options());
    EXPECT_EQ(t.rows(), plain.rows()) << c;
    EXPECT_EQ(t.columns, plain.columns) << c;
  }
  // Damage the middle of each compressed bag: an error that names the bag, no crash, no hang.
  for (const char* c : {"bz2", "lz4"}) {
    std::string bytes = ReadFile(dir / (std::string(c) + ".bag"));
    for (std::size_t i = bytes.size() / 3; i < bytes.size() / 3 + 64; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5a);
    const std::string bad = dir / (std::string("bad_") + c + ".bag");
    WriteFile(bad, bytes);
    try {
      (void)ident::ReadBag(bad, Options());
      ADD_FAILURE() << c << ": the damaged bag was read";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace omnitune::testing
