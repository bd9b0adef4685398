// The in-memory entry points (ReadCsvText, ParseManifest, LoadExperimentText) against their
// file-reading wrappers, and the lean reading of a log (CsvOptions::keep, LoadOptions::only_used).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "omnitune/ident/csv.h"
#include "omnitune/ident/dataset.h"
#include "testing/test_util.h"

namespace omnitune::ident {
namespace {

using ::omnitune::testing::TempDir;
using ::omnitune::testing::WriteFile;
using ::testing::HasSubstr;

// The message of the std::invalid_argument `f` throws ("" if none).
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// t, u, y, z: 12 rows, a blank line after the second.
const std::string kLog = [] {
  std::string s = "t,u,y,z\n0,1,0.5,7\n0.01,1,0.6,7\n\n0.02,2,0.9,7\n0.03,2,1.2,7\n";
  for (int i = 4; i < 12; ++i) s += "0." + std::string(i < 10 ? "0" : "") + std::to_string(i) + ",2,1.5,7\n";
  return s;
}();

TEST(ReadCsvText, SameTableAndMessagesAsTheFile) {
  TempDir dir;
  WriteFile(dir / "log.csv", kLog);
  const CsvTable file = ReadCsv(dir / "log.csv", {});
  const CsvTable text = ReadCsvText(kLog, dir / "log.csv", {});
  EXPECT_EQ(text.path, file.path);
  EXPECT_EQ(text.names, file.names);
  EXPECT_EQ(text.columns, file.columns);
  ASSERT_EQ(text.rows(), 12u);
  EXPECT_EQ(text.line(2), file.line(2));
  EXPECT_EQ(text.line(2), 5u);  // after the blank line
  const std::string bad = "t,u\n0,1\n0.01,x\n";
  WriteFile(dir / "bad.csv", bad);
  const std::string from_file = ErrorOf([&] { (void)ReadCsv(dir / "bad.csv", {}); });
  EXPECT_THAT(from_file, HasSubstr("bad.csv:3:2: non-numeric cell 'x'"));
  EXPECT_EQ(ErrorOf([&] { (void)ReadCsvText(bad, dir / "bad.csv", {}); }), from_file);
  EXPECT_THAT(ErrorOf([] { (void)ReadCsvText("", "empty.csv", {}); }), HasSubstr("empty.csv: the file is empty"));
  // The last line without a newline is a row.
  EXPECT_EQ(ReadCsvText("a\n1\n2", "x.csv", {}).rows(), 2u);
}

TEST(ReadCsvText, KeepStoresOnlyTheChosenColumnsAndStillChecksTheOthers) {
  CsvOptions options;
  options.keep = [](const std::vector<std::string>& names) {
    std::vector<bool> keep;
    for (const auto& n : names) keep.push_back(n == "t" || n == "y");
    return keep;
  };
  const CsvTable table = ReadCsvText(kLog, "log.csv", options);
  ASSERT_EQ(table.rows(), 12u);
  EXPECT_EQ(table.columns[0].size(), 12u);
  EXPECT_TRUE(table.columns[1].empty());
  ASSERT_EQ(table.columns[2].size(), 12u);
  EXPECT_EQ(table.columns[2][3], 1.2);
  EXPECT_TRUE(table.columns[3].empty());
  EXPECT_THAT(ErrorOf([&] { (void)ReadCsvText("t,u,y\n0,nan,1\n", "log.csv", options); }),
              HasSubstr("log.csv:2:2: value 'nan' in column 2 ('u') is not finite"));
}

// A cell of a column that is not stored is only checked, not converted: the table's stored
// columns and every error message must be the same as when every column is stored. Random rows
// of tricky cells, each read both ways.
TEST(ReadCsvText, UnstoredColumnsAreCheckedExactlyLikeStoredOnes) {
  const std::vector<std::string> cells = {
      "0", "-3", "+4", "12.5", "-0.125", "1e5", "1E-05", "2.5e+12", "007", "-3.6520542599999999",
      "-6.8832470000000003E-3", " 8 ", "\"9\"", "1\r", "1e400", "1e-400", "-1e308", "1e99", "1e100",
      "1.5e-99", "nan", "inf", "-inf", "x", "", " ", "1.", ".5", "-.5", "+-3", "1e", "1e+", "0x10", "1.2.3",
      "1,5", "--1", "12345678901234567890123456789012345678901", "0.00000000000000000000000000000000000001",
      "123456789012345678901234567890123456789e99", "\"", "5 \" ", "\t6\t"};
  CsvOptions odd;
  odd.keep = [](const std::vector<std::string>& names) {
    std::vector<bool> keep(names.size(), false);
    for (std::size_t c = 0; c < keep.size(); c += 2) keep[c] = true;
    return keep;
  };
  std::mt19937 rng(20261220);
  std::size_t failures = 0, successes = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string text = "a,b,c,d\n";
    const int rows = 1 + static_cast<int>(rng() % 4);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < 4; ++c) {
        // Mostly plain numbers, so that most files read and the later rows are reached.
        const std::string cell = rng() % 3 == 0 ? cells[rng() % cells.size()] : std::to_string(rng() % 1000) + ".25";
        text += (c == 0 ? "" : ",") + cell;
      }
      text += "\n";
    }
    std::string all_error, odd_error;
    CsvTable all, half;
    try {
      all = ReadCsvText(text, "log.csv", {});
    } catch (const std::invalid_argument& e) {
      all_error = e.what();
    }
    try {
      half = ReadCsvText(text, "log.csv", odd);
    } catch (const std::invalid_argument& e) {
      odd_error = e.what();
    }
    ASSERT_EQ(odd_error, all_error) << text;
    if (!all_error.empty()) {
      ++failures;
      continue;
    }
    ++successes;
    ASSERT_EQ(half.rows(), all.rows()) << text;
    EXPECT_EQ(half.columns[0], all.columns[0]) << text;
    EXPECT_EQ(half.columns[2], all.columns[2]) << text;
    EXPECT_TRUE(half.columns[1].empty());
    EXPECT_TRUE(half.columns[3].empty());
  }
  // Both outcomes are exercised.
  EXPECT_GT(failures, 300u);
  EXPECT_GT(successes, 300u);
}

