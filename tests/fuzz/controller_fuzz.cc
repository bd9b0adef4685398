// libFuzzer target: a controller configuration (omnitune-controller/1 YAML); what loads must
// also export, since export and validate take exactly what the reader accepts.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/export.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  omnitune::fuzz::Guarded([&] {
    const auto config = omnitune::tuning::ParseControllerConfig(omnitune::fuzz::Text(data, size), "controller.yaml");
    (void)omnitune::tuning::ExportRos2(config, "omni_controller");
    (void)omnitune::tuning::ExportHeader(config);
  });
  return 0;
}
