#include "common.h"

#include "omnitune/common/input_check.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <system_error>

#include <fcntl.h>
#include <unistd.h>

namespace omnitune::app {

namespace fs = std::filesystem;

void WriteFileAtomic(const std::string& path, const std::string& content) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(dir)) {
    throw std::invalid_argument(path + ": cannot write, folder '" + dir.string() + "' does not exist");
  }
  std::random_device rd;
  const fs::path tmp = dir / ("." + target.filename().string() + ".tmp" + std::to_string(rd()));
  {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw std::invalid_argument(path + ": cannot write (permission denied?)");
    std::size_t written = 0;
    bool ok = true;
    while (ok && written < content.size()) {
      const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
      ok = n > 0;
      if (ok) written += static_cast<std::size_t>(n);
    }
    // On disk before the rename, so a crash leaves either the old file or the whole new one.
    ok = ok && ::fsync(fd) == 0;
    ok = (::close(fd) == 0) && ok;
    if (!ok) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error(path + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::invalid_argument(path + ": cannot replace the file: " + ec.message());
  }
}

void Note(const GlobalOptions& g, const std::string& message) {
  if (!g.quiet) std::cerr << message << '\n';
}

void Warn(const std::string& message) { std::cerr << "omnitune: warning: " << message << '\n'; }

void PrintJson(const nlohmann::json& doc) { std::cout << common::DumpJson(doc) << '\n'; }

void EmitDocument(const GlobalOptions& g, const nlohmann::json& doc, const std::string& output,
                  const std::function<void()>& print_tables) {
  if (!output.empty()) {
    WriteFileAtomic(output, common::DumpJson(doc) + "\n");
    Note(g, "wrote " + output);
  }
  if (g.json) {
    PrintJson(doc);
  } else {
    print_tables();
  }
}

namespace {

// One printable, bounded line, whatever a message quotes.
std::string Bounded(const std::string& message) {
  return common::Excerpt(message, common::kMaxMessageBytes);
}

bool IsInputError(const std::error_code& code) {
  static const std::errc kInput[] = {std::errc::filename_too_long, std::errc::not_a_directory,
                                     std::errc::is_a_directory, std::errc::no_such_file_or_directory,
                                     std::errc::permission_denied, std::errc::illegal_byte_sequence,
                                     std::errc::too_many_symbolic_link_levels, std::errc::file_exists};
  for (const std::errc e : kInput) {
    if (code == e) return true;
  }
  return false;
}

}  // namespace

int Main(int argc, char** argv) {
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

  RegisterInspect(app, reg);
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

  // Every argument is a candidate path: checked (encoding, length) before the file system sees it.
  for (int i = 1; i < argc; ++i) {
    if (argv[i][0] == '\0') continue;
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
    std::cerr << "omnitune: error: " << e.what() << "\n(run 'omnitune --help' for usage)\n";
    return kExitBadInput;
  }
  for (auto& [sub, fn] : reg.commands) {
    if (!sub->parsed()) continue;
    try {
      return fn();
    } catch (const std::invalid_argument& e) {
      std::cerr << "omnitune " << sub->get_name() << ": error: " << Bounded(e.what()) << '\n';
      return kExitBadInput;
    } catch (const std::filesystem::filesystem_error& e) {
      // A path the system refuses (too long, a file where a folder must be) is bad input.
      const bool input = IsInputError(e.code());
      std::cerr << "omnitune " << sub->get_name() << (input ? ": error: " : ": internal error: ")
                << Bounded(e.what()) << '\n';
      return input ? kExitBadInput : kExitInternal;
    } catch (const NotBuiltError& e) {
      std::cerr << "omnitune " << sub->get_name() << ": not available yet: " << e.what() << '\n';
      return kExitInternal;
    } catch (const std::exception& e) {
      std::cerr << "omnitune " << sub->get_name() << ": internal error: " << Bounded(e.what()) << '\n';
      return kExitInternal;
    }
  }
  std::cerr << "omnitune: error: no command given\n";
  return kExitBadInput;
}

}  // namespace omnitune::app

namespace omnitune::app {

LoadedDataset LoadDataset(const std::string& manifest, const GlobalOptions& g) {
  LoadedDataset out;
  out.dataset = ident::LoadManifest(manifest);
  for (const auto& x : out.dataset.experiments) {
    out.logs.push_back(ident::LoadExperiment(out.dataset, x));
    Note(g, "loaded " + x.file + " (" + std::to_string(out.logs.back().size()) + " samples)");
  }
  return out;
}

void RequireFile(const std::string& path, const std::string& option) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (fs::is_regular_file(status)) return;
  if (fs::is_directory(status))
    throw std::invalid_argument(option + ": '" + path + "' is a folder, expected a file");
  if (fs::exists(status))
    throw std::invalid_argument(option + ": '" + path + "' is not a regular file, expected a file");
  throw std::invalid_argument(option + ": file '" + path + "' not found");
}

nlohmann::json ReadJsonFile(const std::string& path) { return common::ReadJsonFile(path); }

}  // namespace omnitune::app
