// libFuzzer target: a dataset manifest (keys, channels and their muparser expressions) and one
// log (every experiment reads it, whatever file it names); input = manifest, "\n%%\n", log.
// Each experiment is read twice, with every channel and with the used ones only
// (LoadOptions::only_used): both must accept or refuse it alike and agree on what the lean
// reading keeps.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>

#include "fuzz_util.h"
#include "omnitune/ident/dataset.h"

namespace {

std::optional<omnitune::ident::TimeSeries> Read(const omnitune::ident::Dataset& ds,
                                                const omnitune::ident::ExperimentSpec& x, std::string_view log,
                                                bool only_used) {
  try {
    return omnitune::ident::LoadExperimentText(ds, x, log, {only_used});
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = omnitune::fuzz::Split(data, size);
  const std::string_view manifest = parts.first;  // not a structured binding: lambdas capture it
  const std::string_view log = parts.second;
  omnitune::fuzz::Guarded([&] {
    omnitune::ident::ManifestOptions options;
    options.check_files = false;  // every log the manifest names is the attachment
    const omnitune::ident::Dataset ds = omnitune::ident::ParseManifest(manifest, "/fuzz/dataset.yaml", options);
    for (const auto& x : ds.experiments) {
      if (x.path.size() > 4 && x.path.compare(x.path.size() - 4, 4, ".bag") == 0) continue;  // bags: not text
      const auto full = Read(ds, x, log, false);
      const auto lean = Read(ds, x, log, true);
      if (full.has_value() != lean.has_value()) std::abort();  // the same checks either way
      if (!full) continue;
      if (lean->time() != full->time()) std::abort();
      for (const auto& name : lean->channel_names()) {
        if (!full->HasChannel(name) || lean->Channel(name) != full->Channel(name)) std::abort();
      }
    }
  });
  return 0;
}