// With a tab (or space) as the delimiter, the one-pass reading took delimiters at the end of a
// row for white space around the last cell, so "0<tab>6.<tab><tab>" read as two cells there and
// as a ragged row of three on the careful path (found by the CSV fuzz target's differential check).
TEST(ReadCsvText, WhiteSpaceDelimitersAreNeverTakenForPadding) {
  for (const char delimiter : {'\t', ' '}) {
    CsvOptions options;
    options.delimiter = delimiter;
    const std::string d(1, delimiter);
    const std::string text = "a" + d + "b\n0" + d + "6." + d + d + "\n";
    EXPECT_THAT(ErrorOf([&] { (void)ReadCsvText(text, "log.csv", options); }),
                HasSubstr("log.csv:2: ragged row: 3 fields, expected 2"));
    // One trailing delimiter is still tolerated.
    const CsvTable t = ReadCsvText("a" + d + "b\n0" + d + "6." + d + "\n1" + d + "7\n", "log.csv", options);
    ASSERT_EQ(t.rows(), 2u);
    EXPECT_EQ(t.columns[1][0], 6.0);
  }
}

// The one-pass reading of plain decimal cells must give the double std::from_chars gives, bit
// for bit: random cells of 1 to 25 digits, with and without a fraction, an exponent, a sign and
// padding, one per row (the careful path reads the rest).
TEST(ReadCsvText, OnePassNumbersAreTheDoublesFromCharsReads) {
  std::mt19937_64 rng(20261221);
  const auto digits = [&](int n) {
    std::string d;
    for (int i = 0; i < n; ++i) d += static_cast<char>('0' + rng() % 10);
    return d;
  };
  std::vector<std::string> cells;
  for (int i = 0; i < 20000; ++i) {
    std::string cell = rng() % 4 == 0 ? "-" : (rng() % 8 == 0 ? "+" : "");
    cell += digits(static_cast<int>(rng() % 13));
    if (rng() % 3 != 0) cell += "." + digits(static_cast<int>(rng() % 13));
    if (cell.find_first_of("0123456789") == std::string::npos) cell += "7";
    if (rng() % 5 == 0) cell += (rng() % 2 == 0 ? "e" : "E-") + std::to_string(rng() % 40);
    if (rng() % 10 == 0) cell = " " + cell + "\t";
    cells.push_back(cell);
  }
  std::string text = "x,k\n";
  for (std::size_t i = 0; i < cells.size(); ++i) text += cells[i] + "," + std::to_string(i) + "\n";
  const CsvTable table = ReadCsvText(text, "log.csv", {});
  ASSERT_EQ(table.rows(), cells.size());
  CsvOptions careful;
  careful.one_pass = false;
  EXPECT_EQ(ReadCsvText(text, "log.csv", careful).columns, table.columns);
  for (std::size_t i = 0; i < cells.size(); ++i) {
    std::string cell = cells[i];
    cell.erase(0, cell.find_first_not_of(" \t+"));
    cell.erase(cell.find_last_not_of(" \t") + 1);
    double expected = 0.0;
    const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), expected);
    ASSERT_TRUE(ec == std::errc() && ptr == cell.data() + cell.size()) << cells[i];
    ASSERT_EQ(std::memcmp(&table.columns[0][i], &expected, sizeof expected), 0)
        << cells[i] << " read as " << table.columns[0][i] << ", from_chars " << expected;
  }
}

