#include "omnitune/ident/csv.h"

#include "omnitune/common/input_check.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace omnitune::ident {

namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '"')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '"')) {
    s.remove_suffix(1);
  }
  return s;
}

bool IsBlank(std::string_view s) {
  for (char c : s) {
    if (!std::isspace(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

// Splits one line into fields; `fields` is reused across lines.
void Split(std::string_view line, char delimiter, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t pos = line.find(delimiter, start);
    if (pos == std::string_view::npos) {
      fields.push_back(line.substr(start));
      return;
    }
    fields.push_back(line.substr(start, pos - start));
    start = pos + 1;
  }
}

[[noreturn]] void Fail(const std::string& path, std::size_t line, std::size_t column,
                       const std::string& what) {
  std::ostringstream os;
  os << path << ":" << line;
  if (column > 0) os << ":" << column;
  os << ": " << what;
  throw std::invalid_argument(os.str());
}

std::string ColumnLabel(const std::vector<std::string>& names, std::size_t c) {
  return "column " + std::to_string(c + 1) + " ('" + common::Excerpt(names[c], 32) + "')";
}

// A cell that from_chars reads completely as a number.
bool IsNumber(std::string_view cell) {
  if (cell.empty()) return false;
  const char* first = cell.data();
  const char* last = cell.data() + cell.size();
  if (*first == '+') ++first;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(first, last, value);
  return ec == std::errc() && ptr == last;
}

}  // namespace

bool IsIdentifier(const std::string& name) {
  if (name.empty()) return false;
  if (!(std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_')) return false;
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

CsvTable ReadCsv(const std::string& path, const CsvOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": cannot open file (does it exist and is it readable?)");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();

  CsvTable table;
  table.path = path;
  std::vector<std::string_view> fields;
  std::size_t width = 0;
  bool have_width = false;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  const std::string_view all(text);

  while (pos <= all.size()) {
    std::size_t end = all.find('\n', pos);
    if (end == std::string_view::npos) end = all.size();
    std::string_view line = all.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (line_no <= options.skip_lines) {
      if (end == all.size()) break;
      continue;
    }
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (IsBlank(line)) {
      if (end == all.size()) break;
      continue;
    }
    Split(line, options.delimiter, fields);
    // A trailing delimiter leaves an empty last field: tolerate it.
    if (fields.size() > 1 && Trim(fields.back()).empty()) fields.pop_back();

    if (!have_width) {
      have_width = true;
      width = fields.size();
      if (options.header) {
        std::vector<std::string_view> glued;
        if (options.glued_header) {
          std::size_t first_number = fields.size();
          for (std::size_t c = 0; c < fields.size(); ++c) {
            if (IsNumber(Trim(fields[c]))) {
              first_number = c;
              break;
            }
          }
          glued.assign(fields.begin() + static_cast<std::ptrdiff_t>(first_number), fields.end());
          fields.resize(first_number);
          if (fields.empty()) {
            Fail(path, line_no, 1, "read.glued_header: the header line starts with a number, expected column names");
          }
          width = fields.size();
        }
        for (std::size_t c = 0; c < fields.size(); ++c) {
          std::string name(Trim(fields[c]));
          if (!common::IsUtf8(name)) {
            Fail(path, line_no, c + 1,
                 "column name '" + common::Excerpt(name) + "' is not valid UTF-8, expected UTF-8 text");
          }
          if (name.empty()) name = "col" + std::to_string(c + 1);
          table.names.push_back(name);
        }
        table.columns.resize(width);
        if (!options.columns.empty() && options.columns.size() != width) {
          Fail(path, line_no, 0,
               "the header has " + std::to_string(width) + " columns but read.columns names " +
                   std::to_string(options.columns.size()));
        }
        if (!options.columns.empty()) table.names = options.columns;
        if (glued.empty()) continue;
        fields = glued;  // the glued first data row is parsed below like any other row
      } else {
        if (!options.columns.empty()) {
          if (options.columns.size() != width) {
            Fail(path, line_no, 0,
                 "the first row has " + std::to_string(width) + " fields but read.columns names " +
                     std::to_string(options.columns.size()) + " columns");
          }
          table.names = options.columns;
        } else {
          for (std::size_t c = 0; c < width; ++c) table.names.push_back("col" + std::to_string(c + 1));
        }
        table.columns.resize(width);
      }
    }

    if (fields.size() != width) {
      Fail(path, line_no, 0,
           "ragged row: " + std::to_string(fields.size()) + " fields, expected " +
               std::to_string(width) + " like the first row");
    }
    for (std::size_t c = 0; c < width; ++c) {
      const std::string_view cell = Trim(fields[c]);
      double value = 0.0;
      const char* first = cell.data();
      const char* last = cell.data() + cell.size();
      if (!cell.empty() && *first == '+') ++first;
      const auto [ptr, ec] = std::from_chars(first, last, value);
      if (cell.empty() || ec != std::errc() || ptr != last) {
        if (!options.header && table.rows() == 0 && !cell.empty() &&
            std::isalpha(static_cast<unsigned char>(cell[0]))) {
          Fail(path, line_no, c + 1,
               "non-numeric cell '" + common::Excerpt(cell) +
                   "' in the first row; is this a header row? (set read.header: true)");
        }
        Fail(path, line_no, c + 1,
             std::string(cell.empty() ? "empty cell" : "non-numeric cell '" + common::Excerpt(cell) + "'") +
                 " in " + ColumnLabel(table.names, c) + ", expected a number");
      }
      if (!std::isfinite(value)) {
        Fail(path, line_no, c + 1,
             "value '" + common::Excerpt(cell) + "' in " + ColumnLabel(table.names, c) +
                 " is not finite (NaN or infinite), expected a finite number");
      }
      table.columns[c].push_back(value);
    }
    table.lines.push_back(line_no);
    if (end == all.size()) break;
  }
  if (!have_width) throw std::invalid_argument(path + ": the file is empty");
  return table;
}

}  // namespace omnitune::ident
