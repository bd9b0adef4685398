#include "omnitune/ident/csv.h"

#include "omnitune/common/input_check.h"

#include <sys/mman.h>
#include <sys/stat.h>

#if defined(__x86_64__) && defined(__GLIBC__)
#include <fpu_control.h>
#define OMNITUNE_CSV_X87 1
#endif

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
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

bool IsNumberCharacter(char c) noexcept { return std::string_view("0123456789.+-eE").find(c) != std::string_view::npos; }

bool IsIdentifier(const std::string& name) {
  if (name.empty()) return false;
  if (!(std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_')) return false;
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

std::size_t CsvTable::line(std::size_t r) const noexcept {
  // The last run starting at or before r.
  auto it = std::upper_bound(line_runs_.begin(), line_runs_.end(), r,
                             [](std::size_t row, const auto& run) { return row < run.first; });
  if (it == line_runs_.begin()) return r + 1;
  --it;
  return r + it->second;
}

void CsvTable::AddRun(std::size_t line_no) { line_runs_.emplace_back(rows_, line_no - rows_); }

void CsvTable::KeepRows(const std::vector<bool>& keep) {
  CsvTable out;
  out.path = path;
  out.names = names;
  out.columns.resize(columns.size());
  for (std::size_t r = 0; r < rows_; ++r) {
    if (!keep[r]) continue;
    out.AddRow(line(r));
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (columns[c].size() == rows_) out.columns[c].push_back(columns[c][r]);
    }
  }
  *this = std::move(out);
}

namespace {

// Reads a file block by block and hands out its lines (without the newline); a line longer
// than the block grows the buffer. Memory: one block, whatever the file's size.
class LineReader {
 public:
  explicit LineReader(const std::string& path) : file_(std::fopen(path.c_str(), "rb")) {
    if (file_ == nullptr) {
      throw std::invalid_argument(path + ": cannot open file (does it exist and is it readable?)");
    }
    buffer_.reset(new char[kBlock]);
    base_ = buffer_.get();
    capacity_ = kBlock;
  }
  // Lines of text held in memory (not copied; `text` outlives the reader).
  explicit LineReader(std::string_view text)
      : file_(nullptr), base_(text.data() != nullptr ? text.data() : ""), capacity_(text.size()), end_(text.size()), eof_(true) {}
  ~LineReader() {
    if (file_ != nullptr) std::fclose(file_);
  }
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  // The next line (without its newline); false at the end of the file.
  bool Next(std::string_view& line) {
    while (true) {
      if (pos_ > end_) return false;
      const char* begin = base_ + pos_;
      const std::size_t avail = end_ - pos_;
      const char* nl = static_cast<const char*>(std::memchr(begin, '\n', avail));
      if (nl != nullptr) {
        line = std::string_view(begin, static_cast<std::size_t>(nl - begin));
        pos_ = static_cast<std::size_t>(nl - base_) + 1;
        return true;
      }
      if (eof_) {
        if (avail == 0) return false;
        line = std::string_view(begin, avail);  // the last line, without a newline
        pos_ = end_ + 1;
        return true;
      }
      // Keep the partial line, then fill the rest of the buffer.
      if (capacity_ - avail < kBlock / 2) {  // a line longer than half the buffer: grow it
        std::unique_ptr<char[]> grown(new char[2 * capacity_]);
        std::memcpy(grown.get(), begin, avail);
        buffer_ = std::move(grown);
        base_ = buffer_.get();
        capacity_ *= 2;
      } else {
        std::memmove(buffer_.get(), begin, avail);
      }
      end_ = avail;
      pos_ = 0;
      const std::size_t got = std::fread(buffer_.get() + end_, 1, capacity_ - end_, file_);
      if (got == 0) {
        if (std::ferror(file_) != 0) error_ = true;
        eof_ = true;
      }
      end_ += got;
    }
  }
  [[nodiscard]] bool error() const noexcept { return error_; }
  // The end of the bytes in memory: a line handed out that ends before it is followed there by
  // its '\n' (the last line of a file without a final newline ends at it).
  [[nodiscard]] const char* readable_end() const noexcept { return base_ + end_; }
  // Bytes of the file (0 if unknown), to size the columns.
  [[nodiscard]] std::size_t FileSize() const {
    if (file_ == nullptr) return capacity_;  // the text in memory
    struct stat st {};
    if (fstat(fileno(file_), &st) != 0 || st.st_size <= 0) return 0;
    return static_cast<std::size_t>(st.st_size);
  }

 private:
  // Small enough to come from the heap, not fresh (page-faulting) memory, on every call.
  static constexpr std::size_t kBlock = std::size_t{64} << 10;
  std::FILE* file_;
  std::unique_ptr<char[]> buffer_;  // the block (empty for text in memory)
  const char* base_ = nullptr;      // the block, or the text in memory
  std::size_t capacity_ = 0;
  std::size_t pos_ = 0, end_ = 0;
  bool eof_ = false, error_ = false;
};

// Parses one cell as the reader accepts it (trimmed, an optional leading '+'); false if it is
// not a finite number read completely.
inline bool ParseCell(std::string_view cell, double& value) {
  cell = Trim(cell);
  if (cell.empty()) return false;
  const char* first = cell.data();
  const char* last = first + cell.size();
  if (*first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, value);
  return ec == std::errc() && ptr == last && std::isfinite(value);
}

// Large columns are written once, front to back: huge pages save most of the page faults
// (a measurable share of the reading time on a large log). Only a hint; errors are ignored.
void AdviseHugePages(void* data, std::size_t bytes) {
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// Exact powers of ten as doubles (10^22 is the largest one a double holds exactly).
constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                             1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

#ifdef OMNITUNE_CSV_X87
// Powers of ten exact in the x87 80-bit format (64-bit significand: 5^27 < 2^63).
constexpr long double kPow10Long[] = {
    1e0L,  1e1L,  1e2L,  1e3L,  1e4L,  1e5L,  1e6L,  1e7L,  1e8L,  1e9L,  1e10L, 1e11L, 1e12L, 1e13L,
    1e14L, 1e15L, 1e16L, 1e17L, 1e18L, 1e19L, 1e20L, 1e21L, 1e22L, 1e23L, 1e24L, 1e25L, 1e26L, 1e27L};
#endif

// m x 10^e for a mantissa above 2^53 (the 16 to 19 digits of a log written at full precision,
// such as 75.680000000001812), as std::from_chars rounds it; false to leave the cell to from_chars.
// - e = 0: the conversion of m rounds it once, correctly.
// - Otherwise m (below 2^63) and 10^|e| (|e| <= 27) are exact in the x87 80-bit format, so one
//   division or multiplication there rounds the value once, to 64 bits. Rounding that to 53 bits
//   gives the correctly rounded double unless the 64-bit result lies exactly halfway between two
//   doubles (its last 11 bits 10000000000): any other 64-bit result is on the same side of every
//   such midpoint as the exact value, since rounding is monotonic and midpoints are representable.
//   That case goes to from_chars, and so does a result whose last 11 bits are zero, which is also
//   what an emulator that computes x87 arithmetic in double precision (valgrind) produces.
// - Elsewhere than x86-64 with glibc, or with the x87 unit not in extended precision and
//   round-to-nearest, every such cell goes to from_chars.
inline bool LongMantissa(std::uint64_t m, int exp10, double& value) {
  if (exp10 == 0) {
    value = static_cast<double>(m);
    return true;
  }
#ifdef OMNITUNE_CSV_X87
  if (exp10 < -27 || exp10 > 27 || m >= (std::uint64_t{1} << 63)) return false;
  fpu_control_t cw;
  _FPU_GETCW(cw);
  if ((cw & 0xF00) != _FPU_EXTENDED) return false;  // precision bits 11, rounding bits 00 (nearest)
  const long double x = static_cast<long double>(static_cast<std::int64_t>(m));
  const long double r = exp10 < 0 ? x / kPow10Long[-exp10] : x * kPow10Long[exp10];
  std::uint64_t significand = 0;
  std::memcpy(&significand, &r, sizeof significand);  // the format's first 8 bytes
  const std::uint64_t low = significand & 0x7FF;
  if (low == 0x400 || low == 0) return false;
  value = static_cast<double>(r);
  return true;
#else
  return false;
#endif
}

// A plain decimal cell ([+-]digits[.[digits]] or [+-].digits, then [e[+-]digits], surrounded by
// what Trim strips) read in one pass: the value is m x 10^e with m <= 2^53 and |e| <= 22, both
// exact as doubles, so one multiplication or division rounds it correctly, the same double as
// std::from_chars; a longer mantissa of at most 19 digits goes through LongMantissa. Returns
// where the cell stopped being plain (the delimiter or the end of the line for a plain cell;
// ParseRowFast sends anything else to the careful path), or nullptr for a cell this reader does
// not take, which from_chars then reads (or rejects).
// The byte at `end` must be readable and end the line ('\n', or the '\r' before it): the loops
// over digits, signs and the decimal point stop there without comparing positions.
inline const char* FastCell(const char* p, const char* end, char delimiter, double& value) {
  bool negative = false;
  if (static_cast<unsigned>(*p - '0') >= 10) {  // padding, quotes or a sign first
    while (p < end && *p != delimiter && (*p == ' ' || *p == '\t' || *p == '"')) ++p;
    if (*p == '-' || *p == '+') {
      negative = *p == '-';
      ++p;
    }
  }
  // m is kept only for at most 19 digits in all (leading zeros included): m < 10^19 fits. A
  // longer cell wraps m around (unsigned, defined) and goes to from_chars.
  std::uint64_t m = 0;
  int exp10 = 0;
  const char* digits = p;
  for (; static_cast<unsigned>(*p - '0') < 10; ++p) m = m * 10 + static_cast<unsigned>(*p - '0');
  std::ptrdiff_t count = p - digits;
  if (*p == '.') {
    const char* fraction = ++p;
    for (; static_cast<unsigned>(*p - '0') < 10; ++p) m = m * 10 + static_cast<unsigned>(*p - '0');
    exp10 = -static_cast<int>(p - fraction);
    count += p - fraction;
  }
  if (static_cast<std::size_t>(count) - 1 < 15 && (p == end || *p == delimiter)) {
    // The common cell: 1 to 15 digits and nothing after them, so m < 10^15 < 2^53 and the
    // power of ten are exact, and one division rounds the value (none for an integer: a
    // division costs several multiplications, and most cells of some logs are integers).
    double v = static_cast<double>(m);
    if (exp10 != 0) v /= kPow10[-exp10];
    value = negative ? -v : v;
    return p;
  }
  if (count == 0 || count > 19) return nullptr;
  if (p < end && *p != delimiter) {  // an exponent, padding, or not a plain number
    if (*p == 'e' || *p == 'E') {
      ++p;
      bool exp_negative = false;
      if (*p == '-' || *p == '+') {
        exp_negative = *p == '-';
        ++p;
      }
      if (static_cast<unsigned>(*p - '0') >= 10) return nullptr;
      int e = 0;
      for (; static_cast<unsigned>(*p - '0') < 10; ++p) {
        e = e * 10 + (*p - '0');
        if (e > 1000) return nullptr;
      }
      exp10 += exp_negative ? -e : e;
    }
    while (p < end && *p != delimiter && (*p == ' ' || *p == '\t' || *p == '"' || *p == '\r')) ++p;
  }
  double v = 0.0;
  if (m != 0) {
    if (m > (std::uint64_t{1} << 53)) {
      if (!LongMantissa(m, exp10, v)) return nullptr;
    } else {
      if (exp10 < -22 || exp10 > 22) return nullptr;
      v = static_cast<double>(m);
      v = exp10 < 0 ? v / kPow10[-exp10] : v * kPow10[exp10];
    }
  }
  value = negative ? -v : v;
  return p;
}

// A cell of a column that is not stored only has to be a number, so it is checked without being
// converted. The form accepted, [+-]digits[.digits][e[+-]d[d]] with at most 40 digits between the
// characters Trim strips, is a strict subset of the cells ParseCell reads as finite numbers (at
// most 10^140 in size). Returns where the cell stopped being plain (as FastCell), or nullptr for
// anything else, which ParseCell then reads or rejects exactly as for a stored column.
inline const char* SkipPlainCell(const char* p, const char* end, char delimiter) {
  if (static_cast<unsigned>(*p - '0') >= 10) {
    while (p < end && *p != delimiter && (*p == ' ' || *p == '\t' || *p == '"')) ++p;
    if (*p == '-' || *p == '+') ++p;
  }
  const char* digits = p;
  while (static_cast<unsigned>(*p - '0') < 10) ++p;
  if (p == digits) return nullptr;
  std::ptrdiff_t count = p - digits;
  if (*p == '.') {
    const char* fraction = ++p;
    while (static_cast<unsigned>(*p - '0') < 10) ++p;
    if (p == fraction) return nullptr;
    count += p - fraction;
  }
  if (count > 40) return nullptr;
  if (*p == 'e' || *p == 'E') {
    ++p;
    if (*p == '-' || *p == '+') ++p;
    const char* exponent = p;
    while (static_cast<unsigned>(*p - '0') < 10) ++p;
    if (p == exponent || p - exponent > 2) return nullptr;
  }
  while (p < end && *p != delimiter && (*p == ' ' || *p == '\t' || *p == '"' || *p == '\r')) ++p;
  return p;
}

// The common case of a data row: exactly `width` numeric cells (a trailing delimiter
// tolerated). `stored[c]` is 0 for a column whose values are not kept: its cells are only
// checked. Column c's value goes to row[c x stride]. False on anything else, which the careful
// path then reports, and for a line that is not `terminated`: followed in memory by the byte
// that ended it (a last line without its newline is not).
bool ParseRowFast(std::string_view line, bool terminated, char delimiter, const std::vector<std::uint8_t>& stored,
                  double* row, std::size_t stride, std::size_t width) {
  const char* p = line.data();
  const char* end = p + line.size();
  if (!terminated) return false;  // the cell loops need that byte (see FastCell)
  for (std::size_t c = 0; c < width; ++c) {
    double& value = row[c * stride];
    const char* q = stored[c] != 0 ? FastCell(p, end, delimiter, value) : SkipPlainCell(p, end, delimiter);
    if (q == nullptr || (q != end && *q != delimiter)) {  // not plain: the general reading
      const char* d = static_cast<const char*>(std::memchr(p, delimiter, static_cast<std::size_t>(end - p)));
      q = d != nullptr ? d : end;
      if (!ParseCell(std::string_view(p, static_cast<std::size_t>(q - p)), value)) return false;
    }
    if (q == end) return c + 1 == width;
    p = q + 1;
  }
  // After the last cell: nothing, or only the empty field a trailing delimiter leaves.
  const std::string_view rest(p, static_cast<std::size_t>(end - p));
  return rest.find(delimiter) == std::string_view::npos && Trim(rest).empty();
}

}  // namespace

namespace {

CsvTable Parse(LineReader& reader, const std::string& path, const CsvOptions& options) {
  CsvTable table;
  table.path = path;
  std::vector<std::string_view> fields;
  std::vector<double> row;
  std::vector<std::size_t> kept;       // the columns whose values are stored
  std::vector<std::uint8_t> stored;    // per column: 1 if stored
  // Rows of the one-pass reading not yet in the columns, column by column (value c of staged
  // row r at c x staged_capacity + r): appending a block of each column at a time costs less
  // than appending every value to its column as it is read.
  // At most 16 Ki values (128 KiB), and at least one row however wide.
  constexpr std::size_t kStagedValues = 16384;
  std::vector<double> staged;
  std::size_t staged_rows = 0, staged_capacity = 1;
  std::size_t width = 0;  // fields per row, from the first row read (at least one)
  const auto flush = [&] {
    for (const std::size_t c : kept) {
      const double* from = staged.data() + c * staged_capacity;
      table.columns[c].insert(table.columns[c].end(), from, from + staged_rows);
    }
    staged_rows = 0;
  };
  // Once the names are final: the columns to store (CsvOptions::keep), and the row buffers.
  const auto select = [&] {
    row.assign(width, 0.0);
    staged_capacity = std::max<std::size_t>(1, kStagedValues / width);
    staged.assign(staged_capacity * width, 0.0);
    kept.clear();
    std::vector<bool> keep = options.keep ? options.keep(table.names) : std::vector<bool>(table.names.size(), true);
    keep.resize(table.names.size(), false);
    stored.assign(keep.size(), 0);
    for (std::size_t c = 0; c < keep.size(); ++c) {
      if (keep[c]) kept.push_back(c);
      stored[c] = keep[c] ? 1 : 0;
    }
  };
  // The one-pass row reading reads a number's characters before it looks for the delimiter:
  // with a delimiter that a number can hold, only the careful path splits the cells right.
  const bool fast = options.one_pass && !IsNumberCharacter(options.delimiter);
  bool have_width = false;
  std::size_t line_no = 0;
  std::size_t bytes_seen = 0;
  std::string_view line;

  while (reader.Next(line)) {
    ++line_no;
    bytes_seen += line.size() + 1;
    // A UTF-8 byte-order mark (spreadsheet exports write one) is not part of the first cell.
    if (line_no == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    if (line_no <= options.skip_lines) continue;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (fast && have_width && !row.empty() && stored.size() == row.size() &&
        ParseRowFast(line, line.data() + line.size() < reader.readable_end(), options.delimiter, stored,
                     staged.data() + staged_rows, staged_capacity, width)) {
      table.AddRow(line_no);
      if (++staged_rows == staged_capacity) flush();
      // Size the columns once from the first rows' length: no reallocation on a big file.
      if (table.rows() == 64) {
        const std::size_t size = reader.FileSize();
        if (size > bytes_seen) {
          const std::size_t estimate = table.rows() * size / bytes_seen + table.rows() / 8 + 16;
          for (const std::size_t c : kept) {
            auto& column = table.columns[c];
            column.reserve(estimate);
            AdviseHugePages(column.data(), column.capacity() * sizeof(double));
          }
        }
      }
      continue;
    }
    flush();  // the rows before this one go in first
    if (IsBlank(line)) continue;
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
        select();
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
        select();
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
      row[c] = value;
    }
    for (const std::size_t c : kept) table.columns[c].push_back(row[c]);
    table.AddRow(line_no);
  }
  flush();
  if (reader.error()) throw std::invalid_argument(path + ": read error after line " + std::to_string(line_no));
  if (!have_width) throw std::invalid_argument(path + ": the file is empty");
  return table;
}

}  // namespace

CsvTable ReadCsv(const std::string& path, const CsvOptions& options) {
  LineReader reader(path);
  return Parse(reader, path, options);
}

CsvTable ReadCsvText(std::string_view text, const std::string& path, const CsvOptions& options) {
  LineReader reader(text);
  return Parse(reader, path, options);
}

}  // namespace omnitune::ident