// Logs written at full precision (75.680000000001812: 17 digits, a mantissa above 2^53) take the
// one-pass reading's extended-precision conversion, which must also give from_chars' double bit
// for bit: random 16- to 19-digit mantissas with exponents from -30 to +30, random doubles
// printed with 16 to 19 significant digits, and decimals that lie exactly halfway between two
// doubles (N / 2^j, N odd with 54 bits, and such integers written with an exponent), where
// rounding twice would go wrong.
TEST(ReadCsvText, FullPrecisionCellsAreTheDoublesFromCharsReads) {
  std::mt19937_64 rng(20261222);
  std::vector<std::string> cells;
  const auto digits = [&](int n) {
    std::string d(1, static_cast<char>('1' + rng() % 9));
    for (int i = 1; i < n; ++i) d += static_cast<char>('0' + rng() % 10);
    return d;
  };
  for (int i = 0; i < 60000; ++i) {
    std::string d = digits(16 + static_cast<int>(rng() % 4));
    const int point = static_cast<int>(rng() % (d.size() + 1));
    if (point < static_cast<int>(d.size())) d.insert(static_cast<std::size_t>(point), ".");
    if (rng() % 3 == 0) d += "e" + std::to_string(static_cast<int>(rng() % 61) - 30);
    cells.push_back((rng() % 4 == 0 ? "-" : "") + d);
  }
  char text_buffer[64];
  for (int i = 0; i < 30000; ++i) {
    std::uint64_t bits = (rng() % 2046 + 1) << 52 | (rng() & ((std::uint64_t{1} << 52) - 1));
    double x = 0.0;
    std::memcpy(&x, &bits, sizeof x);
    int exponent = 0;
    x = std::ldexp(std::frexp(x, &exponent), static_cast<int>(rng() % 120) - 60);
    for (const char* format : {"%.17g", "%.18g", "%.19g", "%.16g"}) {
      std::snprintf(text_buffer, sizeof text_buffer, format, x);
      cells.emplace_back(text_buffer);
    }
  }
  for (int i = 0; i < 20000; ++i) {
    // N / 2^j with N odd in [2^53, 2^54): N * 5^j with the point j places from the right.
    const std::uint64_t n = (std::uint64_t{1} << 53) | (rng() & ((std::uint64_t{1} << 53) - 1)) | 1;
    const int j = 1 + static_cast<int>(rng() % 3);
    std::uint64_t scaled = n;  // below 2^54 * 125 < 2^61
    for (int k = 0; k < j; ++k) scaled *= 5;
    std::string d = std::to_string(scaled);
    d.insert(d.size() - static_cast<std::size_t>(j), ".");
    cells.push_back(d);
    // An integer midpoint N * 2^(t + k) written as m e k: N = q 5^k odd in [2^53, 2^54), and
    // m = q 2^t, above 2^53 and below 10^19.
    const int k = 1 + static_cast<int>(rng() % 8);
    std::uint64_t five = 1;
    for (int t = 0; t < k; ++t) five *= 5;
    const std::uint64_t lo = ((std::uint64_t{1} << 53) + five - 1) / five;
    const std::uint64_t hi = ((std::uint64_t{1} << 54) - 1) / five;
    const std::uint64_t q = (lo + rng() % (hi - lo)) | 1;
    if (q > hi) continue;
    int t = 0;
    while ((q << t) <= (std::uint64_t{1} << 53)) ++t;
    t += static_cast<int>(rng() % 4);
    const std::uint64_t m = q << t;
    if ((m >> t) != q || m >= std::uint64_t{10000000000000000000u}) continue;
    cells.push_back(std::to_string(m) + "e" + std::to_string(k));
  }
  std::string text = "x,k\n";
  for (std::size_t i = 0; i < cells.size(); ++i) text += cells[i] + "," + std::to_string(i) + "\n";
  const CsvTable table = ReadCsvText(text, "log.csv", {});
  ASSERT_EQ(table.rows(), cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    double expected = 0.0;
    const std::string& cell = cells[i];
    const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), expected);
    ASSERT_TRUE(ec == std::errc() && ptr == cell.data() + cell.size()) << cell;
    ASSERT_EQ(std::memcmp(&table.columns[0][i], &expected, sizeof expected), 0)
        << cell << " read as " << table.columns[0][i] << ", from_chars " << expected;
  }
}

