// omnitune export --controller controller.yaml --format ros2|ros1|header|json [-o FILE] [--force]
#include <iostream>

#include "omnitune/workflow/context.h"
#include "omnitune/workflow/steps.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/export.h"

namespace omnitune::workflow {

ExportStepResult RunExportStep(const tuning::ControllerConfig& c, const ExportStepOptions& o, const GlobalOptions&) {
  const tuning::ExportFormat* format = tuning::FindExportFormat(o.format);
  if (!format) throw std::invalid_argument("--format: found '" + o.format + "', expected " + tuning::ExportFormatChoices());
  if (!c.has_pose && !format->wheel_only) {
    throw std::invalid_argument("--format " + o.format + ": " + o.source +
                                " has only the wheel loops (tuned without body models), and this format needs the pose "
                                "loop; expected --format firmware, or body_step experiments identified and tuned again");
  }
  if (o.fixed_point && format->write_files == nullptr) {
    throw std::invalid_argument("--fixed-point: only for --format firmware");
  }
  const tuning::ExportCheck check = tuning::CheckForExport(c);
  for (const auto& w : check.warnings) Warn(w);
  if (!check.accepted) {
    for (const auto& f : check.failures) Warn(f);
    if (!o.force) {
      Warn("export: the margins recomputed from " + o.source + " fail their acceptance; nothing written " +
           "(re-run tune, or --force to export anyway)");
      return {};
    }
    Warn("export: --force: exporting although the margins fail");
  }
  control::WriteOptions w;
  w.tool_version = OMNITUNE_VERSION;
  w.source = o.source;
  w.notes = check.notes;
  w.ros2_node = o.node;
  // ROS 1 has no `/**`: a namespace defaults to the node name unless that is a ROS 2 wildcard.
  w.ros1_namespace = o.ros1_namespace ? *o.ros1_namespace : (o.node.find('*') == std::string::npos ? o.node : "");
  w.header_prefix = o.prefix;
  w.fixed_point = o.fixed_point;
  ExportStepResult out;
  if (format->write_files != nullptr) {
    out.files = format->write_files(c, w);
  } else {
    out.text = format->write(c, w);
  }
  out.written = true;
  return out;
}


}  // namespace omnitune::workflow
