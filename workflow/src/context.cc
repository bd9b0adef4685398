// The shared plumbing of the steps: documents out, errors to exit codes, datasets in.
#include "omnitune/workflow/context.h"

#include <fmt/format.h>

#include <exception>
#include <filesystem>
#include <iostream>
#include <system_error>

#include "json_io.h"
#include "omnitune/common/input_check.h"
#include "omnitune/common/parallel.h"
#include "omnitune/tuning/margins.h"

namespace omnitune::workflow {

namespace fs = std::filesystem;

namespace {

// A printable, bounded message, whatever it quotes: the lines a message is made of (a list of
// problems, one per line) stay lines, every other control character is shown escaped.
std::string Bounded(const std::string& message) {
  std::string out;
  std::size_t start = 0;
  while (start <= message.size() && out.size() < common::kMaxMessageBytes) {
    const std::size_t end = std::min(message.find('\n', start), message.size());
    if (!out.empty()) out += '\n';
    out += common::Excerpt(message.substr(start, end - start), common::kMaxMessageBytes - out.size());
    start = end + 1;
  }
  if (start <= message.size()) out += "... (" + std::to_string(message.size()) + " bytes)";
  return out;
}

bool IsInputError(const std::error_code& code) {
  static const std::errc kInput[] = {std::errc::filename_too_long, std::errc::not_a_directory,
                                     std::errc::is_a_directory, std::errc::no_such_file_or_directory,
                                     std::errc::permission_denied, std::errc::illegal_byte_sequence,
                                     std::errc::too_many_symbolic_link_levels, std::errc::file_exists,
                                     std::errc::read_only_file_system, std::errc::no_space_on_device,
                                     std::errc::file_too_large, std::errc::operation_not_permitted,
                                     std::errc::directory_not_empty};
  for (const std::errc e : kInput) {
    if (code == e) return true;
  }
  return false;
}

}  // namespace

int ReportCommandError(const std::string& command) {
  try {
    throw;
  } catch (const std::invalid_argument& e) {
    std::cerr << "omnitune " << command << ": error: " << Displayed(Bounded(e.what())) << '\n';
    return kExitBadInput;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the system refuses (too long, a file where a folder must be) is bad input.
    const bool input = IsInputError(e.code());
    std::cerr << "omnitune " << command << (input ? ": error: " : ": internal error: ")
              << Displayed(Bounded(e.what())) << '\n';
    return input ? kExitBadInput : kExitInternal;
  } catch (const NotBuiltError& e) {
    std::cerr << "omnitune " << command << ": not available yet: " << e.what() << '\n';
    return kExitInternal;
  } catch (const std::exception& e) {
    std::cerr << "omnitune " << command << ": internal error: " << Displayed(Bounded(e.what())) << '\n';
    return kExitInternal;
  }
}


void MakePlotsFolder(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw std::invalid_argument("--plots: cannot create folder '" + dir + "'" + (ec ? ": " + ec.message() : ""));
  }
}

void RecordFigures(const GlobalOptions& g, const std::vector<evaluation::FigureFile>& files, const std::string& dir) {
  Note(g, fmt::format("wrote {} figure{} to {}", files.size(), files.size() == 1 ? "" : "s", dir));
}

void PrintJson(const nlohmann::json& doc) { std::cout << common::DumpJson(doc) << '\n'; }

nlohmann::json ReadJsonFile(const std::string& path) { return common::ReadJsonFile(path); }

void EmitDocument(const GlobalOptions& g, const std::string& document, const std::string& output,
                  const std::function<void()>& print_tables) {
  if (!output.empty()) {
    WriteFileAtomic(output, document + "\n");
    Note(g, "wrote " + output);
  }
  if (g.json) {
    std::cout << document << '\n';
  } else {
    print_tables();
  }
}

LoadedDataset LoadDataset(const std::string& manifest, const GlobalOptions& g, const ident::LoadOptions& load) {
  LoadedDataset out;
  out.dataset = ident::LoadManifest(manifest);
  // The logs are read on every core (reading was a quarter of `ident`'s time). What the user
  // sees is that of reading them in order: a note per log up to the first that fails, then that
  // log's error.
  const std::size_t n = out.dataset.experiments.size();
  std::vector<ident::TimeSeries> logs(n);
  std::vector<std::exception_ptr> errors(n);
  common::ParallelFor(n, 0, [&](std::size_t i) {
    try {
      logs[i] = ident::LoadExperiment(out.dataset, out.dataset.experiments[i], load);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  out.logs.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (errors[i]) std::rethrow_exception(errors[i]);
    out.logs.push_back(std::move(logs[i]));
    Note(g, "loaded " + out.dataset.experiments[i].file + " (" + std::to_string(out.logs.back().size()) + " samples)");
    for (const std::string& note : out.logs.back().notes()) Note(g, "  " + note);
  }
  return out;
}

void PrintMarginsOf(const tuning::ControllerConfig& c, const std::string& heading) {
  std::cout << heading << "\n";
  std::cout << fmt::format("  {:<9} {:>6} {:>9} {:>8} {:>9} {:>9} {:>7}\n", "loop", "stable", "GM", "GM", "PM", "DM",
                           "Ms");
  std::cout << fmt::format("  {:<9} {:>6} {:>9} {:>8} {:>9} {:>9} {:>7}\n", "", "", "[ratio]", "[dB]", "[deg]", "[s]",
                           "[-]");
  auto row = [](const char* name, const tuning::LoopMargins& m) {
    std::cout << fmt::format("  {:<9} {:>6} {:>9.3g} {:>8.3g} {:>9.4g} {:>9.4g} {:>7.4g}\n", name,
                             m.stable ? "yes" : "NO", m.gain_margin, m.gain_margin_db, m.phase_margin_deg,
                             m.delay_margin, m.peak_sensitivity);
  };
  const auto& w = c.wheel_pi;
  row("wheel_pi", tuning::ComputeMargins(tuning::WheelPiLoop({w.K, w.tau, w.L}, w.Kc, w.Ti, w.period)));
  for (std::size_t a = 0; a < 3; ++a) {
    const auto& x = c.pose.axes[a];
    row(control::kAxisNames[a], tuning::ComputeMargins(tuning::PosePdLoop({x.K, x.tau, x.L}, x.Kc, x.Td, c.pose.period)));
  }
}

void RefuseOutputOverInput(const std::string& output, const std::vector<std::pair<std::string, std::string>>& inputs) {
  if (output.empty()) return;
  for (const auto& [option, input] : inputs) {
    if (input.empty()) continue;
    std::error_code ec;
    if (fs::equivalent(output, input, ec) && !ec) {
      throw std::invalid_argument("-o: '" + common::Excerpt(output) + "' is the " + option +
                                  " input; writing it would destroy what was read, expected another output file");
    }
  }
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

}  // namespace omnitune::workflow
