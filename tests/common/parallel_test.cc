// The worker pool: every job once, the same results and the same error for any thread count.
#include "omnitune/common/parallel.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <fstream>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "testing/test_util.h"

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

namespace omnitune::common {
namespace {

// Each job writes its own file (a worker's memory is its own); the files are the same whatever
// the number of processes, done() runs here once per job, and the one-process path is the plain
// loop.
TEST(ProcessParallelFor, EveryJobOnceInFilesForAnyProcessCount) {
  const omnitune::testing::TempDir tmp;
  for (const int processes : {1, 2, 3, 8}) {
    SCOPED_TRACE(processes);
    std::vector<int> done_count(7, 0);
    ProcessParallelFor(
        7, processes,
        [&](std::size_t i) {
          std::ofstream(tmp.path() / ("job" + std::to_string(i) + "_" + std::to_string(processes))) << i * i;
        },
        [&](std::size_t i) { ++done_count.at(i); });
    for (std::size_t i = 0; i < 7; ++i) {
      EXPECT_EQ(done_count[i], 1) << i;
      std::ifstream in(tmp.path() / ("job" + std::to_string(i) + "_" + std::to_string(processes)));
      std::size_t v = 0;
      ASSERT_TRUE(in >> v) << i;
      EXPECT_EQ(v, i * i);
    }
  }
}

TEST(ProcessParallelFor, RethrowsTheLowestFailingIndexWithItsType) {
  for (const int processes : {1, 2, 4}) {
    SCOPED_TRACE(processes);
    try {
      ProcessParallelFor(9, processes, [](std::size_t i) {
        if (i == 3) throw std::invalid_argument("bad target 3");
        if (i == 6) throw std::runtime_error("disk 6");
      });
      ADD_FAILURE() << "no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_STREQ(e.what(), "bad target 3");
    }
    // Other exceptions: the job's own in one process, a std::runtime_error with its message
    // across processes.
    try {
      ProcessParallelFor(5, processes, [](std::size_t i) {
        if (i == 4) throw std::logic_error("x");
      });
      ADD_FAILURE() << "no exception";
    } catch (const std::exception& e) {
      EXPECT_STREQ(e.what(), "x");
      EXPECT_EQ(dynamic_cast<const std::runtime_error*>(&e) != nullptr, processes > 1);
    }
  }
}

// A library that ends the process (PLplot calls exit when it cannot open a file) does not go
// unnoticed: the jobs it did not report are an error.
TEST(ProcessParallelFor, AWorkerThatExitsOrDiesIsAnError) {
  EXPECT_THROW(ProcessParallelFor(4, 2, [](std::size_t i) {
                 if (i == 1) ::_exit(1);
               }),
               std::runtime_error);
  try {
    ProcessParallelFor(4, 2, [](std::size_t i) {
      if (i == 2) std::raise(SIGKILL);
    });
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("died"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace omnitune::common