// The one-pass reading moves its rows into the columns a block at a time: across many blocks,
// with blank lines (read by the careful path) between them and a last line without its newline,
// every value lands in its row, in file order, with its file line, also with a column not kept.
TEST(ReadCsvText, RowsKeepTheirOrderAcrossBlocksAndCarefulLines) {
  std::string text = "i,twice,line\n";
  std::size_t line = 1;
  std::vector<double> lines;
  const std::size_t rows = 50000;
  for (std::size_t r = 0; r < rows; ++r) {
    if (r % 7001 == 3) {
      text += "\n";
      ++line;
    }
    ++line;
    lines.push_back(static_cast<double>(line));
    text += std::to_string(r) + "," + std::to_string(2 * r) + ".5," + std::to_string(line);
    if (r + 1 < rows) text += "\n";
  }
  CsvOptions odd;
  odd.keep = [](const std::vector<std::string>& names) {
    std::vector<bool> keep(names.size(), true);
    keep[1] = false;
    return keep;
  };
  CsvOptions careful;
  careful.one_pass = false;
  for (const CsvOptions& options : {CsvOptions{}, odd, careful}) {
    const CsvTable t = ReadCsvText(text, "log.csv", options);
    ASSERT_EQ(t.rows(), rows);
    ASSERT_EQ(t.columns[0].size(), rows);
    EXPECT_EQ(t.columns[1].size(), options.keep ? 0u : rows);
    EXPECT_EQ(t.columns[2], lines);
    for (std::size_t r = 0; r < rows; ++r) {
      ASSERT_EQ(t.columns[0][r], static_cast<double>(r)) << "row " << r;
      if (!options.keep) {
        ASSERT_EQ(t.columns[1][r], 2.0 * static_cast<double>(r) + 0.5) << "row " << r;
      }
      ASSERT_EQ(t.line(r), static_cast<std::size_t>(lines[r])) << "row " << r;
    }
  }
}

// A delimiter that numbers are written with ('.', 'e', a digit, a sign) splits the cells before
// they are read, as the careful path does; a manifest refuses such a delimiter where it is written.
TEST(ReadCsvText, ADelimiterThatNumbersHoldSplitsCellsFirst) {
  for (const char delimiter : {'.', 'e', '5', '-'}) {
    CsvOptions options;
    options.header = false;
    options.delimiter = delimiter;
    const std::string d(1, delimiter);
    const CsvTable t = ReadCsvText("1" + d + "2" + d + "3\n4" + d + "6" + d + "7\n", "log.csv", options);
    ASSERT_EQ(t.rows(), 2u) << delimiter;
    ASSERT_EQ(t.columns.size(), 3u) << delimiter;
    EXPECT_EQ(t.columns[0][1], 4.0);
    EXPECT_EQ(t.columns[2][1], 7.0);
  }
  // Where the one-pass reading, taking the delimiter for part of a number, found as many cells
  // as the row should have: a ragged row was accepted, or a cell read as another number.
  for (const char delimiter : {'.', 'e'}) {
    CsvOptions options;
    options.delimiter = delimiter;
    const std::string d(1, delimiter);
    EXPECT_THAT(ErrorOf([&] { (void)ReadCsvText("x" + d + "y\n1" + d + "5" + d + "2\n", "log.csv", options); }),
                HasSubstr("log.csv:2: ragged row: 3 fields, expected 2"))
        << delimiter;
  }
  CsvOptions zero;
  zero.delimiter = '0';
  const CsvTable z = ReadCsvText("a\n10\n", "log.csv", zero);  // "1" and a trailing delimiter
  ASSERT_EQ(z.rows(), 1u);
  EXPECT_EQ(z.columns[0][0], 1.0);
  ManifestOptions lax;
  lax.check_files = false;
  const std::string manifest = "format: omnitune-dataset/1\nname: x\nread: {delimiter: '.'}\n"
                               "experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y}\n";
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(manifest, "m.yaml", lax); }),
              HasSubstr("m.yaml:3:19: read.delimiter: found '.', a character that numbers are written with"));
}

