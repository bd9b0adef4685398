// The hand-read trial table mixes a text column (motion) with numbers, which the numeric
// ReadCsv of csv.h rejects by design; this reader handles only that small two-layout table.
#include "omnitune/ident/deadzone_table.h"

#include <fmt/format.h>

#include "omnitune/common/input_check.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <stdexcept>

namespace omnitune::ident {

namespace {

struct Cell {
  std::string text;
  std::size_t column = 0;  ///< 1-based character column of the cell
};

std::string Trim(const std::string& s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b])) != 0) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1])) != 0) --e;
  std::string t = s.substr(b, e - b);
  if (t.size() >= 2 && t.front() == '"' && t.back() == '"') t = t.substr(1, t.size() - 2);
  return t;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::vector<Cell> Split(const std::string& line) {
  std::vector<Cell> cells;
  std::size_t start = 0;
  for (std::size_t k = 0; k <= line.size(); ++k) {
    if (k == line.size() || line[k] == ',') {
      cells.push_back({Trim(line.substr(start, k - start)), start + 1});
      start = k + 1;
    }
  }
  return cells;
}

std::optional<double> ParseNumber(const std::string& text) {
  if (text.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v))
    return std::nullopt;
  return v;
}

// The motion named by a wide-layout column header, if any.
std::optional<control::Axis> MotionColumn(const std::string& name) {
  std::string n = Lower(name);
  if (n.size() > 2 && n.compare(n.size() - 2, 2, "_v") == 0) n = n.substr(0, n.size() - 2);
  return control::ParseAxis(n);
}

}  // namespace

std::vector<DeadzoneTableRow> ReadDeadzoneTable(const std::string& path) {
  common::RequireRegularFile(path, "trial table");
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open the trial table");
  common::NoteInputFile(path);
  std::string line;
  std::size_t line_no = 0;
  std::vector<Cell> header;
  while (header.empty() && std::getline(in, line)) {
    ++line_no;
    // A UTF-8 byte-order mark (spreadsheet exports write one) is not part of the first cell, as
    // in the logs' reader.
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = Trim(line);
    if (t.empty() || t.front() == '#') continue;
    header = Split(line);
  }
  if (header.empty())
    throw std::invalid_argument(path + ": empty trial table, expected a header row");
  const std::size_t header_line = line_no;

  std::optional<std::size_t> motion_col;
  std::optional<std::size_t> voltage_col;
  std::optional<std::size_t> trial_col;
  std::vector<std::pair<std::size_t, control::Axis>> wide;
  for (std::size_t c = 0; c < header.size(); ++c) {
    const std::string name = Lower(header[c].text);
    for (std::size_t d = 0; d < c && !name.empty(); ++d) {
      if (Lower(header[d].text) == name) {
        throw std::invalid_argument(fmt::format("{}:{}:{}: header: column '{}' again (also column {}), expected each "
                                                "column name once",
                                                path, header_line, header[c].column, common::Excerpt(header[c].text, 80),
                                                header[d].column));
      }
    }
    if (name == "motion") {
      motion_col = c;
    } else if (name == "voltage" || name == "voltage_v" || name == "dead_zone") {
      voltage_col = c;
    } else if (name == "trial") {
      trial_col = c;
    } else if (const auto m = MotionColumn(header[c].text)) {
      wide.emplace_back(c, *m);
    }
  }
  const bool is_long = motion_col.has_value() || voltage_col.has_value();
  if (is_long && !(motion_col && voltage_col)) {
    throw std::invalid_argument(fmt::format(
        "{}:{}: header: found '{}' but not '{}', expected the columns motion and "
        "voltage (long layout) or v_V, vn_V, w_V (wide layout)",
        path, header_line, motion_col ? "motion" : "voltage", motion_col ? "voltage" : "motion"));
  }
  if (!is_long && wide.empty()) {
    throw std::invalid_argument(
        fmt::format("{}:{}: header: no column motion/voltage nor v_V/vn_V/w_V, expected "
                    "'motion,voltage' or 'trial,v_V,vn_V,w_V'",
                    path, header_line));
  }

  std::vector<DeadzoneTableRow> rows;
  std::size_t data_row = 0;
  auto voltage_of = [&](const Cell& cell, const std::string& what) {
    const auto v = ParseNumber(cell.text);
    if (!v || *v <= 0.0) {
      throw std::invalid_argument(
          fmt::format("{}:{}:{}: {}: '{}' is not a voltage, expected a positive number of "
                      "volts",
                      path, line_no, cell.column, what, common::Excerpt(cell.text, 80)));
    }
    if (*v > 1000.0) {
      throw std::invalid_argument(fmt::format("{}:{}:{}: {}: {} V, expected a dead-zone voltage in (0, 1000] V", path,
                                              line_no, cell.column, what, *v));
    }
    return *v;
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = Trim(line);
    if (t.empty() || t.front() == '#') continue;
    ++data_row;
    const std::vector<Cell> cells = Split(line);
    if (cells.size() != header.size()) {
      throw std::invalid_argument(
          fmt::format("{}:{}: {} cells, expected {} as in the header (line {})", path, line_no,
                      cells.size(), header.size(), header_line));
    }
    const std::string trial = trial_col ? cells[*trial_col].text : std::to_string(data_row);
    if (is_long) {
      const Cell& mc = cells[*motion_col];
      const auto motion = control::ParseAxis(Lower(mc.text));
      if (!motion) {
        throw std::invalid_argument(
            fmt::format("{}:{}:{}: motion: unknown motion '{}', expected v, vn or w", path, line_no,
                        mc.column, mc.text));
      }
      rows.push_back({*motion, voltage_of(cells[*voltage_col], "voltage"), trial, line_no});
    } else {
      for (const auto& [c, motion] : wide) {
        if (cells[c].text.empty()) continue;
        rows.push_back({motion, voltage_of(cells[c], header[c].text), trial, line_no});
      }
    }
  }
  if (rows.empty())
    throw std::invalid_argument(path + ": no trial in the table, expected at least one row");
  return rows;
}

}  // namespace omnitune::ident
