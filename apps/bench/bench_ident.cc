// Benchmarks of omnitune::ident.
#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "common.h"
#include "omnitune/ident/csv.h"
#include "omnitune/ident/dataset.h"
#include "omnitune/ident/models.h"

namespace {

// The benchmarks run with the allocator settings of the omnitune process (apps/common.h).
const bool kAllocatorAsInTheCli = (omnitune::app::KeepFreedMemoryForReuse(), true);

// The authors' real logs: $OMNITUNE_REAL_DATA/5dpo-msl (default ../shared/real/5dpo-msl).
std::filesystem::path RealLogs() {
  const char* real = std::getenv("OMNITUNE_REAL_DATA");
  return std::filesystem::path(real != nullptr ? real : "../shared/real") / "5dpo-msl";
}

// Loading the real body-step log v_1.csv (12.8k rows, headerless) through a manifest with
// derived channels and body velocity. Skipped when the real logs are absent.
void BM_LoadBodyStepLog(benchmark::State& state) {
  const std::filesystem::path dir = RealLogs();
  // Absolute: the manifest is written in the temporary folder, where a relative path would not resolve.
  const auto log = std::filesystem::absolute(dir / "body-step" / "v_1.csv");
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
  // The log's bytes per second of the whole loading (manifest, CSV, channel expressions).
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(std::filesystem::file_size(log)));
}
BENCHMARK(BM_LoadBodyStepLog)->Unit(benchmark::kMillisecond);

// CSV reading alone of the same real body-step log, every column kept: bytes per second.
// Skipped when the real logs are absent.
void BM_ReadCsvBodyLog(benchmark::State& state) {
  const auto log = RealLogs() / "body-step" / "v_1.csv";
  if (!std::filesystem::exists(log)) {
    state.SkipWithError("real logs not found (set OMNITUNE_REAL_DATA)");
    return;
  }
  omnitune::ident::CsvOptions options;
  options.header = false;
  for (auto _ : state) {
    auto table = omnitune::ident::ReadCsv(log.string(), options);
    benchmark::DoNotOptimize(table.columns.data());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(std::filesystem::file_size(log)));
}
BENCHMARK(BM_ReadCsvBodyLog)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {

// A synthetic wheel-motor log at 1 kHz (t [s], pwm, vbatt [V], encoder ticks per sample, speed
// [rad/s]): a first-order motor (K = 2.76 rad/s/V, tau = 0.1 s) stepped 0 -> A -> 2A -> A -> 0,
// each level held for a quarter of the log. `rows` sets the size (8.6 M rows: about 200 MB).
std::string WriteMotorLog(std::size_t rows) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("omnitune_bench_motor_" + std::to_string(rows) + ".csv");
  if (std::filesystem::exists(path)) return path.string();
  const auto part = path.string() + ".part";
  std::FILE* f = std::fopen(part.c_str(), "wb");
  if (f == nullptr) return {};
  std::fputs("t,pwm,vbatt,ticks,w\n", f);
  const double dt = 0.001, vbatt = 28.2, K = 2.76, tau = 0.1, ticks_per_rad = 12288.0 / (2.0 * 3.141592653589793);
  const int levels[] = {0, 200, 400, 200, 0};
  double w = 0.0, angle = 0.0;
  long long ticks_before = 0;
  char line[96];
  for (std::size_t r = 0; r < rows; ++r) {
    const int pwm = levels[std::min<std::size_t>(4, r * 5 / rows)];
    const double volts = pwm * vbatt / 1023.0;
    w += dt / tau * (K * volts - w);
    angle += w * dt;
    const auto ticks_now = static_cast<long long>(std::floor(angle * ticks_per_rad));
    const long long ticks = ticks_now - ticks_before;
    ticks_before = ticks_now;
    const int n = std::snprintf(line, sizeof line, "%.3f,%d,%.2f,%lld,%.4f\n", static_cast<double>(r) * dt, pwm,
                                vbatt, ticks, static_cast<double>(ticks) / ticks_per_rad / dt);
    std::fwrite(line, 1, static_cast<std::size_t>(n), f);
  }
  std::fclose(f);
  std::filesystem::rename(part, path);
  return path.string();
}

