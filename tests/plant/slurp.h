#pragma once
// Whole-file read through C stdio (the istreambuf_iterator read of test_util.h trips GCC 12's
// -Wnull-dereference when inlined here).
#include <cstdio>
#include <string>

namespace omnitune::plant::testing {

inline std::string Slurp(const std::string& path) {
  std::string out;
  if (FILE* f = std::fopen(path.c_str(), "rb")) {
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, n);
    std::fclose(f);
  }
  return out;
}

}  // namespace omnitune::plant::testing

#include <sys/wait.h>

#include <cstdlib>

#include "testing/test_util.h"

namespace omnitune::plant::testing {

/// Like omnitune::testing::RunCli, reading the captured output with Slurp.
inline omnitune::testing::CliResult RunOmnitune(const std::string& args) {
  const omnitune::testing::TempDir tmp;
  const std::string out = tmp / "stdout";
  const std::string err = tmp / "stderr";
  const std::string cmd =
      std::string("'") + OMNITUNE_BIN + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  omnitune::testing::CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  return r;
}

}  // namespace omnitune::plant::testing

namespace omnitune::plant::testing {

/// `text` with every occurrence of `from` replaced by `to` (literal, no regex).
inline std::string ReplaceAll(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t pos = text.find(from); pos != std::string::npos;
       pos = text.find(from, pos + to.size())) {
    text.replace(pos, from.size(), to);
  }
  return text;
}

/// `text` without the lines that contain `needle`.
inline std::string DropLines(const std::string& text, const std::string& needle) {
  std::string out;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    end = end == std::string::npos ? text.size() : end + 1;
    const std::string line = text.substr(start, end - start);
    if (line.find(needle) == std::string::npos) out += line;
    start = end;
  }
  return out;
}

}  // namespace omnitune::plant::testing
