#pragma once
/// The `omnitune-deadzone/1` JSON document (docs/deadzone.md), built here as the
/// models document is built in models.h: one entry per trial (logged trials with their holds,
/// noise and per-direction results; hand-read rows of a table), the statistics per motion
/// (paper Table 2) and the compensation block (paper Algorithm 1) when there were trials.

#include <map>
#include <string>
#include <vector>

#include "omnitune/ident/dataset.h"
#include "omnitune/ident/deadzone.h"
#include "omnitune/ident/deadzone_table.h"
#include "omnitune/common/statistics.h"

namespace omnitune::ident {

using common::Median;
using common::Summarise;
using common::SummaryStatistics;

/// A logged trial and what AnalyseDeadzone read from it.
struct DeadzoneLoggedTrial {
  ExperimentSpec spec;
  DeadzoneTrialResult result;
};

/// Everything the document holds, in the order it is written.
struct DeadzoneDocument {
  std::vector<DeadzoneLoggedTrial> logged;  ///< first in "trials"
  std::string table_file;                   ///< the --table file ("" for none)
  std::vector<DeadzoneTableRow> table;      ///< then its rows
  std::map<std::string, SummaryStatistics> statistics;  ///< by DeadzoneGroup
  CompensationOptions compensation_options;
  CompensationResult compensation;  ///< written unless its status is kNoTrials
};

/// The document as JSON text (2-space indent, a final newline).
[[nodiscard]] std::string DeadzoneJson(const DeadzoneDocument& doc);

}  // namespace omnitune::ident