// CSV parsing alone on a generated 40 MB log (1.7 M rows, 5 columns): bytes per second.
void BM_ReadCsvLarge(benchmark::State& state) {
  const std::string path = WriteMotorLog(1700000);
  const auto bytes = static_cast<std::int64_t>(std::filesystem::file_size(path));
  omnitune::ident::CsvOptions options;
  for (auto _ : state) {
    auto table = omnitune::ident::ReadCsv(path, options);
    benchmark::DoNotOptimize(table.columns.data());
  }
  state.SetBytesProcessed(state.iterations() * bytes);
}
BENCHMARK(BM_ReadCsvLarge)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {

// ident on a generated 200 MB log (8.6 M rows at 1 kHz, 4 steps): read, channels, segments,
// fits, the whole library path of `omnitune ident`. Counters: the file's size and the peak
// resident memory of the process [MB]. Generating the file once takes a few seconds.
void BM_IdentLargeLog(benchmark::State& state) {
  const std::string log = WriteMotorLog(static_cast<std::size_t>(state.range(0)));
  const auto manifest = std::filesystem::temp_directory_path() / "omnitune_bench_large.yaml";
  std::ofstream(manifest) << "format: omnitune-dataset/1\n"
                             "channels: {V: pwm * vbatt / 1023}\n"
                             "experiments:\n"
                             "  - {kind: wheel_step, motion: v, file: " << log << ", input: V, output: w}\n";
  std::size_t segments = 0;
  for (auto _ : state) {
    const auto ds = omnitune::ident::LoadManifest(manifest.string());
    std::vector<omnitune::ident::TimeSeries> logs;
    logs.push_back(omnitune::ident::LoadExperiment(ds, ds.experiments[0], omnitune::ident::LoadOptions{true}));
    const auto report = omnitune::ident::Identify(ds, logs, omnitune::ident::IdentOptions{});
    segments = report.segments.size();
    benchmark::DoNotOptimize(segments);
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(log)) / 1e6;
  state.counters["peak_rss_MB"] = static_cast<double>(usage.ru_maxrss) / 1e3;
  state.counters["segments"] = static_cast<double>(segments);
}
BENCHMARK(BM_IdentLargeLog)->Arg(8600000)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

namespace {

// The library path of `omnitune -q ident motors.yaml --dead-time zero` on the authors' three
// motor-step logs (3.6 MB, 69 segments): manifest, reading, derived channels, segmentation and
// every fit, on one thread (Arg 1) and on every core (Arg 0). The whole-process figures against
// the numpy/scipy peer are in docs/ident.md. Skipped when the real logs are absent.
void BM_IdentRealMotorLogs(benchmark::State& state) {
  const std::filesystem::path dir = std::filesystem::absolute(RealLogs() / "motors-step");
  if (!std::filesystem::exists(dir / "run-1_pwm_w(1)_raw.csv")) {
    state.SkipWithError("real logs not found (set OMNITUNE_REAL_DATA)");
    return;
  }
  const auto manifest = std::filesystem::temp_directory_path() / "omnitune_bench_motors.yaml";
  std::ofstream out(manifest);
  out << "format: omnitune-dataset/1\n"
         "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n"
         "channels:\n"
         "  V1: pwm1 * vbatt / 1023\n  V2: pwm2 * vbatt / 1023\n  V3: pwm3 * vbatt / 1023\n"
         "  w1: o1 * 2 * _pi / 12288 / 0.01\n  w2: o2 * 2 * _pi / 12288 / 0.01\n  w3: o3 * 2 * _pi / 12288 / 0.01\n"
         "experiments:\n";
  const std::pair<const char*, const char*> runs[] = {
      {"w", "run-1_pwm_w(1)_raw.csv"}, {"v", "run-2_pwm_v(1)_raw.csv"}, {"vn", "run-2_pwm_vn(1)_raw.csv"}};
  for (const auto& [motion, file] : runs) {
    out << "  - {kind: wheel_step, motion: " << motion << ", file: \"" << (dir / file).string()
        << "\", input: [V1, V2, V3], output: [w1, w2, w3]}\n";
  }
  out.close();
  omnitune::ident::IdentOptions options;
  options.fit.fit_dead_time = false;
  options.threads = static_cast<int>(state.range(0));
  std::size_t segments = 0;
  for (auto _ : state) {
    const auto ds = omnitune::ident::LoadManifest(manifest.string());
    std::vector<omnitune::ident::TimeSeries> logs;
    for (const auto& e : ds.experiments) logs.push_back(omnitune::ident::LoadExperiment(ds, e));
    const auto report = omnitune::ident::Identify(ds, logs, options);
    segments = report.segments.size();
    benchmark::DoNotOptimize(segments);
  }
  state.counters["segments"] = static_cast<double>(segments);
}
BENCHMARK(BM_IdentRealMotorLogs)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
