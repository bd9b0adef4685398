// libFuzzer target: a dataset manifest (keys, channels and their muparser expressions) and one
// log it may name as `log.csv`; input = manifest, "\n%%\n", log.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "omnitune/ident/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto [manifest, log] = omnitune::fuzz::Split(data, size);
  omnitune::fuzz::Scratch("log.csv", log);
  const std::string path = omnitune::fuzz::Scratch("dataset.yaml", manifest);
  omnitune::fuzz::Guarded([&] {
    const omnitune::ident::Dataset ds = omnitune::ident::LoadManifest(path);
    for (const auto& x : ds.experiments) {
      omnitune::fuzz::Guarded([&] { (void)omnitune::ident::LoadExperiment(ds, x); });
    }
  });
  return 0;
}
