// libFuzzer target: the ident output read by tune (omnitune-models/1 JSON).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "omnitune/tuning/inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  omnitune::fuzz::Guarded([&] { (void)omnitune::tuning::ParseModels(omnitune::fuzz::Text(data, size), "models.json"); });
  return 0;
}
