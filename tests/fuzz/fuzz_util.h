#pragma once
// Shared by the libFuzzer targets. Each reader has an in-memory entry point (ParseManifest,
// ReadCsvText, ParseModels, ...) that its file-reading function wraps, so the targets parse the
// input where it lies: no scratch file, the same parsing code as the command line. A reader may
// refuse an input only with std::invalid_argument (bad input, exit 2 on the command line); any
// other exception escapes and libFuzzer reports it.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace omnitune::fuzz {

/// The input as text (not copied).
inline std::string_view Text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// The input split at the first "\n%%\n": (document, attachment).
inline std::pair<std::string_view, std::string_view> Split(const std::uint8_t* data, std::size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  const auto cut = all.find("\n%%\n");
  if (cut == std::string_view::npos) return {all, {}};
  return {all.substr(0, cut + 1), all.substr(cut + 4)};
}

/// Runs `body`; bad input (std::invalid_argument) is the expected way to refuse.
template <typename Body>
void Guarded(Body&& body) {
  try {
    body();
  } catch (const std::invalid_argument&) {
  }
}

}  // namespace omnitune::fuzz
