#pragma once
/// Runtime configurations generated from a controller configuration (`omnitune export`).
///
/// - ROS 2 parameter file: `<node>: {ros__parameters: {...}}` with nested groups robot,
///   wheel_pi, dead_zone, pose.{v,vn,w}, feedforward; every real value written as a double
///   (with a decimal point) so that ROS 2 types them as double parameters; M per speed as two
///   parallel arrays feedforward.window_speeds (double[]) and feedforward.window_M (integer[]).
/// - ROS 1 parameter YAML: the same tree under a namespace key (for `rosparam load`).
/// - C/C++ firmware header: `static constexpr` (C++) or `static const` (C) values with their
///   units in comments, an include guard, per-axis feed-forward gains of eq. 9.
/// - JSON: the controller document itself.
///
/// The margins block of the document is informational and is not exported.

#include <string>

#include "omnitune/tuning/controller_config.h"

namespace omnitune::tuning {

/// ROS 2 parameter file for node `node` (a valid ROS name: [A-Za-z_][A-Za-z0-9_/]*).
[[nodiscard]] std::string ExportRos2(const ControllerConfig& config, const std::string& node = "omni_controller");

/// ROS 1 parameter YAML under namespace `ns` (empty: parameters at the top level).
[[nodiscard]] std::string ExportRos1(const ControllerConfig& config, const std::string& ns = "omni_controller");

/// C/C++ header; identifiers start with `prefix` (a C identifier, e.g. "omnitune").
[[nodiscard]] std::string ExportHeader(const ControllerConfig& config, const std::string& prefix = "omnitune");

}  // namespace omnitune::tuning
