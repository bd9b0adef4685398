// libFuzzer target: an experiment plan (omnitune-plan/1 YAML).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "omnitune/plant/plan.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = omnitune::fuzz::Scratch("plan.yaml", {reinterpret_cast<const char*>(data), size});
  omnitune::fuzz::Guarded([&] { (void)omnitune::plant::LoadPlan(path); });
  return 0;
}
