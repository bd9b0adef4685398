#pragma once
/// Numeric CSV logs, with or without a header row.

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace omnitune::ident {

struct CsvOptions {
  /// True: the first non-empty line names the columns.
  bool header = true;
  /// Column names for a headerless file, in order (empty: col1, col2, ...).
  std::vector<std::string> columns;
  /// Field separator.
  char delimiter = ',';
  /// Lines skipped at the top of the file before the header (or the first row), >= 0: free-form
  /// metadata some loggers write first. Blank lines are never counted as rows anyway.
  std::size_t skip_lines = 0;
  /// The header line also carries the first data row after its names (a logger that forgot the
  /// newline): the cells from the first numeric one on are that row. Needs `header`.
  bool glued_header = false;
  /// Which columns keep their values, given the final column names (empty: all). A column not
  /// kept is still read and checked like the others (every cell a finite number) but its vector
  /// stays empty: a caller that needs a few columns of a wide, large log pays for those only.
  std::function<std::vector<bool>(const std::vector<std::string>& names)> keep = nullptr;
  /// True: plain numeric rows are read in one pass, the rest by splitting the line and reading
  /// each cell with std::from_chars. False: every row the careful way. The result and every
  /// message are the same either way (the CSV fuzz target checks it); false is for that check.
  bool one_pass = true;
};

/// A numeric table. Every cell is a finite number; every row has the same width.
struct CsvTable {
  std::string path;
  /// Names of the columns as written in the header (or given), col1.. otherwise.
  std::vector<std::string> names;
  /// columns[c][r]: value of column c in data row r (empty for a column CsvOptions::keep drops).
  std::vector<std::vector<double>> columns;
  [[nodiscard]] std::size_t rows() const noexcept { return rows_; }
  /// 1-based file line of data row `r` (< rows()), for messages.
  [[nodiscard]] std::size_t line(std::size_t r) const noexcept;
  /// Records one more data row, found on file line `line` (increasing); the values go to
  /// `columns` separately. Lines are kept as runs (one entry per blank or skipped stretch),
  /// not one number per row, so that a large log costs its values only.
  void AddRow(std::size_t line) {
    if (line_runs_.empty() || line_runs_.back().second != line - rows_) AddRun(line);
    ++rows_;
  }
  /// Keeps the data rows r with keep[r] (keep.size() == rows()), with their lines.
  void KeepRows(const std::vector<bool>& keep);

 private:
  void AddRun(std::size_t line);

  std::size_t rows_ = 0;
  /// (first row, line - row) at every row where the offset between line and row changes.
  std::vector<std::pair<std::size_t, std::size_t>> line_runs_;
};

/// Reads the file, streaming it in blocks (memory: the values, not the text). Throws std::invalid_argument "path:line:column: what, expected ..." on a
/// missing file, a non-numeric, empty, NaN or infinite cell, or a row of the wrong width.
[[nodiscard]] CsvTable ReadCsv(const std::string& path, const CsvOptions& options);

/// Parses CSV text held in memory exactly as ReadCsv parses a file (ReadCsv streams the file
/// through the same parser); `path` names the text in messages and becomes CsvTable::path.
[[nodiscard]] CsvTable ReadCsvText(std::string_view text, const std::string& path, const CsvOptions& options);

/// True if `name` is a valid expression identifier ([A-Za-z_][A-Za-z0-9_]*).
[[nodiscard]] bool IsIdentifier(const std::string& name);

/// True for a character that numbers are written with (a digit, '.', a sign, 'e' or 'E'): such
/// a character cannot separate the cells of a numeric log.
[[nodiscard]] bool IsNumberCharacter(char c) noexcept;

}  // namespace omnitune::ident
