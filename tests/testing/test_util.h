#pragma once
// Helpers shared by the test executables: scratch folders, files, the real logs, the CLI.

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string>

#include <sys/wait.h>

namespace omnitune::testing {

namespace fs = std::filesystem;

/// A fresh folder removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = fs::temp_directory_path() / ("omnitune_test_" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const fs::path& path() const { return path_; }
  [[nodiscard]] std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

inline void WriteFile(const std::string& path, const std::string& content) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << content;
}

inline std::string ReadFile(const std::string& path) {
  // Through a stringstream: GCC 12's -Wnull-dereference flags istreambuf_iterator at -O2.
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  if (in) out << in.rdbuf();
  return out.str();
}

/// The folder of the real logs (`$OMNITUNE_REAL_DATA/5dpo-msl`), or nothing when absent.
inline std::optional<fs::path> RealData() {
  const char* env = std::getenv("OMNITUNE_REAL_DATA");
  if (env == nullptr || *env == '\0') return std::nullopt;
  const fs::path dir = fs::path(env) / "5dpo-msl";
  if (!fs::is_directory(dir)) return std::nullopt;
  return dir;
}

/// Why the real logs are not there, for the skip message of the tests that need them.
inline std::string RealDataMissing() {
  const char* env = std::getenv("OMNITUNE_REAL_DATA");
  if (env == nullptr || *env == '\0') {
    return "needs the real 5DPO logs, not shipped with the repository: OMNITUNE_REAL_DATA is not set (set it to "
           "the folder that holds 5dpo-msl/)";
  }
  return std::string("needs the real 5DPO logs: '") + env + "/5dpo-msl' is not a folder (OMNITUNE_REAL_DATA)";
}

#define OMNITUNE_REQUIRE_REAL_DATA(var)                                              \
  const auto var##_opt = ::omnitune::testing::RealData();                            \
  if (!var##_opt) GTEST_SKIP() << ::omnitune::testing::RealDataMissing();         \
  const std::filesystem::path var = *var##_opt

inline std::string SourceDir() { return OMNITUNE_SOURCE_DIR; }

struct CliResult {
  int code = -1;
  std::string out;
  std::string err;
};

/// Runs `omnitune <args>` through the shell; captures exit code, stdout and stderr.
inline CliResult RunCli(const std::string& args) {
  const TempDir tmp;
  const std::string out = tmp / "stdout";
  const std::string err = tmp / "stderr";
  const std::string cmd = std::string("'") + OMNITUNE_BIN + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  return r;
}

}  // namespace omnitune::testing
