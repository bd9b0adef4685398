// libFuzzer target: the deadzone output read by tune (omnitune-deadzone/1 JSON).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "omnitune/tuning/inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  omnitune::fuzz::Guarded([&] {
    const auto dz = omnitune::tuning::ParseDeadzone(omnitune::fuzz::Text(data, size), "deadzone.json");
    if (!(dz.Vd >= 0.0 && dz.Vd <= dz.V0)) std::abort();  // what the reader promises
  });
  return 0;
}
