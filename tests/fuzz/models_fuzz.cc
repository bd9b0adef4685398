// libFuzzer target: the ident output read by tune (omnitune-models/1 JSON).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "omnitune/tuning/inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = omnitune::fuzz::Scratch("models.json", {reinterpret_cast<const char*>(data), size});
  omnitune::fuzz::Guarded([&] { (void)omnitune::tuning::ReadModels(path); });
  return 0;
}
