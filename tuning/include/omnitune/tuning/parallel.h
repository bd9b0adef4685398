#pragma once
/// Runs independent jobs on a small pool of std::thread workers. Jobs write only their own
/// result slot, so the results do not depend on the number of threads or on the schedule.
/// (A pool on std::thread rather than oneTBB: the jobs are a few dozen to a few thousand whole
/// simulations of 0.1 s or more each, where a shared atomic counter balances the load as well
/// as work stealing would, and the runtime library stays free of another dependency.)

#include <cstddef>
#include <functional>

namespace omnitune::tuning {

/// Worker count for a request: `requested` if > 0, else the machine's hardware threads (at
/// least 1), never more than `jobs`.
[[nodiscard]] int WorkerCount(int requested, std::size_t jobs) noexcept;

/// Calls job(i) for every i in [0, n) on WorkerCount(threads, n) threads. The first exception a
/// job throws is rethrown here once all workers stopped (the remaining jobs are skipped).
void ParallelFor(std::size_t n, int threads, const std::function<void(std::size_t)>& job);

}  // namespace omnitune::tuning
