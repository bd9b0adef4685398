#include "omnitune/common/output.h"

#include <fmt/format.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <random>
#include <stdexcept>
#include <system_error>

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include "omnitune/common/input_check.h"

namespace omnitune::common {

namespace fs = std::filesystem;

namespace {

// Every byte, through interruptions and (on a descriptor a parent made non-blocking) a full
// pipe; false with errno set on a real failure.
bool WriteAll(int fd, const std::string& content) {
  std::size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd p{fd, POLLOUT, 0};
      if (::poll(&p, 1, -1) < 0 && errno != EINTR) return false;
      continue;
    }
    if (n <= 0) return false;
    written += static_cast<std::size_t>(n);
  }
  return true;
}

// An existing target that is not a regular file: a rename would replace the node itself (as
// root, -o /dev/null turned /dev/null into a regular file). A character device (/dev/null,
// /dev/stdout on a terminal) or a FIFO with a reader is written in place; anything else is
// refused. A FIFO is opened without blocking, so one that no process reads is an error, not a
// hang.
void WriteSpecialFile(const std::string& path, const fs::file_status& status, const std::string& content) {
  const std::string name = Excerpt(path, 200);
  if (fs::is_directory(status)) {
    throw std::invalid_argument(name + ": is a folder, expected the path of an output file");
  }
  if (!fs::is_character_file(status) && !fs::is_fifo(status)) {
    throw std::invalid_argument(name + ": exists and is not a regular file (a socket or block device), "
                                "expected the path of an output file");
  }
  const int fd = ::open(path.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    throw std::invalid_argument(name + (fs::is_fifo(status) ? ": a FIFO that no process reads" : ": cannot write") +
                                ", expected a writable output");
  }
  const int flags = ::fcntl(fd, F_GETFL);
  bool ok = flags >= 0 && ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK) == 0;
  ok = ok && WriteAll(fd, content);
  ok = (::close(fd) == 0) && ok;
  if (!ok) throw std::invalid_argument(name + ": write failed (a full device, or the reader went away)");
}

}  // namespace

void RefuseWritingOverAnInput(const std::string& path) {
  const std::string input = InputFileAt(path);
  if (input.empty()) return;
  throw std::invalid_argument(Excerpt(path, 200) + ": is an input of this run (read as '" +
                              Excerpt(input, 200) +
                              "'); writing it would destroy what was read, expected another output file");
}

