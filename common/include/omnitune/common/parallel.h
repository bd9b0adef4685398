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

/// ParallelFor for jobs that cannot share a process (a library with global state, such as
/// PLplot): job(i) for every i in [0, n) in WorkerCount(processes, n) forked worker processes,
/// worker w taking i = w, w + workers, ...; done(i) is called in this process as each job
/// finishes (for a progress line). One worker, or n <= 1, runs the jobs here in order: the plain
/// path. Jobs must keep their results in files (a worker's memory is its own). The calling
/// process must have no other thread running. If jobs throw, the exception of the lowest failing
/// index is rethrown here with its message (from workers, std::invalid_argument stays one and
/// anything else becomes std::runtime_error; the one-process path rethrows the job's own); a
/// worker that dies, or ends before reporting its jobs, is a std::runtime_error.
void ProcessParallelFor(std::size_t n, int processes, const std::function<void(std::size_t)>& job,
                        const std::function<void(std::size_t)>& done = {});

}  // namespace omnitune::common
