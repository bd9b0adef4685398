#pragma once
/// Hand-read dead-zone trials: a CSV table of the voltage [V] up to which the robot stayed
/// still in each trial (paper section 3.2, the values behind Table 2).
///
/// Two layouts, recognised by the header row (names are case-insensitive, blanks trimmed):
/// - long: columns `motion` (v, vn or w) and `voltage` [V], one row per trial; other columns
///   (for example `trial`) are ignored;
/// - wide: one row per trial number, a column per motion named `v`, `vn`, `w` or `v_V`, `vn_V`,
///   `w_V` (the authors' `author_dead_zone_table.csv`); an empty cell is a missing trial.
/// Lines starting with `#` and blank lines are skipped. Cells may be wrapped in double quotes.

#include <cstddef>
#include <string>
#include <vector>

#include "omnitune/ident/dataset.h"

namespace omnitune::ident {

struct DeadzoneTableRow {
  control::Axis motion = control::Axis::kV;
  double voltage = 0.0;  ///< the trial's dead zone [V], > 0
  std::string trial;     ///< the trial column's text if there is one, else the row number
  std::size_t line = 0;  ///< 1-based line of the file
};

/// Reads a trial table. Throws std::invalid_argument "path:line:column: what, expected ..." on
/// a missing file, an unrecognised header, an unknown motion, or a voltage that is not a
/// finite positive number; and "path: no trial" when the table has no row.
[[nodiscard]] std::vector<DeadzoneTableRow> ReadDeadzoneTable(const std::string& path);

}  // namespace omnitune::ident