namespace {

// The number N when `path` names one of this process's own descriptors: /dev/stdout,
// /dev/fd/N, /proc/self/fd/N, or a link that ends at one; else -1. The chain is followed link
// by link and stopped at the descriptor folder, whose entries are links to whatever the
// descriptor holds (a file, a pipe, a socket, a deleted file).
int OwnDescriptor(const fs::path& path) {
  std::error_code ec;
  const fs::path own = fs::canonical("/proc/self/fd", ec);
  if (ec) return -1;
  fs::path p = path;
  for (int hop = 0; hop <= 40; ++hop) {
    const fs::path parent = fs::weakly_canonical(p.has_parent_path() ? p.parent_path() : fs::path("."), ec);
    const std::string leaf = p.filename().string();
    if (!ec && parent == own && !leaf.empty() && leaf.size() <= 9 &&
        std::all_of(leaf.begin(), leaf.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      return std::stoi(leaf);
    }
    if (!fs::is_symlink(fs::symlink_status(p, ec))) return -1;
    const fs::path to = fs::read_symlink(p, ec);
    if (ec) return -1;
    p = to.is_absolute() ? to : p.parent_path() / to;
  }
  return -1;
}

}  // namespace

int OutputDescriptor(const std::string& path) { return path == "-" ? STDOUT_FILENO : OwnDescriptor(path); }

namespace {

// Written where the descriptor points, at its offset, the way a shell redirection writes:
// `-o /dev/stdout >result.yaml` renamed a temporary file over /dev/stdout (as root, the system's
// /dev/stdout became a regular file and the output never reached result.yaml), and
// `>>log` must append, not replace.
void WriteDescriptor(const std::string& path, int fd, const std::string& content) {
  const std::string name = Excerpt(path, 200);
  if (::fcntl(fd, F_GETFL) < 0) {
    throw std::invalid_argument(name + ": descriptor " + std::to_string(fd) +
                                " is not open, expected a writable output");
  }
  // After what was printed before (also for /dev/fd/3 with 3>&1).
  std::cout.flush();
  std::fflush(stdout);
  if (!WriteAll(fd, content)) {
    const int error = errno;
    throw std::invalid_argument(name + ": write failed on descriptor " + std::to_string(fd) + " (" +
                                std::strerror(error) + ")");
  }
}

// The file a chain of symbolic links ends at (the path itself when it is not a link); a chain
// that loops or is longer than the system's own limit (40) is refused.
fs::path FollowLinks(const std::string& path) {
  fs::path p = path;
  std::error_code ec;
  for (int hop = 0; fs::is_symlink(fs::symlink_status(p, ec)); ++hop) {
    const fs::path to = fs::read_symlink(p, ec);
    if (ec) {
      throw std::invalid_argument(Excerpt(path, 200) + ": the link '" + Excerpt(p.string(), 200) +
                                  "' cannot be read (" + ec.message() + ")");
    }
    if (hop == 40) {
      throw std::invalid_argument(Excerpt(path, 200) +
                                  ": a chain of symbolic links that loops or is longer than 40, expected a link "
                                  "that ends at a file");
    }
    p = to.is_absolute() ? to : p.parent_path() / to;
    common::CheckPath(p.string(), "the target of the link '" + Excerpt(path, 200) + "'");
  }
  return p;
}

}  // namespace

namespace {

// One output of WriteFilesAtomic once its content is safely on disk (or known to go elsewhere).
struct PendingOutput {
  enum class Kind { kDescriptor, kSpecial, kTemporary } kind = Kind::kTemporary;
  std::string path, shown;
  int fd = -1;               // kDescriptor
  fs::file_status status;    // kSpecial
  fs::path tmp, target;      // kTemporary
  const std::string* content = nullptr;
};

std::string WriteError(int error) {
  std::string reason = std::strerror(error);
  if (error == ENOSPC || error == EDQUOT) reason += ": the disk is full";
  if (error == EFBIG) reason += ": larger than this process may write (ulimit -f)";
  return reason;
}

void RemoveTemporaries(const std::vector<PendingOutput>& pending) {
  for (const PendingOutput& p : pending) {
    std::error_code ec;
    if (p.kind == PendingOutput::Kind::kTemporary && !p.tmp.empty()) fs::remove(p.tmp, ec);
  }
}

// Checks one output and, for a regular file, writes its content to a temporary file beside the
// target (flushed to disk). Throws std::invalid_argument naming the path and the reason.
PendingOutput Prepare(const std::string& path, const std::string& content, LinkAtTarget link) {
  PendingOutput out;
  out.path = path;
  out.content = &content;
  if (path.empty()) throw std::invalid_argument("an output path is empty, expected the name of a file");
  // `-o -` is standard output, as in most command-line tools (it made a file named '-').
  if (link == LinkAtTarget::kWriteThrough) {
    const int fd = OutputDescriptor(path);
    if (fd >= 0) {
      RefuseWritingOverAnInput("/proc/self/fd/" + std::to_string(fd));  // `>>models.json`
      out.kind = PendingOutput::Kind::kDescriptor;
      out.fd = fd;
      return out;
    }
  }
  // A link named by -o (current.yaml -> versions/v3.yaml) is written through, as a shell
  // redirection would: the file it names gets the new content and the link stays.
  const fs::path target = link == LinkAtTarget::kWriteThrough ? FollowLinks(path) : fs::path(path);
  out.shown = target == fs::path(path) ? path : path + " (a link to '" + Excerpt(target.string(), 200) + "')";
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(dir)) {
    throw std::invalid_argument(out.shown + ": cannot write, folder '" + dir.string() + "' does not exist");
  }
  if (target.filename().empty() || target.filename() == "." || target.filename() == "..") {
    throw std::invalid_argument(out.shown + ": names a folder, expected the path of an output file");
  }
  RefuseWritingOverAnInput(target.string());
  {
    std::error_code ec;
    const fs::file_status status =
        link == LinkAtTarget::kWriteThrough ? fs::status(target, ec) : fs::symlink_status(target, ec);
    if (fs::exists(status) && !fs::is_regular_file(status) && !fs::is_symlink(status)) {
      if (fs::is_directory(status)) {
        throw std::invalid_argument(out.shown + ": is a folder, expected the path of an output file");
      }
      out.kind = PendingOutput::Kind::kSpecial;
      out.status = status;
      out.target = target;
      return out;
    }
  }
  // The temporary name stays short whatever the target's (a 255-byte file name is allowed).
  std::random_device rd;
  const std::string stem = target.filename().string().substr(0, 64);
  out.tmp = dir / ("." + stem + ".tmp" + std::to_string(rd()));
  out.target = target;
  const int fd = ::open(out.tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    // The reason as the system gives it: a read-only file system, no permission, or a working
    // folder that was deleted ("No such file or directory").
    const int error = errno;
    out.tmp.clear();
    throw std::invalid_argument(out.shown + ": cannot write (" + WriteError(error) + ")");
  }
  bool ok = WriteAll(fd, content);
  int error = ok ? 0 : errno;
  // On disk before the rename, so a crash leaves either the old file or the whole new one.
  if (ok && ::fsync(fd) != 0) ok = false, error = errno;
  if (::close(fd) != 0 && ok) ok = false, error = errno;
  if (!ok) {
    std::error_code ec;
    fs::remove(out.tmp, ec);
    throw std::invalid_argument(out.shown + ": write failed (" + WriteError(error == 0 ? EIO : error) +
                                "); nothing was replaced");
  }
  return out;
}

}  // namespace

