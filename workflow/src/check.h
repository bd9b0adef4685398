#pragma once
// What `omnitune check` finds, as a function of the loaded dataset and ident's report: RunCheck
// prints and returns it, the ident step runs it on its own fits and warns with its failures.
#include <string>
#include <vector>

#include "omnitune/ident/models.h"
#include "omnitune/workflow/commands.h"
#include "omnitune/workflow/context.h"

namespace omnitune::workflow {

/// One finding: an experiment (or the dataset, experiment -1), the check, and whether it fails.
struct CheckFinding {
  long experiment = -1;
  std::string file, check, detail, advice;
  enum class Level { kOk, kWarning, kFail } level = Level::kOk;
};

/// Per experiment and per parameter, whether the data determine the models (the checks of
/// docs/experiments.md), from the fits of `report` on `data` with the thresholds of `o`.
[[nodiscard]] std::vector<CheckFinding> CheckIdentifiability(const LoadedDataset& data, const ident::IdentReport& report,
                                                             const CheckOptions& o);

}  // namespace omnitune::workflow
