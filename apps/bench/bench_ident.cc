// Benchmarks of omnitune::ident.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "omnitune/ident/dataset.h"

namespace {

// Loading the real body-step log v_1.csv (12.8k rows, headerless) through a manifest with
// derived channels and body velocity. Skipped when the real logs are absent.
void BM_LoadBodyStepLog(benchmark::State& state) {
  const char* real = std::getenv("OMNITUNE_REAL_DATA");
  const std::filesystem::path dir = std::filesystem::path(real ? real : "../shared/real") / "5dpo-msl";
  const auto log = dir / "body-step" / "v_1.csv";
  if (!std::filesystem::exists(log)) {
    state.SkipWithError("real logs not found (set OMNITUNE_REAL_DATA)");
    return;
  }
  const auto manifest = std::filesystem::temp_directory_path() / "omnitune_bench_body.yaml";
  std::ofstream(manifest) << "format: omnitune-dataset/1\n"
                             "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n"
                             "read: {header: false, columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, wr1, wr2, wr3, v_ref, vn_ref, w_ref, vbatt]}\n"
                             "channels:\n"
                             "  w1: enc1 * 2 * _pi / 12288 / 0.01\n"
                             "  w2: enc2 * 2 * _pi / 12288 / 0.01\n"
                             "  w3: enc3 * 2 * _pi / 12288 / 0.01\n"
                             "body_velocity: [w1, w2, w3]\n"
                             "experiments:\n"
                             "  - {kind: body_step, motion: v, file: " << log.string() << ", input: v_ref, output: v}\n";
  for (auto _ : state) {
    const auto ds = omnitune::ident::LoadManifest(manifest.string());
    auto series = omnitune::ident::LoadExperiment(ds, ds.experiments[0]);
    benchmark::DoNotOptimize(series);
  }
}
BENCHMARK(BM_LoadBodyStepLog)->Unit(benchmark::kMillisecond);

}  // namespace
