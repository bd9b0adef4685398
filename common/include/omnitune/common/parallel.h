#pragma once
// Runs independent jobs on a small pool of std::thread workers. Jobs write only their own
// result slot, so the results do not depend on the number of threads or on the schedule.
// (A pool on std::thread rather than oneTBB: the jobs are a few dozen to a few thousand step
// fits or whole simulations, from 0.1 ms to seconds each, where a shared atomic counter balances
// the load as well as work stealing would, and the libraries stay free of another dependency.)

#include <cstddef>
#include <functional>

namespace omnitune::common {

/// Worker count for a request: `requested` if > 0, else the machine's hardware threads (at
/// least 1), never more than `jobs` (and at least 1).
[[nodiscard]] int WorkerCount(int requested, std::size_t jobs) noexcept;

/// Calls job(i) for every i in [0, n) on WorkerCount(threads, n) threads (the calling thread is
/// one of them; threads <= 0: every hardware thread). Jobs are handed out in index order. If jobs
/// throw, the exception of the lowest failing index is rethrown once all workers stopped, the
/// same whatever the thread count; jobs of higher indices not yet started are skipped.
void ParallelFor(std::size_t n, int threads, const std::function<void(std::size_t)>& job);

}  // namespace omnitune::common
