#pragma once
/// The worker pool moved to the common library (omnitune/common/parallel.h); these names keep
/// the callers written against omnitune::tuning working.

#include "omnitune/common/parallel.h"

namespace omnitune::tuning {

using omnitune::common::ParallelFor;
using omnitune::common::WorkerCount;

}  // namespace omnitune::tuning
