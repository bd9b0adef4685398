#include "common.h"

#include "omnitune/common/input_check.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <cerrno>
#include <exception>
#include <cstdio>
#include <cstring>
#include <limits>
#include <filesystem>
#include <functional>
#include <iostream>
#include <system_error>

#include <fcntl.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <unistd.h>

namespace omnitune::app {

namespace fs = std::filesystem;

namespace {

// Levenshtein distance, for "did you mean" suggestions.
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// The long and short names of every option of `sub` and of the global flags, with dashes.
std::vector<std::string> OptionNames(const CLI::App& app, const CLI::App* sub) {
  std::vector<std::string> names;
  for (const CLI::App* a : {&app, sub}) {
    if (a == nullptr) continue;
    for (const CLI::Option* opt : a->get_options()) {
      for (const auto& n : opt->get_lnames()) names.push_back("--" + n);
      for (const auto& n : opt->get_snames()) names.push_back("-" + n);
    }
  }
  return names;
}

// "unknown option '--settling' (did you mean --settling-time?)" for the first argument after
// the command that names no option of it; "" when every option is known.
std::string UnknownOption(const CLI::App& app, const CLI::App* sub, int argc, char** argv, int first) {
  const std::vector<std::string> names = OptionNames(app, sub);
  for (int i = first; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--") break;
    if (arg.size() < 2 || arg[0] != '-' || (arg[1] >= '0' && arg[1] <= '9') || arg[1] == '.') continue;
    arg = arg.substr(0, arg.find('='));
    if (arg.size() > 2 && arg[1] != '-') arg = arg.substr(0, 2);  // -j4
    if (std::find(names.begin(), names.end(), arg) != names.end()) continue;
    std::string best;
    std::size_t best_d = std::numeric_limits<std::size_t>::max();
    for (const auto& n : names) {
      // A prefix of a longer name is the most likely slip (--settling for --settling-time).
      const std::size_t d = n.rfind(arg, 0) == 0 ? 1 : EditDistance(arg, n);
      if (d < best_d) best_d = d, best = n;
    }
    std::string message = "unknown option '" + arg + "'";
    if (!best.empty() && best_d <= std::max<std::size_t>(2, arg.size() / 3)) message += " (did you mean " + best + "?)";
    return message;
  }
  return "";
}

}  // namespace

namespace {

// Two outputs of one command given the same path would have the second overwrite the first
// (calibrate -o x --report x lost the calibrated robot): refused before any work. Devices and
// FIFOs (/dev/null twice) are written in place and may be shared.
const std::vector<std::string>& OutputOptionNames() {
  static const std::vector<std::string> kOutputs = {"output", "report", "plots", "record", "write-robot", "slurm"};
  return kOutputs;
}

// The folders an output path would need that do not exist yet, deepest first: what a failed
// command may have created (a --plots folder made before the runs) and must not leave behind.
std::vector<fs::path> MissingOutputFolders(const CLI::App& sub) {
  std::vector<fs::path> missing;
  for (const CLI::Option* opt : sub.get_options()) {
    if (opt->count() == 0 || opt->get_lnames().empty()) continue;
    const std::string& name = opt->get_lnames().front();
    const std::vector<std::string>& outputs = OutputOptionNames();
    if (std::find(outputs.begin(), outputs.end(), name) == outputs.end()) continue;
    for (const std::string& value : opt->results()) {
      if (value.empty()) continue;
      std::error_code ec;
      fs::path at = fs::absolute(value, ec).lexically_normal();
      if (ec) continue;
      if (!at.has_filename() && at.has_parent_path()) at = at.parent_path();  // "dir/"
      for (int depth = 0; !at.empty() && depth < 64; ++depth, at = at.parent_path()) {
        if (fs::exists(fs::symlink_status(at, ec))) break;
        missing.push_back(at);
        if (at == at.parent_path()) break;
      }
    }
  }
  return missing;
}

// After a failed command: the folders of MissingOutputFolders that it created and left empty.
void RemoveEmptyNewFolders(const std::vector<fs::path>& folders) {
  for (const fs::path& dir : folders) {
    std::error_code ec;
    if (fs::is_directory(fs::symlink_status(dir, ec)) && fs::is_empty(dir, ec) && !ec) fs::remove(dir, ec);
  }
}

// Every value given to an output option, with the option as typed (-o or --name).
void ForEachOutput(const CLI::App& sub, const std::function<void(const std::string&, const std::string&)>& fn) {
  const std::vector<std::string>& kOutputs = OutputOptionNames();
  for (const CLI::Option* opt : sub.get_options()) {
    if (opt->count() == 0 || opt->get_lnames().empty()) continue;
    const std::string& name = opt->get_lnames().front();
    if (std::find(kOutputs.begin(), kOutputs.end(), name) == kOutputs.end()) continue;
    for (const std::string& value : opt->results()) fn(name == "output" ? "-o" : "--" + name, value);
  }
}

void CheckDistinctOutputs(const CLI::App& sub) {
  std::vector<std::pair<std::string, fs::path>> given;  // (option as typed, normalised path)
  ForEachOutput(sub, [&](const std::string& typed, const std::string& value) {
    if (value.empty()) return;
    std::error_code ec;
    const fs::file_status status = fs::status(value, ec);
    if (fs::is_character_file(status) || fs::is_fifo(status)) return;
    fs::path normal = fs::weakly_canonical(fs::absolute(value, ec), ec);
    if (ec) normal = fs::absolute(value).lexically_normal();
    if (!normal.has_filename() && normal.has_parent_path()) normal = normal.parent_path();  // "dir/"
    for (const auto& [other, path] : given) {
      if (path == normal) {
        throw std::invalid_argument(typed + ": '" + common::Excerpt(value, 200) + "' is also the " + other +
                                    " output; each output needs its own path (the second would replace the first)");
      }
    }
    given.emplace_back(typed, normal);
  });
}

// Whether an output option names standard output; two of them are refused (their contents
// would be interleaved).
bool OutputOnStandardOutput(const CLI::App& sub) {
  std::string first;
  ForEachOutput(sub, [&](const std::string& typed, const std::string& value) {
    if (OutputDescriptor(value) != STDOUT_FILENO) return;
    if (!first.empty()) {
      throw std::invalid_argument(typed + ": '" + common::Excerpt(value, 200) + "' is standard output, as " + first +
                                  " is; each output needs its own path");
    }
    first = typed;
  });
  return !first.empty();
}

// CLI11 converts numbers with the C library: "nan" passes as a FLOAT (and then every comparison
// with it is false, so `--max-distance-error nan` switched the acceptance off), and "-1" or
// 10^23 pass as a UINT (wrapped or saturated: `--seed -1`). Every numeric option given is checked
// here, by its type, before any work.
void CheckNumericOptions(const CLI::App& sub) {
  for (const CLI::Option* opt : sub.get_options()) {
    if (opt->count() == 0) continue;
    const std::string type = opt->get_type_name();
    const bool is_float = type.find("FLOAT") != std::string::npos;
    const bool is_uint = type.find("UINT") != std::string::npos;
    if (!is_float && !is_uint) continue;
    const std::string name = opt->get_name(false, true);
    for (const std::string& given : opt->results()) {
      std::size_t start = 0;
      while (start <= given.size()) {
        std::size_t end = given.find(',', start);
        if (end == std::string::npos) end = given.size();
        const std::string value = given.substr(start, end - start);
        start = end + 1;
        if (value.empty()) continue;
        if (is_float) {
          const double v = std::strtod(value.c_str(), nullptr);
          if (std::isnan(v)) {
            throw std::invalid_argument(name + ": found '" + common::Excerpt(value) + "', expected a number (not NaN)");
          }
        } else {
          const std::string digits = value[0] == '+' ? value.substr(1) : value;
          bool ok = !digits.empty() && digits.find_first_not_of("0123456789") == std::string::npos;
          if (ok) {
            errno = 0;
            (void)std::strtoull(digits.c_str(), nullptr, 10);
            ok = errno != ERANGE;
          }
          if (!ok) {
            throw std::invalid_argument(name + ": found '" + common::Excerpt(value) +
                                        "', expected a whole number in [0, 18446744073709551615]");
          }
        }
      }
    }
  }
}

}  // namespace

namespace {

// A closed standard stream is taken by the first file this process opens: with `>&-`, an output's
// temporary file became descriptor 1 and received the tables printed on stdout. Closed ones are
// opened on /dev/full (stdout: what is printed there then fails, and is reported) or /dev/null.
// Returns whether stdout was closed.
bool ReopenClosedStandardStreams() {
  bool stdout_closed = false;
  for (const int fd : {STDIN_FILENO, STDOUT_FILENO, STDERR_FILENO}) {
    if (::fcntl(fd, F_GETFD) >= 0 || errno != EBADF) continue;
    if (fd == STDOUT_FILENO) stdout_closed = true;
    const int n = ::open(fd == STDOUT_FILENO ? "/dev/full" : "/dev/null", O_RDWR);
    if (n >= 0 && n != fd) {
      ::dup2(n, fd);
      ::close(n);
    }
  }
  return stdout_closed;
}

// What was printed on stdout reached it: `--json ... >/dev/full` ended with exit 0 and the result
// lost. Reported (exit 2, unless the command already failed); the output files were written.
int CheckStandardOutput(const std::string& command, bool closed, int code) {
  errno = 0;
  std::cout.flush();
  const int flush_error = errno;
  const bool failed = std::fflush(stdout) != 0 || std::ferror(stdout) != 0 || std::cout.fail();
  if (!failed) return code;
  const int error = errno != 0 ? errno : flush_error;
  std::cerr << "omnitune " << command << ": error: standard output "
            << (closed ? std::string("is closed") : "failed: " + std::string(error != 0 ? std::strerror(error) : "a write was refused (a full device?)"))
            << "; what was printed there is lost (files written with -o are complete)\n";
  return code != 0 ? code : kExitBadInput;
}

}  // namespace

void KeepFreedMemoryForReuse() {
#ifdef __GLIBC__
  // Blocks up to 32 MiB come from the heap (glibc's own ceiling for its adaptive threshold), and
  // up to 256 MiB freed at the top of the heap stay there. Setting either fixes both: glibc stops
  // adapting them.
  (void)mallopt(M_MMAP_THRESHOLD, 32 << 20);
  (void)mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
}

int Main(int argc, char** argv) {
  KeepFreedMemoryForReuse();
  const bool stdout_closed = ReopenClosedStandardStreams();
  CLI::App app{"omnitune: from logged step experiments of an omnidirectional robot to validated "
               "controller gains (IMC PI wheel loops, Bessel PD + feed-forward pose loops)",
               "omnitune"};
  app.set_version_flag("--version", std::string("omnitune ") + OMNITUNE_VERSION);
  app.require_subcommand(1);
  app.fallthrough();
  Registry reg;
  reg.global.argv.assign(argv, argv + argc);
  app.add_flag("--json", reg.global.json, "Print the result document as JSON on stdout");
  app.add_flag("-q,--quiet", reg.global.quiet, "No progress messages on stderr");
  // Every option's default appears in --help.
  app.option_defaults()->always_capture_default();

  RegisterInspect(app, reg);
  RegisterCheck(app, reg);
  RegisterExperiment(app, reg);
  RegisterIdent(app, reg);
  RegisterDeadzone(app, reg);
  RegisterTune(app, reg);
  RegisterSimulate(app, reg);
  RegisterValidate(app, reg);
  RegisterSweep(app, reg);
  RegisterAutotune(app, reg);
  RegisterExport(app, reg);
  RegisterScore(app, reg);
  RegisterCalibrate(app, reg);
  RegisterPipeline(app, reg);
  RegisterFleet(app, reg);
  RegisterMerge(app, reg);
  // The global flags work after the command too: list them in every command's help.
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    sub->add_flag("--json", reg.global.json, "Print the result document as JSON on stdout");
    sub->add_flag("-q,--quiet", reg.global.quiet, "No progress messages on stderr");
  }

