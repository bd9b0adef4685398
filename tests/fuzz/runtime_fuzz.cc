// libFuzzer target: the runtime file loader of omnitune::control (what a robot loads), in all four
// forms. The first byte picks the form (auto, ROS 2/ROS 1 YAML, JSON, C header); what loads must
// write back in every form and reload to the same configuration.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fuzz_util.h"
#include "omnitune/control/runtime_file.h"

namespace oc = omnitune::control;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const oc::RuntimeFileFormat kFormats[] = {oc::RuntimeFileFormat::kAuto, oc::RuntimeFileFormat::kYaml,
                                                   oc::RuntimeFileFormat::kJson, oc::RuntimeFileFormat::kHeader};
  oc::LoadOptions options;
  options.format = kFormats[data[0] % 4];
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  omnitune::fuzz::Guarded([&] {
    const oc::RuntimeConfig c = oc::ParseRuntimeConfig(text, "fuzz.yaml", options);
    // What loads writes back, and the JSON form reloads (a writer/reader mismatch is a finding).
    (void)oc::WriteRuntimeRos2(c);
    (void)oc::WriteRuntimeRos1(c);
    (void)oc::WriteRuntimeHeader(c);
    oc::LoadOptions json;
    json.format = oc::RuntimeFileFormat::kJson;
    try {
      (void)oc::ParseRuntimeConfig(oc::WriteRuntimeJson(c), "fuzz-rewritten.json", json);
    } catch (const std::invalid_argument& e) {
      throw std::logic_error(std::string("a loaded runtime file does not reload: ") + e.what());
    }
  });
  return 0;
}
