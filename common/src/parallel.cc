#include "omnitune/common/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdint>
#include <cstring>

namespace omnitune::common {

int WorkerCount(int requested, std::size_t jobs) noexcept {
  int n = requested > 0 ? requested : static_cast<int>(std::thread::hardware_concurrency());
  n = std::max(n, 1);
  if (jobs < static_cast<std::size_t>(n)) n = static_cast<int>(std::max<std::size_t>(jobs, 1));
  return n;
}

void ParallelFor(std::size_t n, int threads, const std::function<void(std::size_t)>& job) {
  const int workers = WorkerCount(threads, n);
  if (workers <= 1 || n <= 1) {
    for (std::size_t i = 0; i < n; ++i) job(i);
    return;
  }
  // Indices are claimed in increasing order: when job f fails, every job below f has already
  // been claimed and runs to its end, so the lowest failing index is always found.
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::size_t error_index = std::numeric_limits<std::size_t>::max();
  std::mutex error_mutex;
  auto work = [&]() {
    while (!failed.load()) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        job(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (i < error_index) {
          error = std::current_exception();
          error_index = i;
        }
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(workers - 1));
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

namespace {

// A worker's report on its pipe: 'D' + index for a finished job, 'E' or 'I' + index + length +
// message for a failed one (I: std::invalid_argument).
struct Report {
  char kind = 'D';
  std::uint64_t index = 0;
  std::uint32_t length = 0;
};

bool WriteAll(int fd, const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t w = ::write(fd, p, size);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    size -= static_cast<std::size_t>(w);
  }
  return true;
}

bool ReadAll(int fd, void* data, std::size_t size) {
  char* p = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t r = ::read(fd, p, size);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    size -= static_cast<std::size_t>(r);
  }
  return true;
}

[[noreturn]] void RunWorker(int fd, std::size_t first, std::size_t step, std::size_t n,
                            const std::function<void(std::size_t)>& job) {
  int code = 0;
  for (std::size_t i = first; i < n; i += step) {
    Report r;
    r.index = i;
    std::string message;
    try {
      job(i);
    } catch (const std::invalid_argument& e) {
      r.kind = 'I';
      message = e.what();
    } catch (const std::exception& e) {
      r.kind = 'E';
      message = e.what();
    } catch (...) {
      r.kind = 'E';
      message = "unknown error";
    }
    r.length = static_cast<std::uint32_t>(std::min<std::size_t>(message.size(), 1u << 16));
    if (!WriteAll(fd, &r, sizeof r) || !WriteAll(fd, message.data(), r.length)) code = 3;
    if (r.kind != 'D') {
      code = 1;
      break;
    }
  }
  ::close(fd);
  ::_exit(code);  // no atexit handlers, no second flush of the parent's buffers
}

}  // namespace

void ProcessParallelFor(std::size_t n, int processes, const std::function<void(std::size_t)>& job,
                        const std::function<void(std::size_t)>& done) {
  const int workers = WorkerCount(processes, n);
  if (workers <= 1 || n <= 1) {
    for (std::size_t i = 0; i < n; ++i) {
      job(i);
      if (done) done(i);
    }
    return;
  }
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error(std::string("cannot start worker processes: ") + std::strerror(errno));
  std::fflush(stdout);
  std::fflush(stderr);
  std::vector<pid_t> pids;
  for (int w = 0; w < workers; ++w) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::close(fds[0]);
      RunWorker(fds[1], static_cast<std::size_t>(w), static_cast<std::size_t>(workers), n, job);
    }
    if (pid < 0) {
      const int error = errno;
      // The workers started do their share; the rest is done here below.
      if (pids.empty()) {
        ::close(fds[0]);
        ::close(fds[1]);
        throw std::runtime_error(std::string("cannot start worker processes: ") + std::strerror(error));
      }
      break;
    }
    pids.push_back(pid);
  }
  ::close(fds[1]);
  std::size_t error_index = std::numeric_limits<std::size_t>::max();
  char error_kind = 'D';
  std::string error_message;
  std::vector<char> finished(n, 0);
  Report r;
  while (ReadAll(fds[0], &r, sizeof r)) {
    if (r.index >= n) break;
    std::string message(r.length, '\0');
    if (r.length > 0 && !ReadAll(fds[0], message.data(), r.length)) break;
    if (r.kind == 'D') {
      finished[static_cast<std::size_t>(r.index)] = 1;
      if (done) done(static_cast<std::size_t>(r.index));
    } else if (r.index < error_index) {
      error_index = static_cast<std::size_t>(r.index);
      error_kind = r.kind;
      error_message = message;
    }
  }
  ::close(fds[0]);
  std::string died;
  for (const pid_t pid : pids) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (WIFSIGNALED(status) && died.empty()) {
      died = std::string("a worker process died (") + strsignal(WTERMSIG(status)) + ")";
    } else if (WIFEXITED(status) && WEXITSTATUS(status) != 0 && WEXITSTATUS(status) != 1 && died.empty()) {
      died = "a worker process stopped with exit code " + std::to_string(WEXITSTATUS(status));
    }
  }
  // A worker that ended without reporting all its jobs (a library that called exit) failed too.
  for (std::size_t w = 0; w < pids.size() && error_kind == 'D' && died.empty(); ++w) {
    for (std::size_t i = w; i < n; i += static_cast<std::size_t>(workers)) {
      if (!finished[i]) {
        died = "a worker process stopped before job " + std::to_string(i) + " was done";
        break;
      }
    }
  }
  // Workers that could not be started: their jobs here, in order.
  for (std::size_t w = pids.size(); w < static_cast<std::size_t>(workers) && error_kind == 'D' && died.empty(); ++w) {
    for (std::size_t i = w; i < n; i += static_cast<std::size_t>(workers)) {
      job(i);
      if (done) done(i);
    }
  }
  if (error_kind == 'I') throw std::invalid_argument(error_message);
  if (error_kind == 'E') throw std::runtime_error(error_message);
  if (!died.empty()) throw std::runtime_error(died);
}

}  // namespace omnitune::common
