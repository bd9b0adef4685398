#pragma once
/// What every command's outputs go through: atomic files, output trees written all or none,
/// the refusal to write over an input, and the lines on stderr (notes, warnings, progress).

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace omnitune::common {

/// Writes `content` to `path` atomically: a temporary file in the same folder, flushed, then
/// renamed over the target. A failure leaves no partial file and keeps the old one. An existing
/// character device or FIFO (/dev/null, /dev/stdout, a pipe with a reader) is written in place,
/// never replaced; a folder, socket or block device is refused (std::invalid_argument).
/// With kWriteThrough (user-named outputs), a symbolic link is followed and the file it ends at
/// is written (the link stays), and a path naming one of this process's descriptors
/// (/dev/stdout, /dev/fd/N, /proc/self/fd/N), or `-`, is written to that descriptor (`-`:
/// stdout). With kReplace (the files of an output folder) a link at the target is replaced, so
/// nothing lands outside it.
enum class LinkAtTarget { kWriteThrough, kReplace };
void WriteFileAtomic(const std::string& path, const std::string& content,
                     LinkAtTarget link = LinkAtTarget::kWriteThrough);

/// Several outputs of one command, all or none: every file is checked and its content written to
/// a temporary file beside it (and flushed) before any is renamed into place; outputs that
/// cannot be staged (a descriptor, a device) are written after that and before the renames. A
/// failure (a full disk, a read-only file system, no permission, an empty path) throws
/// std::invalid_argument naming the path and the system's reason, and replaces nothing.
void WriteFilesAtomic(const std::vector<std::pair<std::string, std::string>>& files,
                      LinkAtTarget link = LinkAtTarget::kWriteThrough);

/// The descriptor an output path writes to: stdout for `-`, N for one of this process's own
/// descriptors (/dev/stdout, /dev/fd/N, /proc/self/fd/N, or a link that ends at one), else -1.
[[nodiscard]] int OutputDescriptor(const std::string& path);

/// Writes files below `root` (paths relative to it), all or none: every target is checked first
/// (not a folder, not an input of this run, no file where a folder must go), and a failure part-way
/// removes what this call created.
void WriteTree(const std::string& root, const std::vector<std::pair<std::string, std::string>>& files);

/// A folder a command records a dataset into (`simulate -o`, `validate --record`) may be new,
/// empty, or an earlier recording: a `dataset.yaml` in it that does not hold `marker` (the text
/// `writer` puts in its manifests) is someone else's and is not replaced (std::invalid_argument
/// naming `option`).
void RefuseReplacingAForeignManifest(const std::string& option, const std::string& dir, const std::string& marker,
                                     const std::string& writer);

/// Throws std::invalid_argument when `path` is a file this run has read (InputFileAt): an output
/// never replaces an input. WriteFileAtomic calls it; writers of several files call it for each
/// before writing any.
void RefuseWritingOverAnInput(const std::string& path);

/// Paths in messages: while the pipeline works in its temporary folder, messages name the
/// output folder the results will be moved to (set `from` empty to stop).
void SetDisplayedFolder(const std::string& from, const std::string& to);
/// `text` with the temporary folder replaced as set by SetDisplayedFolder.
[[nodiscard]] std::string Displayed(const std::string& text);

/// Progress and diagnostics on stderr (nothing when quiet).
void Note(bool quiet, const std::string& message);
/// Warnings always go to stderr.
void Warn(const std::string& message);

/// Progress of a loop of `total` items on stderr: on a terminal, one line rewritten in place
/// (count, rate, time left) from the first second on; otherwise a plain line every 5 s; both
/// end with a closing line (count and time); nothing when quiet. Tick() is thread-safe.
class Progress {
 public:
  Progress(bool quiet, std::string what, std::size_t total, std::string unit);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void Tick();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace omnitune::common
