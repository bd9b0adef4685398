// libFuzzer target: an experiment plan (omnitune-plan/1 YAML).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "omnitune/plant/plan.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  omnitune::fuzz::Guarded([&] { (void)omnitune::plant::ParsePlan(omnitune::fuzz::Text(data, size), "plan.yaml"); });
  return 0;
}
