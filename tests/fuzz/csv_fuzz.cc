// libFuzzer target: the CSV reader, its options chosen by the first byte. Three readings must
// agree: every column stored, every other one stored, and every row through the careful path.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "omnitune/ident/csv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  omnitune::ident::CsvOptions options;
  const std::uint8_t mode = data[0];
  options.header = (mode & 1) != 0;
  options.glued_header = options.header && (mode & 2) != 0;
  // Bit 7: '.', a delimiter that numbers hold (the one-pass reading is then off).
  options.delimiter = (mode & 0x80) != 0 ? '.' : ",;\t "[(mode >> 2) & 3];
  options.skip_lines = (mode >> 4) & 3;
  if ((mode & 0x40) != 0) options.columns = {"t", "a", "b"};
  const std::string_view text = omnitune::fuzz::Text(data + 1, size - 1);
  // The same text with every other column left unstored: those cells are only checked, and the
  // outcome (the stored values, or the message) must not change.
  omnitune::ident::CsvOptions odd = options;
  odd.keep = [](const std::vector<std::string>& names) {
    std::vector<bool> keep(names.size(), false);
    for (std::size_t c = 0; c < keep.size(); c += 2) keep[c] = true;
    return keep;
  };
  std::string all_error, odd_error;
  omnitune::ident::CsvTable all, half;
  try {
    all = omnitune::ident::ReadCsvText(text, "log.csv", options);
  } catch (const std::invalid_argument& e) {
    all_error = e.what();
  }
  try {
    half = omnitune::ident::ReadCsvText(text, "log.csv", odd);
  } catch (const std::invalid_argument& e) {
    odd_error = e.what();
  }
  // Every row the careful way (split, then from_chars per cell): the same table, bit for bit,
  // or the same message.
  omnitune::ident::CsvOptions careful = options;
  careful.one_pass = false;
  std::string careful_error;
  omnitune::ident::CsvTable slow;
  try {
    slow = omnitune::ident::ReadCsvText(text, "log.csv", careful);
  } catch (const std::invalid_argument& e) {
    careful_error = e.what();
  }
  if (odd_error != all_error || careful_error != all_error) std::abort();
  if (all_error.empty()) {
    if (slow.rows() != all.rows() || slow.columns.size() != all.columns.size() || slow.names != all.names) std::abort();
    for (std::size_t c = 0; c < all.columns.size(); ++c) {
      if (slow.columns[c].size() != all.columns[c].size()) std::abort();
      for (std::size_t r = 0; r < all.columns[c].size(); ++r) {
        if (std::memcmp(&slow.columns[c][r], &all.columns[c][r], sizeof(double)) != 0) std::abort();
        if (slow.line(r) != all.line(r)) std::abort();
      }
    }
  }
  if (!all_error.empty()) return 0;
  for (const auto& column : all.columns) {
    if (column.size() != all.rows()) std::abort();  // every column has every row
  }
  if (half.rows() != all.rows() || half.columns.size() != all.columns.size()) std::abort();
  for (std::size_t c = 0; c < all.columns.size(); ++c) {
    const auto& expected = c % 2 == 0 ? all.columns[c] : std::vector<double>{};
    if (half.columns[c].size() != expected.size()) std::abort();
    for (std::size_t r = 0; r < expected.size(); ++r) {
      // Bit for bit: a stored value must not depend on which other columns are stored.
      if (std::memcmp(&half.columns[c][r], &expected[r], sizeof(double)) != 0) std::abort();
    }
  }
  return 0;
}
