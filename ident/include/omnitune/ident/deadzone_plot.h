#pragma once
/// Plot of one dead-zone trial (omnitune deadzone --plots): the staircase and the wheel speeds
/// with what the analysis read from them.

#include <string>
#include <vector>

#include "omnitune/ident/deadzone.h"
#include "omnitune/ident/plot.h"
#include "omnitune/ident/timeseries.h"

namespace omnitune::ident {

/// Writes a two-panel plot to `path` (*.png or *.svg): top, every input [V] over time with the
/// dead zone (green) and breakaway (red) levels of the deciding wheel; bottom, every output
/// with the deciding channel's at-rest band (grey) and, at the middle of each hold, its
/// response (the median of the settled part, signed as the wheel turns): green at rest, red
/// moving, grey not entered from rest. Channels with the same samples are one line labelled
/// "V1 = V2 = V3"; both panels reserve the same legend width, so their time axes line up.
/// Throws std::invalid_argument for a bad path (see WritePlot).
void WriteDeadzonePlot(const std::string& path, const std::string& title, const TimeSeries& log,
                       const std::vector<std::string>& inputs,
                       const std::vector<std::string>& outputs, const DeadzoneTrialResult& result);

/// The two panels WriteDeadzonePlot draws (top, bottom), for other renderers and for tests.
[[nodiscard]] std::vector<Plot> DeadzonePlots(const std::string& title, const TimeSeries& log,
                                              const std::vector<std::string>& inputs,
                                              const std::vector<std::string>& outputs,
                                              const DeadzoneTrialResult& result);

}  // namespace omnitune::ident
