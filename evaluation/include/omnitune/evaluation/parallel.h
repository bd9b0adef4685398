#pragma once
/// The worker pool of the common library (omnitune/common/parallel.h), by its names in
/// omnitune::evaluation.

#include "omnitune/common/parallel.h"

namespace omnitune::evaluation {

using omnitune::common::ParallelFor;
using omnitune::common::WorkerCount;

}  // namespace omnitune::evaluation