// A time base in the wrong unit (a scale of 1e-200) was accepted: tau of 1e-21 s, a sample
// period written as 0, and 130 KB of Ceres' solver log on stderr. The median time step must be a
// sample period of at most 1 MHz.
TEST(LoadExperimentText, ATimeBaseOfAbsurdRateIsRefused) {
  std::string log = "t,u,y\n";
  for (int k = 0; k < 20; ++k) log += std::to_string(k) + "e-200," + std::to_string(k % 5) + ",1\n";
  const std::string manifest = "format: omnitune-dataset/1\nname: fast\n"
                               "experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y}\n";
  ManifestOptions lax;
  lax.check_files = false;
  const Dataset ds = ParseManifest(manifest, "m.yaml", lax);
  EXPECT_THAT(ErrorOf([&] { (void)LoadExperimentText(ds, ds.experiments[0], log); }),
              HasSubstr("m.yaml:4:5: experiments[0].read.time: the median time step of log.csv is 1e-200 s, expected "
                        "between 1e-06 s and 1000 s"));
}

// A log of a header and no data rows, read with a window: the window check read the first and
// last time of the empty series (undefined behaviour; fuzz_manifest's finding of 2026-12-21).
// Now the count of samples is what is refused, with or without a window.
TEST(LoadExperimentText, AHeaderWithoutRowsIsRefusedWithAWindowToo) {
  ManifestOptions lax;
  lax.check_files = false;
  for (const std::string window : {"", ", window: [0.0, 0.3]"}) {
    const std::string manifest = "format: omnitune-dataset/1\nname: x\nexperiments:\n"
                                 "  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y" +
                                 window + "}\n";
    const Dataset ds = ParseManifest(manifest, "m.yaml", lax);
    for (const std::string log : {"t,u,y\n", "t,u,y\n\n\n", "t,u,y"}) {
      EXPECT_THAT(ErrorOf([&] { (void)LoadExperimentText(ds, ds.experiments[0], log); }),
                  HasSubstr("m.yaml:4:5: experiments[0]: only 0 samples in log.csv, expected at least 10"))
          << window << " " << log;
    }
  }
}

// yaml-cpp's Load reads the first document of a stream: a second one (after ---, or content
// after ...) was silently ignored.
TEST(ParseManifest, ASecondYamlDocumentIsRefusedWhereItStarts) {
  ManifestOptions lax;
  lax.check_files = false;
  const std::string one = "format: omnitune-dataset/1\nname: x\n"
                          "experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y}\n";
  EXPECT_NO_THROW((void)ParseManifest("---\n" + one, "m.yaml", lax));
  EXPECT_NO_THROW((void)ParseManifest(one + "...\n", "m.yaml", lax));
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(one + "---\nformat: garbage\n", "m.yaml", lax); }),
              HasSubstr("m.yaml:6:1: a second YAML document, expected one document per file"));
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(one + "...\nname: other\n", "m.yaml", lax); }),
              HasSubstr("m.yaml:6:1: a second YAML document"));
  // Empty or null documents after the first hold nothing that could be ignored.
  EXPECT_NO_THROW((void)ParseManifest(one + "---\n---\n~\n...\n", "m.yaml", lax));
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(one + "---\n---\n- [1, 2\n", "m.yaml", lax); }),
              HasSubstr("m.yaml:7:1: a second YAML document"));
  // A syntax error after the first document is an error too (Load never looked there).
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(one + "---\n@x\n", "m.yaml", lax); }),
              HasSubstr("m.yaml:6:1: YAML syntax error"));
}

// The second document is refused where it starts, before the parser goes through it: one that
// would expand to 10^9 nodes (nested aliases) ends in a message, not in memory or time.
TEST(ParseManifest, ASecondDocumentIsRefusedBeforeItIsRead) {
  ManifestOptions lax;
  lax.check_files = false;
  std::string bomb = "---\na0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 10; ++i) {
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) bomb += (k ? ", *a" : "*a") + std::to_string(i - 1);
    bomb += "]\n";
  }
  for (int k = 0; k < 20000; ++k) bomb += "b" + std::to_string(k) + ": *a9\n";
  const std::string one = "format: omnitune-dataset/1\nname: x\n"
                          "experiments:\n  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y}\n";
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(one + bomb, "m.yaml", lax); }),
              HasSubstr("m.yaml:6:1: a second YAML document"));
}