void WriteFilesAtomic(const std::vector<std::pair<std::string, std::string>>& files, LinkAtTarget link) {
  std::vector<PendingOutput> pending;
  pending.reserve(files.size());
  try {
    for (const auto& [path, content] : files) pending.push_back(Prepare(path, content, link));
    // Descriptors and devices cannot be staged: written after every file is on disk, before any
    // file is renamed into place, so a full /dev/full leaves the old files as they were.
    for (const PendingOutput& p : pending) {
      if (p.kind == PendingOutput::Kind::kDescriptor) WriteDescriptor(p.path, p.fd, *p.content);
      if (p.kind == PendingOutput::Kind::kSpecial) WriteSpecialFile(p.target.string(), p.status, *p.content);
    }
  } catch (...) {
    RemoveTemporaries(pending);
    throw;
  }
  for (std::size_t i = 0; i < pending.size(); ++i) {
    PendingOutput& p = pending[i];
    if (p.kind != PendingOutput::Kind::kTemporary) continue;
    std::error_code ec;
    fs::rename(p.tmp, p.target, ec);
    if (ec) {
      RemoveTemporaries({pending.begin() + static_cast<std::ptrdiff_t>(i), pending.end()});
      throw std::invalid_argument(p.shown + ": cannot replace the file (" + ec.message() + ")");
    }
  }
}

void WriteFileAtomic(const std::string& path, const std::string& content, LinkAtTarget link) {
  WriteFilesAtomic({{path, content}}, link);
}

namespace {

std::pair<std::string, std::string>& DisplayedFolder() {
  static std::pair<std::string, std::string> folder;
  return folder;
}

}  // namespace

void SetDisplayedFolder(const std::string& from, const std::string& to) { DisplayedFolder() = {from, to}; }

std::string Displayed(const std::string& text) {
  const auto& [from, to] = DisplayedFolder();
  if (from.empty()) return text;
  std::string out = text;
  for (std::size_t at = out.find(from); at != std::string::npos; at = out.find(from, at + to.size())) {
    out.replace(at, from.size(), to);
  }
  return out;
}

void Note(bool quiet, const std::string& message) {
  if (!quiet) std::cerr << Displayed(message) << '\n';
}

void Warn(const std::string& message) { std::cerr << "omnitune: warning: " << Displayed(message) << '\n'; }

struct Progress::State {
  bool quiet = false, tty = false, drew = false;
  std::string what, unit;
  std::size_t total = 0, done = 0;
  std::chrono::steady_clock::time_point start, last;
  std::mutex mutex;
};

Progress::Progress(bool quiet, std::string what, std::size_t total, std::string unit)
    : state_(std::make_unique<State>()) {
  state_->quiet = quiet;
  state_->tty = ::isatty(STDERR_FILENO) == 1;
  state_->what = std::move(what);
  state_->unit = std::move(unit);
  state_->total = total;
  state_->start = state_->last = std::chrono::steady_clock::now();
}

