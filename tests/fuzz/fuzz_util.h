#pragma once
// Shared by the libFuzzer targets: the readers take paths, so each input goes through a scratch
// file in a private folder. A reader may refuse an input only with std::invalid_argument (bad
// input, exit 2 on the command line); any other exception escapes and libFuzzer reports it.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include <unistd.h>

namespace omnitune::fuzz {

/// The private scratch folder of this process (created once).
inline const std::string& ScratchDir() {
  static const std::string dir = [] {
    std::string pattern = "/tmp/omnitune_fuzz_XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) std::abort();
    return pattern;
  }();
  return dir;
}

/// Writes `content` to `name` in the scratch folder; returns the path.
inline std::string Scratch(const std::string& name, std::string_view content) {
  const std::string path = ScratchDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  if (!out) std::abort();
  return path;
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
