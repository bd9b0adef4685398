#pragma once
/// Plot of one dead-zone trial (omnitune deadzone --plots): the staircase and the wheel speeds
/// with what the analysis read from them.

#include <string>
#include <vector>

#include "omnitune/ident/deadzone.h"
#include "omnitune/ident/timeseries.h"

namespace omnitune::ident {

/// Writes a two-panel plot to `path` (*.png or *.svg): top, every input [V] over time with the
/// dead zone (green) and breakaway (red) levels of the deciding wheel; bottom, every output
/// with the deciding channel's at-rest band (grey) and, at the middle of each hold, its
/// response (|median| of the settled part): green at rest, red moving, grey not entered from
/// rest. Throws std::invalid_argument for a bad path (see WritePlot).
void WriteDeadzonePlot(const std::string& path, const std::string& title, const TimeSeries& log,
                       const std::vector<std::string>& inputs,
                       const std::vector<std::string>& outputs, const DeadzoneTrialResult& result);

}  // namespace omnitune::ident