void Progress::Tick() {
  State& s = *state_;
  const std::lock_guard<std::mutex> lock(s.mutex);
  ++s.done;
  if (s.quiet) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - s.start).count();
  const double since = std::chrono::duration<double>(now - s.last).count();
  // A terminal line from the first second on, ten times a second; plain lines every 5 s.
  if (s.tty ? (elapsed < 1.0 || since < 0.1) && s.done < s.total : since < 5.0) return;
  if (!s.tty && s.done == s.total) return;  // the closing line says it
  s.last = now;
  const double rate = elapsed > 0.0 ? static_cast<double>(s.done) / elapsed : 0.0;
  const double left = rate > 0.0 ? static_cast<double>(s.total - s.done) / rate : 0.0;
  const std::string line = fmt::format("{}: {}/{} {}, {:.1f} {}/s, about {:.0f} s left", s.what, s.done, s.total,
                                       s.unit, rate, s.unit, left);
  if (s.tty) {
    std::cerr << "\r\033[K" << line << std::flush;
    s.drew = true;
  } else {
    std::cerr << line << '\n';
  }
}

Progress::~Progress() {
  State& s = *state_;
  if (s.quiet) return;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - s.start).count();
  if (s.drew) std::cerr << "\r\033[K";
  std::cerr << fmt::format("{}: {}/{} {} in {:.1f} s\n", s.what, s.done, s.total, s.unit, elapsed);
}

void WriteTree(const std::string& root, const std::vector<std::pair<std::string, std::string>>& files) {
  for (const auto& [rel, content] : files) {
    const fs::path path = fs::path(root) / rel;
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      throw std::invalid_argument(path.string() + ": is a folder, cannot write a log there");
    }
    RefuseWritingOverAnInput(path.string());  // a log named like the plan or the robot beside them
    for (fs::path dir = path.parent_path(); !dir.empty(); dir = dir.parent_path()) {
      if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
        throw std::invalid_argument(path.string() + ": '" + dir.string() +
                                    "' is a file, expected a folder");
      }
      if (dir == fs::path(root) || dir == dir.parent_path()) break;  // the output folder itself may be a link
      // A link inside the output folder (sub -> /elsewhere) had a log written outside it.
      if (fs::is_symlink(dir, ec)) {
        throw std::invalid_argument(path.string() + ": '" + dir.string() + "' is a symbolic link (to '" +
                                    fs::read_symlink(dir, ec).string() +
                                    "'); a log written through it would land outside the output folder, "
                                    "expected a real folder inside it");
      }
    }
  }
  std::vector<fs::path> created;  // new files and folders, in creation order
  try {
    for (const auto& [rel, content] : files) {
      const fs::path path = fs::path(root) / rel;
      std::vector<fs::path> missing;
      std::error_code ec;
      for (fs::path dir = path.parent_path(); !dir.empty() && !fs::exists(dir, ec);
           dir = dir.parent_path()) {
        missing.push_back(dir);
      }
      for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
        fs::create_directory(*it);
        created.push_back(*it);
      }
      const bool fresh = !fs::exists(path, ec);
      // A link at a log's own name is replaced, never written through (out of the folder).
      WriteFileAtomic(path.string(), content, LinkAtTarget::kReplace);
      if (fresh) created.push_back(path);
    }
  } catch (...) {
    std::error_code ec;
    for (auto it = created.rbegin(); it != created.rend(); ++it) fs::remove(*it, ec);
    throw;
  }
}


void RefuseReplacingAForeignManifest(const std::string& option, const std::string& dir, const std::string& marker,
                                     const std::string& writer) {
  const fs::path manifest = fs::path(dir) / "dataset.yaml";
  std::error_code ec;
  if (!fs::is_regular_file(manifest, ec)) return;
  std::ifstream in(manifest, std::ios::binary);
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  if (head.find(marker) != std::string::npos) return;  // an earlier recording: replaced
  throw std::invalid_argument(option + ": '" + Excerpt(dir, 200) + "' holds a dataset.yaml that " + writer +
                              " did not write; not replacing it, expected a new or empty folder or an earlier "
                              "recording");
}

}  // namespace omnitune::common
