// libFuzzer target: the CSV reader, its options chosen by the first byte.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "omnitune/ident/csv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  omnitune::ident::CsvOptions options;
  const std::uint8_t mode = data[0];
  options.header = (mode & 1) != 0;
  options.glued_header = options.header && (mode & 2) != 0;
  options.delimiter = ",;\t "[(mode >> 2) & 3];
  options.skip_lines = (mode >> 4) & 3;
  if ((mode & 0x40) != 0) options.columns = {"t", "a", "b"};
  omnitune::fuzz::Guarded([&] {
    const auto table = omnitune::ident::ReadCsvText(omnitune::fuzz::Text(data + 1, size - 1), "log.csv", options);
    for (const auto& column : table.columns) {
      if (column.size() != table.rows()) std::abort();  // every column has every row
    }
  });
  return 0;
}
