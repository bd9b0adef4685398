// The worker pool: every job once, the same results and the same error for any thread count.
#include "omnitune/common/parallel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace omnitune::common {
namespace {

TEST(WorkerCount, RequestedAllCoresAndJobBound) {
  EXPECT_EQ(WorkerCount(3, 10), 3);
  EXPECT_EQ(WorkerCount(8, 2), 2);  // never more workers than jobs
  EXPECT_EQ(WorkerCount(4, 0), 1);  // at least one
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  EXPECT_EQ(WorkerCount(0, 1000), cores);
  EXPECT_EQ(WorkerCount(-1, 1000), cores);
}

TEST(ParallelFor, EveryIndexExactlyOnceAndSameResultsForAnyThreadCount) {
  constexpr std::size_t kJobs = 257;
  std::vector<double> reference;
  for (int threads : {1, 2, 3, 8, 0}) {
    std::vector<std::atomic<int>> calls(kJobs);
    std::vector<double> out(kJobs, 0.0);
    ParallelFor(kJobs, threads, [&](std::size_t i) {
      ++calls[i];
      double s = 0.0;
      for (std::size_t k = 0; k <= i; ++k) s += std::sin(static_cast<double>(k));
      out[i] = s;
    });
    for (std::size_t i = 0; i < kJobs; ++i) ASSERT_EQ(calls[i].load(), 1) << "job " << i << ", threads " << threads;
    if (reference.empty()) reference = out;
    EXPECT_EQ(out, reference) << "threads " << threads;
  }
}

TEST(ParallelFor, ZeroJobsCallsNothing) {
  int calls = 0;
  ParallelFor(0, 4, [&](std::size_t) { ++calls; });
  EXPECT_EQ(calls, 0);
}

TEST(ParallelFor, RethrowsTheLowestFailingIndexForAnyThreadCount) {
  for (int threads : {1, 2, 4, 16}) {
    try {
      ParallelFor(100, threads, [](std::size_t i) {
        if (i == 37 || i == 38 || i == 90) throw std::runtime_error("job " + std::to_string(i));
      });
      FAIL() << "no exception with " << threads << " threads";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "job 37") << "threads " << threads;
    }
  }
}

}  // namespace
}  // namespace omnitune::common
