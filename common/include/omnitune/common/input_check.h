#pragma once
// Checks for untrusted input, shared by every reader (manifests, logs, models, controller
// configurations, robot descriptions, plans, command-line paths).
//
// The rules they implement: every message quotes at most a short excerpt of what it found, with
// bytes that are not UTF-8 escaped; every path is checked (length, encoding) before the file
// system sees it; no document is walked by recursion on its own depth.

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <istream>
#include <cstdint>
#include <string>
#include <string_view>

namespace omnitune::common {

/// Longest quote of user text in a message [bytes].
inline constexpr std::size_t kExcerptBytes = 80;
/// Deepest nesting accepted in a JSON or YAML document; ours nest at most 5 levels.
inline constexpr int kMaxDocumentDepth = 64;
/// Most nodes visited in one YAML document (aliases can multiply a small file).
inline constexpr std::size_t kMaxYamlNodes = 1'000'000;
/// Longest path component and whole path [bytes] (Linux NAME_MAX and PATH_MAX).
inline constexpr std::size_t kMaxNameBytes = 255;
inline constexpr std::size_t kMaxPathBytes = 4095;
/// Longest error line printed by the command line [bytes].
inline constexpr std::size_t kMaxMessageBytes = 2000;

/// True when `text` is well-formed UTF-8 (no overlong forms, no surrogates, at most U+10FFFF).
[[nodiscard]] bool IsUtf8(std::string_view text) noexcept;

/// Byte offset of the first byte that is not part of a well-formed UTF-8 sequence, or npos.
[[nodiscard]] std::size_t FirstBadUtf8(std::string_view text) noexcept;

/// `text` made safe to print: bytes that are not well-formed UTF-8 and control characters become
/// `\xNN`; longer than `max_bytes` it is cut (on a character boundary) and "... (N bytes)"
/// appended.
[[nodiscard]] std::string Excerpt(std::string_view text, std::size_t max_bytes = kExcerptBytes);

/// Throws std::invalid_argument "<what>: ..." unless `path` is non-empty, well-formed UTF-8
/// without control characters, at most kMaxPathBytes long, with no component longer than
/// kMaxNameBytes.
void CheckPath(const std::string& path, const std::string& what);

/// Walks a YAML document without recursion and throws std::invalid_argument
/// "<path>:<line>:<column>: <key>: ..." for a key repeated in a mapping (at its second
/// occurrence), a scalar that is not UTF-8, nesting deeper than kMaxDocumentDepth or more than
/// kMaxYamlNodes nodes. yaml-cpp keeps the first of two equal keys silently, hence the check.
void CheckYamlDocument(const YAML::Node& root, const std::string& path);

/// "<path>:<line>:<column>: <message>" when `message` starts with a key of `root` in dotted form
/// ("pose.v.Kc: ...", "wheels.diameter[2] = ...", "feedforward.window_sizes[1].speed: ..."),
/// at that key's value; "<path>: <message>" when it does not. For checks that run on the values
/// after reading (ranges, relations between keys), which know the key but not the node.
[[nodiscard]] std::string LocatedByLeadingKey(const YAML::Node& root, const std::string& path,
                                              const std::string& message);

/// Throws std::invalid_argument "<path>: ..." unless `path` names a regular file (after
/// symbolic links): a folder, a FIFO, a socket or a device (/dev/zero) is refused before it is
/// opened, so that reading it can neither block nor run forever; `what` names the document.
void RequireRegularFile(const std::string& path, const std::string& what);

/// Records the regular file `path` as an input of this process (by device and inode, so any
/// other path to it matches). The readers of untrusted files call it; writers ask InputFileAt
/// before replacing a file, so that no output lands over what was read (`-o` naming a log, a
/// reference trajectory, the controller read, a shard being merged). Thread-safe.
void NoteInputFile(const std::string& path);

/// The recorded input that `path` names (the path it was read by), or "" when `path` is not one.
[[nodiscard]] std::string InputFileAt(const std::string& path);

/// The whole content of a file. Throws std::invalid_argument "<path>: ..." for what
/// RequireRegularFile refuses, a file that cannot be opened (the message says "<what> not found
/// or not readable"), a read error, or a file larger than `max_bytes` (a configuration or models
/// document is kilobytes; a 167 MB models.json was parsed for half a minute).
inline constexpr std::uintmax_t kMaxDocumentBytes = std::uintmax_t{64} << 20;
/// A YAML configuration (controller, robot description, plan) is kilobytes, and yaml-cpp reads
/// about 1 MB/s: a 2.6 MB controller took export 2.6 s.
inline constexpr std::uintmax_t kMaxConfigBytes = std::uintmax_t{4} << 20;
/// A manifest of 10,000 experiments (ident::kMaxExperiments) is about 1 MB.
inline constexpr std::uintmax_t kMaxManifestBytes = std::uintmax_t{16} << 20;
[[nodiscard]] std::string ReadTextFile(const std::string& path, const std::string& what,
                                       std::uintmax_t max_bytes = kMaxDocumentBytes);

/// Parses YAML text and checks it with CheckYamlDocument; syntax errors carry the position, and
/// so does a second document (yaml-cpp's Load would drop it silently), which is refused.
/// `path` names the text in messages (the file it came from); `what` names the document
/// ("plan", "robot description"). The in-memory entry point LoadYamlFile wraps (and the fuzz
/// targets call).
[[nodiscard]] YAML::Node LoadYamlText(std::string_view text, const std::string& path, const std::string& what);

/// Reads a YAML file (ReadTextFile) and parses it with LoadYamlText.
[[nodiscard]] YAML::Node LoadYamlFile(const std::string& path, const std::string& what);

/// Parses a JSON document, rejecting nesting deeper than kMaxDocumentDepth; every error
/// (syntax, a number out of the range of a double, depth) throws std::invalid_argument naming
/// `path` and the byte position.
[[nodiscard]] nlohmann::json ParseJson(std::istream& in, const std::string& path);

/// Parses JSON text held in memory like ParseJson; `path` names it in messages.
[[nodiscard]] nlohmann::json ParseJsonText(std::string_view text, const std::string& path);

/// Reads a JSON file (ReadTextFile) and parses it with ParseJsonText.
[[nodiscard]] nlohmann::json ReadJsonFile(const std::string& path);

/// A JSON value for a message: its type for arrays and objects, an excerpt of it otherwise.
[[nodiscard]] std::string Describe(const nlohmann::json& value);

/// The JSON text of `doc`; strings that are not UTF-8 (which readers reject, so only a bug lets
/// one through) are written with U+FFFD instead of throwing.
[[nodiscard]] std::string DumpJson(const nlohmann::json& doc, int indent = 2);

}  // namespace omnitune::common