std::string InMemoryManifest(const std::string& experiments) {
  return "format: omnitune-dataset/1\nname: lean\n"
         "robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}\n"
         "channels:\n  V: u * 2\n  W: V + col3\n  Unused: z * 3\n  Late: t * 10\n"
         "experiments:\n" + experiments;
}

// muparser evaluates an assignment and overwrites the column it names: refused where it is
// written, comparisons still accepted.
TEST(ParseManifest, AnAssignmentInAnExpressionIsRefusedWhereItIsWritten) {
  ManifestOptions lax;
  lax.check_files = false;
  const std::string exp = "  - {kind: wheel_step, motion: v, file: log.csv, input: V, output: W}\n";
  std::string m = InMemoryManifest(exp);
  m.replace(m.find("V: u * 2"), 8, "V: u = 3");
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(m, "/d/m.yaml", lax); }),
              HasSubstr("/d/m.yaml:5:6: channels.V: 'u = 3' assigns a value, expected an expression of columns"));
  m = InMemoryManifest(exp);
  m.replace(m.find("V: u * 2"), 8, "V: u += 3");
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(m, "/d/m.yaml", lax); }), HasSubstr("assigns a value"));
  m = InMemoryManifest(exp);
  m.replace(m.find("V: u * 2"), 8, "V: (u >= 1) * (u <= 2) * (u == 2) * (u != 0)");
  EXPECT_EQ(ErrorOf([&] { (void)ParseManifest(m, "/d/m.yaml", lax); }), "");
  m = InMemoryManifest(exp) + "read: {time: t = 1}\n";
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(m, "/d/m.yaml", lax); }), HasSubstr("read.time: 't = 1' assigns a value"));
}

TEST(ParseManifest, SameDatasetAsTheFileAndFilesCheckedOnlyWhenAsked) {
  TempDir dir;
  WriteFile(dir / "log.csv", kLog);
  const std::string m = InMemoryManifest("  - {kind: wheel_step, motion: v, file: log.csv, input: V, output: W}\n");
  WriteFile(dir / "m.yaml", m);
  const Dataset file = LoadManifest(dir / "m.yaml");
  const Dataset text = ParseManifest(m, dir / "m.yaml");
  ASSERT_EQ(text.experiments.size(), 1u);
  EXPECT_EQ(text.experiments[0].path, file.experiments[0].path);
  EXPECT_EQ(text.name, "lean");
  const std::string missing = InMemoryManifest("  - {kind: wheel_step, motion: v, file: nowhere.csv, input: V, output: W}\n");
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(missing, dir / "m.yaml"); }), HasSubstr("nowhere.csv' not found"));
  ManifestOptions lax;
  lax.check_files = false;
  const Dataset unchecked = ParseManifest(missing, dir / "m.yaml", lax);
  const TimeSeries s = LoadExperimentText(unchecked, unchecked.experiments[0], kLog);
  EXPECT_DOUBLE_EQ(s.Channel("W")[3], 4.0 + 1.2);
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest("format: [", dir / "m.yaml"); }), HasSubstr("m.yaml:1:"));
}

