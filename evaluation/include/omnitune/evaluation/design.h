#pragma once
/// The controller-design types and functions (omnitune::tuning) that the evaluation takes and
/// calls, by their names in omnitune::evaluation.

#include "omnitune/tuning/bessel.h"
#include "omnitune/tuning/bessel_pd.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/export.h"
#include "omnitune/tuning/feedforward.h"
#include "omnitune/tuning/first_order.h"
#include "omnitune/tuning/imc_pi.h"
#include "omnitune/tuning/inputs.h"
#include "omnitune/tuning/margins.h"

namespace omnitune::evaluation {

using tuning::BesselPdOptions;
using tuning::BesselPdResult;
using tuning::BesselPoles;
using tuning::BesselSource;
using tuning::CheckForExport;
using tuning::ComputeMargins;
using tuning::ComputedBesselPoles;
using tuning::ControllerConfig;
using tuning::DeadZoneConfig;
using tuning::DeadzoneInput;
using tuning::DiscreteSystem;
using tuning::ExportCheck;
using tuning::FeedforwardConfig;
using tuning::FeedforwardFor;
using tuning::FeedforwardGains;
using tuning::FirstOrderModel;
using tuning::FrequencyResponse;
using tuning::FutureWindowSize;
using tuning::GroupStatistic;
using tuning::GroupStatistics;
using tuning::ImcPiOptions;
using tuning::ImcPiResult;
using tuning::LoopMargins;
using tuning::MarginFigures;
using tuning::MarginOptions;
using tuning::MarginsConfig;
using tuning::ModelsInput;
using tuning::ParameterSpread;
using tuning::PoseAxisConfig;
using tuning::PoseConfig;
using tuning::PosePdLoop;
using tuning::ReadControllerConfig;
using tuning::RegionBox;
using tuning::RuntimeConfigFrom;
using tuning::Series;
using tuning::SettlingTime;
using tuning::TuneBesselPd;
using tuning::TuneImcPi;
using tuning::ValidateControllerConfig;
using tuning::WheelPiConfig;
using tuning::WheelPiLoop;
using tuning::WheelSegmentFit;
using tuning::WindowSize;
using tuning::WriteControllerYaml;
using tuning::ZohDiscretize;
using tuning::kMaxWindowSizes;
using tuning::kMinWindowSize;

}  // namespace omnitune::evaluation
