// ident on a large generated log within 2 times the file's size in memory (issue 15). Generating
// the 110 MB log and fitting it take several seconds, so the test is behind OMNITUNE_LONG_TESTS=1;
// the figures for several sizes come from BM_IdentLargeLog and /usr/bin/time (docs/ident.md).
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "testing/test_util.h"

namespace omnitune::testing {
namespace {

// A first-order motor (K = 2.76 rad/s/V, tau = 0.1 s) at 1 kHz stepped 0 -> A -> 2A -> A -> 0:
// t [s], pwm, vbatt [V], encoder ticks per sample, speed [rad/s].
void WriteMotorLog(const std::string& path, std::size_t rows) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  std::fputs("t,pwm,vbatt,ticks,w\n", f);
  const double dt = 0.001, vbatt = 28.2, K = 2.76, tau = 0.1, ticks_per_rad = 12288.0 / (2.0 * M_PI);
  const int levels[] = {0, 200, 400, 200, 0};
  double w = 0.0, angle = 0.0;
  long long before = 0;
  for (std::size_t r = 0; r < rows; ++r) {
    const int pwm = levels[std::min<std::size_t>(4, r * 5 / rows)];
    w += dt / tau * (K * pwm * vbatt / 1023.0 - w);
    angle += w * dt;
    const auto now = static_cast<long long>(std::floor(angle * ticks_per_rad));
    std::fprintf(f, "%.3f,%d,%.2f,%lld,%.4f\n", static_cast<double>(r) * dt, pwm, vbatt, now - before,
                 static_cast<double>(now - before) / ticks_per_rad / dt);
    before = now;
  }
  std::fclose(f);
}

TEST(LargeLog, IdentWithinTwiceTheFileSizeInMemory) {
  const char* long_tests = std::getenv("OMNITUNE_LONG_TESTS");
  if (long_tests == nullptr || std::string(long_tests) != "1") {
    GTEST_SKIP() << "generates a 110 MB log (several seconds): set OMNITUNE_LONG_TESTS=1 to run it";
  }
  TempDir dir;
  WriteMotorLog(dir / "motor.csv", 4'000'000);
  WriteFile(dir / "m.yaml", "format: omnitune-dataset/1\nchannels: {V: pwm * vbatt / 1023}\nexperiments:\n"
                            "  - {kind: wheel_step, motion: v, file: motor.csv, input: V, output: w}\n");
  const CliResult r = RunCli("-q ident " + dir / "m.yaml" + " -o " + dir / "models.json");
  ASSERT_EQ(r.code, 0) << r.err;
  rusage usage{};
  getrusage(RUSAGE_CHILDREN, &usage);  // the largest finished descendant: omnitune
  const double peak = static_cast<double>(usage.ru_maxrss) * 1024.0;
  const double file = static_cast<double>(std::filesystem::file_size(dir / "motor.csv"));
  EXPECT_LT(peak, 2.0 * file) << "peak RSS " << peak / 1e6 << " MB for a " << file / 1e6 << " MB log";
  EXPECT_NE(ReadFile(dir / "models.json").find("\"K\""), std::string::npos);
}

}  // namespace
}  // namespace omnitune::testing