// The lean reading keeps the used channels (identical to the full reading's) and nothing else;
// a bad value in a column nothing uses is still refused.
TEST(LoadExperiment, OnlyUsedKeepsTheUsedChannelsUnchanged) {
  TempDir dir;
  WriteFile(dir / "log.csv", kLog);
  const std::vector<std::string> experiments = {
      "  - {kind: wheel_step, motion: v, file: log.csv, input: V, output: W}\n",
      "  - {kind: wheel_step, motion: v, file: log.csv, input: col2, output: t}\n",       // aliases, time
      "  - {kind: wheel_step, motion: v, file: log.csv, input: Late, output: y}\n",       // a channel of t
      "  - {kind: body_step, motion: w, file: log.csv, input: u, output: w, body_velocity: [u, y, V]}\n",
      "  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y, read: {sample_period: 'z * 0.001'}}\n",
      "  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y, read: {time: 't * 2 + z'}}\n",
  };
  for (const std::string& e : experiments) {
    SCOPED_TRACE(e);
    WriteFile(dir / "m.yaml", InMemoryManifest(e));
    const Dataset ds = LoadManifest(dir / "m.yaml");
    const ExperimentSpec& x = ds.experiments[0];
    const TimeSeries full = LoadExperiment(ds, x);
    const TimeSeries lean = LoadExperiment(ds, x, LoadOptions{true});
    EXPECT_EQ(lean.time(), full.time());
    std::vector<std::string> want = x.input;
    want.insert(want.end(), x.output.begin(), x.output.end());
    std::sort(want.begin(), want.end());
    want.erase(std::unique(want.begin(), want.end()), want.end());
    std::vector<std::string> kept = lean.channel_names();
    std::sort(kept.begin(), kept.end());
    EXPECT_EQ(kept, want);
    for (const auto& n : kept) EXPECT_EQ(lean.Channel(n), full.Channel(n)) << n;
    EXPECT_GT(full.channel_names().size(), kept.size());
  }
  WriteFile(dir / "bad.csv", kLog + "0.12,1,0.6,oops\n");
  WriteFile(dir / "m.yaml", InMemoryManifest("  - {kind: wheel_step, motion: v, file: bad.csv, input: u, output: y}\n"));
  const Dataset ds = LoadManifest(dir / "m.yaml");
  EXPECT_THAT(ErrorOf([&] { (void)LoadExperiment(ds, ds.experiments[0], LoadOptions{true}); }),
              HasSubstr("bad.csv:15:4: non-numeric cell 'oops'"));
}

// The real-shaped simulated dataset: every experiment's used channels are the same either way.
TEST(LoadExperiment, OnlyUsedOnTheSimulatedDataset) {
  const Dataset ds = LoadManifest(::omnitune::testing::SourceDir() + "/datasets/sim-5dpo/dataset.yaml");
  for (const ExperimentSpec& x : ds.experiments) {
    const TimeSeries full = LoadExperiment(ds, x);
    const TimeSeries lean = LoadExperiment(ds, x, LoadOptions{true});
    EXPECT_EQ(lean.time(), full.time());
    for (const auto& n : x.output) EXPECT_EQ(lean.Channel(n), full.Channel(n)) << x.file << " " << n;
    for (const auto& n : x.input) EXPECT_EQ(lean.Channel(n), full.Channel(n)) << x.file << " " << n;
  }
}

// A 355 KB manifest of 3,000 channels and 3,000 experiments on one small log asked inspect for
// 24 GB (killed by the system): every experiment evaluates and holds the channels that apply to
// it. The counts are bounded where they are read, before the channels are copied.
TEST(ParseManifest, ChannelAndExperimentCountsAreBounded) {
  ManifestOptions lax;
  lax.check_files = false;
  auto channels = [](std::size_t n, const std::string& indent, const std::string& stem = "c") {
    std::string text;
    for (std::size_t k = 0; k < n; ++k) text += indent + stem + std::to_string(k) + ": u + " + std::to_string(k) + "\n";
    return text;
  };
  const std::string head = "format: omnitune-dataset/1\nname: x\n";
  const std::string one = "  - {kind: wheel_step, motion: v, file: log.csv, input: u, output: y}\n";
  auto experiments = [&](std::size_t n) {
    std::string text = "experiments:\n";
    for (std::size_t k = 0; k < n; ++k) text += one;
    return text;
  };
  // At the bounds: accepted.
  EXPECT_NO_THROW((void)ParseManifest(head + "channels:\n" + channels(kMaxChannels, "  ") + experiments(1), "m.yaml", lax));
  EXPECT_NO_THROW((void)ParseManifest(head + experiments(kMaxExperiments), "m.yaml", lax));
  // One more channel in the manifest, or in an experiment beside the manifest's.
  EXPECT_THAT(ErrorOf([&] {
                (void)ParseManifest(head + "channels:\n" + channels(kMaxChannels + 1, "  ") + experiments(1), "m.yaml", lax);
              }),
              HasSubstr("m.yaml:4:3: channels: 1001 channels, expected at most 1000 derived channels per experiment"));
  const std::string own = head + "channels:\n" + channels(600, "  ") + "experiments:\n" +
                          "  - kind: wheel_step\n    motion: v\n    file: log.csv\n    input: u\n    output: y\n"
                          "    channels:\n" + channels(401, "      ", "own");
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(own, "m.yaml", lax); }),
              HasSubstr("experiments[0].channels: 1001 channels with the manifest's 600, expected at most 1000"));
  // An experiment's own channels that replace the manifest's are not counted twice.
  const std::string replaced = head + "channels:\n" + channels(600, "  ") + "experiments:\n" +
                               "  - kind: wheel_step\n    motion: v\n    file: log.csv\n    input: u\n    output: y\n"
                               "    channels:\n" + channels(500, "      ");
  EXPECT_NO_THROW((void)ParseManifest(replaced, "m.yaml", lax));
  // One experiment too many.
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(head + experiments(kMaxExperiments + 1), "m.yaml", lax); }),
              HasSubstr("m.yaml:4:3: experiments: 10001 experiments, expected at most 10000 (split the dataset"));
  // The sum over the experiments: 1,000 manifest-wide channels for 1,001 experiments.
  EXPECT_THAT(ErrorOf([&] {
                (void)ParseManifest(head + "channels:\n" + channels(kMaxChannels, "  ") + experiments(1001), "m.yaml",
                                    lax);
              }),
              HasSubstr("experiments[1000]: experiments[0..1000] use 1001000 derived channels in all (each "
                        "evaluates the 1000 manifest-wide channels), expected at most 1000000"));
}