  // Every argument is a candidate path: checked (encoding, length) before the file system sees it.
  // A list of numbers (`--speeds 0.1,0.2,...`) is no path: its length is not a file name's.
  const auto numbers = [](const char* arg) {
    return std::string_view(arg).find_first_not_of("0123456789.,eE+- ") == std::string_view::npos;
  };
  for (int i = 1; i < argc; ++i) {
    if (argv[i][0] == '\0' || numbers(argv[i])) continue;
    try {
      common::CheckPath(argv[i], "");
    } catch (const std::invalid_argument& e) {
      const bool named = i > 1 && argv[i - 1][0] == '-';
      std::cerr << "omnitune: error: argument " << i << (named ? std::string(" (") + argv[i - 1] + ")" : "")
                << ": " << e.what() << '\n';
      return kExitBadInput;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (argc > 1 && argv[1][0] != '-' && app.get_subcommands([&](const CLI::App* s) { return s->get_name() == argv[1]; }).empty()) {
      std::cerr << "omnitune: error: unknown command '" << argv[1] << "'\n(run 'omnitune --help' for the commands)\n";
      return kExitBadInput;
    }
    // Point at the help of the command being parsed, and name an unknown option as typed.
    const CLI::App* sub = nullptr;
    int first = 1;
    for (int i = 1; i < argc && sub == nullptr; ++i) {
      const auto found = app.get_subcommands([&](const CLI::App* s) { return s->get_name() == argv[i]; });
      if (!found.empty()) sub = found.front(), first = i + 1;
    }
    std::string message = e.what();
    // An unknown option explains most parse errors (a misspelt required option is "missing" too).
    const std::string unknown = UnknownOption(app, sub, argc, argv, first);
    if (!unknown.empty()) message = unknown;
    const std::string help = sub != nullptr ? "omnitune " + sub->get_name() + " --help" : "omnitune --help";
    std::cerr << "omnitune" << (sub != nullptr ? " " + sub->get_name() : std::string()) << ": error: " << message
              << "\n(run '" << help << "' for usage)\n";
    return kExitBadInput;
  }
  for (auto& [sub, fn] : reg.commands) {
    if (!sub->parsed()) continue;
    try {
      CheckDistinctOutputs(*sub);
      CheckNumericOptions(*sub);
    } catch (...) {
      return ReportCommandError(sub->get_name());
    }
    try {
      // With an output on stdout (`-o -`, `-o /dev/stdout`), what the command prints for people
      // goes to stderr, so that stdout holds the output alone.
      if (OutputOnStandardOutput(*sub)) {
        if (reg.global.json) {
          throw std::invalid_argument("--json: the result document and the output file would both go to standard "
                                      "output, expected one of them (give -o a file, or drop --json)");
        }
        std::cout.rdbuf(std::cerr.rdbuf());
      }
    } catch (...) {
      return ReportCommandError(sub->get_name());
    }
    const std::vector<fs::path> fresh = MissingOutputFolders(*sub);
    int code = 0;
    try {
      code = fn();
    } catch (...) {
      code = ReportCommandError(sub->get_name());
    }
    code = CheckStandardOutput(sub->get_name(), stdout_closed, code);
    if (code != 0) RemoveEmptyNewFolders(fresh);
    return code;
  }
  std::cerr << "omnitune: error: no command given\n";
  return kExitBadInput;
}

void RefuseImplicitOverwrite(const CLI::Option& option, const std::string& path) {
  if (option.count() > 0 || !fs::exists(path)) return;
  throw std::invalid_argument("-o not given and '" + path + "' exists: not replacing it; give -o " + path +
                              " to replace it, or -o another path");
}

}  // namespace omnitune::app
