#pragma once
// The score document (omnitune-score/1) and its tables, shared by score, calibrate and pipeline.

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "omnitune/workflow/context.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/evaluation/score.h"

namespace omnitune::workflow {

/// Loads a manifest and extracts its trajectory runs (std::invalid_argument if it has none).
[[nodiscard]] std::vector<evaluation::RecordedRun> LoadRecordedRuns(const std::string& manifest, const GlobalOptions& g,
                                                               std::size_t drop_first = 0);

/// The metrics of one run as JSON (the names of omnitune-validation/1).
[[nodiscard]] nlohmann::json MetricsJson(const evaluation::TrackingMetrics& m);

/// e_h(M) curves as JSON.
[[nodiscard]] nlohmann::json CurvesJson(const std::vector<evaluation::ScoreCurve>& curves);

/// The whole omnitune-score/1 document; `models` (may be null) adds the comparison with the
/// step-identified body models.
[[nodiscard]] nlohmann::json ScoreJson(const std::string& dataset, const std::vector<evaluation::RecordedRun>& runs,
                                       const std::vector<evaluation::ScoredRun>& scored,
                                       const tuning::ModelsInput* models);

/// The human-readable tables of a score document.
[[nodiscard]] std::string ScoreTables(const nlohmann::json& doc);

}  // namespace omnitune::workflow