// `from_filename: '(a*)*b'` on a 60-character file name ran for more than a minute with a
// backtracking matcher, a pattern nested 20,000 deep crashed a recursive compiler, and nested
// lookaheads grew as n^depth. The pattern is RE2's (linear time, bounded memory) and at most as
// long as a file name; what RE2 cannot do (back-references, look-around) is refused where it is
// written.
TEST(ParseManifest, FileNamePatternsCannotHangOrCrash) {
  ManifestOptions lax;
  lax.check_files = false;
  const std::string name = std::string(60, 'a') + ".csv";
  auto manifest = [&](const std::string& pattern) {
    return "format: omnitune-dataset/1\nname: x\nchannels:\n  run: {from_filename: '" + pattern +
           "'}\nexperiments:\n  - {kind: wheel_step, motion: v, file: " + name + ", input: u, output: y}\n";
  };
  const std::string log = "t,u,y\n0,0,0\n0.01,1,0\n0.02,1,1\n";
  const Dataset slow = ParseManifest(manifest("(a*)*b"), "m.yaml", lax);
  EXPECT_THAT(ErrorOf([&] { (void)LoadExperimentText(slow, slow.experiments[0], log); }),
              HasSubstr("m.yaml:4:8: channels.run.from_filename: pattern '(a*)*b' does not match the file name"));
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(manifest(std::string(20000, '(') + "a" + std::string(20000, ')')), "m.yaml", lax); }),
              HasSubstr("channels.run.from_filename: pattern '(((("));
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(manifest(std::string(20000, '(') + "a" + std::string(20000, ')')), "m.yaml", lax); }),
              HasSubstr("of 40001 bytes, expected at most 255 (the longest file name)"));
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(manifest("(a)\\1"), "m.yaml", lax); }),
              HasSubstr("channels.run.from_filename: pattern '(a)\\1' is not a valid regular expression"));
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(manifest("(?=(?=(?=(?=(?=a*)a*)a*)a*)a*)([0-9]+)"), "m.yaml", lax); }),
              HasSubstr("is not a valid regular expression"));
  // What leftmost-longest matching cannot honour (a lazy quantifier would act greedy) or would make slow
  // (counted repetitions multiply the automaton) is refused with the reason.
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(manifest("v([0-9]+?)_"), "m.yaml", lax); }),
              HasSubstr("pattern 'v([0-9]+?)_' has a lazy quantifier ('+?')"));
  EXPECT_THAT(ErrorOf([&] { (void)ParseManifest(manifest("(a{0,150}){0,300}"), "m.yaml", lax); }),
              HasSubstr("counted repetitions ({n,m}) whose counts multiply to more than 255"));
  EXPECT_NO_THROW((void)ParseManifest(manifest("(?:x)?a{3}([0-9]{1,8})[?*]"), "m.yaml", lax));
  // What the patterns are for still works: the group's number becomes a constant channel.
  const Dataset ok = ParseManifest(manifest("(a{3})a*\\.csv"), "m.yaml", lax);
  EXPECT_THAT(ErrorOf([&] { (void)LoadExperimentText(ok, ok.experiments[0], log); }),
              HasSubstr("the group captures 'aaa' in the file name"));
}

}  // namespace
}  // namespace omnitune::ident
