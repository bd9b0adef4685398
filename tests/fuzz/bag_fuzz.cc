// libFuzzer target: a ROS 1 bag (format 2.0) read as a log source. The input is the bag's bytes;
// its first byte picks the options (the topic and one of a few field paths), so that the decoder
// of the stored message definitions is reached as well as the record parser.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzz_util.h"
#include "omnitune/ident/bag_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const kFields[] = {"header.stamp", "data[0]", "wheels[1].speed", "pose.pose.position.x", "@time"};
  omnitune::ident::BagOptions options;
  options.topic = (data[0] & 1) ? "/robot" : "/motors";
  options.fields = {{"t", "@time"}, {"x", kFields[(data[0] >> 1) % 5]}};
  std::vector<unsigned char> bytes(data + 1, data + size);
  omnitune::fuzz::Guarded([&] { (void)omnitune::ident::ReadBagBytes(std::move(bytes), "fuzz.bag", options); });
  return 0;
}
